"""Forward dynamics of a spatial robot in O(n): the articulated-body algorithm, flexible
bodies included (docs/spatial.md §4, "The articulated-body recursion"); and the inverse
dynamics on the same sweep, `newton_euler` (the recursive Newton-Euler algorithm).

`spacerobot.model.spatial.dynamics.forward` builds the whole mass matrix (O(n^2)) and
factors it; this module solves the same equations,

    sum_b J_B^T (M_b ydot_b + g_b) = G u - K q ,      ydot_b = J_B nudot + [kappa_b; 0] ,

body by body with only relative quantities, as Featherstone's articulated-body algorithm
does for rigid chains. Body b's quasi-velocities are ``y_b = [V_b; etad_b]`` (its twist in
its axes, v then w, and its own elastic rates), M_b and g_b those of
`dynamics.body_terms`.

**Kinematics.** Link i (parent p = i - 1) has the local coordinates ``qd_i = [thd_i;
etad_i]`` (1 + n_i), and

    y_i = Abar_i y_p + S_i qd_i ,       ydot_i = Abar_i ydot_p + S_i qdd_i + cbar_i ,

    Abar_i = [A_i; 0],   A_i = Q^T [[I, -[s]x, Phi_tip], [0, I, T Psi_tip]]  (6 x (6 + n_p)),
    S_i = [[a_i, 0], [0, I_{n_i}]] ,   cbar_i = [c_i; 0] ,

with Q, s, T of `dynamics.relative_motion` (the joint's frame, its position on the parent's
tip, the tip's rate map), ``Phi_tip``, ``Psi_tip`` the tip's deflection and rotation per
unit of the parent's eta (absent for a rigid parent), a_i the joint's axis, and c_i the
velocity products of `dynamics.bias` (its value for a parent at rest in acceleration).
The base has ``y_0 = S_0 nu[:6]``, ``S_0 = blockdiag(R^T, I)`` and no bias.

**Backward pass** (i = L .. 1), from ``IA_i = M_i``, ``pA_i = g_i`` and what the children
added:

    D_i = S_i^T IA_i S_i ,      u_i = tau_i - S_i^T pA_i ,
    Ia_i = IA_i - IA_i S_i D_i^-1 S_i^T IA_i ,
    pa_i = pA_i + Ia_i cbar_i + IA_i S_i D_i^-1 u_i ,
    IA_p += Abar_i^T Ia_i Abar_i ,      pA_p += Abar_i^T pa_i ,

tau_i the rows of ``G u - K q`` of thd_i and etad_i. Abar_i's zero rows leave only the
first six rows and columns of Ia_i and pa_i to compute; the congruence with A_i is a
rotation of each 3 x 3 block by Q, a shift by s (cross products) and, for a flexible
parent, the columns ``[Phi_tip; T Psi_tip]``.

**Base.** ``S_0^T (IA_0 S_0 nudot[:6] + pA_0) = tau_0`` with S_0 orthogonal:
``IA_0 ydot_0 = S_0 tau_0 - pA_0`` (6 x 6), ``nudot[:6] = S_0^T ydot_0``.

**Forward pass** (i = 1 .. L):

    qdd_i = D_i^-1 (u_i - S_i^T IA_i (Abar_i ydot_p + cbar_i)) ,
    ydot_i = Abar_i ydot_p + cbar_i + S_i qdd_i .

Each D_i (1 + n_i square) and IA_0 are factored by Cholesky on a leading block of a buffer
(``spacerobot.model.linalg.cholesky_leading``, which takes no slice): a pivot that
is not positive (M not positive definite) makes `forward_articulated` return False, as
`dynamics.forward` does. The buffers belong to a `Workspace`: a call allocates nothing.

**Compiled code.** What a call costs beyond its arithmetic is reference counting: a
compiled function increments and decrements the count of each array it holds (an atomic
operation each), and the compiler removes such a pair only where it can see that no exit
bypasses the decrement. A call to another compiled function is such an exit (its error
status returns at once), and so is a second ``return``; a named tuple held across a call
keeps every array in it counted. Hence:

- `forward_articulated` calls the one path or the other through an intrinsic that reads
  the callee's error status as False (`_without_status`; the paths raise nothing): with
  no such exit and one ``return``, the arrays of A and W it holds are not counted;
- a chain without elastic coordinates (a rigid limit) goes through `_forward_rigid`:
  every helper of the rigid path (`_base_twist`, `_rigid_joint`, `_rigid_body`,
  `_generalized_forces`, `_rigid_pivot`, `_articulate_rigid`, `_accelerate_rigid`,
  `_base_acceleration`, and theirs: the rigid terms, the axis rotation, the quaternion's
  matrix, the base's Cholesky factor) compiled again to be inlined (`_inlined`), one
  ``return`` and the "numpy" error model (no exit for a division by zero), so that it
  counts nothing. D_i is a scalar;
- a chain with elastic coordinates goes through `_forward_flexible`, which takes every
  array from the named tuples before its first call and calls the helpers compiled
  once: a rigid body below a rigid parent through the small functions of arrays above
  (one ``return`` each, so that they count nothing), a flexible body or parent through
  copies of `dynamics.relative_motion`, `dynamics.bias` and the elastic terms of
  `dynamics.body_terms` compiled to be inlined (``inline="always"``; the same Python
  functions, so the same arithmetic);
- the helpers take the arrays they use, indexed, rather than the workspace or slices of it.

Compiling `_forward_rigid` apart from the flexible path costs its own compile: a cold
first call takes 45 s against 28 s before; a call on the rigid limit of the shipped
robots takes a half to a third of the time it took with the counts (docs/spatial.md §7).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba.core import cgutils, types
from numba.extending import intrinsic

from spacerobot.cache import Entry, njit
from spacerobot.generated.spatial import axis_rotation, rigid_terms
from spacerobot.model.linalg import cholesky_leading, cholesky_solve_leading
from spacerobot.model.spatial.dynamics import (
    bias,
    elastic_terms,
    quaternion_matrix,
    relative_motion,
)

__all__ = [
    "Workspace",
    "workspace",
    "forward_articulated",
    "FORWARD_ARTICULATED",
    "newton_euler",
]

# dynamics' kinematics and elastic terms and the rigid body's terms, compiled again to be
# inlined here: the same code, without a call (module docstring, "Compiled code"); not
# cached on their own, as they are never compiled on their own
_relative_motion = njit(inline="always")(relative_motion.py_func)
_bias = njit(inline="always")(bias.py_func)
_elastic_terms = njit(inline="always")(elastic_terms.py_func)
_rigid_terms = njit(inline="always")(rigid_terms.py_func)

#: The buffers `dynamics.relative_motion` and `dynamics.bias` read and write (their names
#: in `dynamics.Workspace`); V (L + 1, 6) is each body's twist, body axes.
Joint = namedtuple("Joint", ["E", "T", "b", "Ra", "Q", "Rt", "gamma", "gammad", "th", "vec", "V"])

#: The buffers `dynamics.body_terms` reads and writes (V the same array as Joint's).
Body = namedtuple("Body", ["V", "Mb", "gb", "M6", "g6", "M7", "g7", "M5", "g5", "x2", "x4", "pp"])

#: Buffers of the articulated-body recursion, one set per robot (`workspace`); n is the
#: largest number of elastic coordinates of a body.
Workspace = namedtuple(
    "Workspace",
    [
        "joint",  # Joint
        "body",  # Body
        "R0",  # (3, 3): the base's axes in inertial axes
        "rot",  # (L + 1, 3, 3): link i's Q (parent or tip axes to its own)
        "s",  # (L + 1, 3): joint i's position in the parent's (tip) axes
        "C",  # (L + 1, 6, n): [Phi_tip; T Psi_tip], the parent's elastic columns of A_i
        "c",  # (L + 1, 6): the velocity products c_i
        "zero",  # (6,): a parent's bias taken as zero (c_i = bias(kappa_p = 0))
        "IA", "pA",  # (L + 1, 6 + n, 6 + n), (L + 1, 6 + n): articulated inertia and bias
        "U",  # (L + 1, 6, 1 + n): the first six rows of IA_i S_i
        "DL",  # (L + 1, 1 + n, 1 + n): the Cholesky factor of D_i
        "ui",  # (L + 1, 1 + n): u_i
        "D", "sol", "LU",  # (1 + n, 1 + n), (1 + n,), (1 + n, 6): D_i, a solve, L^-1 U^T
        "Ia", "pa",  # (6, 6), (6,): one body's Ia_i, pa_i (their first six rows)
        "Y", "YC", "QI",  # (6, 6), (6, n), (3, 3): Ia_i and C in the parent's axes
        "tau",  # (nv,): G u - K q
        "L0", "y0",  # (6, 6), (6,): the base's factor and [R^T rddot; omegadot]
        "acc",  # (L + 1, 6): the first six entries of each ydot_i
    ],
)  # fmt: skip


def workspace(model):
    """Buffers for `model` (a `spacerobot.model.spatial.model.SpatialModel`)."""
    L, nv = model.n_links, model.nv
    n = max([int(c) for c in model.arrays.count] + [0])
    m = 6 + n
    z = np.zeros
    V = z((L + 1, 6))
    joint = Joint(z((3, 3)), z((3, 3)), z(3), z((3, 3)), z((3, 3)), z((3, 3)), z(3), z(3),
                  z(1), z((10, 3)), V)  # fmt: skip
    body = Body(V, z((m, m)), z(m), z((6, 6)), z(6), z((7, 7)), z(7), z((5, 5)), z(5), z(2),
                z(4), z(8))  # fmt: skip
    return Workspace(
        joint, body,
        z((3, 3)), z((L + 1, 3, 3)), z((L + 1, 3)), z((L + 1, 6, n)), z((L + 1, 6)), z(6),
        z((L + 1, m, m)), z((L + 1, m)), z((L + 1, 6, 1 + n)), z((L + 1, 1 + n, 1 + n)),
        z((L + 1, 1 + n)),
        z((1 + n, 1 + n)), z(1 + n), z((1 + n, 6)),
        z((6, 6)), z(6),
        z((6, 6)), z((6, n)), z((3, 3)),
        z(nv),
        z((6, 6)), z(6),
        z((L + 1, 6)),
    )  # fmt: skip


@njit(cache=True)
def _generalized_forces(q, u, G, K, start, count, tau):
    """tau = G u - K q, K block diagonal per link (`SpatialModel`)."""
    L = start.shape[0] - 1
    for a in range(tau.shape[0]):
        s = 0.0
        for c in range(u.shape[0]):
            s += G[a, c] * u[c]
        tau[a] = s
    for bi in range(1, L + 1):
        k0, n = start[bi], count[bi]
        for k in range(k0, k0 + n):
            s = 0.0
            for c in range(k0, k0 + n):
                s += K[k, c] * q[7 + L + c]
            tau[6 + L + k] -= s


@njit(cache=True)
def _rigid_joint(i, q, nu, position, rotation, axis, V, th, Ra, rot, s, c):
    """Link i below a rigid parent p = i - 1: rot[i] = Q = E_i Rot(a, th) (E_i the joint's
    fixed rotation), s[i], V[i] and c[i], as `dynamics.relative_motion` and `dynamics.bias`
    give them when the tip terms vanish:

        w_i = Q^T w_p + a thd,   v_i = Q^T (v_p + w_p x s),
        c_v = Q^T (w_p x (w_p x s)),   c_w = -(a thd) x w_i' ,   w_i' = Q^T w_p .

    The arrays alone are passed, so that no named tuple is copied into the call."""
    p = i - 1
    th[0] = q[7 + i - 1]
    thd = nu[6 + i - 1]
    axis_rotation(axis[i], th, Ra)
    for a in range(3):
        r0, r1, r2 = rotation[i, a, 0], rotation[i, a, 1], rotation[i, a, 2]
        for e in range(3):
            rot[i, a, e] = r0 * Ra[0, e] + r1 * Ra[1, e] + r2 * Ra[2, e]
    s0, s1, s2 = position[i, 0], position[i, 1], position[i, 2]
    s[i, 0], s[i, 1], s[i, 2] = s0, s1, s2
    v0, v1, v2 = V[p, 0], V[p, 1], V[p, 2]
    w0, w1, w2 = V[p, 3], V[p, 4], V[p, 5]
    x0 = w1 * s2 - w2 * s1  # w_p x s
    x1 = w2 * s0 - w0 * s2
    x2 = w0 * s1 - w1 * s0
    t0, t1, t2 = v0 + x0, v1 + x1, v2 + x2
    k0 = w1 * x2 - w2 * x1  # w_p x (w_p x s)
    k1 = w2 * x0 - w0 * x2
    k2 = w0 * x1 - w1 * x0
    a0, a1, a2 = axis[i, 0] * thd, axis[i, 1] * thd, axis[i, 2] * thd
    u0 = rot[i, 0, 0] * w0 + rot[i, 1, 0] * w1 + rot[i, 2, 0] * w2  # Q^T w_p
    u1 = rot[i, 0, 1] * w0 + rot[i, 1, 1] * w1 + rot[i, 2, 1] * w2
    u2 = rot[i, 0, 2] * w0 + rot[i, 1, 2] * w1 + rot[i, 2, 2] * w2
    for a in range(3):
        V[i, a] = rot[i, 0, a] * t0 + rot[i, 1, a] * t1 + rot[i, 2, a] * t2
        c[i, a] = rot[i, 0, a] * k0 + rot[i, 1, a] * k1 + rot[i, 2, a] * k2
    V[i, 3], V[i, 4], V[i, 5] = u0 + a0, u1 + a1, u2 + a2
    c[i, 3] = -(a1 * u2 - a2 * u1)
    c[i, 4] = -(a2 * u0 - a0 * u2)
    c[i, 5] = -(a0 * u1 - a1 * u0)


@njit(cache=True)
def _flexible_joint(i, q, nu, A, J, rot, s, C, c, zero):
    """Link i below a flexible parent: `dynamics.relative_motion` and `dynamics.bias`, and
    A_i's elastic columns C[i]."""
    _relative_motion(i, q, nu, A, J)
    Q, vec, T = J.Q, J.vec, J.T
    for a in range(3):  # element by element: a slice's copy costs more here
        for e in range(3):
            rot[i, a, e] = Q[a, e]
        s[i, a] = vec[0, a]
    k0, n = A.start[i - 1], A.count[i - 1]
    for k in range(n):
        g = A.tip_rotation[k0 + k]
        for a in range(3):
            C[i, a, k] = A.tip_deflection[k0 + k, a]
            C[i, 3 + a, k] = T[a, 0] * g[0] + T[a, 1] * g[1] + T[a, 2] * g[2]
    _bias(i, zero, J, c[i])


@njit(cache=True)
def _flexible_body(i, q, nu, A, B, IA, pA):
    """A flexible body's IA = M_b, pA = g_b, as `dynamics.body_terms` gives them."""
    Mb, gb, M6, g6 = B.Mb, B.gb, B.M6, B.g6
    m = 6 + A.count[i]
    rigid_terms(B.V[i], A.rigid[i], M6, g6)
    for a in range(m):
        for e in range(m):
            Mb[a, e] = 0.0
        gb[a] = 0.0
    for a in range(6):
        for e in range(6):
            Mb[a, e] += M6[a, e]
        gb[a] += g6[a]
    _elastic_terms(i, q, nu, A, B)
    for a in range(m):
        for e in range(m):
            IA[i, a, e] = Mb[a, e]
        pA[i, a] = gb[a]


@njit(cache=True)
def _base_twist(q, nu, R0, V):
    """The base's axes R0 = R(quaternion) and twist ``V[0] = y_0 = S_0 nu[:6] = [R^T rdot;
    omega]``."""
    quaternion_matrix(q[3:7], R0)
    for a in range(3):
        V[0, a] = R0[0, a] * nu[0] + R0[1, a] * nu[1] + R0[2, a] * nu[2]
        V[0, 3 + a] = nu[3 + a]


@njit(cache=True)
def _rigid_body(i, V, rigid, IA, pA):
    """A rigid body's IA = M_b, pA = g_b (``rigid_terms``, inlined)."""
    _rigid_terms(V[i], rigid[i], IA[i], pA[i])


@njit(cache=True)
def _bodies(q, nu, A, J, B, R0, rot, s, C, c, zero, IA, pA):
    """The forward sweep of kinematics: each link's Q, s, A_i's elastic columns C, c_i and
    twist, and each body's IA = M_b, pA = g_b (`dynamics.body_terms`). A rigid parent's
    joint and a rigid body's terms take only the arrays they use (`_rigid_joint`,
    `_rigid_body`); the flexible ones the named tuples of `dynamics`."""
    L = A.rigid.shape[0] - 1
    V = J.V
    _base_twist(q, nu, R0, V)
    position, rotation, axis, rigid = A.position, A.rotation, A.axis, A.rigid
    count, pf = A.count, A.parent_flexible
    th, Ra = J.th, J.Ra
    for i in range(L + 1):
        if i > 0:
            if pf[i]:
                _flexible_joint(i, q, nu, A, J, rot, s, C, c, zero)
            else:
                _rigid_joint(i, q, nu, position, rotation, axis, V, th, Ra, rot, s, c)
        if count[i]:
            _flexible_body(i, q, nu, A, B, IA, pA)
        else:
            _rigid_body(i, V, rigid, IA, pA)


@njit(cache=True)
def _articulate(i, k0, n, n_p, axis, tau, IA, pA, c, U, DL, ui, D, LU, sol, Ia, pa, rot, s, C,
                Y, YC, QI):  # fmt: skip
    """Body i's U, D_i (factored into DL[i]) and u_i, then the first six rows and columns
    of Ia_i and pa_i (module docstring, backward pass), and their share of the parent's
    (`_to_parent`, n_p the parent's elastic coordinates). False if D_i is not positive
    definite."""
    L = IA.shape[0] - 1
    r = 1 + n
    ax0, ax1, ax2 = axis[i, 0], axis[i, 1], axis[i, 2]
    for a in range(6):  # U = (IA S)[:6]
        U[i, a, 0] = IA[i, a, 3] * ax0 + IA[i, a, 4] * ax1 + IA[i, a, 5] * ax2
        for k in range(n):
            U[i, a, 1 + k] = IA[i, a, 6 + k]
    for j in range(r):  # D = S^T IA S, u = tau_i - S^T pA
        D[0, j] = ax0 * U[i, 3, j] + ax1 * U[i, 4, j] + ax2 * U[i, 5, j]
        D[j, 0] = D[0, j]
    for k in range(n):
        for l in range(n):  # noqa: E741
            D[1 + k, 1 + l] = IA[i, 6 + k, 6 + l]
        ui[i, 1 + k] = tau[6 + L + k0 + k] - pA[i, 6 + k]
    ui[i, 0] = tau[6 + i - 1] - (ax0 * pA[i, 3] + ax1 * pA[i, 4] + ax2 * pA[i, 5])
    F = DL[i]
    if not cholesky_leading(D, F, r):
        return False
    # LU = F^-1 U^T, so that U D^-1 U^T = LU^T LU; sol = D^-1 u
    for a in range(6):
        for j in range(r):
            y = U[i, a, j]
            for k in range(j):
                y -= F[j, k] * LU[k, a]
            LU[j, a] = y / F[j, j]
    for j in range(r):
        sol[j] = ui[i, j]
    cholesky_solve_leading(F, sol, sol, r)
    for a in range(6):  # Ia = IA - U D^-1 U^T
        for e in range(a, 6):
            y = IA[i, a, e]
            for j in range(r):
                y -= LU[j, a] * LU[j, e]
            Ia[a, e] = y
            Ia[e, a] = y
    for a in range(6):  # pa = pA + Ia c + U D^-1 u
        y = pA[i, a]
        for e in range(6):
            y += Ia[a, e] * c[i, e]
        for j in range(r):
            y += U[i, a, j] * sol[j]
        pa[a] = y
    _to_parent(i, n_p, rot, s, C, Ia, pa, IA, pA, Y, YC, QI)
    return True


@njit(cache=True)
def _rigid_pivot(i, axis, IA, U):
    """U = (IA_i S_i)[:6] and D_i = a^T IA_i[3:, 3:] a, a scalar, for a rigid body below a
    rigid parent (its first step of `_articulate`)."""
    ax0, ax1, ax2 = axis[i, 0], axis[i, 1], axis[i, 2]
    for a in range(6):
        U[i, a, 0] = IA[i, a, 3] * ax0 + IA[i, a, 4] * ax1 + IA[i, a, 5] * ax2
    return ax0 * U[i, 3, 0] + ax1 * U[i, 4, 0] + ax2 * U[i, 5, 0]


@njit(cache=True)
def _articulate_rigid(i, d, axis, tau, IA, pA, c, U, DL, ui, rot, s, C, Ia, pa, Y, YC, QI):
    """The rest of `_articulate`, then `_to_parent`, for a rigid body below a rigid parent
    whose D_i = d (`_rigid_pivot`) is positive: Ia_i = IA_i - U U^T / D_i, a rank-one
    update."""
    ax0, ax1, ax2 = axis[i, 0], axis[i, 1], axis[i, 2]
    DL[i, 0, 0] = np.sqrt(d)
    u = tau[6 + i - 1] - (ax0 * pA[i, 3] + ax1 * pA[i, 4] + ax2 * pA[i, 5])
    ui[i, 0] = u
    inv = 1.0 / d
    for a in range(6):  # Ia = IA - U U^T / D
        ua = U[i, a, 0] * inv
        for e in range(a, 6):
            y = IA[i, a, e] - ua * U[i, e, 0]
            Ia[a, e] = y
            Ia[e, a] = y
    ud = u * inv
    for a in range(6):  # pa = pA + Ia c + U u / D
        y = pA[i, a] + U[i, a, 0] * ud
        for e in range(6):
            y += Ia[a, e] * c[i, e]
        pa[a] = y
    _to_parent(i, 0, rot, s, C, Ia, pa, IA, pA, Y, YC, QI)


@njit(cache=True, inline="always")
def _rotate_block(i, bi, bj, rot, Ia, Y, QI):
    """The 3 x 3 block (bi, bj) of ``Y = blockdiag(Q, Q) Ia blockdiag(Q, Q)^T``, Q = rot[i],
    and its transpose (bj, bi); a diagonal block (bi = bj) from its upper triangle. The
    offsets are literals at each call, so that the loops unroll."""
    for a in range(3):
        for e in range(3):
            QI[a, e] = (rot[i, a, 0] * Ia[bi, bj + e] + rot[i, a, 1] * Ia[bi + 1, bj + e]
                        + rot[i, a, 2] * Ia[bi + 2, bj + e])  # fmt: skip
    for a in range(3):
        for e in range(a if bi == bj else 0, 3):
            y = QI[a, 0] * rot[i, e, 0] + QI[a, 1] * rot[i, e, 1] + QI[a, 2] * rot[i, e, 2]
            Y[bi + a, bj + e] = y
            Y[bj + e, bi + a] = y


@njit(cache=True, inline="always")
def _to_parent(i, n_p, rot, s, C, Ia, pa, IA, pA, Y, YC, QI):
    """IA_p += A^T Ia A and pA_p += A^T pa for body i's A = Q^T [[I, -[s]x, C_v], [0, I,
    C_w]] (the first six rows of Abar, C with n_p columns), p = i - 1; pa is overwritten."""
    p = i - 1
    # Y = blockdiag(Q, Q) Ia blockdiag(Q, Q)^T, block by block (Y symmetric)
    _rotate_block(i, 0, 0, rot, Ia, Y, QI)
    _rotate_block(i, 0, 3, rot, Ia, Y, QI)
    _rotate_block(i, 3, 3, rot, Ia, Y, QI)
    # the elastic columns: Y C, then C^T Y C
    for a in range(6):
        for k in range(n_p):
            y = 0.0
            for e in range(6):
                y += Y[a, e] * C[i, e, k]
            YC[a, k] = y
    for k in range(n_p):
        for l in range(n_p):  # noqa: E741
            y = 0.0
            for a in range(6):
                y += C[i, a, k] * YC[a, l]
            IA[p, 6 + k, 6 + l] += y
    # the shift X = [[I, -[s]x], [0, I]]: Y X (columns 3..5), then X^T (rows 3..5)
    s0, s1, s2 = s[i, 0], s[i, 1], s[i, 2]
    for a in range(6):
        y0, y1, y2 = Y[a, 0], Y[a, 1], Y[a, 2]
        Y[a, 3] += s1 * y2 - s2 * y1
        Y[a, 4] += s2 * y0 - s0 * y2
        Y[a, 5] += s0 * y1 - s1 * y0
    for e in range(6):
        y0, y1, y2 = Y[0, e], Y[1, e], Y[2, e]
        Y[3, e] += s1 * y2 - s2 * y1
        Y[4, e] += s2 * y0 - s0 * y2
        Y[5, e] += s0 * y1 - s1 * y0
    for k in range(n_p):
        y0, y1, y2 = YC[0, k], YC[1, k], YC[2, k]
        YC[3, k] += s1 * y2 - s2 * y1
        YC[4, k] += s2 * y0 - s0 * y2
        YC[5, k] += s0 * y1 - s1 * y0
    for a in range(6):
        for e in range(6):
            IA[p, a, e] += Y[a, e]
        for k in range(n_p):
            IA[p, a, 6 + k] += YC[a, k]
            IA[p, 6 + k, a] += YC[a, k]
    _force_to_parent(i, n_p, rot, s, C, pa, pA)


@njit(cache=True, inline="always")
def _force_to_parent(i, n_p, rot, s, C, pa, pA):
    """pA_p += A_i^T pa, p = i - 1 (the end of `_to_parent`; `newton_euler`'s backward
    pass); pa (6) is overwritten."""
    p = i - 1
    s0, s1, s2 = s[i, 0], s[i, 1], s[i, 2]
    # pA_p += A^T pa = [f_v; f_w + s x f_v; C^T f], f = blockdiag(Q, Q) pa
    f0, f1, f2, f3, f4, f5 = pa[0], pa[1], pa[2], pa[3], pa[4], pa[5]
    for a in range(3):
        pa[a] = rot[i, a, 0] * f0 + rot[i, a, 1] * f1 + rot[i, a, 2] * f2
        pa[3 + a] = rot[i, a, 0] * f3 + rot[i, a, 1] * f4 + rot[i, a, 2] * f5
    pA[p, 0] += pa[0]
    pA[p, 1] += pa[1]
    pA[p, 2] += pa[2]
    pA[p, 3] += pa[3] + s1 * pa[2] - s2 * pa[1]
    pA[p, 4] += pa[4] + s2 * pa[0] - s0 * pa[2]
    pA[p, 5] += pa[5] + s0 * pa[1] - s1 * pa[0]
    for k in range(n_p):
        y = 0.0
        for a in range(6):
            y += C[i, a, k] * pa[a]
        pA[p, 6 + k] += y


@njit(cache=True, inline="always")
def _joint_motion(i, n_p, kp, rot, s, C, c, t, acc, nudot):
    """acc[i] = A_i ydot_p + c_i, the first six entries of ydot_i but its joint's own
    acceleration (forward pass); kp is the parent's first elastic coordinate, n_p their
    number (0 for a rigid parent), t a buffer of 6."""
    L = acc.shape[0] - 1
    p = i - 1
    # t = the parent's motion at the joint, parent axes: a_p - s x wdot_p + Phi etadd_p and
    # wdot_p + T Psi etadd_p
    s0, s1, s2 = s[i, 0], s[i, 1], s[i, 2]
    t[0] = acc[p, 0] - (s1 * acc[p, 5] - s2 * acc[p, 4])
    t[1] = acc[p, 1] - (s2 * acc[p, 3] - s0 * acc[p, 5])
    t[2] = acc[p, 2] - (s0 * acc[p, 4] - s1 * acc[p, 3])
    t[3], t[4], t[5] = acc[p, 3], acc[p, 4], acc[p, 5]
    for k in range(n_p):
        e = nudot[6 + L + kp + k]
        for a in range(6):
            t[a] += C[i, a, k] * e
    for a in range(3):  # x = A_i ydot_p + c_i
        acc[i, a] = rot[i, 0, a] * t[0] + rot[i, 1, a] * t[1] + rot[i, 2, a] * t[2] + c[i, a]
        acc[i, 3 + a] = (rot[i, 0, a] * t[3] + rot[i, 1, a] * t[4] + rot[i, 2, a] * t[5]
                         + c[i, 3 + a])  # fmt: skip


@njit(cache=True)
def _accelerate(i, k0, n, n_p, kp, axis, rot, s, C, c, U, DL, ui, sol, t, acc, nudot):
    """Body i's qdd_i into nudot and ydot_i's first six into acc[i] (forward pass); kp is
    the parent's first elastic coordinate, t a buffer of 6."""
    L = acc.shape[0] - 1
    r = 1 + n
    _joint_motion(i, n_p, kp, rot, s, C, c, t, acc, nudot)
    for j in range(r):  # qdd = D^-1 (u - U^T x)
        y = ui[i, j]
        for a in range(6):
            y -= U[i, a, j] * acc[i, a]
        sol[j] = y
    cholesky_solve_leading(DL[i], sol, sol, r)
    nudot[6 + i - 1] = sol[0]
    for k in range(n):
        nudot[6 + L + k0 + k] = sol[1 + k]
    for a in range(3):
        acc[i, 3 + a] += axis[i, a] * sol[0]


@njit(cache=True)
def _accelerate_rigid(i, axis, rot, s, c, U, DL, ui, acc, nudot):
    """`_accelerate` for a rigid body below a rigid parent (D_i a scalar)."""
    p = i - 1
    s0, s1, s2 = s[i, 0], s[i, 1], s[i, 2]
    b3, b4, b5 = acc[p, 3], acc[p, 4], acc[p, 5]
    t0 = acc[p, 0] - (s1 * b5 - s2 * b4)
    t1 = acc[p, 1] - (s2 * b3 - s0 * b5)
    t2 = acc[p, 2] - (s0 * b4 - s1 * b3)
    y = ui[i, 0]
    for a in range(3):  # x = A_i ydot_p + c_i
        x = rot[i, 0, a] * t0 + rot[i, 1, a] * t1 + rot[i, 2, a] * t2 + c[i, a]
        acc[i, a] = x
        y -= U[i, a, 0] * x
    for a in range(3):
        x = rot[i, 0, a] * b3 + rot[i, 1, a] * b4 + rot[i, 2, a] * b5 + c[i, 3 + a]
        acc[i, 3 + a] = x
        y -= U[i, 3 + a, 0] * x
    f = DL[i, 0, 0]
    qdd = y / f / f
    nudot[6 + i - 1] = qdd
    for a in range(3):
        acc[i, 3 + a] += axis[i, a] * qdd


@njit(cache=True)
def _base_acceleration(tau, R0, IA, pA, L0, y0, acc, nudot):
    """The base: ``IA_0 ydot_0 = S_0 tau_0 - pA_0``, nudot[:6] = S_0^T ydot_0 and acc[0] =
    ydot_0. False if IA_0 is not positive definite."""
    for a in range(3):
        y0[a] = R0[0, a] * tau[0] + R0[1, a] * tau[1] + R0[2, a] * tau[2] - pA[0, a]
        y0[3 + a] = tau[3 + a] - pA[0, 3 + a]
    if not cholesky_leading(IA[0], L0, 6):
        return False
    cholesky_solve_leading(L0, y0, y0, 6)
    for a in range(3):
        acc[0, a] = y0[a]
        acc[0, 3 + a] = y0[3 + a]
        nudot[a] = R0[a, 0] * y0[0] + R0[a, 1] * y0[1] + R0[a, 2] * y0[2]
        nudot[3 + a] = y0[3 + a]
    return True


def _without_status(dispatcher):
    """An intrinsic calling compiled `dispatcher` as ``dispatcher(q, nu, u, A, W, nudot) ->
    bool``, its error status read as False rather than returned at once.

    A call returns an error status beside its result, and compiled code returns that status
    at once if it is set, without the decrements its arrays are owed: the compiler then keeps
    every increment and decrement of the caller's arrays (module docstring, "Compiled code"),
    here those of every array of `A` and `W`, on every call. The callees here raise nothing
    (their divisions are by pivots tested positive), so that no status is lost.
    """

    @intrinsic
    def call(typingctx, q, nu, u, A, W, nudot):
        args = (q, nu, u, A, W, nudot)
        fnty = typingctx.resolve_value_type(dispatcher)
        callsig = typingctx.resolve_function_type(fnty, args, {})  # compiles the callee

        def codegen(context, builder, sig, values):
            cres = dispatcher.overloads[callsig.args]
            context.add_linking_libs([cres.library])
            llty = context.call_conv.get_function_type(callsig.return_type, callsig.args)
            fn = cgutils.get_or_insert_function(builder.module, llty, cres.fndesc.mangled_name)
            status, ok = context.call_conv.call_function(
                builder, fn, callsig.return_type, callsig.args, values
            )
            return builder.select(status.is_ok, ok, context.get_constant(types.boolean, False))

        return types.boolean(*args), codegen

    return call


def _inlined(dispatcher, **callees):
    """`dispatcher`'s Python function compiled again to be inlined, its globals `callees`
    replaced (by their own inlined copies): the same code, without a call."""
    f = dispatcher.py_func
    g = dict(f.__globals__, **callees)
    return njit(inline="always")(type(f)(f.__code__, g, f.__name__, f.__defaults__,
                                         f.__closure__))  # fmt: skip


# the rigid path's helpers and theirs, compiled again to be inlined into `_forward_rigid`
# (the flexible path calls the helpers themselves, compiled once)
_cholesky_leading = njit(inline="always")(cholesky_leading.py_func)
_cholesky_solve_leading = njit(inline="always")(cholesky_solve_leading.py_func)
_in_base_twist = _inlined(_base_twist, quaternion_matrix=njit(inline="always")(
    quaternion_matrix.py_func))  # fmt: skip
_in_rigid_joint = _inlined(_rigid_joint, axis_rotation=njit(inline="always")(
    axis_rotation.py_func))  # fmt: skip
_in_rigid_body = _inlined(_rigid_body)
_in_generalized_forces = _inlined(_generalized_forces)
_in_rigid_pivot = _inlined(_rigid_pivot)
_in_articulate_rigid = _inlined(_articulate_rigid)
_in_accelerate_rigid = _inlined(_accelerate_rigid)
_in_base_acceleration = _inlined(_base_acceleration, cholesky_leading=_cholesky_leading,
                                 cholesky_solve_leading=_cholesky_solve_leading)  # fmt: skip


@njit(cache=True, error_model="numpy")
def _forward_rigid(q, nu, u, A, W, nudot):
    """`forward_articulated` for a chain without elastic coordinates (a rigid limit): every
    helper inlined and one ``return``, so that no array is counted (module docstring,
    "Compiled code"); the "numpy" error model, as a division by zero has no exit to take
    (its divisors are pivots tested positive)."""
    L = A.rigid.shape[0] - 1
    start, count, axis, rigid, G, K = A.start, A.count, A.axis, A.rigid, A.G, A.K
    position, rotation = A.position, A.rotation
    R0, rot, s, C, c, IA, pA = W.R0, W.rot, W.s, W.C, W.c, W.IA, W.pA
    U, DL, ui, pa, tau, acc = W.U, W.DL, W.ui, W.pa, W.tau, W.acc
    Ia, Y, YC, QI, L0, y0 = W.Ia, W.Y, W.YC, W.QI, W.L0, W.y0
    J = W.joint
    V, th, Ra = J.V, J.th, J.Ra
    _in_base_twist(q, nu, R0, V)
    _in_rigid_body(0, V, rigid, IA, pA)
    for i in range(1, L + 1):
        _in_rigid_joint(i, q, nu, position, rotation, axis, V, th, Ra, rot, s, c)
        _in_rigid_body(i, V, rigid, IA, pA)
    _in_generalized_forces(q, u, G, K, start, count, tau)
    ok = True
    for i in range(L, 0, -1):
        d = _in_rigid_pivot(i, axis, IA, U)
        if not d > 0.0:
            ok = False
            break
        _in_articulate_rigid(i, d, axis, tau, IA, pA, c, U, DL, ui, rot, s, C, Ia, pa, Y, YC, QI)
    if ok:
        ok = _in_base_acceleration(tau, R0, IA, pA, L0, y0, acc, nudot)
    if ok:
        for i in range(1, L + 1):
            _in_accelerate_rigid(i, axis, rot, s, c, U, DL, ui, acc, nudot)
    return ok


@njit(cache=True)
def _forward_flexible(q, nu, u, A, W, nudot):
    """`forward_articulated` for a chain with elastic coordinates."""
    L = A.rigid.shape[0] - 1
    # the arrays are taken from the named tuples before the first call (module docstring,
    # "Compiled code")
    start, count, axis, pf, G, K = A.start, A.count, A.axis, A.parent_flexible, A.G, A.K
    R0, rot, s, C, c, IA, pA = W.R0, W.rot, W.s, W.C, W.c, W.IA, W.pA
    U, DL, ui, sol, pa, tau, acc = W.U, W.DL, W.ui, W.sol, W.pa, W.tau, W.acc
    D, LU, Ia, Y, YC, QI, L0, y0 = W.D, W.LU, W.Ia, W.Y, W.YC, W.QI, W.L0, W.y0
    _bodies(q, nu, A, W.joint, W.body, R0, rot, s, C, c, W.zero, IA, pA)
    _generalized_forces(q, u, G, K, start, count, tau)
    for i in range(L, 0, -1):
        if count[i] == 0 and not pf[i]:
            d = _rigid_pivot(i, axis, IA, U)
            if not d > 0.0:
                return False
            _articulate_rigid(i, d, axis, tau, IA, pA, c, U, DL, ui, rot, s, C, Ia, pa, Y, YC, QI)
        elif not _articulate(i, start[i], count[i], count[i - 1] if pf[i] else 0, axis, tau,
                             IA, pA, c, U, DL, ui, D, LU, sol, Ia, pa, rot, s, C, Y, YC,
                             QI):  # fmt: skip
            return False
    if not _base_acceleration(tau, R0, IA, pA, L0, y0, acc, nudot):
        return False
    for i in range(1, L + 1):
        if count[i] == 0 and not pf[i]:
            _accelerate_rigid(i, axis, rot, s, c, U, DL, ui, acc, nudot)
        else:
            _accelerate(i, start[i], count[i], count[i - 1] if pf[i] else 0, start[i - 1],
                        axis, rot, s, C, c, U, DL, ui, sol, pa, acc, nudot)  # fmt: skip
    return True


@njit(cache=True)
def newton_euler(q, nu, nudot, A, W, tau):
    """tau = M(q) nudot + h(q, nu) in O(n), without K q and G u (Pinocchio's ``rnea``):
    the recursive Newton-Euler algorithm on the sweep of `forward_articulated`.

    After the sweep (`_bodies`: each link's Q, s, C and c_i, each body's M_b and g_b in
    IA and pA), the forward pass gives each body's accelerations (module docstring,
    kinematics)

        ydot_0 = S_0 nudot[:6] ,    ydot_i = Abar_i ydot_p + cbar_i + S_i qdd_i ,

    each body's force ``f_i = M_i ydot_i + g_i`` (into pA[i]), and the backward pass
    (i = L .. 1) its share ``tau_i = S_i^T f_i`` and its parent's ``f_p += Abar_i^T f_i``
    (`_force_to_parent`), the base's ``tau_0 = S_0^T f_0``: the sum over the bodies of
    ``J_B^T (M_b ydot_b + g_b)`` that `dynamics.inverse_dynamics` forms with each body's
    Jacobian (O(n^2)). The spatial controller (``spacerobot.control.pose``) differentiates
    it to linearise the elastic motion about the rigid one.
    """
    L = A.rigid.shape[0] - 1
    start, count, axis, pf = A.start, A.count, A.axis, A.parent_flexible
    R0, rot, s, C, c, IA, pA = W.R0, W.rot, W.s, W.C, W.c, W.IA, W.pA
    pa, acc, t = W.pa, W.acc, W.y0
    _bodies(q, nu, A, W.joint, W.body, R0, rot, s, C, c, W.zero, IA, pA)
    for a in range(3):  # ydot_0 = S_0 nudot[:6]
        acc[0, a] = R0[0, a] * nudot[0] + R0[1, a] * nudot[1] + R0[2, a] * nudot[2]
        acc[0, 3 + a] = nudot[3 + a]
    for i in range(1, L + 1):
        n_p = count[i - 1] if pf[i] else 0
        _joint_motion(i, n_p, start[i - 1], rot, s, C, c, t, acc, nudot)
        for a in range(3):
            acc[i, 3 + a] += axis[i, a] * nudot[6 + i - 1]
    for i in range(L + 1):  # f_i = M_i ydot_i + g_i, into pA[i]
        k0, n = start[i], count[i]
        for a in range(6 + n):
            y = pA[i, a]
            for e in range(6):
                y += IA[i, a, e] * acc[i, e]
            for k in range(n):
                y += IA[i, a, 6 + k] * nudot[6 + L + k0 + k]
            pA[i, a] = y
    for i in range(L, 0, -1):
        k0, n = start[i], count[i]
        tau[6 + i - 1] = axis[i, 0] * pA[i, 3] + axis[i, 1] * pA[i, 4] + axis[i, 2] * pA[i, 5]
        for k in range(n):
            tau[6 + L + k0 + k] = pA[i, 6 + k]
        for a in range(6):
            pa[a] = pA[i, a]
        _force_to_parent(i, count[i - 1] if pf[i] else 0, rot, s, C, pa, pA)
    for a in range(3):  # tau_0 = S_0^T f_0
        tau[a] = R0[a, 0] * pA[0, 0] + R0[a, 1] * pA[0, 1] + R0[a, 2] * pA[0, 2]
        tau[3 + a] = pA[0, 3 + a]


_call_rigid = _without_status(_forward_rigid)
_call_flexible = _without_status(_forward_flexible)


@njit(cache=True)
def forward_articulated(q, nu, u, A, W, nudot):
    """nudot of `dynamics.forward` in O(n) (module docstring). False if a pivot (of D_i or
    of the base's articulated inertia) is not positive."""
    # two calls without an error status and one return: no array of A or W is counted
    # here (`_without_status`)
    if A.mode.shape[0] == 0:
        ok = _call_rigid(q, nu, u, A, W, nudot)
    else:
        ok = _call_flexible(q, nu, u, A, W, nudot)
    return ok


def _signature():
    """`forward_articulated`'s types, the same for every spatial robot (read off one rigid
    link on the base)."""
    import numba

    from spacerobot.model.spatial.description import SpatialBase, SpatialDescription, SpatialLink
    from spacerobot.model.spatial.model import SpatialModel

    link = SpatialLink(False, 1.0, 1.0, inertia=(1, 1, 1))
    model = SpatialModel(SpatialDescription(SpatialBase(), (link,)))
    vec = types.float64[::1]
    A, W = numba.typeof(model.arrays), numba.typeof(workspace(model))
    return types.boolean(vec, vec, vec, A, W, vec)


#: `forward_articulated` compiled with its signature on first use, for compiled code that
#: takes it as a pointer (a ``numba.types.FunctionType`` of
#: ``FORWARD_ARTICULATED.dispatcher.nopython_signatures[0]``) and so does not compile it
#: again into its own library (docs/performance.md, "Why a caller costs what its callees
#: cost"). A call from Python after it loads the two paths from the cache and compiles
#: only `forward_articulated` itself again (about 4 s against 45 s).
FORWARD_ARTICULATED = Entry(forward_articulated.py_func, _signature)
