"""Chapter 3, a target whose motion is known a priori: the optimal plan of the rigid robot
and the design of the first-order controller about it.

The planner works on any chain of L >= 2 links after the base (n = L + 2 planning
coordinates, :meth:`PlanningKinematics.from_description`); the dissertation's robot is
the case n = 5.

``kinematics``
    Planning coordinates, output map and desired output (Secs. 3.1, 3.4).
``shooting``
    The compiled optimality system and its variational equations.
``planner``
    :class:`Planner`: Eq. (3.30) solved by homotopy or Newton shooting (the
    module's docstring derives both formulations and their end conditions).
``homotopy``
    The probability-one homotopy of Eqs. (3.24)-(3.28).
``transcription``
    Direct transcription, an independent check and the default start.
``robustness``
    Success of the solvers against the distance of the initial guess.
``perturbation``
    Inverse dynamics (Eq. 2.22), the first-order system (Eq. 3.32), disturbance
    rejection and the finite-horizon LQR (Eqs. 3.33-3.39).
"""

from spacerobot import lazy
from spacerobot.planning.kinematics import (
    CASES,
    DesiredOutput,
    PlanningKinematics,
    dependent,
    example_output,
    project_onto_output,
    redundant,
)

#: What spacerobot.planning.planner exports through this package.
_PLANNER = (
    "Planner",
    "Trajectory",
    "Plan",
    "plan",
    "STATUS",
    "CONVERGED",
    "NOT_CONVERGED",
    "SINGULAR",
    "UNREACHABLE",
    "OUTPUT_MISMATCH",
)

__all__ = [
    "PlanningKinematics",
    "DesiredOutput",
    "example_output",
    "CASES",
    "project_onto_output",
    "redundant",
    "dependent",
    *_PLANNER,
    "Transcription",
    "transcribe",
    "robustness_table",
    "format_robustness",
]

# The planner and its compiled shooting map load on first use of these names: the planning
# kinematics (scenario checks) need no compiled code.
__getattr__ = lazy.exports(
    __name__,
    {
        **{name: "spacerobot.planning.planner" for name in _PLANNER},
        "Transcription": "spacerobot.planning.transcription",
        "transcribe": "spacerobot.planning.transcription",
        "robustness_table": "spacerobot.planning.robustness",
        "format_robustness": "spacerobot.planning.robustness",
    },
)
