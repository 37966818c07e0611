"""Optimal trajectory planning of the rigid robot (Sec. 3.1, Eqs. 3.1-3.30; example Sec. 3.4).

The robot is rigid and its base does not rotate (th0 = 0). The planning
coordinates are ``q = [x0, y0, th1, th2, th3]`` (n = 5) and the output is
``y_e = f(q) = [x_e, y_e, psi]`` (Eq. 3.40 with the base offset L0)::

    x_e = x0 + L1 cos th1 + L2 cos th2 + L3 cos th3
    y_e = y0 + L0 + L1 sin th1 + L2 sin th2 + L3 sin th3
    psi = cos th3

with the Jacobian J = df/dq of Eq. (3.42). Among the motions that realise a
desired output ``y_d(t)``, t in [0, t_f], from ``q(0) = c``, the planner finds
the one that minimises ``L = integral qd^T W qd dt`` (Eqs. 3.7, 3.11; W = I in
the dissertation, any symmetric positive definite W here).

Two formulations of the optimality conditions
---------------------------------------------
**Euler form** (Eqs. 3.16-3.21, 3.29, 3.30). With the constraint f(q) = y_d(t)
adjoined by a multiplier, Euler's equation is ``2 W qdd = J^T lambda``; with
``J qdd = y_d'' - Jdot qd`` this gives the 2n first-order system::

    qd = v,    vd = J_W^+(q) (y_d'' - Jdot v),    J_W^+ = W^-1 J^T (J W^-1 J^T)^-1

(for W = I, ``J_W^+ = J^+ = J^T (J J^T)^-1``: Eq. 3.21). End conditions: q(0)
= c; q(t_f) is free on the manifold ``f(q) = y_d(t_f)``, so the boundary term
of the first variation, ``2 W v(t_f) . dq(t_f)``, must vanish for every
``dq(t_f)`` in the null space of ``J(q(t_f))``: ``W v(t_f)`` lies in the range
of ``J^T``, which with ``J v = y_d'`` is ``v(t_f) = J_W^+(q(t_f)) y_d'(t_f)``
(Eq. 3.29). Shooting on ``w = v(0)`` gives Eq. (3.30)::

    F(w) = v(t_f; w) - J_W^+(q(t_f; w)) y_d'(t_f) = 0        (5 equations, 5 unknowns)

*Does F(w) = 0 make the plan realise y_d?* The system keeps ``J v - y_d'``
constant: ``d/dt (J v) = Jdot v + J vd = y_d''``. F(w) = 0 gives ``J v(t_f) =
J J_W^+ y_d'(t_f) = y_d'(t_f)``, so the constant is zero, ``J(c) w = y_d'(0)``,
and ``f(q(t)) - y_d(t) = f(c) - y_d(0)`` for all t. So F(w) = 0 does imply
``J(c) w = y_d'(0)``: of its five equations, three (the range of J) say
``J(c) w = y_d'(0)`` and two (the null space of J) are the transversality
condition. Eq. (3.30) is the right system, provided ``f(c) = y_d(0)``, which
the planner enforces by projecting c (below). Its iterates, however, do not
realise y_d: with ``e = J(c) w - y_d'(0) != 0`` the output drifts as
``f(q(t)) = y_d(t) + e t``, and when ``psi_d(t) + e_3 t`` leaves [-1, 1] the
trajectory reaches ``sin th3 = 0``, where J J^T is singular and th3 rate
diverges. F is therefore defined only on a slab of w (in the example, which
starts at th3 = pi/4 in both cases, ``cos th3(t) = sqrt(2)/2 (1 - w_5 t)``
and the slab is ``-0.083 < w_5 < 0.483`` rad/s); outside it the planner reports the
singularity (``residual`` returns NaN there). ``unknowns="redundant"`` solves
the same conditions on the remaining two unknowns instead: w is restricted
to ``J(c) w = y_d'(0)`` by taking the arm rates ``z = (th1d(0), th2d(0))`` as
unknowns and solving J(c) w = y_d'(0) for ``(x0d, y0d, th3d)(0)`` (the
columns [0, 1, 4] of J are nonsingular wherever sin th3 != 0), and the end
condition is the (th1, th2) components of F, which with ``J F = 0`` (kept by
the system) is all of it. Every iterate then realises y_d and F is defined
on all of R^2.

**Pontryagin form** (Eqs. 3.8-3.15). State q, "control" y, ``qd = g(q, y, t) =
J^+ y_d' + (I - J^+ J) y`` (Eq. 3.4), Hamiltonian ``H = qd^T W qd + p^T qd``.
H is minimised over y where ``P (2 W qd + p) = 0`` (P = I - J^+ J), i.e.
where ``2 W qd + p = 2 J^T nu`` for some nu; with ``J qd = y_d'`` this gives::

    nu = (J W^-1 J^T)^-1 (y_d' + 1/2 J W^-1 p),   qd = W^-1 (J^T nu - p / 2)
       = J_W^+ y_d' - 1/2 Z p,   Z = W^-1 - W^-1 J^T (J W^-1 J^T)^-1 J W^-1

(for W = I: ``Z = I - J^+ J`` and ``y = -1/2 (I - J^+ J) p``, Eq. 3.13; qd is
Eq. 3.15). The costate equation ``pd = -dH/dq`` (Eq. 3.14b), taken on the
minimised Hamiltonian ``H* = y_d'^T (J W^-1 J^T)^-1 y_d' + p^T J_W^+ y_d' - 1/4
p^T Z p`` (the same as dH/dq at fixed y, since dH/dy = 0 there), reduces to::

    pd = 2 Jdot(q, qd)^T nu

End conditions: ``q(0) = c`` and, q(t_f) being free, ``p(t_f) = 0``; shooting
on ``p(0)`` solves ``F(p0) = p(t_f; p0) = 0``. Consistency with the Euler form:
at t_f, ``2 W qd = 2 J^T nu - p = 2 J^T nu`` lies in the range of J^T, which is
the Euler end condition ``qd(t_f) = J_W^+ y_d'(t_f)``; and ``J qd = y_d'`` holds
by construction, so every iterate realises y_d. (The costate is defined up to
``p -> p + J(q)^T alpha``, alpha constant, which leaves q(t) unchanged and
shifts H by ``alpha^T y_d'``: only the null-space part of p(t_f) = 0 is a
condition on the trajectory, the rest fixes alpha.) Differentiating ``2 W qd
+ p = 2 J^T nu`` and using ``pd = 2 Jdot^T nu`` gives ``W qdd = J^T nud``:
the extremals are those of the Euler form, so the two formulations give one
trajectory (the dissertation's claim, tested).

Initial configurations
----------------------
The 4-digit configurations of Sec. 3.4 (:data:`CASES`) put the tip at (15, 0)
at 45 deg only to 1.4e-5 m (case 1) and 1.9e-5 m (case 2). The planner
projects c onto the output manifold ``f(q) = y_d(0)`` by minimum-norm Newton
steps ``q <- q - J^+ (f(q) - y_d(0))`` (two steps to 1e-13; the correction,
in ``Planner.projection``, is 1.4e-5 and 3.6e-6). Without the projection
(``project=False``) the plan keeps the offset ``f(c) - y_d(0)`` and reports it
as an output error (status OUTPUT_MISMATCH).

Starting guesses and several extremals
--------------------------------------
F has several zeros, extremals of the cost that are not all minima, and it
is strongly nonlinear: away from a solution the arms whirl (rates of several
rad/s), and DF has singular values from about 0.1 to 300 (case 2) or 4000
(near the symmetric extremal of case 1). Case 1 starts with both arms along
x; its minimum-norm rate ``J^+(c) y_d'(0)`` moves them alike, and the system
then keeps them collinear, so a solver started there stays in that symmetric
subspace (where the homotopy's start is not generic) and can at best find
the symmetric extremal, cost 12.27, a saddle: a transcription started on it
leaves it for the minima. The two minima, cost 1.606, are mirror images
(th1 <-> th2, L1 = L2). The default start is therefore the initial rate of a
coarse direct transcription (:meth:`Planner.guess`), which lies near a
minimum. Extremals with fast motions also exist (cost 8.62 in case 2): where
the grid is too coarse for them the output check reports them
(OUTPUT_MISMATCH) instead of returning an inaccurate plan.

Integration and Jacobians
-------------------------
Both systems are integrated by fixed-step classical RK4 on ``n_steps`` equal
steps (compiled); the desired output is sampled at the stage times once, so
any ``DesiredOutput`` (three callables) can be planned. The Jacobian of F
comes from the variational equations ``Sd = A(t) S`` integrated along with
the state by the same RK4 stages, which makes it the exact derivative of the
discrete shooting map (Newton converges quadratically on it). The closed
forms they need use that f is separable: ``f(q) = sum_k f_k(q_k)``, so
``dJ/dq_k = f_k''(q_k) e_k^T``, ``Jdot v = sum_k f_k''(q_k) v_k^2`` and
``d(Jdot v)/dq_k = f_k'''(q_k) v_k^2``, with ``f_k''' = -f_k'`` for the angles.

Solvers: the probability-one homotopy (:func:`spacerobot.homotopy.homotopy_solve`,
Eq. 3.24) and Newton shooting (:func:`scipy.optimize.root` with the
variational Jacobian) as the baseline. Both return a :class:`Plan`.

Example::

    from spacerobot.planning import Planner, example_output, CASES
    plan = Planner(CASES[1], example_output()).solve("homotopy")
    plan.status, plan.message, plan.cost, plan.output_error
"""
from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from spacerobot.errors import (DimensionError, ParameterError, SolverError, check_matrix,
                               check_positive, check_vector)
from spacerobot.model.parameters import Parameters

__all__ = [
    "PlanningKinematics",
    "DesiredOutput",
    "example_output",
    "CASES",
    "project_onto_output",
    "Planner",
    "Trajectory",
    "Plan",
    "plan",
    "Transcription",
    "transcribe",
    "robustness_table",
    "format_robustness",
    "STATUS",
    "CONVERGED",
    "NOT_CONVERGED",
    "SINGULAR",
    "UNREACHABLE",
    "OUTPUT_MISMATCH",
]

N_COORDINATES = 5
N_OUTPUTS = 3

#: Initial configurations of Sec. 3.4 (th0 = 0), as printed (4 digits):
#: ``[x0, y0, th1, th2, th3]`` [m, m, rad, rad, rad].
CASES = {
    1: (-6.4142, -3.9142, 0.0, 0.0, math.pi / 4),
    2: (-3.4853, -10.9853, 0.0, math.pi / 4, math.pi / 4),
}

#: Coordinates whose initial rates are the unknowns of ``unknowns="redundant"``
#: (th1, th2); the others (x0, y0, th3) follow from ``J(c) w = y_d'(0)``.
REDUNDANT = (2, 3)
_DEPENDENT = (0, 1, 4)

# status codes of a plan (messages in STATUS)
CONVERGED, NOT_CONVERGED, SINGULAR, UNREACHABLE, OUTPUT_MISMATCH = range(5)
STATUS = {
    CONVERGED: "converged: the plan meets the end conditions and realises the desired output",
    NOT_CONVERGED: "the solver stopped before the end conditions were met",
    SINGULAR: "J W^-1 J^T became singular along the trajectory",
    UNREACHABLE: "the desired output leaves the reachable workspace",
    OUTPUT_MISMATCH: "the plan does not realise the desired output to the tolerance",
}

FORMULATIONS = ("euler", "pontryagin")
UNKNOWNS = ("velocity", "redundant")
METHODS = ("homotopy", "newton")

# codes of the compiled integrator
_EULER, _PONTRYAGIN = 0, 1
_OK, _SINGULAR, _DIVERGED = 0, 1, 2
#: J W^-1 J^T counts as singular when a Cholesky pivot falls below this times its trace.
SINGULAR_TOL = 1e-12
#: A state larger than this (in any component) counts as diverged.
_BIG = 1e8


# ---------------------------------------------------------------------------
# compiled kernels
# ---------------------------------------------------------------------------

@njit(cache=True)
def _geometry(q, L, y, J, D, T):
    """Output f(q) (3.40), Jacobian J (3.42) and the column derivatives of J.

    ``D[:, k] = d J[:, k] / d q_k = f_k''(q_k)`` and ``T[:, k] = f_k'''(q_k)``
    (all other second and third derivatives vanish: f is separable).
    ``L = [L0, L1, L2, L3]``.
    """
    c1 = math.cos(q[2])
    s1 = math.sin(q[2])
    c2 = math.cos(q[3])
    s2 = math.sin(q[3])
    c3 = math.cos(q[4])
    s3 = math.sin(q[4])
    L0, L1, L2, L3 = L[0], L[1], L[2], L[3]
    y[0] = q[0] + L1 * c1 + L2 * c2 + L3 * c3
    y[1] = q[1] + L0 + L1 * s1 + L2 * s2 + L3 * s3
    y[2] = c3
    for i in range(3):
        for k in range(5):
            J[i, k] = 0.0
            D[i, k] = 0.0
            T[i, k] = 0.0
    J[0, 0] = 1.0
    J[1, 1] = 1.0
    J[0, 2] = -L1 * s1
    J[1, 2] = L1 * c1
    J[0, 3] = -L2 * s2
    J[1, 3] = L2 * c2
    J[0, 4] = -L3 * s3
    J[1, 4] = L3 * c3
    J[2, 4] = -s3
    D[0, 2] = -L1 * c1
    D[1, 2] = -L1 * s1
    D[0, 3] = -L2 * c2
    D[1, 3] = -L2 * s2
    D[0, 4] = -L3 * c3
    D[1, 4] = -L3 * s3
    D[2, 4] = -c3
    for k in range(2, 5):
        for i in range(3):
            T[i, k] = -J[i, k]


@njit(cache=True)
def _pseudo_inverse(J, Winv, JW, G, Lc, Jp, rtol):
    """J_W^+ = W^-1 J^T (J W^-1 J^T)^-1 into Jp (5, 3); JW = W^-1 J^T, G = J W^-1 J^T.

    Returns False when a Cholesky pivot of G is at most ``rtol`` times its
    trace (G singular to the tolerance).
    """
    for i in range(5):
        for j in range(3):
            acc = 0.0
            for k in range(5):
                acc += Winv[i, k] * J[j, k]
            JW[i, j] = acc
    trace = 0.0
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(5):
                acc += J[i, k] * JW[k, j]
            G[i, j] = acc
        trace += G[i, i]
    tiny = rtol * trace
    for j in range(3):                      # Cholesky G = Lc Lc^T
        s = G[j, j]
        for k in range(j):
            s -= Lc[j, k] * Lc[j, k]
        if not s > tiny:
            return False
        d = math.sqrt(s)
        Lc[j, j] = d
        for i in range(j + 1, 3):
            s = G[i, j]
            for k in range(j):
                s -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = s / d
    for r in range(5):                      # Jp[r, :] = G^-1 JW[r, :]
        for i in range(3):
            s = JW[r, i]
            for k in range(i):
                s -= Lc[i, k] * Jp[r, k]
            Jp[r, i] = s / Lc[i, i]
        for i in range(2, -1, -1):
            s = Jp[r, i]
            for k in range(i + 1, 3):
                s -= Lc[k, i] * Jp[r, k]
            Jp[r, i] = s / Lc[i, i]
    return True


@njit(cache=True)
def _g_solve(Lc, b, x):
    """x = G^-1 b from the Cholesky factor Lc of G (3 x 3); x may alias b."""
    for i in range(3):
        s = b[i]
        for k in range(i):
            s -= Lc[i, k] * x[k]
        x[i] = s / Lc[i, i]
    for i in range(2, -1, -1):
        s = x[i]
        for k in range(i + 1, 3):
            s -= Lc[k, i] * x[k]
        x[i] = s / Lc[i, i]


@njit(cache=True)
def _null_projector(Winv, Jp, JW, Z):
    """Z = W^-1 - J_W^+ J W^-1 (= W^-1 - W^-1 J^T G^-1 J W^-1, symmetric)."""
    for i in range(5):
        for j in range(5):
            acc = Winv[i, j]
            for k in range(3):
                acc -= Jp[i, k] * JW[j, k]
            Z[i, j] = acc


@njit(cache=True)
def _stage(form, x, yd, ydd, L, Winv, want_A, dx, A, y, J, D, T, JW, G, Lc, Jp, Z, b3, c3,
           dnu):
    """Vector field of the Euler (3.21) or Pontryagin (3.14) system at x, and its Jacobian A.

    Euler: x = [q, v], ``dx = [v, J_W^+ (ydd - Jdot v)]``.
    Pontryagin: x = [q, p], ``dx = [qd, 2 Jdot(q, qd)^T nu]`` with ``nu = G^-1
    (yd + J W^-1 p / 2)``, ``qd = W^-1 J^T nu - W^-1 p / 2``.
    Returns _OK or _SINGULAR.
    """
    _geometry(x[:5], L, y, J, D, T)
    if not _pseudo_inverse(J, Winv, JW, G, Lc, Jp, SINGULAR_TOL):
        return _SINGULAR
    if want_A:
        _null_projector(Winv, Jp, JW, Z)
        for i in range(10):
            for j in range(10):
                A[i, j] = 0.0
    if form == _EULER:
        for i in range(3):                  # b3 = ydd - Jdot v
            acc = ydd[i]
            for k in range(5):
                acc -= D[i, k] * x[5 + k] * x[5 + k]
            b3[i] = acc
        for i in range(5):
            dx[i] = x[5 + i]
            acc = 0.0
            for j in range(3):
                acc += Jp[i, j] * b3[j]
            dx[5 + i] = acc
        if want_A:
            _g_solve(Lc, b3, c3)            # c3 = mu = G^-1 (ydd - Jdot v)
            for i in range(5):
                A[i, 5 + i] = 1.0
            for k in range(5):
                vk = x[5 + k]
                ak = dx[5 + k]
                dmu = D[0, k] * c3[0] + D[1, k] * c3[1] + D[2, k] * c3[2]
                for i in range(5):
                    jd = 0.0                # J_W^+ (D_k a_k + T_k v_k^2) and J_W^+ D_k
                    jt = 0.0
                    for j in range(3):
                        jd += Jp[i, j] * D[j, k]
                        jt += Jp[i, j] * T[j, k]
                    # d a / d q_k = (D_k . mu) Z_k - J_W^+ (D_k a_k + T_k v_k^2)
                    A[5 + i, k] = dmu * Z[i, k] - jd * ak - jt * vk * vk
                    # d a / d v_k = -2 v_k J_W^+ D_k
                    A[5 + i, 5 + k] = -2.0 * vk * jd
    else:
        for i in range(3):                  # b3 = yd + J W^-1 p / 2 (= yd + JW^T p / 2)
            acc = yd[i]
            for k in range(5):
                acc += 0.5 * JW[k, i] * x[5 + k]
            b3[i] = acc
        _g_solve(Lc, b3, c3)                # c3 = nu
        for i in range(5):
            acc = 0.0
            for j in range(3):
                acc += JW[i, j] * c3[j]
            for k in range(5):
                acc -= 0.5 * Winv[i, k] * x[5 + k]
            dx[i] = acc
        for k in range(5):
            dnuk = D[0, k] * c3[0] + D[1, k] * c3[1] + D[2, k] * c3[2]
            dx[5 + k] = 2.0 * dx[k] * dnuk
        if want_A:
            for k in range(5):
                qdk = dx[k]
                dnuk = D[0, k] * c3[0] + D[1, k] * c3[1] + D[2, k] * c3[2]
                # d qd / d q_k = (D_k . nu) Z_k - J_W^+ D_k qd_k ; d qd / d p_k = -Z_k / 2
                for i in range(5):
                    jd = Jp[i, 0] * D[0, k] + Jp[i, 1] * D[1, k] + Jp[i, 2] * D[2, k]
                    A[i, k] = dnuk * Z[i, k] - jd * qdk
                    A[i, 5 + k] = -0.5 * Z[i, k]
                # d nu / d q_k = -(G^-1 D_k qd_k + Jp[k, :] (D_k . nu))
                # d nu / d p_k = Jp[k, :] / 2
                for j in range(3):
                    b3[j] = D[j, k]
                _g_solve(Lc, b3, b3)
                for j in range(3):
                    dnu[j, k] = -(b3[j] * qdk + Jp[k, j] * dnuk)
                    dnu[j, 5 + k] = 0.5 * Jp[k, j]
            # pd_i = 2 qd_i (D_i . nu)
            for i in range(5):
                qdi = dx[i]
                dnui = D[0, i] * c3[0] + D[1, i] * c3[1] + D[2, i] * c3[2]
                tnui = T[0, i] * c3[0] + T[1, i] * c3[1] + T[2, i] * c3[2]
                for m in range(10):
                    acc = A[i, m] * dnui
                    acc += qdi * (D[0, i] * dnu[0, m] + D[1, i] * dnu[1, m] + D[2, i] * dnu[2, m])
                    if m == i:
                        acc += qdi * tnui
                    A[5 + i, m] = 2.0 * acc
    return _OK


@njit(cache=True)
def _integrate(form, x0, h, n_steps, Yd, Ydd, L, W, Winv, want_S, X, Xd, S, info):
    """Classical RK4 of the Euler or Pontryagin system on n_steps steps of length h.

    Yd, Ydd (2 n_steps + 1, 3): desired velocity and acceleration at t_0,
    t_0 + h/2, t_0 + h, ... (the stage times). Writes the states X and their
    derivatives Xd (n_steps + 1, 10) at the grid points, the sensitivities S
    (10, m) (given S(0) on entry, advanced by the same stages) when want_S,
    and ``info = [cost, step reached, status]``, the cost ``integral qd^T W qd
    dt`` by the RK4 quadrature. Returns the status (_OK, _SINGULAR, _DIVERGED).
    """
    m = S.shape[1]
    y = np.empty(3)
    J = np.empty((3, 5))
    D = np.empty((3, 5))
    T = np.empty((3, 5))
    JW = np.empty((5, 3))
    G = np.empty((3, 3))
    Lc = np.zeros((3, 3))
    Jp = np.empty((5, 3))
    Z = np.empty((5, 5))
    b3 = np.empty(3)
    c3 = np.empty(3)
    dnu = np.empty((3, 10))
    A = np.zeros((10, 10))
    k = np.empty((4, 10))
    K = np.empty((4, 10, m))
    xs = np.empty(10)
    Ss = np.empty((10, m))
    cs = np.empty(4)
    x = x0.copy()
    for i in range(10):
        X[0, i] = x[i]
    info[0] = 0.0
    info[1] = 0.0
    info[2] = _OK
    weights = (1.0, 2.0, 2.0, 1.0)
    offsets = (0.0, 0.5, 0.5, 1.0)
    for step in range(n_steps):
        for s in range(4):
            for i in range(10):
                xs[i] = x[i] if s == 0 else x[i] + offsets[s] * h * k[s - 1, i]
            if want_S:
                for i in range(10):
                    for j in range(m):
                        Ss[i, j] = S[i, j] if s == 0 else S[i, j] + offsets[s] * h * K[s - 1, i, j]
            index = 2 * step + (0 if s == 0 else (1 if s < 3 else 2))
            status = _stage(form, xs, Yd[index], Ydd[index], L, Winv, want_S, k[s], A, y, J, D,
                            T, JW, G, Lc, Jp, Z, b3, c3, dnu)
            if status != _OK:
                info[1] = step
                info[2] = status
                return status
            acc = 0.0
            for i in range(5):
                for j in range(5):
                    acc += k[s, i] * W[i, j] * k[s, j]
            cs[s] = acc
            if want_S:
                for i in range(10):
                    for j in range(m):
                        acc = 0.0
                        for l in range(10):
                            acc += A[i, l] * Ss[l, j]
                        K[s, i, j] = acc
        for i in range(10):
            Xd[step, i] = k[0, i]
        for i in range(10):
            x[i] += h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
        if want_S:
            for i in range(10):
                for j in range(m):
                    S[i, j] += h / 6.0 * (K[0, i, j] + 2.0 * K[1, i, j] + 2.0 * K[2, i, j]
                                          + K[3, i, j])
        for s in range(4):
            info[0] += h / 6.0 * weights[s] * cs[s]
        bad = False
        for i in range(10):
            if not abs(x[i]) < _BIG:
                bad = True
        if bad:
            info[1] = step
            info[2] = _DIVERGED
            return _DIVERGED
        for i in range(10):
            X[step + 1, i] = x[i]
    status = _stage(form, x, Yd[2 * n_steps], Ydd[2 * n_steps], L, Winv, False, k[0], A, y, J,
                    D, T, JW, G, Lc, Jp, Z, b3, c3, dnu)
    info[1] = n_steps
    if status != _OK:
        info[2] = status
        return status
    for i in range(10):
        Xd[n_steps, i] = k[0, i]
    return _OK


@njit(cache=True)
def _end_condition(q, v, yd, L, Winv, r, dr):
    """r = v - J_W^+(q) yd (Eq. 3.29) and dr = dr/dq (5, 5); returns False if singular.

    ``d (J_W^+ u) / d q_k = (D_k . mu) Z_k - J_W^+ D_k b_k`` with ``mu = G^-1 u``,
    ``b = J_W^+ u``.
    """
    y = np.empty(3)
    J = np.empty((3, 5))
    D = np.empty((3, 5))
    T = np.empty((3, 5))
    JW = np.empty((5, 3))
    G = np.empty((3, 3))
    Lc = np.zeros((3, 3))
    Jp = np.empty((5, 3))
    Z = np.empty((5, 5))
    mu = np.empty(3)
    b = np.empty(5)
    _geometry(q, L, y, J, D, T)
    if not _pseudo_inverse(J, Winv, JW, G, Lc, Jp, SINGULAR_TOL):
        return False
    _null_projector(Winv, Jp, JW, Z)
    _g_solve(Lc, yd, mu)
    for i in range(5):
        b[i] = Jp[i, 0] * yd[0] + Jp[i, 1] * yd[1] + Jp[i, 2] * yd[2]
        r[i] = v[i] - b[i]
    for k in range(5):
        dmu = D[0, k] * mu[0] + D[1, k] * mu[1] + D[2, k] * mu[2]
        for i in range(5):
            jd = Jp[i, 0] * D[0, k] + Jp[i, 1] * D[1, k] + Jp[i, 2] * D[2, k]
            dr[i, k] = -(dmu * Z[i, k] - jd * b[k])
    return True


@njit(cache=True)
def _accelerations(Q, Qd, Ydd, L, Winv, out):
    """qdd = J_W^+ (ydd - Jdot qd) at every row (the Euler equation, met by both forms)."""
    y = np.empty(3)
    J = np.empty((3, 5))
    D = np.empty((3, 5))
    T = np.empty((3, 5))
    JW = np.empty((5, 3))
    G = np.empty((3, 3))
    Lc = np.zeros((3, 3))
    Jp = np.empty((5, 3))
    b = np.empty(3)
    for r in range(Q.shape[0]):
        _geometry(Q[r], L, y, J, D, T)
        if not _pseudo_inverse(J, Winv, JW, G, Lc, Jp, 0.0):
            for i in range(5):
                out[r, i] = np.nan
            continue
        for i in range(3):
            acc = Ydd[r, i]
            for k in range(5):
                acc -= D[i, k] * Qd[r, k] * Qd[r, k]
            b[i] = acc
        for i in range(5):
            out[r, i] = Jp[i, 0] * b[0] + Jp[i, 1] * b[1] + Jp[i, 2] * b[2]


# ---------------------------------------------------------------------------
# kinematics and desired output
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PlanningKinematics:
    """Output map of the planning problem (Eq. 3.40 with L0) and its derivatives, vectorised.

    Every method takes arrays whose last axis is the coordinate axis
    (``q[..., 5]``) and returns arrays with the same leading axes.

    Attributes
    ----------
    L0, L1, L2, L3 : float
        Base offset, arm lengths and the joint-3-to-tip distance [m].
    """

    L0: float = 2.5
    L1: float = 10.0
    L2: float = 10.0
    L3: float = 2.0

    def __post_init__(self):
        for name in ("L0", "L1", "L2", "L3"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))

    @classmethod
    def from_parameters(cls, params: Parameters | None = None) -> "PlanningKinematics":
        """The lengths of a :class:`~spacerobot.Parameters` (default: Sec. 3.4)."""
        params = Parameters() if params is None else params
        return cls(params.L0, params.L1, params.L2, params.L3)

    @property
    def lengths(self) -> np.ndarray:
        """``[L0, L1, L2, L3]`` as the compiled kernels take them."""
        return np.array([self.L0, self.L1, self.L2, self.L3])

    def _angles(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (N_COORDINATES,):
            raise DimensionError(f"q: expected shape (..., 5), got {q.shape}")
        return q, np.cos(q[..., 2:]), np.sin(q[..., 2:])

    def output(self, q) -> np.ndarray:
        """``f(q) = [x_e, y_e, cos th3]`` (Eq. 3.40 with L0), shape (..., 3)."""
        q, c, s = self._angles(q)
        L1, L2, L3 = self.L1, self.L2, self.L3
        return np.stack([q[..., 0] + L1 * c[..., 0] + L2 * c[..., 1] + L3 * c[..., 2],
                         q[..., 1] + self.L0 + L1 * s[..., 0] + L2 * s[..., 1] + L3 * s[..., 2],
                         c[..., 2]], axis=-1)

    def jacobian(self, q) -> np.ndarray:
        """``J = df/dq`` (Eq. 3.42), shape (..., 3, 5)."""
        q, c, s = self._angles(q)
        lengths = np.array([self.L1, self.L2, self.L3])
        J = np.zeros(q.shape[:-1] + (3, 5))
        J[..., 0, 0] = 1.0
        J[..., 1, 1] = 1.0
        J[..., 0, 2:] = -lengths * s
        J[..., 1, 2:] = lengths * c
        J[..., 2, 4] = -s[..., 2]
        return J

    def jacobian_derivative(self, q) -> np.ndarray:
        """``dJ_ij / dq_k`` (the output Hessians), shape (..., 3, 5, 5); zero unless j = k."""
        q, c, s = self._angles(q)
        lengths = np.array([self.L1, self.L2, self.L3])
        H = np.zeros(q.shape[:-1] + (3, 5, 5))
        for a in range(3):
            k = 2 + a
            H[..., 0, k, k] = -lengths[a] * c[..., a]
            H[..., 1, k, k] = -lengths[a] * s[..., a]
        H[..., 2, 4, 4] = -c[..., 2]
        return H

    def jdot_v(self, q, v) -> np.ndarray:
        """``Jdot(q, v) v = sum_k f_k''(q_k) v_k^2`` (Eq. 3.3), shape (..., 3)."""
        v = np.asarray(v, dtype=float)
        return np.einsum("...ijk,...j,...k->...i", self.jacobian_derivative(q), v, v)

    def jdot_v_derivatives(self, q, v):
        """``d(Jdot v)/dq`` and ``d(Jdot v)/dv = 2 Jdot``, each (..., 3, 5).

        ``d(Jdot v)/dq_k = f_k'''(q_k) v_k^2`` with ``f_k''' = -f_k' = -J[:, k]``
        for the angles (zero for x0, y0).
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        third = -self.jacobian(q)
        third[..., :, :2] = 0.0
        dq = third * (v * v)[..., None, :]
        dv = 2.0 * np.einsum("...ijk,...k->...ij", self.jacobian_derivative(q), v)
        return dq, dv


@dataclass(frozen=True)
class DesiredOutput:
    """A desired output ``y_d(t) = [x, y, psi]`` on [0, t_f] with its first two derivatives.

    Attributes
    ----------
    position, velocity, acceleration : callable
        ``t -> array_like (3,)``: y_d, y_d' and y_d'' at time t [s] (m, m/s,
        m/s^2 for x and y; psi = cos th3 and its rates).
    t_f : float
        Final time [s].
    """

    position: Callable
    velocity: Callable
    acceleration: Callable
    t_f: float

    def __post_init__(self):
        for name in ("position", "velocity", "acceleration"):
            if not callable(getattr(self, name)):
                raise ParameterError(f"DesiredOutput.{name}: expected a callable t -> (3,), "
                                     f"got {type(getattr(self, name)).__name__}")
        object.__setattr__(self, "t_f", check_positive(self.t_f, "DesiredOutput.t_f"))

    def sample(self, t):
        """``(y_d, y_d', y_d'')`` at the times t, each (len(t), 3); checks shape and finiteness."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = []
        for name in ("position", "velocity", "acceleration"):
            fn = getattr(self, name)
            rows = np.empty((t.size, 3))
            for i, ti in enumerate(t):
                rows[i] = check_vector(fn(float(ti)), 3, f"DesiredOutput.{name}({ti:g})")
            out.append(rows)
        return tuple(out)


_OMEGA = 0.2 * math.pi
_SQRT2 = math.sqrt(2.0)


def _example_position(t):
    c = math.cos(_OMEGA * t)
    return np.array([7.5 * c + 7.5, -7.5 * c + 7.5, _SQRT2 / 2.0 - 0.2 * _SQRT2 * t])


def _example_velocity(t):
    s = 7.5 * _OMEGA * math.sin(_OMEGA * t)
    return np.array([-s, s, -0.2 * _SQRT2])


def _example_acceleration(t):
    c = 7.5 * _OMEGA**2 * math.cos(_OMEGA * t)
    return np.array([-c, c, 0.0])


def example_output() -> DesiredOutput:
    """The desired output of Eq. (3.41), t in [0, 5] s.

    ``x = 7.5 cos(0.2 pi t) + 7.5``, ``y = -7.5 cos(0.2 pi t) + 7.5``,
    ``psi = sqrt(2)/2 - 0.2 sqrt(2) t``: the tip from (15, 0) m at 45 deg to
    (0, 15) m at 135 deg, at rest at both ends; psi falls at a constant rate.
    """
    return DesiredOutput(_example_position, _example_velocity, _example_acceleration, 5.0)


def project_onto_output(q, y, kinematics=None, *, tol=1e-13, max_iter=20):
    """Move q onto the manifold ``f(q) = y`` by minimum-norm Newton steps.

    ``q <- q - J^+(q) (f(q) - y)`` until ``||f(q) - y||_inf <= tol``; from a
    point near the manifold this converges quadratically to a point near the
    closest one.

    Parameters
    ----------
    q : array_like, shape (5,)
    y : array_like, shape (3,)
        The output to reach; ``|psi| < 1`` for J to have full rank.
    kinematics : PlanningKinematics, optional
    tol : float, optional
    max_iter : int, optional

    Returns
    -------
    q : numpy.ndarray, shape (5,)
    iterations : int

    Raises
    ------
    SolverError
        If the iteration does not reach `tol` in `max_iter` steps (e.g. y is
        unreachable, ``|psi| > 1``).
    """
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    q = check_vector(q, N_COORDINATES, "q").copy()
    y = check_vector(y, N_OUTPUTS, "y")
    for it in range(max_iter + 1):
        e = kin.output(q) - y
        if np.max(np.abs(e)) <= tol:
            return q, it
        if it == max_iter:
            break
        J = kin.jacobian(q)
        try:
            q -= J.T @ np.linalg.solve(J @ J.T, e)
        except np.linalg.LinAlgError:
            break
    raise SolverError(f"cannot project q onto f(q) = {y.tolist()}: |f(q) - y| = "
                      f"{np.max(np.abs(e)):.3g} after {it} Newton steps (|psi| must be < 1)")


# ---------------------------------------------------------------------------
# the planner
# ---------------------------------------------------------------------------

@dataclass
class Trajectory:
    """One integration of the Euler or Pontryagin system from given shooting unknowns.

    Attributes
    ----------
    t : (k,) grid times [s] (k = n_steps + 1, fewer when the integration stopped)
    q, qd, qdd : (k, 5) configuration, rate and acceleration
    costate : (k, 5) p(t) (Pontryagin form) or None
    cost : float, ``integral qd^T W qd dt`` (RK4 quadrature; over the part integrated)
    status : int, CONVERGED (0) when integrated to t_f, else SINGULAR
    message : str
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    costate: np.ndarray | None
    cost: float
    status: int
    message: str

    @property
    def complete(self) -> bool:
        return self.status == CONVERGED


@dataclass
class Plan:
    """A planned motion (Sec. 3.1) and how it was found, as ``scipy.optimize.root`` reports.

    Attributes
    ----------
    t : (K+1,) grid [s]
    q, qd, qdd : (K+1, 5) the planned configuration, rate and acceleration
        (qdd realised: ``J_W^+ (y_d'' - Jdot qd)`` along the plan). Rows up to
        the failure when the last iterate's trajectory was singular; empty
        (0, 5) when the desired output was rejected before solving.
    cost : float, ``integral qd^T W qd dt``
    w : (5,) the initial rate qd(0)
    unknowns : the shooting unknowns solved for (v(0), the arm rates, or p(0))
    formulation : "euler" or "pontryagin"; unknowns_kind : "velocity" or "redundant"
    method : "homotopy" or "newton"
    status : int (0 converged, 1 not converged, 2 singular, 3 unreachable,
        4 output not realised); message : str
    nfev, njev : int, calls of F and DF by the solver
    residual : float, ``||F||_inf`` of the shooting system at `unknowns`
    end_condition : float, ``||qd(t_f) - J_W^+ y_d'(t_f)||_inf`` (Eq. 3.29)
    output_error : float, ``max_t ||f(q(t)) - y_d(t)||_inf`` on the grid
    velocity_error : float, ``max_t ||J qd - y_d'||_inf`` on the grid
    lam, arclength : lambda reached and arc length followed (homotopy), else None
    costate : (K+1, 5) p(t) (Pontryagin form) or None
    wall_time : float [s]
    solver : the solver's own result object
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    cost: float
    w: np.ndarray
    unknowns: np.ndarray
    formulation: str
    unknowns_kind: str
    method: str
    status: int
    message: str
    nfev: int
    njev: int
    residual: float
    end_condition: float
    output_error: float
    velocity_error: float
    lam: float | None = None
    arclength: float | None = None
    costate: np.ndarray | None = field(default=None, repr=False)
    wall_time: float = 0.0
    solver: object = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status == CONVERGED

    @property
    def solver_status(self):
        """The solver's own status code (homotopy STATUS, or scipy's), None if none ran."""
        return getattr(self.solver, "status", None)


class _SingularIterate(Exception):
    """Internal: F is not defined at the iterate x (its trajectory is singular)."""

    def __init__(self, message, x):
        super().__init__(message)
        self.x = np.array(x, dtype=float)


def _check_W(W):
    """W as a symmetric positive definite (5, 5) float array, and its inverse."""
    if W is None:
        return np.eye(N_COORDINATES), np.eye(N_COORDINATES)
    W = check_matrix(W, (N_COORDINATES, N_COORDINATES), "W")
    if not np.allclose(W, W.T, rtol=1e-12, atol=1e-14 * np.max(np.abs(W))):
        raise ParameterError("W: expected a symmetric positive definite matrix, got a "
                             "non-symmetric one")
    lowest = float(np.linalg.eigvalsh(W)[0])
    if not lowest > 1e-12 * float(np.max(np.abs(W))):
        raise ParameterError(f"W: expected a symmetric positive definite matrix, smallest "
                             f"eigenvalue {lowest:.3g}")
    Winv = np.linalg.inv(W)
    return np.ascontiguousarray(W), np.ascontiguousarray(0.5 * (Winv + Winv.T))


def _choice(value, options, name):
    if value not in options:
        expected = ", ".join(map(repr, options))
        raise ParameterError(f"{name} = {value!r}: expected one of {expected}")
    return value


def _count(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) or value < 1:
        raise ParameterError(f"{name} = {value!r}: expected a positive integer")
    return int(value)


class Planner:
    """Shooting formulation of the optimal-trajectory problem of Sec. 3.1 for one start c.

    Construction validates and samples the desired output; nothing is solved
    until :meth:`solve`.

    Parameters
    ----------
    c : array_like, shape (5,)
        Initial configuration ``q(0) = [x0, y0, th1, th2, th3]`` (e.g.
        ``CASES[1]``).
    desired : DesiredOutput, optional
        Default :func:`example_output` (Eq. 3.41).
    W : array_like, shape (5, 5), optional
        Symmetric positive definite weight of ``integral qd^T W qd dt``;
        default I (Eq. 3.11).
    formulation : {"euler", "pontryagin"}, optional
        Euler form (Eq. 3.21, shooting on v(0)) or Pontryagin form (Eq. 3.14,
        shooting on p(0)); see the module notes.
    unknowns : {"velocity", "redundant"}, optional
        Euler form only: shoot on all of ``w = v(0)`` with Eq. (3.30) as
        written, or on the arm rates ``(th1d, th2d)(0)`` with the rest from
        ``J(c) w = y_d'(0)``.
    n_steps : int, optional
        RK4 steps on [0, t_f] (default 1000: the plans of Sec. 3.4 realise
        y_d to 5e-10, or 5e-9 with ``unknowns="redundant"``; the error falls
        as h^4).
    kinematics : PlanningKinematics, optional
        Default: the lengths of ``spacerobot.Parameters()``.
    project : bool, optional
        Project c onto ``f(q) = y_d(0)`` first (default True).
    output_tol : float, optional
        A converged plan whose output error exceeds this is reported with
        status OUTPUT_MISMATCH (default 1e-6).

    Raises
    ------
    ParameterError
        For an unknown option, a non-positive count or tolerance, or a W that
        is not symmetric positive definite.
    DimensionError, NonFiniteError
        For a c or W of the wrong shape or with NaN/inf, or a desired output
        that does not return finite (3,) arrays.
    """

    def __init__(self, c, desired=None, *, W=None, formulation="euler", unknowns="velocity",
                 n_steps=1000, kinematics=None, project=True, output_tol=1e-6):
        self.kinematics = (PlanningKinematics.from_parameters() if kinematics is None
                           else kinematics)
        if not isinstance(self.kinematics, PlanningKinematics):
            raise ParameterError(f"kinematics: expected a PlanningKinematics, got "
                                 f"{type(self.kinematics).__name__}")
        self.desired = example_output() if desired is None else desired
        if not isinstance(self.desired, DesiredOutput):
            raise ParameterError(f"desired: expected a DesiredOutput, got "
                                 f"{type(self.desired).__name__}")
        self.formulation = _choice(formulation, FORMULATIONS, "formulation")
        self.unknowns = _choice(unknowns, UNKNOWNS, "unknowns")
        if self.formulation == "pontryagin" and self.unknowns != "velocity":
            raise ParameterError("unknowns: the Pontryagin form shoots on p(0); "
                                 "unknowns='redundant' is for the Euler form")
        self.n_steps = _count(n_steps, "n_steps")
        self.output_tol = check_positive(output_tol, "output_tol")
        self.W, self.Winv = _check_W(W)
        self.c_given = check_vector(c, N_COORDINATES, "c").copy()
        self._L = self.kinematics.lengths
        t_f = self.desired.t_f
        self.h = t_f / self.n_steps
        self.t = np.linspace(0.0, t_f, self.n_steps + 1)
        stages = np.linspace(0.0, t_f, 2 * self.n_steps + 1)
        self._Y, self._Yd, self._Ydd = self.desired.sample(stages)
        self.problem = self._check_desired()
        self.c = self.c_given.copy()
        #: ``(||c - c_given||_inf, Newton steps)`` of the projection of c (None if not projected)
        self.projection = None
        if project and self.problem is None:
            try:
                self.c, steps = project_onto_output(self.c_given, self._Y[0], self.kinematics)
                self.projection = (float(np.max(np.abs(self.c - self.c_given))), steps)
            except SolverError as exc:
                self.problem = (UNREACHABLE, f"{STATUS[UNREACHABLE]}: {exc}")
        self._form = _EULER if self.formulation == "euler" else _PONTRYAGIN
        self._affine = self._initial_rate_map() if self.problem is None else None
        self._cache_key = None
        self._cache = None
        self._failure = None

    # -- the problem ------------------------------------------------------

    def _check_desired(self):
        """(status, message) if y_d leaves the workspace or meets a singularity, else None.

        The base translates freely, so every tip position is reachable; the
        outputs reachable are exactly ``|psi| <= 1`` and J (3.42) loses rank
        exactly at ``|psi| = 1`` (sin th3 = 0).
        """
        psi = self._Y[:, 2]
        stages = np.linspace(0.0, self.desired.t_f, psi.size)
        out = np.flatnonzero(np.abs(psi) > 1.0)
        if out.size:
            i = out[0]
            return UNREACHABLE, (f"{STATUS[UNREACHABLE]}: psi_d = {psi[i]:.6g} at t = "
                                 f"{stages[i]:.4g} s, but psi = cos th3 lies in [-1, 1]")
        margin = 1.0 - psi**2
        near = np.flatnonzero(margin <= 1e-10)
        if near.size:
            i = near[0]
            return SINGULAR, (f"{STATUS[SINGULAR]}: the desired output passes through a "
                              f"singularity of J (psi_d = {psi[i]:.6g}, sin th3 = 0) at "
                              f"t = {stages[i]:.4g} s")
        return None

    @property
    def n_unknowns(self) -> int:
        """Number of shooting unknowns: 5 (v(0) or p(0)) or 2 (the arm rates)."""
        return 2 if self.unknowns == "redundant" else N_COORDINATES

    def _initial_rate_map(self):
        """(w0, B) with ``v(0) = w0 + B z`` for the redundant unknowns z, else None."""
        if self.formulation != "euler" or self.unknowns != "redundant":
            return None
        J = self.kinematics.jacobian(self.c)
        dep, red = list(_DEPENDENT), list(REDUNDANT)
        Jd = J[:, dep]
        w0 = np.zeros(N_COORDINATES)
        B = np.zeros((N_COORDINATES, 2))
        w0[dep] = np.linalg.solve(Jd, self._Yd[0])
        B[red, :] = np.eye(2)
        B[dep, :] = -np.linalg.solve(Jd, J[:, red])
        return w0, B

    def initial_rate(self, x) -> np.ndarray:
        """The initial rate qd(0) that the shooting unknowns x stand for."""
        x = check_vector(x, self.n_unknowns, "x")
        if self._form == _PONTRYAGIN:
            J = self.kinematics.jacobian(self.c)
            G = J @ self.Winv @ J.T
            nu = np.linalg.solve(G, self._Yd[0] + 0.5 * J @ self.Winv @ x)
            return self.Winv @ (J.T @ nu - 0.5 * x)
        if self._affine is not None:
            w0, B = self._affine
            return w0 + B @ x
        return x.copy()

    def unknowns_from_rate(self, w) -> np.ndarray:
        """The shooting unknowns for an initial rate w = qd(0) (inverse of :meth:`initial_rate`).

        Euler form: w itself, or its arm rates ``w[2:4]``; Pontryagin form: the
        p(0) whose qd(0) is the part of w that ``J(c) qd = y_d'(0)`` allows,
        ``p(0) = -2 W Z W w`` (then ``qd(0) = J_W^+ y_d'(0) + Z W w``).
        """
        w = check_vector(w, N_COORDINATES, "w")
        if self._form == _PONTRYAGIN:
            J = self.kinematics.jacobian(self.c)
            Z = self.Winv - self.Winv @ J.T @ np.linalg.solve(J @ self.Winv @ J.T,
                                                              J @ self.Winv)
            return -2.0 * self.W @ Z @ self.W @ w
        return w[list(REDUNDANT)].copy() if self.unknowns == "redundant" else w.copy()

    def guess(self, kind="transcription") -> np.ndarray:
        """A start for the solvers, in the shooting unknowns.

        ``"transcription"``: the initial rate of a coarse direct transcription
        (:func:`transcribe`, 20 intervals, a few ms), a second-order one-sided
        difference ``(-3 q_0 + 4 q_1 - q_2) / (2 h)``; it starts the solvers
        near the minimum of the cost. ``"min-norm"``: the minimum-norm rate
        ``J_W^+(c) y_d'(0)``. In case 1 (both arms along x) the minimum-norm
        rate moves both arms alike and the system keeps them collinear: the
        solvers then stay in that symmetric subspace, where the homotopy's
        start is not generic, and at best find the symmetric extremal (cost
        12.27), a saddle; the two minima (cost 1.606) are mirror images
        (th1 <-> th2).
        """
        _choice(kind, ("transcription", "min-norm"), "guess")
        if kind == "transcription":
            K = 20
            tr = transcribe(self.c, self.desired, n_intervals=K, W=self.W,
                            kinematics=self.kinematics, project=False)
            if tr.success:
                h = self.desired.t_f / K
                w = (-3.0 * tr.q[0] + 4.0 * tr.q[1] - tr.q[2]) / (2.0 * h)
                return self.unknowns_from_rate(w)
        J = self.kinematics.jacobian(self.c)
        w = self.Winv @ J.T @ np.linalg.solve(J @ self.Winv @ J.T, self._Yd[0])
        return self.unknowns_from_rate(w)

    # -- one shot ---------------------------------------------------------

    def _run(self, x, sensitivities):
        """Integrate from the unknowns x; cached on x (the last call)."""
        x = np.ascontiguousarray(x, dtype=float)
        key = (x.tobytes(), bool(sensitivities))
        if self._cache is not None and (self._cache_key == key
                                        or (not sensitivities
                                            and self._cache_key == (key[0], True))):
            return self._cache
        m = self.n_unknowns
        x0 = np.empty(2 * N_COORDINATES)
        x0[:5] = self.c
        S = np.zeros((2 * N_COORDINATES, m))
        if self._form == _PONTRYAGIN:
            x0[5:] = x
            S[5:, :] = np.eye(N_COORDINATES)
        elif self._affine is not None:
            w0, B = self._affine
            x0[5:] = w0 + B @ x
            S[5:, :] = B
        else:
            x0[5:] = x
            S[5:, :] = np.eye(N_COORDINATES)
        X = np.empty((self.n_steps + 1, 10))
        Xd = np.empty((self.n_steps + 1, 10))
        info = np.zeros(3)
        status = _integrate(self._form, x0, self.h, self.n_steps, self._Yd, self._Ydd, self._L,
                            self.W, self.Winv, bool(sensitivities), X, Xd, S, info)
        result = (status, X, Xd, S, info)
        self._cache_key, self._cache = key, result
        return result

    def _stop_message(self, x, status, info):
        step = int(info[1])
        t = step * self.h
        what = ("J W^-1 J^T became singular" if status == _SINGULAR
                else "the state exceeded 1e8 (diverged)")
        return (f"{STATUS[SINGULAR]}: from unknowns {np.array2string(np.asarray(x), precision=4)}"
                f", {what} near t = {t:.4g} s")

    def _shooting(self, x, sensitivities):
        """F(x) and (optionally) DF(x); raises _SingularIterate where F is undefined."""
        status, X, Xd, S, info = self._run(x, sensitivities)
        if status != _OK:
            self._failure = self._stop_message(x, status, info)
            raise _SingularIterate(self._failure, x)
        if self._form == _PONTRYAGIN:
            return X[-1, 5:].copy(), (S[5:, :].copy() if sensitivities else None)
        r = np.empty(N_COORDINATES)
        drdq = np.empty((N_COORDINATES, N_COORDINATES))
        if not _end_condition(X[-1, :5], X[-1, 5:], self._Yd[-1], self._L, self.Winv, r, drdq):
            self._failure = self._stop_message(x, _SINGULAR, np.array([0.0, self.n_steps, 1.0]))
            raise _SingularIterate(self._failure, x)
        DF = drdq @ S[:5, :] + S[5:, :] if sensitivities else None
        if self.unknowns == "redundant":
            red = list(REDUNDANT)
            return r[red], (DF[red, :] if sensitivities else None)
        return r, DF

    def residual(self, x) -> np.ndarray:
        """The shooting function F(x) (Eq. 3.30, its redundant-rate restriction, or p(t_f)).

        NaN where F is not defined (the trajectory from x becomes singular).
        """
        x = check_vector(x, self.n_unknowns, "x")
        self._require_problem()
        try:
            return self._shooting(x, False)[0]
        except _SingularIterate:
            return np.full(self.n_unknowns, np.nan)

    def jacobian(self, x) -> np.ndarray:
        """DF(x) from the variational equations (NaN where F is not defined)."""
        x = check_vector(x, self.n_unknowns, "x")
        self._require_problem()
        try:
            return self._shooting(x, True)[1]
        except _SingularIterate:
            return np.full((self.n_unknowns, self.n_unknowns), np.nan)

    def _require_problem(self):
        if self.problem is not None:
            raise SolverError(self.problem[1])

    def trajectory(self, x) -> Trajectory:
        """Integrate from the shooting unknowns x (rows up to a singularity, if one is met)."""
        x = check_vector(x, self.n_unknowns, "x")
        self._require_problem()
        status, X, Xd, S, info = self._run(x, False)
        rows = self.n_steps + 1 if status == _OK else int(info[1]) + 1
        q = X[:rows, :5].copy()
        qd = Xd[:rows, :5].copy() if status == _OK else X[:rows, 5:].copy()
        if status != _OK and self._form == _PONTRYAGIN:
            qd = np.vstack([Xd[:rows - 1, :5], np.full((1, 5), np.nan)])
        qdd = np.empty_like(q)
        _accelerations(q, np.ascontiguousarray(qd), self._Ydd[0:2 * rows - 1:2], self._L,
                       self.Winv, qdd)
        costate = X[:rows, 5:].copy() if self._form == _PONTRYAGIN else None
        if status == _OK:
            return Trajectory(self.t.copy(), q, qd, qdd, costate, float(info[0]), CONVERGED,
                              "integrated to t_f")
        return Trajectory(self.t[:rows].copy(), q, qd, qdd, costate, float(info[0]), SINGULAR,
                          self._stop_message(x, status, info))

    # -- solving ----------------------------------------------------------

    def solve(self, method="homotopy", guess=None, *, tol=1e-10, end_tol=1e-8, max_steps=1000,
              max_arclength=1e4, max_jev=None, root_method="hybr", maxfev=None) -> Plan:
        """Solve the shooting equations and return the :class:`Plan`.

        Parameters
        ----------
        method : {"homotopy", "newton"}
            The probability-one homotopy (Eq. 3.24,
            :func:`spacerobot.homotopy.homotopy_solve`) or Newton shooting
            (:func:`scipy.optimize.root` with the variational Jacobian).
        guess : array_like or str, optional
            Start of the solver, in the shooting unknowns (v(0) (5,), the arm
            rates (2,), or p(0) (5,); :meth:`unknowns_from_rate` converts an
            initial rate), or ``"transcription"`` (default) or ``"min-norm"``
            (see :meth:`guess`).
        tol : float
            Homotopy: ``||F|| <= tol (1 + ||x||)`` at lambda = 1; Newton:
            scipy's ``xtol`` (relative step) is ``tol / 100``.
        end_tol : float
            A solver's success is accepted only if ``||F||_inf <= end_tol``.
        max_steps, max_arclength, max_jev
            Homotopy budgets (passed on).
        root_method : {"hybr", "lm"}
            Method of scipy.optimize.root: MINPACK's hybrj (Powell's hybrid
            Newton-dogleg, default) or lmder (Levenberg-Marquardt).
        maxfev : int, optional
            Newton: budget of F evaluations (scipy's default when None).

        Returns
        -------
        Plan
            Never raises for a solver failure: ``status`` and ``message`` say
            what happened (see :data:`STATUS`).
        """
        _choice(method, METHODS, "method")
        _choice(root_method, ("hybr", "lm"), "root_method")
        end_tol = check_positive(end_tol, "end_tol")
        start = time.perf_counter()
        if self.problem is not None:
            return self._rejected(method, self.problem, start)
        if guess is None or isinstance(guess, str):
            x0 = self.guess("transcription" if guess is None else guess)
        else:
            x0 = check_vector(guess, self.n_unknowns, "guess")
        self._failure = None
        lam = arclength = None
        if method == "homotopy":
            from spacerobot.homotopy import NON_FINITE, homotopy_solve
            res = homotopy_solve(self.residual, self.jacobian, x0, tol=tol, max_steps=max_steps,
                                 max_arclength=max_arclength, max_jev=max_jev)
            x, nfev, njev, lam, arclength = res.w, res.nfev, res.njev, res.lam, res.arclength
            ok = res.success
            if ok:
                status, message = CONVERGED, "homotopy: " + res.message
            elif res.status == NON_FINITE and self._failure is not None:
                status, message = SINGULAR, f"homotopy stopped: {self._failure}"
            else:
                status = NOT_CONVERGED
                message = f"{STATUS[NOT_CONVERGED]}: homotopy: {res.message}"
        else:
            import scipy.optimize
            counts = [0, 0]

            def fun(x):
                counts[0] += 1
                counts[1] += 1
                return self._shooting(x, True)

            options = {"xtol": tol / 100.0}
            if maxfev is not None:
                key = "maxfev" if root_method == "hybr" else "maxiter"
                options[key] = _count(maxfev, "maxfev")
            try:
                res = scipy.optimize.root(fun, x0, jac=True, method=root_method, options=options)
                x, ok = res.x, bool(res.success)
                status, message = ((CONVERGED, f"newton ({root_method}): {res.message}") if ok
                                   else (NOT_CONVERGED, f"{STATUS[NOT_CONVERGED]}: newton "
                                         f"({root_method}): {res.message}"))
            except _SingularIterate as exc:
                res, x, ok = None, exc.x, False
                status, message = SINGULAR, f"newton stopped: {exc}"
            nfev, njev = counts
        return self._finish(x, method, status, message, ok, nfev, njev, lam, arclength, res,
                            end_tol, start)

    def _finish(self, x, method, status, message, ok, nfev, njev, lam, arclength, res, end_tol,
                start):
        """Assemble the Plan at x, checking the end conditions and the output."""
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            x = self.guess("min-norm")
        traj = self.trajectory(x)
        if not traj.complete and status == CONVERGED:
            status, message = SINGULAR, traj.message
        residual = end_condition = math.nan
        if traj.complete:
            F = self.residual(x)
            residual = float(np.max(np.abs(F)))
            r = np.empty(N_COORDINATES)
            drdq = np.empty((N_COORDINATES, N_COORDINATES))
            _end_condition(traj.q[-1], traj.qd[-1], self._Yd[-1], self._L, self.Winv, r, drdq)
            end_condition = float(np.max(np.abs(r)))
            if status == CONVERGED and not residual <= end_tol:
                status = NOT_CONVERGED
                message = (f"{STATUS[NOT_CONVERGED]}: the solver reported success ({message}) "
                           f"but ||F||_inf = {residual:.3g} > end_tol = {end_tol:.3g}")
        rows = traj.q.shape[0]
        y = self.kinematics.output(traj.q)
        e_out = float(np.max(np.abs(y - self._Y[0:2 * rows - 1:2]))) if rows else math.nan
        J = self.kinematics.jacobian(traj.q)
        yd = np.einsum("kij,kj->ki", J, traj.qd)
        e_vel = float(np.nanmax(np.abs(yd - self._Yd[0:2 * rows - 1:2]))) if rows else math.nan
        if status == CONVERGED and not e_out <= self.output_tol:
            status = OUTPUT_MISMATCH
            message = (f"{STATUS[OUTPUT_MISMATCH]}: max |f(q) - y_d| = {e_out:.3g} > output_tol "
                       f"= {self.output_tol:.3g}")
        return Plan(t=traj.t, q=traj.q, qd=traj.qd, qdd=traj.qdd, cost=traj.cost,
                    w=self.initial_rate(x), unknowns=x.copy(), formulation=self.formulation,
                    unknowns_kind=self.unknowns, method=method, status=status, message=message,
                    nfev=int(nfev), njev=int(njev), residual=residual,
                    end_condition=end_condition, output_error=e_out, velocity_error=e_vel,
                    lam=lam, arclength=arclength, costate=traj.costate,
                    wall_time=time.perf_counter() - start, solver=res)

    def _rejected(self, method, problem, start):
        empty = np.zeros((0, N_COORDINATES))
        nan = np.full(N_COORDINATES, np.nan)
        return Plan(t=np.zeros(0), q=empty, qd=empty.copy(), qdd=empty.copy(), cost=math.nan,
                    w=nan, unknowns=np.full(self.n_unknowns, np.nan),
                    formulation=self.formulation, unknowns_kind=self.unknowns, method=method,
                    status=problem[0], message=problem[1], nfev=0, njev=0, residual=math.nan,
                    end_condition=math.nan, output_error=math.nan, velocity_error=math.nan,
                    wall_time=time.perf_counter() - start)


def plan(case=1, method="homotopy", *, desired=None, **options) -> Plan:
    """Plan one of the cases of Sec. 3.4 (or a given c): ``Planner(...).solve(method)``.

    `case` is 1, 2 or a configuration (5,); `options` go to :class:`Planner`
    (W, formulation, unknowns, n_steps, ...) or to :meth:`Planner.solve`
    (guess, tol, ...).
    """
    c = CASES[case] if isinstance(case, int) and case in CASES else case
    solve_keys = {"guess", "tol", "end_tol", "max_steps", "max_arclength", "max_jev",
                  "root_method", "maxfev"}
    solve_options = {k: options.pop(k) for k in list(options) if k in solve_keys}
    return Planner(c, desired, **options).solve(method, **solve_options)


# ---------------------------------------------------------------------------
# direct transcription (an independent check)
# ---------------------------------------------------------------------------

@dataclass
class Transcription:
    """Result of :func:`transcribe`: the discrete minimiser on a grid of K intervals.

    Attributes
    ----------
    t : (K+1,) grid [s]
    q : (K+1, 5) configurations (q[0] = c)
    cost : float, ``sum_k (q_k+1 - q_k)^T W (q_k+1 - q_k) / h``
    constraint_error : float, ``max_k ||f(q_k) - y_d(t_k)||_inf``
    success : bool; message : str; nit : int (iterations of the optimiser)
    wall_time : float [s]
    """

    t: np.ndarray
    q: np.ndarray
    cost: float
    constraint_error: float
    success: bool
    message: str
    nit: int
    wall_time: float


def transcribe(c, desired=None, *, n_intervals=20, W=None, kinematics=None, project=True,
               method="least_squares", guess=None, tol=1e-14, maxiter=500) -> Transcription:
    """Minimise ``sum_k qd_k^T W qd_k h`` subject to ``f(q_k) = y_d(t_k)`` on a uniform grid.

    The direct transcription of the problem of Sec. 3.1, independent of the
    optimality conditions: the unknowns are ``q_1 .. q_K`` (q_0 = c, q_K
    free), the rates are forward differences ``qd_k = (q_k+1 - q_k) / h`` (the
    cost is that of the piecewise-linear motion through the q_k), and the
    output is imposed at every grid point. Its optimality conditions are the
    central-difference Euler equation ``W (q_k+1 - 2 q_k + q_k-1) / h^2 = J_k^T
    lambda_k`` and, at the free end, ``W (q_K - q_K-1) / h`` in the range of
    ``J_K^T``, a second-order approximation of the end condition (``W qdd`` is
    in the range of J^T too), so the q_k approach the optimal motion as h^2.

    Two solvers, both with analytic derivatives and both started from the
    minimum-norm path (each q_k the projection of q_k-1 onto ``f(q) =
    y_d(t_k)``) unless a guess is given:

    - ``"least_squares"`` (default): the constraints are eliminated. Given
      the arm angles (th1, th2), ``f(q) = y_d`` fixes ``th3 = +-arccos psi_d``
      (the sign of sin th3 at c; it cannot change without crossing a
      singularity) and then x0, y0; the cost is a sum of squares of
      ``W^(1/2) (q_k+1 - q_k) / sqrt(h)``, minimised over the 2K arm angles
      by :func:`scipy.optimize.least_squares`.
    - ``"slsqp"``: :func:`scipy.optimize.minimize` (SLSQP) on all 5K
      coordinates with the 3K output constraints (slow beyond K = 20).

    Parameters
    ----------
    c : array_like, shape (5,)
    desired : DesiredOutput, optional (default Eq. 3.41)
    n_intervals : int, optional
    W : array_like (5, 5), optional (default I)
    kinematics : PlanningKinematics, optional
    project : bool, optional
        Project c onto ``f(q) = y_d(0)`` first, as the planner does.
    method : {"least_squares", "slsqp"}, optional
    guess : array_like (K+1, 5), optional
        Start of the optimiser (each row projected onto its output first).
    tol, maxiter : optional
        The optimiser's tolerance (least_squares' ftol, xtol, gtol; SLSQP's
        ftol) and iteration budget.

    Returns
    -------
    Transcription
    """
    import scipy.optimize

    start = time.perf_counter()
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    desired = example_output() if desired is None else desired
    K = _count(n_intervals, "n_intervals")
    _choice(method, ("least_squares", "slsqp"), "method")
    W, _ = _check_W(W)
    c = check_vector(c, N_COORDINATES, "c")
    t = np.linspace(0.0, desired.t_f, K + 1)
    Y = desired.sample(t)[0]
    if np.any(np.abs(Y[:, 2]) >= 1.0):
        raise ParameterError("desired: psi_d = cos th3 must stay inside (-1, 1) for the "
                             "transcription")
    if project:
        c, _ = project_onto_output(c, Y[0], kin)
    h = desired.t_f / K
    start_path = None if guess is None else check_matrix(guess, (K + 1, N_COORDINATES), "guess")
    guess = np.empty((K, N_COORDINATES))
    prev = c
    for k in range(K):
        prev, _ = project_onto_output(prev if start_path is None else start_path[k + 1],
                                      Y[k + 1], kin)
        guess[k] = prev

    if method == "least_squares":
        root_W = np.linalg.cholesky(W).T          # W = R^T R
        sign = 1.0 if math.sin(c[4]) > 0.0 else -1.0
        th3 = sign * np.arccos(Y[1:, 2])
        L0, L1, L2, L3 = kin.L0, kin.L1, kin.L2, kin.L3

        def path(x):
            a = x.reshape(K, 2)
            q = np.empty((K + 1, N_COORDINATES))
            q[0] = c
            q[1:, 2:4] = a
            q[1:, 4] = th3
            q[1:, 0] = Y[1:, 0] - L1 * np.cos(a[:, 0]) - L2 * np.cos(a[:, 1]) - L3 * np.cos(th3)
            q[1:, 1] = (Y[1:, 1] - L0 - L1 * np.sin(a[:, 0]) - L2 * np.sin(a[:, 1])
                        - L3 * np.sin(th3))
            return q

        def residuals(x):
            return (np.diff(path(x), axis=0) @ root_W.T).ravel() / math.sqrt(h)

        def jacobian(x):
            a = x.reshape(K, 2)
            dq = np.zeros((K, N_COORDINATES, 2))   # d q_k / d (th1_k, th2_k)
            dq[:, 0, 0] = L1 * np.sin(a[:, 0])
            dq[:, 0, 1] = L2 * np.sin(a[:, 1])
            dq[:, 1, 0] = -L1 * np.cos(a[:, 0])
            dq[:, 1, 1] = -L2 * np.cos(a[:, 1])
            dq[:, 2, 0] = 1.0
            dq[:, 3, 1] = 1.0
            Rdq = np.einsum("ij,kjl->kil", root_W, dq) / math.sqrt(h)
            out = np.zeros((K * N_COORDINATES, 2 * K))
            for k in range(K):                     # residual k = R (q_k+1 - q_k)
                out[5 * k:5 * k + 5, 2 * k:2 * k + 2] = Rdq[k]
                if k >= 1:
                    out[5 * k:5 * k + 5, 2 * k - 2:2 * k] = -Rdq[k - 1]
            return out

        res = scipy.optimize.least_squares(residuals, guess[:, 2:4].ravel(), jac=jacobian,
                                           method="lm", ftol=tol, xtol=tol, gtol=tol,
                                           max_nfev=maxiter * (2 * K + 1))
        q = path(res.x)
        nit = int(res.nfev)
    else:
        def path(x):
            return np.vstack([c, x.reshape(K, N_COORDINATES)])

        def cost(x):
            dq = np.diff(path(x), axis=0)
            Wdq = dq @ W
            grad = np.zeros((K + 1, N_COORDINATES))
            grad[1:] += 2.0 * Wdq / h
            grad[:-1] -= 2.0 * Wdq / h
            return float(np.sum(Wdq * dq)) / h, grad[1:].ravel()

        def constraint(x):
            return (kin.output(path(x)[1:]) - Y[1:]).ravel()

        def constraint_jac(x):
            J = kin.jacobian(path(x)[1:])
            out = np.zeros((K * N_OUTPUTS, K * N_COORDINATES))
            for k in range(K):
                out[3 * k:3 * k + 3, 5 * k:5 * k + 5] = J[k]
            return out

        res = scipy.optimize.minimize(cost, guess.ravel(), jac=True, method="SLSQP",
                                      constraints=[{"type": "eq", "fun": constraint,
                                                    "jac": constraint_jac}],
                                      options={"ftol": tol, "maxiter": maxiter})
        q = path(res.x)
        nit = int(res.nit)
    dq = np.diff(q, axis=0)
    return Transcription(t=t, q=q, cost=float(np.sum((dq @ W) * dq)) / h,
                         constraint_error=float(np.max(np.abs(kin.output(q) - Y))),
                         success=bool(res.success), message=str(res.message), nit=nit,
                         wall_time=time.perf_counter() - start)


# ---------------------------------------------------------------------------
# robustness of the solvers
# ---------------------------------------------------------------------------

def robustness_table(case, n_guesses=100, seed=0, *, sigmas=(1.0, 5.0), center="zero",
                     unknowns=("velocity", "redundant"), methods=("homotopy", "newton"),
                     n_steps=500, max_steps=1000, desired=None):
    """Success rate and cost of the homotopy and of Newton shooting from random guesses.

    The guesses are initial rates ``w = w_c + sigma * xi``, ``xi ~ N(0, I_5)``
    drawn once from ``numpy.random.default_rng(seed)`` (the same xi for every
    sigma, method and kind of unknowns), with ``w_c = 0`` (``center="zero"``)
    or the reference plan's initial rate (``center="reference"``); for
    ``unknowns="redundant"`` the guess is the arm rates ``(w_3, w_4)`` of the
    same w. A run succeeds when
    its plan has status CONVERGED (end conditions met, output realised to
    1e-6). The reference is the plan found from the transcription start
    (:meth:`Planner.guess`), the minimum of the cost as far as the
    transcription tells.

    Parameters
    ----------
    case : int or array_like (5,)
        1 or 2 (Sec. 3.4), or an initial configuration.
    n_guesses, seed : int
    sigmas : sequence of float
    center : {"zero", "reference"}
    unknowns, methods : sequence of str
    n_steps : int
        RK4 steps of the planners (default 500, coarser than the planner's
        default; the plans of Sec. 3.4 still realise y_d to about 3e-10).
    max_steps : int
        Homotopy step budget.
    desired : DesiredOutput, optional

    Returns
    -------
    list of dict
        One row per (unknowns, sigma, method) with the keys ``case``,
        ``unknowns``, ``center``, ``sigma``, ``method``, ``runs``, ``defined`` (guesses at
        which F is defined), ``successes``, ``success_rate``, ``minimum``
        (successes at the reference's cost, mirror images included),
        ``plans`` (distinct plans found), ``mean_nfev``, ``mean_njev`` (over
        all runs), ``mean_nfev_success``, ``mean_njev_success`` (over the
        successes), ``mean_time`` [s] and ``reference_cost``.
    """
    c = CASES[case] if isinstance(case, int) and case in CASES else case
    n_guesses = _count(n_guesses, "n_guesses")
    _choice(center, ("zero", "reference"), "center")
    xi = np.random.default_rng(seed).standard_normal((n_guesses, N_COORDINATES))
    rows = []
    for kind in unknowns:
        planner = Planner(c, desired, unknowns=kind, n_steps=n_steps)
        reference = planner.solve("homotopy", max_steps=max_steps)
        if not reference.success:
            reference = planner.solve("newton")
        if not reference.success:
            raise SolverError(f"robustness_table: no reference plan for case {case!r}: "
                              f"{reference.message}")
        for sigma in sigmas:
            w_c = reference.w if center == "reference" else np.zeros(N_COORDINATES)
            guesses = [planner.unknowns_from_rate(w_c + sigma * x) for x in xi]
            defined = int(sum(np.all(np.isfinite(planner.residual(g))) for g in guesses))
            for method in methods:
                plans = [planner.solve(method, g, max_steps=max_steps) for g in guesses]
                good = [p for p in plans if p.success]
                at_minimum = [p for p in good
                              if abs(p.cost - reference.cost) <= 1e-7 * (1.0 + reference.cost)]
                distinct = []
                for p in good:
                    if all(np.max(np.abs(p.w - o)) >= 1e-6 for o in distinct):
                        distinct.append(p.w)
                rows.append({
                    "case": case, "unknowns": kind, "center": center, "sigma": float(sigma),
                    "method": method,
                    "runs": n_guesses, "defined": defined, "successes": len(good),
                    "success_rate": len(good) / n_guesses, "minimum": len(at_minimum),
                    "plans": len(distinct),
                    "mean_nfev": float(np.mean([p.nfev for p in plans])),
                    "mean_njev": float(np.mean([p.njev for p in plans])),
                    "mean_nfev_success": (float(np.mean([p.nfev for p in good])) if good
                                          else math.nan),
                    "mean_njev_success": (float(np.mean([p.njev for p in good])) if good
                                          else math.nan),
                    "mean_time": float(np.mean([p.wall_time for p in plans])),
                    "reference_cost": reference.cost,
                })
    return rows


def format_robustness(rows) -> str:
    """The rows of :func:`robustness_table` as a Markdown table."""
    head = ("| case | unknowns | guesses w | method | F defined at guess | success "
            "| at the minimum | distinct plans | mean nfev / njev "
            "| mean nfev / njev (successes) | mean time [s] |")
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        centre = "0" if r["center"] == "zero" else "w*"
        lines.append(
            f"| {r['case']} | {r['unknowns']} | {centre} + N(0, {r['sigma']:g}^2 I) | "
            f"{r['method']} | {r['defined']}/{r['runs']} | {r['successes']}/{r['runs']} | "
            f"{r['minimum']} | {r['plans']} | {r['mean_nfev']:.1f} / {r['mean_njev']:.1f} | "
            f"{r['mean_nfev_success']:.1f} / {r['mean_njev_success']:.1f} | "
            f"{r['mean_time']:.3f} |")
    return "\n".join(lines)
