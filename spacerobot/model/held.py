"""A robot's kernels and buffers bound once, for calls from Python at compiled speed.

``Robot.forward_dynamics`` is one compiled call. Entering a compiled function
from Python costs about 50 us per Numba first-class function argument (Numba
converts each one) and about 0.3 us per array; :func:`bind` converts this N's
kernels once and holds them with the robot's constants and buffers in a Numba
StructRef (:class:`HeldRobot`), so that :func:`forward` takes it and the four
vectors of the call. One cached compilation serves every N.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types
from numba.experimental import structref

from spacerobot.cache import entry, njit
from spacerobot.codes import ForwardStatus
from spacerobot.lazy import renamed
from spacerobot.model import dynamics
from spacerobot.model.kernels import MAT, SIGNATURES, VEC, by_arguments
from spacerobot.model.record import Record, define

__all__ = [
    "HeldRobot",
    "HELD_ROBOT_TYPE",
    "bind",
    "forward",
    "advance",
    "ForwardStatus",
]

# the codes of forward (spacerobot.codes.ForwardStatus), as the ints compiled code returns
OK = int(ForwardStatus.OK)
BAD_LENGTH = int(ForwardStatus.BAD_LENGTH)
NON_FINITE = int(ForwardStatus.NON_FINITE)
NOT_POSITIVE_DEFINITE = int(ForwardStatus.NOT_POSITIVE_DEFINITE)

_ARRAYS = ("p", "K", "G", "Q", "M", "h", "L")


class HeldRobotType(Record):
    """Numba type of :class:`HeldRobot`."""


class HeldRobot(structref.StructRefProxy):
    """Kernels, constants and buffers of one robot as compiled code holds them (:func:`bind`)."""


define(HeldRobot, HeldRobotType, ["mass_matrix", "velocity_term", *_ARRAYS])

#: The one Numba type of every HeldRobot (every N).
HELD_ROBOT_TYPE = HeldRobotType(
    [("mass_matrix", SIGNATURES["mass_matrix"]), ("velocity_term", SIGNATURES["velocity_term"])]
    + [(name, VEC if name in ("p", "Q", "h") else MAT) for name in _ARRAYS]
)


@entry(
    HELD_ROBOT_TYPE(
        SIGNATURES["mass_matrix"], SIGNATURES["velocity_term"], VEC, MAT, MAT, VEC, MAT, VEC, MAT
    )
)
def _new(mass_matrix, velocity_term, p, K, G, Q, M, h, L):
    rd = structref.new(HELD_ROBOT_TYPE)
    rd.mass_matrix = mass_matrix
    rd.velocity_term = velocity_term
    rd.p = p
    rd.K = K
    rd.G = G
    rd.Q = Q
    rd.M = M
    rd.h = h
    rd.L = L
    return rd


def bind(model, work):
    """The HeldRobot of a ``Model`` and its ``Workspace`` (whose Q, M, h, L it shares)."""
    k = model.kernels
    return _new(
        by_arguments("mass_matrix", k.mass_matrix),
        by_arguments("velocity_term", k.velocity_term),
        np.ascontiguousarray(model.p),
        np.ascontiguousarray(model.K),
        np.ascontiguousarray(model.G),
        work.Q,
        work.M,
        work.h,
        work.L,
    )


@entry(types.int64(HELD_ROBOT_TYPE, VEC, VEC, VEC, VEC))
def forward(rd, q, qd, F, qdd):
    """qdd of Eq. (2.19) under Q = G F, into qdd; a ``spacerobot.codes.ForwardStatus``.

    The explicit signature accepts only C-contiguous float64 vectors: anything
    else raises TypeError before the call, and the caller checks it the long way.
    """
    n = rd.K.shape[0]
    if q.shape[0] != n or qd.shape[0] != n or F.shape[0] != n or qdd.shape[0] != n:
        return BAD_LENGTH
    for i in range(n):
        if not (math.isfinite(q[i]) and math.isfinite(qd[i]) and math.isfinite(F[i])):
            return NON_FINITE
    return _forward(rd, q, qd, F, qdd)


@njit(cache=True)
def _input_forces(rd, F):
    """rd.Q = G F."""
    n = rd.K.shape[0]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += rd.G[i, j] * F[j]
        rd.Q[i] = s


@njit(cache=True)
def _forward(rd, q, qd, F, qdd):
    """`forward` after its checks."""
    _input_forces(rd, F)
    ok = dynamics.forward_dynamics(
        rd.mass_matrix, rd.velocity_term, q, qd, rd.Q, rd.p, rd.K, rd.M, rd.h, rd.L, qdd
    )
    return OK if ok else NOT_POSITIVE_DEFINITE


@entry(types.int64(HELD_ROBOT_TYPE, VEC, VEC, types.float64, types.int64, MAT, VEC, VEC))
def advance(rd, x, F, dt, steps, k, xs, qdd):
    """x = [q; qd] after `steps` classical RK4 steps of dt under Q = G F held, in place (k
    (4, 2n), xs (2n,) and qdd (n,) are the steps' buffers); a ``ForwardStatus``.

    ``dynamics.rk4_step`` under Q = G F, summed as :func:`forward` sums it: the numbers of
    calling :func:`forward` from Python at each stage and combining the stages with numpy.
    """
    n = rd.K.shape[0]
    if x.shape[0] != 2 * n or F.shape[0] != n or xs.shape[0] != 2 * n or qdd.shape[0] != n:
        return BAD_LENGTH
    if k.shape[0] != 4 or k.shape[1] != 2 * n:
        return BAD_LENGTH
    for i in range(n):
        if not (math.isfinite(x[i]) and math.isfinite(x[n + i]) and math.isfinite(F[i])):
            return NON_FINITE
    _input_forces(rd, F)
    for _ in range(steps):
        if not dynamics.rk4_step(
            rd.mass_matrix, rd.velocity_term, x, rd.Q, rd.p, rd.K, dt, k, xs, rd.M, rd.h, rd.L, qdd
        ):
            return NOT_POSITIVE_DEFINITE
    return OK


#: The old names, for a release (one suffix per role: Workspace for buffers, Constants
#: for what no algorithm writes).
__getattr__ = renamed(
    __name__,
    {
        "RobotData": "HeldRobot",
        "RobotDataType": "HeldRobotType",
        "ROBOT_DATA_TYPE": "HELD_ROBOT_TYPE",
    },
)
