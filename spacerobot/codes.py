"""Every status and law code of the package, in one place.

They are ``IntEnum`` members: plain integers to compiled code (Numba compares
and returns them as int64) and named values to people (``Status(3).name`` is
``"SINGULAR"``). Each enumeration has its messages beside it.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "Status",
    "STATUS_MESSAGES",
    "TrackingLaw",
    "VibrationLaw",
    "Redundancy",
    "PlanStatus",
    "PLAN_MESSAGES",
    "HomotopyStatus",
    "HOMOTOPY_MESSAGES",
    "Formulation",
    "ShootingStep",
    "SamplePart",
]


class Status(IntEnum):
    """How a closed-loop run (``spacerobot.simulation``) stands or ended."""

    RUNNING = -1
    FINISHED = 0
    DIVERGED = 1
    RICCATI_FAILED = 2
    SINGULAR = 3
    INTERRUPTED = 4


STATUS_MESSAGES = {
    Status.FINISHED: "reached the end of the simulation",
    Status.DIVERGED: "the state diverged",
    Status.RICCATI_FAILED: "the Riccati solver did not converge",
    Status.SINGULAR: "a mass matrix or the tracking system was singular",
    Status.INTERRUPTED: "interrupted",
}


class TrackingLaw(IntEnum):
    """The law that sets the rigid generalized force in the loop (Sec. 4.1), or a user's law."""

    ORIGINAL = 0  # Eqs. (4.4), (4.9), (4.10)
    MODIFIED = 1  # Eqs. (4.17), (4.22)-(4.34)
    USER_COMPILED = 2  # law(t, meas, params, Q), compiled with numba.njit
    USER_PYTHON = 3  # the same, a Python function called once per sample
    USER_COMPILED_INPUTS = 4  # a compiled law writing the inputs u = F (Q = G F)


class VibrationLaw(IntEnum):
    """The vibration control of Sec. 4.2."""

    NONE = 0
    NAIVE = 1  # Eqs. (4.43)-(4.48)
    MODIFIED = 2  # Eqs. (4.50)-(4.56)


class Redundancy(IntEnum):
    """The prescribed components of u_r (Sec. 4.3)."""

    ZERO = 0  # case 1, Eq. (4.58)
    BANG_BANG = 1  # case 2, Eq. (4.59)


class PlanStatus(IntEnum):
    """How a plan of Chapter 3 (``spacerobot.planning``) ended."""

    CONVERGED = 0
    NOT_CONVERGED = 1
    SINGULAR = 2
    UNREACHABLE = 3
    OUTPUT_MISMATCH = 4


PLAN_MESSAGES = {
    PlanStatus.CONVERGED: "converged: the plan meets the end conditions and realises the "
    "desired output",
    PlanStatus.NOT_CONVERGED: "the solver stopped before the end conditions were met",
    PlanStatus.SINGULAR: "J W^-1 J^T became singular along the trajectory",
    PlanStatus.UNREACHABLE: "the desired output leaves the reachable workspace",
    PlanStatus.OUTPUT_MISMATCH: "the plan does not realise the desired output to the tolerance",
}


class HomotopyStatus(IntEnum):
    """How a homotopy solve (``spacerobot.planning.homotopy``) ended."""

    CONVERGED = 0
    STEP_BUDGET = 1
    ARC_BUDGET = 2
    STEP_TOO_SMALL = 3
    RANK_DEFICIENT = 4
    NON_FINITE = 5
    JACOBIAN_BUDGET = 6
    CURVE_LOST = 7
    END_GAME_FAILED = 8


HOMOTOPY_MESSAGES = {
    HomotopyStatus.CONVERGED: "reached lambda = 1 and solved F(w) = 0",
    HomotopyStatus.STEP_BUDGET: "the step budget (max_steps) ran out before lambda reached 1",
    HomotopyStatus.ARC_BUDGET: "the arc-length budget (max_arclength) ran out before lambda "
    "reached 1; the zero curve may go to infinity",
    HomotopyStatus.STEP_TOO_SMALL: "the step size fell below its minimum: the correction failed "
    "at every step size tried",
    HomotopyStatus.RANK_DEFICIENT: "the Jacobian [d rho/d lambda, d rho/d w] lost full rank",
    HomotopyStatus.NON_FINITE: "a non-finite value appeared",
    HomotopyStatus.JACOBIAN_BUDGET: "the Jacobian-evaluation budget (max_jev) ran out",
    HomotopyStatus.CURVE_LOST: "the tracker lost the zero curve: every shorter step landed at "
    "lambda < 0",
    HomotopyStatus.END_GAME_FAILED: "the end game at lambda = 1 did not reach the tolerance on "
    "|F(w)|",
}


class Formulation(IntEnum):
    """The optimality conditions the planner integrates (Sec. 3.1)."""

    EULER = 0  # Eq. (3.21)
    PONTRYAGIN = 1  # Eq. (3.14)


class ShootingStep(IntEnum):
    """How the compiled integration of the planner's system stopped."""

    OK = 0
    SINGULAR = 1
    DIVERGED = 2


class ForwardStatus(IntEnum):
    """Outcome of one call of ``spacerobot.model.held.forward`` (qdd from q, qd, F)."""

    OK = 0
    BAD_LENGTH = 1  # a vector is not of length n: checked and converted by the caller
    NON_FINITE = 2  # an input holds NaN or inf
    NOT_POSITIVE_DEFINITE = 3  # M(q) has no Cholesky factor


class SamplePart(IntEnum):
    """What one entry into the compiled loop runs of each sample (``simulation.loop``)."""

    WHOLE = 0  # measure, control, log, plant: samples k0..k1-1
    BEGIN = 1  # measure and control sample k0 (a Python law acts next)
    END = 2  # apply the faults, log sample k0 and advance the plant
