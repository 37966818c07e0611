"""Forward dynamics of Eq. (2.19) and its fixed-step RK4 integration, compiled.

``forward_dynamics`` gives ``qdd = M^-1 (Q - C qd - K q)``. The state of the
integrators is ``x = [q; qd]`` (2n,); generalized forces Q are held constant
over a step (the zero-order hold of the discrete controllers). The kernels
of one N are passed as first-class function arguments (see
``spacerobot.model.kernels``), so one cached compilation serves every number
of modes. Nothing here allocates: every buffer belongs to the caller.

The classical RK4 tableau lives in two helpers, :func:`rk4_stage_state` and
:func:`rk4_combine`, used by :func:`rk4_step` here and by the closed loop of
``spacerobot.simulation.loop`` (which may recompute Q at every stage).
"""

from __future__ import annotations

import numpy as np
from numba import types

from spacerobot.cache import Entry, entry, njit
from spacerobot.model.kernels import MAT, SIGNATURES, VEC
from spacerobot.model.linalg import cholesky, cholesky_solve

__all__ = [
    "forward_dynamics",
    "forward_dynamics_entry",
    "solve_accelerations",
    "rk4_stage_state",
    "rk4_combine",
    "rk4_step",
    "rk4_run",
    "Stages",
    "RK4_NODES",
    "repeat_forward_dynamics",
]

_MASS, _VEL = SIGNATURES["mass_matrix"], SIGNATURES["velocity_term"]

#: Stage times of the classical RK4 tableau, as fractions of the step.
RK4_NODES = (0.0, 0.5, 0.5, 1.0)


@njit(cache=True)
def solve_accelerations(q, Q, K, M, h, L, qdd):
    """qdd = M^-1 (Q - h - K q) of Eq. (2.19), given M and h = C qd already evaluated.

    The part of :func:`forward_dynamics` after the kernels. L is the Cholesky
    factor's workspace. Returns False if M is not positive
    definite.
    """
    n = q.shape[0]
    for i in range(n):
        s = Q[i] - h[i]
        for j in range(n):
            s -= K[i, j] * q[j]
        qdd[i] = s
    if not cholesky(M, L):
        return False
    cholesky_solve(L, qdd, qdd)
    return True


@njit(cache=True)
def forward_dynamics(mass_matrix, velocity_term, q, qd, Q, p, K, M, h, L, qdd):
    """Accelerations of Eq. (2.19) for generalized forces Q.

    Parameters
    ----------
    mass_matrix, velocity_term : compiled kernels of one N
    q, qd : (n,) state
    Q : (n,) generalized forces, Q = G F (Eq. 2.17)
    p : constant vector of the model
    K : (n, n) stiffness matrix
    M, h, L : (n, n), (n,), (n, n) workspace (M, C qd and the Cholesky factor)
    qdd : (n,) output

    Returns
    -------
    bool
        False if M(q) is not positive definite (qdd then undefined).
    """
    mass_matrix(q, p, M)
    velocity_term(q, qd, p, h)
    return solve_accelerations(q, Q, K, M, h, L, qdd)


#: :func:`forward_dynamics` as Python calls it, the kernels converted to first-class
#: functions: the code the closed loop and ``model.held`` run, to the bit (a call with the
#: dispatchers themselves would compile another specialisation, which LLVM may optimise
#: differently). Entering it costs about 70 us (``Robot.forward_dynamics`` costs 3).
forward_dynamics_entry = Entry(
    forward_dynamics.py_func,
    types.boolean(_MASS, _VEL, VEC, VEC, VEC, VEC, MAT, MAT, VEC, MAT, VEC),
)


@njit(cache=True)
def rk4_stage_state(x, k, s, dt, xs):
    """xs = the state of RK4 stage s (0..3) from x and the slopes k[:s] of a step dt."""
    for i in range(x.shape[0]):
        xs[i] = x[i] if s == 0 else x[i] + RK4_NODES[s] * dt * k[s - 1, i]


@njit(cache=True)
def rk4_combine(x, k, dt):
    """x += dt / 6 (k1 + 2 k2 + 2 k3 + k4): the end of an RK4 step, in place."""
    for i in range(x.shape[0]):
        x[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


class Stages:
    """Buffers of one RK4 step for n coordinates: ``k`` (4, 2n), ``xs`` (2n,), M, h, L, qdd."""

    def __init__(self, n):
        self.k = np.zeros((4, 2 * n))
        self.xs = np.zeros(2 * n)
        self.M = np.zeros((n, n))
        self.L = np.zeros((n, n))
        self.h = np.zeros(n)
        self.qdd = np.zeros(n)

    def args(self):
        return self.k, self.xs, self.M, self.h, self.L, self.qdd


@njit(cache=True)
def rk4_step(mass_matrix, velocity_term, x, Q, p, K, dt, k, xs, M, h, L, qdd):
    """Advance x = [q; qd] by one classical RK4 step of length dt, in place.

    Returns False (x unchanged) if M was not positive definite at a stage.
    """
    n = x.shape[0] // 2
    for s in range(4):
        rk4_stage_state(x, k, s, dt, xs)
        if not forward_dynamics(mass_matrix, velocity_term, xs[:n], xs[n:], Q, p, K, M, h, L, qdd):
            return False
        for i in range(n):
            k[s, i] = xs[n + i]
            k[s, n + i] = qdd[i]
    rk4_combine(x, k, dt)
    return True


@entry(
    types.int64(
        _MASS,
        _VEL,
        VEC,
        VEC,
        VEC,
        MAT,
        types.float64,
        types.int64,
        MAT,
        MAT,
        VEC,
        MAT,
        VEC,
        MAT,
        VEC,
    )
)
def rk4_run(mass_matrix, velocity_term, x, Q, p, K, dt, n_steps, out, k, xs, M, h, L, qdd):
    """Integrate n_steps of RK4 with constant Q, storing x after each step in out[j].

    Returns the number of steps taken (fewer than n_steps if M lost
    positive definiteness or the state stopped being finite).
    """
    for j in range(n_steps):
        if not rk4_step(mass_matrix, velocity_term, x, Q, p, K, dt, k, xs, M, h, L, qdd):
            return j
        for i in range(x.shape[0]):
            if not (abs(x[i]) < 1e300):
                return j
            out[j, i] = x[i]
    return n_steps


@entry(
    types.float64(
        SIGNATURES["mass_matrix"],
        SIGNATURES["velocity_term"],
        VEC,
        VEC,
        VEC,
        VEC,
        MAT,
        MAT,
        VEC,
        MAT,
        VEC,
        types.int64,
    )
)
def repeat_forward_dynamics(mass_matrix, velocity_term, q, qd, Q, p, K, M, h, L, qdd, count):
    """forward_dynamics `count` times inside compiled code (timing without Python's call cost)."""
    s = 0.0
    for _ in range(count):
        forward_dynamics(mass_matrix, velocity_term, q, qd, Q, p, K, M, h, L, qdd)
        s += qdd[0]
    return s
