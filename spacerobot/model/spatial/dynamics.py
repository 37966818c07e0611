"""Equations of motion of a spatial robot, assembled recursively in compiled code.

The recursion over the chain (docs/spatial.md §4) gives each body b its velocity
``V_b = [v_b, w_b] = J_b nu`` in its own axes and the part of its acceleration that
does not depend on nudot, ``kappa_b`` (``[a_b, wdot_b] = J_b nudot + kappa_b``, with
``a_b`` the inertial acceleration of its origin). The body-level kernels of
``spacerobot.generated.spatial`` (derived by ``derive.spatial``) give its mass matrix M_b
and inertial forces g_b in its quasi-velocities ``[v_b, w_b, etad_b]``; by the principle
of virtual power (Kane's method)

    M(q) = sum_b J_b^T M_b J_b ,        h(q, nu) = sum_b J_b^T (M_b kappa_b + g_b) ,

with J_b extended by the rows of the body's own elastic rates, and

    M nudot + h + K q = G u .

The buffers belong to a `Workspace`: the per-step functions allocate nothing.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.generated.spatial import (
    axis_rotation,
    mode_terms,
    pair_terms,
    rigid_terms,
    tip_frame,
)
from spacerobot.model.linalg import cholesky, cholesky_solve

__all__ = [
    "Workspace",
    "workspace",
    "quaternion_matrix",
    "relative_motion",
    "bias",
    "frames",
    "mass_and_bias",
    "forward",
    "configuration_rate",
    "elastic_terms",
    "inverse_dynamics",
    "rk4_step",
    "rk4_run",
    "momentum",
]

#: Buffers of the recursion, one set per robot (`workspace`).
Workspace = namedtuple(
    "Workspace",
    [
        "R",  # (L + 2, 3, 3): each frame in inertial axes (frame L + 1: the output)
        "pos",  # (L + 2, 3): each frame's origin, inertial
        "J",  # (L + 2, 6, nv): V_b = J_b nu, body axes
        "kappa",  # (L + 2, 6)
        "V",  # (L + 2, 6)
        "E", "T", "b", "Ra", "Q", "Rt", "gamma", "gammad", "th", "vec",  # one joint's
        "Mb", "gb", "M6", "g6", "M7", "g7", "M5", "g5", "JB", "MJ", "f",  # one body's
        "x2", "x4", "pp", "cols",  # the kernels' arguments, the nonzero columns
        "M", "h", "L", "rhs",  # the whole robot's
        "k", "xs",  # RK4 stages
        "acc",  # one body's accelerations [a_b, wdot_b, etadd_b] (inverse_dynamics)
    ],
)  # fmt: skip


def workspace(model):
    """Buffers for `model` (a `spacerobot.model.spatial.model.SpatialModel`)."""
    L, nv, nq = model.n_links, model.nv, model.nq
    nmax = 6 + max([int(c) for c in model.arrays.count] + [0])
    z = np.zeros
    return Workspace(
        z((L + 2, 3, 3)), z((L + 2, 3)), z((L + 2, 6, nv)), z((L + 2, 6)), z((L + 2, 6)),
        z((3, 3)), z((3, 3)), z(3), z((3, 3)), z((3, 3)), z((3, 3)), z(3), z(3), z(1),
        z((10, 3)),
        z((nmax, nmax)), z(nmax), z((6, 6)), z(6), z((7, 7)), z(7), z((5, 5)), z(5),
        z((nmax, nv)), z((nmax, nv)), z(nmax),
        z(2), z(4), z(8), np.zeros(nv, dtype=np.int64),
        z((nv, nv)), z(nv), z((nv, nv)), z(nv),
        z((4, nq + nv)), z(nq + nv),
        z(nmax),
    )  # fmt: skip


@njit(cache=True)
def quaternion_matrix(quat, R):
    """R(quat): base axes to inertial axes, for a unit quaternion [w, x, y, z]."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - w * z)
    R[0, 2] = 2 * (x * z + w * y)
    R[1, 0] = 2 * (x * y + w * z)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - w * x)
    R[2, 0] = 2 * (x * z - w * y)
    R[2, 1] = 2 * (y * z + w * x)
    R[2, 2] = 1 - 2 * (x * x + y * y)


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def _mm(A, B, out):
    """out = A B for 3 x 3 (written by hand: BLAS costs more than the product here)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True)
def _mv(A, x, out):
    """out = A x for 3 x 3."""
    for i in range(3):
        out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@njit(cache=True)
def _mtv(A, x, out):
    """out = A^T x for 3 x 3."""
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@njit(cache=True)
def relative_motion(i, q, nu, A, W):
    """Frame i relative to its parent p = i - 1 (docs/spatial.md §4), and its velocity.

    Into W: the joint's position ``s`` in the parent's (tip) axes and its rate ``sdot``
    (``W.vec[0]``, ``W.vec[1]``), the tip's angular velocity ``T gammad`` (``W.vec[2]``),
    ``T(gamma)`` and ``Tdot gammad`` (``W.T``, ``W.b``), ``Q = E R0 Rot(a, th)`` (parent
    axes to the child's, ``W.Q``) and ``V_i`` (``W.V[i]``) from ``V_p``:

        w_i = Q^T (w_p + T gammad) + a thd,    v_i = Q^T (v_p + w_p x s + sdot) ,

    with ``w_p x s``, ``Q^T T gammad + a thd`` and ``Q^T (w_p + T gammad)`` left in
    ``W.vec[4]``, ``W.vec[5]`` and ``W.vec[9]`` for `bias`. Frame L + 1 is the output: the
    last link's far end, no joint.
    """
    L = A.rigid.shape[0] - 1
    p = i - 1
    E, b, Q = W.E, W.b, W.Q
    v = W.vec
    s, ds, Tg, w, wxs = v[0], v[1], v[2], v[3], v[4]
    rel, t1, t2, t4 = v[5], v[6], v[7], v[9]
    for a in range(3):  # element by element: a slice's assignment costs more here
        ds[a] = 0.0
        Tg[a] = 0.0
        s[a] = A.position[i, a]
    if A.parent_flexible[i]:
        _tip_motion(p, q, nu, A, W)
    else:
        for a in range(3):
            for c in range(3):
                E[a, c] = 0.0
            E[a, a] = 1.0
            b[a] = 0.0
    # Q = E R0 Ra: parent (or tip) axes to the child's
    if i <= L:
        W.th[0] = q[7 + i - 1]
        axis_rotation(A.axis[i], W.th, W.Ra)
        thd = nu[6 + i - 1]
    else:
        W.Ra[:, :] = 0.0
        for a in range(3):
            W.Ra[a, a] = 1.0
        thd = 0.0
    _mm(E, A.rotation[i], W.Rt)
    _mm(W.Rt, W.Ra, Q)
    wp = W.V[p, 3:]
    vp = W.V[p, :3]
    for a in range(3):
        w[a] = wp[a] + Tg[a]
    _cross(wp, s, wxs)
    _mtv(Q, Tg, rel)
    for a in range(3):
        rel[a] += A.axis[i, a] * thd
    _mtv(Q, w, t4)
    for a in range(3):
        W.V[i, 3 + a] = t4[a] + A.axis[i, a] * thd
        t1[a] = vp[a] + wxs[a] + ds[a]
    _mtv(Q, t1, t2)
    for a in range(3):
        W.V[i, a] = t2[a]


@njit(cache=True)
def _tip_motion(p, q, nu, A, W):
    """A flexible parent p's tip: s and sdot (``W.vec[0]``, ``W.vec[1]``, s holding the
    joint's position), gamma, gammad, E(gamma), T(gamma), Tdot gammad and T gammad
    (``W.vec[2]``). Its own function: a rigid parent's joint is then cheaper to compile
    code for and to call."""
    L = A.rigid.shape[0] - 1
    s, ds, Tg = W.vec[0], W.vec[1], W.vec[2]
    k0, n = A.start[p], A.count[p]
    for a in range(3):
        W.gamma[a] = 0.0
        W.gammad[a] = 0.0
    for k in range(n):
        eta, etad = q[7 + L + k0 + k], nu[6 + L + k0 + k]
        for a in range(3):
            s[a] += A.tip_deflection[k0 + k, a] * eta
            ds[a] += A.tip_deflection[k0 + k, a] * etad
            W.gamma[a] += A.tip_rotation[k0 + k, a] * eta
            W.gammad[a] += A.tip_rotation[k0 + k, a] * etad
    tip_frame(W.gamma, W.gammad, W.E, W.T, W.b)
    _mv(W.T, W.gammad, Tg)


@njit(cache=True)
def bias(i, kp, W, out):
    """Frame i's bias acceleration from its parent's ``kp`` (docs/spatial.md §4), into
    ``out``, after `relative_motion` (whose values in W it reads):

        kv = Q^T (kv_p + kw_p x s + w_p x (w_p x s) + 2 w_p x sdot) ,
        kw = Q^T (kw_p + Tdot gammad) - (Q^T T gammad + a thd) x (Q^T (w_p + T gammad)) .

    With ``kp = 0`` it is the part of frame i's acceleration that the parent's motion and
    the joint's own acceleration do not give (the velocity products).
    """
    Q, b = W.Q, W.b
    v = W.vec
    s, ds, wxs = v[0], v[1], v[4]
    rel, t1, t2, t3, t4 = v[5], v[6], v[7], v[8], v[9]
    wp = W.V[i - 1, 3:]
    _cross(kp[3:], s, t1)
    _cross(wp, wxs, t2)
    _cross(wp, ds, t3)
    for a in range(3):
        t1[a] = kp[a] + t1[a] + t2[a] + 2.0 * t3[a]
    _mtv(Q, t1, t2)
    for a in range(3):
        out[a] = t2[a]
    _cross(rel, t4, t1)
    for a in range(3):
        t3[a] = kp[3 + a] + b[a]
    _mtv(Q, t3, t2)
    for a in range(3):
        out[3 + a] = t2[a] - t1[a]


@njit(cache=True)
def _propagate(i, q, nu, A, W):
    """Frame i from its parent i - 1 (docs/spatial.md §4): R, pos, J, kappa and V."""
    L = A.rigid.shape[0] - 1
    p = i - 1
    relative_motion(i, q, nu, A, W)
    T, Q = W.T, W.Q
    s, t1 = W.vec[0], W.vec[6]
    jp = W.J[p]
    jc = W.J[i]
    jc[:, :] = 0.0
    # Jacobian: Jv = Q^T (Jv_p - [s]x Jw_p + Phi_tip), Jw = Q^T (Jw_p + T Psi_tip) + a;
    # only the columns of the base, the joints up to i and the elastic coordinates of
    # the links before i are nonzero
    ncols = 6 + min(i, L)
    e_end = 6 + L + A.start[p] + A.count[p]
    for c in range(ncols):
        _jac_column(jp, jc, c, s, Q)
    for c in range(6 + L, e_end):
        _jac_column(jp, jc, c, s, Q)
    if A.parent_flexible[i]:
        k0, n = A.start[p], A.count[p]
        for k in range(n):
            c = 6 + L + k0 + k
            _mv(T, A.tip_rotation[k0 + k], t1)
            d = A.tip_deflection[k0 + k]
            for a in range(3):
                jc[a, c] += Q[0, a] * d[0] + Q[1, a] * d[1] + Q[2, a] * d[2]
                jc[3 + a, c] += Q[0, a] * t1[0] + Q[1, a] * t1[1] + Q[2, a] * t1[2]
    if i <= L:
        for a in range(3):
            jc[3 + a, 6 + i - 1] += A.axis[i, a]
    bias(i, W.kappa[p], W, W.kappa[i])
    _mm(W.R[p], Q, W.R[i])
    _mv(W.R[p], s, t1)
    for a in range(3):
        W.pos[i, a] = W.pos[p, a] + t1[a]


@njit(cache=True)
def _jac_column(jp, jc, c, s, Q):
    jw0, jw1, jw2 = jp[3, c], jp[4, c], jp[5, c]
    u0 = jp[0, c] - (s[1] * jw2 - s[2] * jw1)
    u1 = jp[1, c] - (s[2] * jw0 - s[0] * jw2)
    u2 = jp[2, c] - (s[0] * jw1 - s[1] * jw0)
    for a in range(3):
        jc[a, c] = Q[0, a] * u0 + Q[1, a] * u1 + Q[2, a] * u2
        jc[3 + a, c] = Q[0, a] * jw0 + Q[1, a] * jw1 + Q[2, a] * jw2


@njit(cache=True)
def frames(q, nu, A, W):
    """Every frame's pose, Jacobian, bias and velocity (docs/spatial.md §4), into W."""
    L = A.rigid.shape[0] - 1
    nv = nu.shape[0]
    quaternion_matrix(q[3:7], W.R[0])
    W.pos[0] = q[:3]
    J0 = W.J[0]
    J0[:, :] = 0.0
    for a in range(3):
        for c in range(3):
            J0[a, c] = W.R[0, c, a]  # v_0 = R^T rdot
        J0[3 + a, 3 + a] = 1.0
    W.kappa[0, :] = 0.0
    for a in range(6):
        s = 0.0
        for c in range(nv):
            s += J0[a, c] * nu[c]
        W.V[0, a] = s
    for i in range(1, L + 2):
        _propagate(i, q, nu, A, W)


@njit(cache=True)
def body_terms(bi, q, nu, A, W):
    """M_b and g_b of body bi in its quasi-velocities [v, w, etad_b] (derive.spatial), into
    ``W.Mb[:6 + n, :6 + n]`` and ``W.gb[:6 + n]``."""
    n = A.count[bi]
    m = 6 + n
    Mb, gb = W.Mb, W.gb
    V = W.V[bi]
    rigid_terms(V, A.rigid[bi], W.M6, W.g6)
    for a in range(m):  # element by element: a slice's assignment costs more here
        for c in range(m):
            Mb[a, c] = 0.0
        gb[a] = 0.0
    for a in range(6):
        for c in range(6):
            Mb[a, c] += W.M6[a, c]
        gb[a] += W.g6[a]
    if n:
        elastic_terms(bi, q, nu, A, W)


@njit(cache=True)
def elastic_terms(bi, q, nu, A, W):
    """The elastic coordinates' shares of body bi's M_b and g_b (`body_terms`), added to
    W.Mb and W.gb. Its own function: a rigid body's terms are then cheaper to compile code
    for and to call."""
    L = A.rigid.shape[0] - 1
    k0, n = A.start[bi], A.count[bi]
    Mb, gb = W.Mb, W.gb
    V = W.V[bi]
    x, x4, pp = W.x2, W.x4, W.pp
    for k in range(n):
        x[0] = q[7 + L + k0 + k]
        x[1] = nu[6 + L + k0 + k]
        mode_terms(V, x, A.mode[k0 + k], W.M7, W.g7)  # rows [v, w, eta_k]
        for a in range(7):
            ia = a if a < 6 else 6 + k
            gb[ia] += W.g7[a]
            for c in range(7):
                Mb[ia, c if c < 6 else 6 + k] += W.M7[a, c]
    w = V[3:]
    for k in range(n):
        for l in range(k, n):  # noqa: E741  (a pair's kernel holds both orderings)
            half = 0.5 if l == k else 1.0
            mu = half * A.mu[k0 + k, k0 + l]
            jj = half * A.jj[k0 + k, k0 + l]
            if mu == 0.0 and jj == 0.0:
                continue
            x4[0] = q[7 + L + k0 + k]
            x4[1] = q[7 + L + k0 + l]
            x4[2] = nu[6 + L + k0 + k]
            x4[3] = nu[6 + L + k0 + l]
            pp[0], pp[1] = mu, jj
            for a in range(3):
                pp[2 + a] = A.mode[k0 + k, 3 + a]
                pp[5 + a] = A.mode[k0 + l, 3 + a]
            pair_terms(w, x4, pp, W.M5, W.g5)  # rows [w, eta_k, eta_l]
            for a in range(5):
                ia = 3 + a if a < 3 else (6 + k if a == 3 else 6 + l)
                gb[ia] += W.g5[a]
                for c in range(5):
                    ic = 3 + c if c < 3 else (6 + k if c == 3 else 6 + l)
                    Mb[ia, ic] += W.M5[a, c]


@njit(cache=True)
def mass_and_bias(q, nu, A, W):
    """M(q) into W.M and h(q, nu) into W.h (module docstring)."""
    L = A.rigid.shape[0] - 1
    nv = nu.shape[0]
    frames(q, nu, A, W)
    W.M[:, :] = 0.0
    W.h[:] = 0.0
    cols = W.cols
    for bi in range(L + 1):
        body_terms(bi, q, nu, A, W)
        k0, n = A.start[bi], A.count[bi]
        m = 6 + n
        # the nonzero columns of J_b: the base, joints 1..bi, the elastic coordinates of
        # links 1..bi (a serial chain: every earlier link is an ancestor)
        nc = 0
        for c in range(6 + bi):
            cols[nc] = c
            nc += 1
        for c in range(6 + L, 6 + L + k0 + n):
            cols[nc] = c
            nc += 1
        # J_B = [J_b; the selection of the body's own rates]: its last n rows pick the
        # columns 6 + L + k0 + k, which are cols[nc - n + k]
        own = nc - n
        JB = W.JB
        for a in range(6):
            for j in range(nc):
                JB[a, j] = W.J[bi, a, cols[j]]
        Mb, MJ, kap, f = W.Mb, W.MJ, W.kappa[bi], W.f
        for a in range(m):  # f = M_b kappa + g_b; MJ = M_b J_B
            s = W.gb[a]
            for c in range(6):
                s += Mb[a, c] * kap[c]
            f[a] = s
            for j in range(nc):
                s = 0.0
                for e in range(6):
                    s += Mb[a, e] * JB[e, j]
                MJ[a, j] = s
            for k in range(n):
                MJ[a, own + k] += Mb[a, 6 + k]
        for j1 in range(nc):  # h += J_B^T f, M += J_B^T MJ (upper triangle)
            c1 = cols[j1]
            s = 0.0
            for a in range(6):
                s += JB[a, j1] * f[a]
            if j1 >= own:
                s += f[6 + j1 - own]
            W.h[c1] += s
            for j2 in range(j1, nc):
                s = 0.0
                for a in range(6):
                    s += JB[a, j1] * MJ[a, j2]
                if j1 >= own:
                    s += MJ[6 + j1 - own, j2]
                W.M[c1, cols[j2]] += s
    for a in range(nv):  # the upper triangle was summed
        for c in range(a + 1, nv):
            W.M[c, a] = W.M[a, c]


@njit(cache=True)
def inverse_dynamics(q, nu, nudot, A, W, tau):
    """tau = M(q) nudot + h(q, nu), without K q and G u (Pinocchio's ``rnea`` in form).

    Body by body, ``tau += J_B^T (M_b (J_B nudot + [kappa_b; 0]) + g_b)`` with J_B as in
    `mass_and_bias`, which costs no product of J_B with J_B: cheaper than the mass matrix.
    The spatial controller (``spacerobot.control.pose``) differentiates it to linearise the
    elastic motion about the rigid one.
    """
    L = A.rigid.shape[0] - 1
    frames(q, nu, A, W)
    tau[:] = 0.0
    acc, f = W.acc, W.f
    for bi in range(L + 1):
        body_terms(bi, q, nu, A, W)
        k0, n = A.start[bi], A.count[bi]
        m = 6 + n
        Jb, kap = W.J[bi], W.kappa[bi]
        last = 6 + bi  # the base's and joints 1..bi's columns, then the elastic ones
        for a in range(6):
            s = kap[a]
            for c in range(last):
                s += Jb[a, c] * nudot[c]
            for c in range(6 + L, 6 + L + k0 + n):
                s += Jb[a, c] * nudot[c]
            acc[a] = s
        for k in range(n):
            acc[6 + k] = nudot[6 + L + k0 + k]
        Mb = W.Mb
        for a in range(m):
            s = W.gb[a]
            for c in range(m):
                s += Mb[a, c] * acc[c]
            f[a] = s
        for c in range(last):
            s = 0.0
            for a in range(6):
                s += Jb[a, c] * f[a]
            tau[c] += s
        for c in range(6 + L, 6 + L + k0 + n):
            s = 0.0
            for a in range(6):
                s += Jb[a, c] * f[a]
            tau[c] += s
        for k in range(n):
            tau[6 + L + k0 + k] += f[6 + k]


@njit(cache=True)
def forward(q, nu, u, A, W, nudot):
    """nudot = M^-1 (G u - h - K q) (module docstring). False if M is not positive definite."""
    L = A.rigid.shape[0] - 1
    ne = A.K.shape[0]
    mass_and_bias(q, nu, A, W)
    rhs = W.rhs
    for a in range(rhs.shape[0]):
        s = -W.h[a]
        for c in range(u.shape[0]):
            s += A.G[a, c] * u[c]
        rhs[a] = s
    for a in range(ne):
        s = 0.0
        for c in range(ne):
            s += A.K[a, c] * q[7 + L + c]
        rhs[6 + L + a] -= s
    if not cholesky(W.M, W.L):
        return False
    cholesky_solve(W.L, rhs, nudot)
    return True


@njit(cache=True)
def configuration_rate(q, nu, qdot):
    """dq/dt: rdot, the quaternion's 1/2 quat (x) [0, w], then the joint and elastic rates."""
    qdot[:3] = nu[:3]
    qw, qx, qy, qz = q[3], q[4], q[5], q[6]
    wx, wy, wz = nu[3], nu[4], nu[5]
    qdot[3] = 0.5 * (-qx * wx - qy * wy - qz * wz)
    qdot[4] = 0.5 * (qw * wx + qy * wz - qz * wy)
    qdot[5] = 0.5 * (qw * wy + qz * wx - qx * wz)
    qdot[6] = 0.5 * (qw * wz + qx * wy - qy * wx)
    qdot[7 : q.shape[0]] = nu[6:]


@njit(cache=True)
def state_derivative(x, u, A, W, xdot):
    """d/dt [q; nu]: `configuration_rate`, then nudot."""
    nv = A.G.shape[0]
    nq = x.shape[0] - nv
    q, nu = x[:nq], x[nq:]
    configuration_rate(q, nu, xdot)
    return forward(q, nu, u, A, W, xdot[nq:])


@njit(cache=True)
def rk4_step(x, u, dt, A, W):
    """One classical RK4 step of `state_derivative` with u held; the quaternion renormalised
    after the step. False (x unchanged) if M was not positive definite at a stage."""
    k, xs = W.k, W.xs
    if not state_derivative(x, u, A, W, k[0]):
        return False
    xs[:] = x + 0.5 * dt * k[0]
    if not state_derivative(xs, u, A, W, k[1]):
        return False
    xs[:] = x + 0.5 * dt * k[1]
    if not state_derivative(xs, u, A, W, k[2]):
        return False
    xs[:] = x + dt * k[2]
    if not state_derivative(xs, u, A, W, k[3]):
        return False
    x += dt / 6.0 * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])
    norm = np.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    x[3:7] /= norm
    return True


@njit(cache=True)
def rk4_run(x, u, dt, n_steps, A, W, out):
    """`n_steps` RK4 steps from x with u held; out[k] is the state after step k. Returns the
    number of steps done (fewer than n_steps if M lost positive definiteness)."""
    for k in range(n_steps):
        if not rk4_step(x, u, dt, A, W):
            return k
        out[k] = x
    return n_steps


@njit(cache=True)
def momentum(q, nu, A, W, out):
    """[T, V, P (3), H (3)]: kinetic and strain energy, linear momentum and angular momentum
    about the inertial origin, inertial axes (docs/spatial.md §5)."""
    L = A.rigid.shape[0] - 1
    ne = A.K.shape[0]
    frames(q, nu, A, W)
    out[:] = 0.0
    for bi in range(L + 1):
        body_terms(bi, q, nu, A, W)
        k0, n = A.start[bi], A.count[bi]
        m = 6 + n
        Vb = np.empty(m)
        Vb[:6] = W.V[bi]
        for k in range(n):
            Vb[6 + k] = nu[6 + L + k0 + k]
        pb = np.zeros(m)
        for a in range(m):
            for c in range(m):
                pb[a] += W.Mb[a, c] * Vb[c]
        out[0] += 0.5 * (Vb @ pb)
        P = W.R[bi] @ pb[:3]
        H = W.R[bi] @ pb[3:6]
        c = np.empty(3)
        _cross(W.pos[bi], P, c)
        out[2:5] += P
        out[5:8] += H + c
    V = 0.0
    for a in range(ne):
        for c in range(ne):
            V += 0.5 * q[7 + L + a] * A.K[a, c] * q[7 + L + c]
    out[1] = V
