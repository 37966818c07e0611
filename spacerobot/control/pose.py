"""Chapter 4 on a spatial robot: pose tracking and vibration control (docs/spatial_control.md).

The planar scheme of Secs. 4.1-4.2 (``spacerobot.simulation.loop.control``), generalised:

- the output is the end-effector's pose; its error ``e = [p_t - p_e; e_att]`` and rates
  come from ``attitude.pose_error`` (``de/dt = c - J_e v``, ``d2e/dt2 = b - J_e vdot``);
- the tracking laws are the planar ones (``spacerobot.control.tracking``) with six outputs:
  the original (Eq. 4.17) or the modified (Eqs. 4.22-4.34) with n_r - 6 prescribed speeds
  (Eqs. 4.58, 4.59) and six solved;
- the partitioned matrices (Eqs. C.1-C.14) are not generated for a spatial chain: they come
  from the recursion, numerically, at the rigid motion (elastic coordinates and rates
  zero), as ``derive.splits`` defines them: ``M`` and ``h`` from ``mass_and_bias``;
  ``C1 = dh/dv`` by central differences, exact for h quadratic in the speeds; ``K1 =
  d(M(q)[:, r] qdd* + h)/dq + K`` by central differences of the inverse dynamics
  (``articulated.newton_euler``, O(n));
- the vibration control is the planar one (``spacerobot.control.vibration``, the ZOH, the
  DARE warm-started every sample) on the *design* coordinates: the bending coordinates,
  which the piezo actuators act on one per mode and plane. Torsion has no actuator: it is
  kept out of the design model and out of the measurements (the controller sees its
  coordinates as zero), so that the DARE stays well posed;
- the generalized forces ``[Q_r; Q_e]`` on the rigid and design rows are mapped to the inputs
  by ``u = G_a^-1 [Q_r; Q_e]``, G_a the rows of G on those coordinates (square: 6 + L + one
  piezo per bending mode), as the planar ``F = G^-1 Q`` (Eq. 2.80).

A sample is :func:`measure` then :func:`command`, both compiled; :func:`control` calls the
two. The spatial simulator's loop (``spacerobot.simulation.spatial``) calls :func:`measure`
and reaches :func:`command` through a pointer (``POSE_COMMAND``), so that the loop and the
controller compile as two libraries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from spacerobot.cache import compiled_only, njit
from spacerobot.control import attitude, riccati, tracking, vibration, zoh
from spacerobot.control.riccati import RiccatiWorkspace
from spacerobot.control.tracking import TrackingWorkspace
from spacerobot.control.vibration import VibrationWorkspace
from spacerobot.control.zoh import DiscretizeWorkspace
from spacerobot.model.linalg import COUNTS, cholesky, int_zeros, zeros
from spacerobot.model.spatial import articulated
from spacerobot.model.spatial import dynamics as dyn

__all__ = [
    "ORIGINAL",
    "MODIFIED",
    "PoseConstants",
    "PoseWorkspace",
    "control",
    "partitions",
    "target_motion",
]

#: The tracking laws, as compiled code reads them.
ORIGINAL, MODIFIED = 0, 1

#: The step of the central differences in the elastic coordinates (K1): their truncation
#: error is (step / L)^2 of the link length L, their rounding 1e-16 / step; both below 1e-10
#: relative for links of metres.
STEP_Q = 1e-5
#: The step in the elastic rates (C1): h is quadratic in the speeds, so the central
#: difference is exact for any step; 1 keeps the rounding at 1e-16 of h.
STEP_V = 1.0
#: Newton-Hewer steps of the warm start before the sample's DARE is solved from scratch
#: (the planar loop's cap and its reason: ``simulation.loop.WARM_NEWTON_STEPS``).
WARM_NEWTON_STEPS = 8

#: Status codes of :func:`control`.
RUNNING, SINGULAR, RICCATI_FAILED = 0, 1, 2


class PoseConstants(NamedTuple):
    """What the spatial controller reads and no algorithm writes (one per run)."""

    law: int  # ORIGINAL or MODIFIED
    beta: float  # Eq. (4.2b)
    eps: float  # Eq. (4.3)
    t_s: float
    delta: np.ndarray  # (6,) Eq. (4.24)
    prescribed: np.ndarray  # int64 (n_r - 6,) indices into the rigid speeds
    free: np.ndarray  # int64 (6,)
    redundancy: int  # 0 zero (Eq. 4.58), 1 bang-bang (Eq. 4.59)
    t_f: float
    change: np.ndarray  # (n_r - 6,)
    tip_acceleration: int  # 1: measured elastic accelerations in Eq. (4.30); 0: zero
    offset: np.ndarray  # (3,) the target's position, Eq. (4.57) per axis
    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    rate: np.ndarray
    Q0: np.ndarray  # (4,) its attitude at t = 0
    axis: np.ndarray  # (3,) unit tumbling axis, inertial
    spin: float  # tumbling rate [rad/s]
    vibration: int  # vibration.NONE, NAIVE or MODIFIED
    full: int  # 1: M*, C*, K* (Eqs. 4.54a-c); 0: M* only (Eq. 4.55)
    design: np.ndarray  # int64 (m,) the design coordinates among the elastic ones
    hidden: np.ndarray  # int64: the elastic coordinates the controller does not see
    Qw: np.ndarray  # (2m, 2m) LQR weights
    Rw: np.ndarray  # (m, m)
    G_inv: np.ndarray  # (nu, nu): u = G_inv [Q_r; Q_e(design)] in the controller's coordinates
    D: np.ndarray  # (nv, ne): column k the speeds of the controller's elastic coordinate k
    period: float
    warm_start: int
    newton_tol: float
    riccati_tol: float
    riccati_max_iter: int
    residual_tol: float
    check_gain: int  # 1: compare the gain with a converged one at every sample


class PoseWorkspace(NamedTuple):
    """The spatial controller's buffers (allocated once, :meth:`allocate`)."""

    q: np.ndarray  # (nq,) the state as the controller sees it
    v: np.ndarray  # (nv,)
    q0: np.ndarray  # (nq,) the rigid motion: elastic coordinates zero
    v0: np.ndarray  # (nv,)
    vdot: np.ndarray  # (nv,) measured accelerations
    a_star: np.ndarray  # (nv,) [qdd*; 0]
    zero: np.ndarray  # (nv,)
    tp: np.ndarray  # (nv,) central differences
    tm: np.ndarray
    h0: np.ndarray  # (nv,) h at the rigid motion
    f0: np.ndarray  # (nv,) M[:, r] qdd* + h at the rigid motion
    MD: np.ndarray  # (nv, m) M D on the design coordinates
    qdd_c: np.ndarray  # (nr,) the measured rigid accelerations, the controller's coordinates
    Wm: np.ndarray  # (nr, nr) the original law's metric, and its Cholesky factor
    Lm: np.ndarray
    Jt: np.ndarray  # (6, nr) J_r Lm^-T
    ut: np.ndarray  # (nr,)
    udd: np.ndarray  # (ne,) elastic accelerations as Eq. (4.30) uses them
    p_t: np.ndarray  # (3,) the target
    pd_t: np.ndarray
    pdd_t: np.ndarray
    Q_t: np.ndarray  # (4,)
    w_t: np.ndarray  # (3,)
    a_t: np.ndarray  # (3,)
    J: np.ndarray  # (6, nv) output Jacobian, inertial axes
    Jdot_v: np.ndarray  # (6,)
    c: np.ndarray  # (6,)
    J_e: np.ndarray  # (6, nv)
    dQ: np.ndarray  # (4,)
    alpha: np.ndarray  # (6,) decay rates, Eq. (4.3)
    sgn: np.ndarray  # (6,)
    tr: TrackingWorkspace
    vb: VibrationWorkspace
    Q: np.ndarray  # (nu,) [Q_r; Q_e(design)]
    Ad: np.ndarray
    Bd: np.ndarray
    Kd: np.ndarray
    X: np.ndarray  # the DARE's solution, warm start of the next sample
    X_older: np.ndarray  # the one before, and the Ad each solved (riccati.warm_dare)
    Ad_of_X: np.ndarray
    Ad_of_X_older: np.ndarray
    X_swap: np.ndarray
    X_ref: np.ndarray
    Kd_ref: np.ndarray
    disc: DiscretizeWorkspace
    ric: RiccatiWorkspace
    have_X: np.ndarray  # int64 (1,)
    have_X_older: np.ndarray  # int64 (1,)
    iterations: np.ndarray  # int64 (1,) Stein doublings (or SDA iterations) of the sample
    cold_start: np.ndarray  # int64 (1,)
    gain_error: np.ndarray  # (1,)
    hold_signs: np.ndarray  # int64 (1,): 1 keeps the signs of Eq. (4.30) (command)
    art: articulated.Workspace  # the recursion's buffers for `articulated.newton_euler`

    @classmethod
    def allocate(cls, nq, nv, nr, m, model):
        """Buffers for a robot of nq, nv coordinates, nr rigid, m design coordinates, and
        `model` (its ``SpatialModel``)."""
        ne = nv - nr
        nx = 2 * m
        return cls(
            zeros(nq), zeros(nv), zeros(nq), zeros(nv),
            *(zeros(nv) for _ in range(7)), zeros(nv, m), zeros(nr),
            zeros(nr, nr), zeros(nr, nr), zeros(6, nr), zeros(nr), zeros(ne),
            zeros(3), zeros(3), zeros(3), zeros(4), zeros(3), zeros(3),
            zeros(6, nv), zeros(6), zeros(6), zeros(6, nv), zeros(4), zeros(6), zeros(6),
            TrackingWorkspace.allocate(nr, ne, 1, ny=6), VibrationWorkspace.allocate(nr, m),
            zeros(nr + m),
            zeros(nx, nx), zeros(nx, m), zeros(m, nx), *(zeros(nx, nx) for _ in range(6)),
            zeros(m, nx), DiscretizeWorkspace.allocate(nx, m), RiccatiWorkspace.allocate(nx, m),
            *(int_zeros(1) for _ in range(4)), zeros(1), int_zeros(1),
            articulated.workspace(model),
        )  # fmt: skip


@compiled_only
def target_motion(c, t, w):
    """The target at t: Eq. (4.57) per axis, ``p = offset + amplitude sin(frequency t +
    phase) + rate t``, and an attitude tumbling at `spin` about `axis`."""
    for i in range(3):
        arg = c.frequency[i] * t + c.phase[i]
        a, f = c.amplitude[i], c.frequency[i]
        w.p_t[i] = c.offset[i] + a * math.sin(arg) + c.rate[i] * t
        w.pd_t[i] = a * f * math.cos(arg) + c.rate[i]
        w.pdd_t[i] = -a * f * f * math.sin(arg)
        w.w_t[i] = c.spin * c.axis[i]
        w.a_t[i] = 0.0
    attitude.tumbling(c.Q0, c.axis, c.spin, t, w.Q_t)


@compiled_only
def partitions(c, w, A, W, qdd_star, nr):
    """The partitioned matrices at the rigid motion (w.q0, w.v0) on the design coordinates,
    into w.tr (M_r) and w.vb (M_re, M_er, C_re, K_re, M_e, C_e, K_e), and h into w.h0
    (``derive.splits``: M1, C1 = dh/dv, K1 = d(M[:, r] qdd* + h)/dq + K).

    `qdd_star` (nr,) is the rigid acceleration the vibration design assumes.
    """
    nv = w.v0.shape[0]
    dyn.mass_and_bias(w.q0, w.v0, A, W)
    tr, vb, d, D = w.tr, w.vb, c.design, c.D
    m = d.shape[0]
    for i in range(nv):  # MD = M D on the design coordinates
        for j in range(m):
            s = 0.0
            for k in range(nv):
                s += W.M[i, k] * D[k, d[j]]
            w.MD[i, j] = s
    for i in range(nr):
        for j in range(nr):
            tr.M_r[i, j] = W.M[i, j]
        for j in range(m):
            vb.M_re[i, j] = w.MD[i, j]
            vb.M_er[j, i] = w.MD[i, j]
    for i in range(m):
        for j in range(m):
            vb.M_e[i, j] = _along(D, d[i], w.MD[:, j])
    for a in range(nv):
        w.h0[a] = W.h[a]
        s = W.h[a]
        for j in range(nr):
            s += W.M[a, j] * qdd_star[j]
        w.f0[a] = s
    if c.vibration == vibration.NONE:
        return
    for a in range(nv):
        w.a_star[a] = qdd_star[a] if a < nr else 0.0
    for j in range(m):
        # C1 column: h(v0 + s D e) - h(v0 - s D e) = 2 s dh/dv D e (h quadratic in v)
        _central_difference(w, A, D, w.v0, COUNTS[6], d[j], STEP_V, w.zero)
        for i in range(nr):
            vb.C_re[i, j] = w.tp[i]
        for i in range(m):
            vb.C_e[i, j] = _along(D, d[i], w.tp)
        # K1 column: the derivative of M(q)[:, r] qdd* + h(q, v0) along D e
        _central_difference(w, A, D, w.q0, COUNTS[7], d[j], STEP_Q, w.a_star)
        for i in range(nr):
            vb.K_re[i, j] = w.tp[i]
        for i in range(m):
            vb.K_e[i, j] = _along(D, d[i], w.tp) + A.K[d[i], d[j]]


@compiled_only
def _central_difference(w, A, D, y, first, k, step, a):
    """w.tp = (f(y + step D e_k) - f(y - step D e_k)) / (2 step), f the inverse dynamics at
    (w.q0, w.v0) with the accelerations a (`articulated.newton_euler`, O(n)), and y one of
    those two (the speeds, first = 6, or the configuration, first = 7: `_shift`); y is
    restored."""
    _shift(y, first, D, k, step)
    articulated.newton_euler(w.q0, w.v0, a, A, w.art, w.tp)
    _shift(y, first, D, k, -2.0 * step)
    articulated.newton_euler(w.q0, w.v0, a, A, w.art, w.tm)
    _shift(y, first, D, k, step)
    for i in range(w.tp.shape[0]):
        w.tp[i] = (w.tp[i] - w.tm[i]) / (2.0 * step)


@njit(cache=True)
def _along(D, k, x):
    """D[:, k] . x: a row of D^T x, the generalized force on the controller's elastic
    coordinate k of the spatial forces x."""
    s = 0.0
    for a in range(x.shape[0]):
        s += D[a, k] * x[a]
    return s


@njit(cache=True)
def _shift(y, first, D, k, step):
    """y[first + a - 6] += step D[a, k] for the speeds a past the base's six: a step along
    the controller's elastic coordinate k, in the speeds (first = 6) or the configuration
    (first = 7: the quaternion's four entries take the base's three angular speeds' place,
    which D never moves)."""
    for a in range(6, D.shape[0]):
        if D[a, k] != 0.0:
            y[first + a - 6] += step * D[a, k]


@compiled_only
def _original_law(c, w, W, L):
    """The original law (Eq. 4.9) as the least-norm acceleration in the metric of the
    bodies' accelerations: ``|u|_W^2 = |a_0|^2 + sum_b |alpha_b|^2`` (the base's linear
    acceleration, every body's angular one), in the plane the planar law's ``|qdd_r|^2`` in
    absolute angles. With ``W = Lm Lm^T`` the planar law runs on ``J_r Lm^-T`` and its
    acceleration is mapped back by ``Lm^-T``. Needs ``frames`` at the seen state in W.
    False if W is singular."""
    tr = w.tr
    nr = tr.M_r.shape[0]
    Wm, Lm, Jt, ut = w.Wm, w.Lm, w.Jt, w.ut
    for i in range(nr):
        for j in range(nr):
            s = 0.0
            for a in range(3):
                s += W.J[0, a, i] * W.J[0, a, j]
            for b in range(L + 1):
                for a in range(3, 6):
                    s += W.J[b, a, i] * W.J[b, a, j]
            Wm[i, j] = s
    if not cholesky(Wm, Lm):
        return False
    for r in range(6):  # Jt[r] = Lm^-1 J_r[r]^T (forward substitution)
        for i in range(nr):
            s = tr.J_r[r, i]
            for k in range(i):
                s -= Lm[i, k] * Jt[r, k]
            Jt[r, i] = s / Lm[i, i]
    tr.V[0] = tracking.original_law(tr.z, tr.ed, tr.ydd_t, tr.Jdot_qd, Jt, c.beta, w.alpha[0], ut)
    for i in range(nr - 1, -1, -1):  # u_r = Lm^-T ut (back substitution)
        s = ut[i]
        for k in range(i + 1, nr):
            s -= Lm[k, i] * tr.u_r[k]
        tr.u_r[i] = s / Lm[i, i]
    return True


@compiled_only
def control(c, w, A, W, t, x, u_held, first, u):
    """The inputs u at time t from the state x (the spatial Chapter 4 scheme, module
    docstring): :func:`measure` then :func:`command`. `u_held` is the input the plant holds
    until now (the measured accelerations are under it); `first` is True at the first
    sample (the decay rates of Eq. 4.3 are set from its errors). Returns RUNNING, SINGULAR
    (a mass matrix or the tracking system) or RICCATI_FAILED."""
    if not measure(c, w, A, W, x, u_held):
        return SINGULAR
    return command(c, w, A, W, t, x, first, u)


@compiled_only
def measure(c, w, A, W, x, u_held):
    """The accelerations the controller measures, into ``w.vdot``: the plant's at its state
    x under the input held, `u_held` (Eq. 4.30's tip accelerations; with the naive vibration
    control the rigid ones too, Eq. 4.43), when the settings use them. False if M is not
    positive definite."""
    if c.law == MODIFIED and c.tip_acceleration == 1 or c.vibration == vibration.NAIVE:
        nq = w.q.shape[0]
        return dyn.forward(x[:nq], x[nq:], u_held, A, W, w.vdot)
    return True


@compiled_only(pointer=True)  # also POSE_COMMAND (simulation.spatial)
def command(c, w, A, W, t, x, first, u):
    """The inputs u at time t from the state the controller sees, x, and the accelerations
    measured in ``w.vdot`` (:func:`measure`): the rest of :func:`control`. With
    ``w.hold_signs[0] = 1`` the signs of Eq. (4.30) keep their last values (a
    linearisation across a switch means nothing: ``studies``)."""
    nq, nv = w.q.shape[0], w.v.shape[0]
    nr = w.tr.M_r.shape[0]
    L = nr - 6
    ne = nv - nr
    tr, vb = w.tr, w.vb
    D = c.D
    # what the controller sees: the state without the hidden (torsion) coordinates
    for a in range(nq):
        w.q[a] = x[a]
    for a in range(nv):
        w.v[a] = x[nq + a]
    for k in range(c.hidden.shape[0]):
        w.q[7 + L + c.hidden[k]] = 0.0
        w.v[nr + c.hidden[k]] = 0.0
    # the rigid motion: the controller's elastic coordinates and rates zero, its joint
    # coordinates kept (the joint angles plus the tip rotations about the joints' axes)
    w.q0[:] = w.q
    w.v0[:] = w.v
    for k in range(ne):  # less D [eta; etad]: the elastic entries to zero, the joints' kept
        _shift(w.q0, COUNTS[7], D, k, -w.q[7 + L + k])
        _shift(w.v0, COUNTS[6], D, k, -w.v[nr + k])
    # measured elastic accelerations (Eq. 4.30; zero: Eq. 4.27)
    for k in range(ne):
        w.udd[k] = w.vdot[nr + k] if c.tip_acceleration == 1 else 0.0
    for k in range(c.hidden.shape[0]):
        w.udd[c.hidden[k]] = 0.0
    for a in range(nr):  # the rigid accelerations in the controller's coordinates
        s = w.vdot[a]
        for k in range(ne):
            s -= D[a, k] * w.vdot[nr + k]
        w.qdd_c[a] = s
    # the output and its error (attitude.pose_error)
    target_motion(c, t, w)
    dyn.frames(w.q, w.v, A, W)
    o = L + 1
    R_e = W.R[o]
    Jb, kap = W.J[o], W.kappa[o]
    for a in range(3):
        for k in range(nv):
            w.J[a, k] = R_e[a, 0] * Jb[0, k] + R_e[a, 1] * Jb[1, k] + R_e[a, 2] * Jb[2, k]
            w.J[3 + a, k] = R_e[a, 0] * Jb[3, k] + R_e[a, 1] * Jb[4, k] + R_e[a, 2] * Jb[5, k]
        w.Jdot_v[a] = R_e[a, 0] * kap[0] + R_e[a, 1] * kap[1] + R_e[a, 2] * kap[2]
        w.Jdot_v[3 + a] = R_e[a, 0] * kap[3] + R_e[a, 1] * kap[4] + R_e[a, 2] * kap[5]
    attitude.pose_error(
        w.p_t, w.pd_t, w.pdd_t, w.Q_t, w.w_t, w.a_t, W.pos[o], R_e, w.J, w.Jdot_v, w.v,
        tr.e, w.c, tr.ydd_t, w.J_e, w.dQ,
    )  # fmt: skip
    # the planar law's form: ydd_t - Jdot qd is b, J_r and J_u the columns of J_e
    for i in range(6):
        yd = 0.0
        for k in range(nv):
            yd += w.J_e[i, k] * w.v[k]
        tr.ed[i] = w.c[i] - yd
        tr.z[i] = tr.ed[i] + c.beta * tr.e[i]
        tr.Jdot_qd[i] = 0.0
        for k in range(nr):
            tr.J_r[i, k] = w.J_e[i, k]
        for k in range(ne):  # J_e D: the controller's elastic columns
            s = 0.0
            for a in range(nv):
                s += w.J_e[i, a] * D[a, k]
            tr.J_u[i, k] = s
    if first:  # alpha = ln(V0 / eps) / t_s (Eq. 4.3), from the initial errors
        Vt = 0.0
        for i in range(6):
            Vi = 0.5 * tr.z[i] * tr.z[i]
            Vt += Vi
            w.alpha[i] = max(math.log(Vi / c.eps), 0.0) / c.t_s if Vi > 0.0 else 0.0
        if c.law == ORIGINAL:
            w.alpha[0] = max(math.log(Vt / c.eps), 0.0) / c.t_s if Vt > 0.0 else 0.0
    if c.law == ORIGINAL:
        if not _original_law(c, w, W, L):
            return SINGULAR
        for i in range(1, 6):
            tr.V[i] = 0.0
    else:
        tracking.prescribed_acceleration(t, c.redundancy, c.t_f, c.change, tr.u_pre)
        if w.hold_signs[0] == 0:
            tracking.signs(tr.z, w.sgn)
        if not tracking.modified_law(
            tr, w.sgn, w.udd, c.beta, w.alpha, c.delta, c.prescribed, c.free
        ):
            return SINGULAR
    # the rigid motion's partitions, Q_r = M_r u_r + C_r qd_r (Eqs. 4.4, 4.17)
    qdd_star = w.qdd_c if c.vibration == vibration.NAIVE else tr.u_r
    partitions(c, w, A, W, qdd_star, nr)
    for i in range(nr):
        s = w.h0[i]
        for j in range(nr):
            s += tr.M_r[i, j] * tr.u_r[j]
        tr.Q_r[i] = s
        w.Q[i] = s
    m = c.design.shape[0]
    if c.vibration == vibration.NONE:
        for i in range(m):
            vb.Q_er[i] = 0.0
            vb.Q_ec[i] = 0.0
    else:
        for i in range(m):  # Q_er = M_er qdd* + C_er qd_r (Eqs. 4.43, 4.50, C.14)
            vb.Q_er[i] = _along(D, c.design[i], w.f0)
        if not vibration.system_matrices(c.vibration, c.full == 1, tr.M_r, vb):
            return SINGULAR
        zoh.discretize(vb.A, vb.B, c.period, w.Ad, w.Bd, w.disc)
        w.cold_start[0] = 0
        if not riccati.warm_dare(
            w.Ad, w.Bd, c.Qw, c.Rw, w.X, w.X_older, w.Ad_of_X, w.Ad_of_X_older, w.X_swap,
            w.have_X, w.have_X_older, w.cold_start, w.iterations, w.ric, c.warm_start == 1,
            c.newton_tol, COUNTS[WARM_NEWTON_STEPS], c.riccati_tol, c.riccati_max_iter,
            c.residual_tol,
        ):  # fmt: skip
            return RICCATI_FAILED
        if not riccati.dare_gain(w.Ad, w.Bd, c.Rw, w.X, w.Kd, w.ric):
            return RICCATI_FAILED
        if c.check_gain == 1:
            w.gain_error[0] = riccati.gain_error(
                w.Ad, w.Bd, c.Qw, c.Rw, w.X_ref, w.Kd, w.Kd_ref, w.ric, c.riccati_tol,
                c.riccati_max_iter,
            )  # fmt: skip
        for i in range(m):
            vb.xe[i] = w.q[7 + L + c.design[i]]
            vb.xe[m + i] = w.v[nr + c.design[i]]
        vibration.feedback(w.Kd, vb.xe, vb.Q_ec)
    for i in range(m):
        w.Q[nr + i] = vb.Q_er[i] + vb.Q_ec[i]
    # u = G_a^-1 [Q_r; Q_e] (Eq. 2.80 on the actuated rows)
    for a in range(u.shape[0]):
        s = 0.0
        for b in range(w.Q.shape[0]):
            s += c.G_inv[a, b] * w.Q[b]
        u[a] = s
    return RUNNING


# ---------------------------------------------------------------------------
# set up from Python (once a run)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SpatialTarget:
    """A target moving in 3-D: per axis Eq. (4.57)'s ``offset + amplitude sin(frequency t +
    phase) + rate t`` [m], and an attitude ``attitude`` (a unit quaternion [w, x, y, z] at
    t = 0) tumbling at ``spin`` [rad/s] about the inertial unit ``axis``."""

    offset: tuple = (0.0, 0.0, 0.0)
    amplitude: tuple = (0.0, 0.0, 0.0)
    frequency: tuple = (0.0, 0.0, 0.0)
    phase: tuple = (0.0, 0.0, 0.0)
    rate: tuple = (0.0, 0.0, 0.0)
    attitude: tuple = (1.0, 0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    spin: float = 0.0


@dataclass(frozen=True)
class PoseSettings:
    """The spatial scheme's options, the planar scenario's ``[tracking]`` and ``[vibration]``
    keys with six outputs (docs/spatial_control.md)."""

    law: str = "modified"  # "original" (Eq. 4.17) or "modified" (Eqs. 4.22-4.34)
    beta: float = 20.0  # Sec. 4.3
    eps: float = 1e-6
    t_s: float = 2.5
    delta: tuple = (20.0,) * 6
    prescribed: tuple | None = None  # rigid speed names; None: default_prescribed
    redundancy: str = "zero"  # "zero" (Eq. 4.58) or "bang-bang" (Eq. 4.59)
    bang_bang_time: float = 5.0
    bang_bang_change: tuple | None = None
    tip_acceleration: str = "measured"  # or "none" (Eq. 4.27)
    vibration: str = "modified"  # "none", "naive" or "modified"
    modification: str = "full"  # "full" (Eqs. 4.54a-c) or "mass" (Eq. 4.55)
    q_weight: tuple | None = None  # per flexible link, then their rates; None: 2e4, 1e4
    r_weight: float = 1.0
    period: float = 1e-3
    riccati: str = "warm"  # or "sda"
    newton_tol: float = 1e-6
    riccati_tol: float = 1e-12
    residual_tol: float = 1e-12
    riccati_max_iter: int = 200
    check_gain: bool = False


def default_prescribed(robot):
    """The n_r - 6 prescribed speeds by default: the base's angular speeds, then the joints
    from the first (the planar default prescribes the base attitude and the first joints)."""
    rigid = list(robot.speed_names()[: robot.n_rigid])
    return tuple(rigid[3 : 3 + robot.n_rigid - 6])


def design_coordinates(robot):
    """(design, hidden): the elastic coordinates a piezo acts on (bending, one actuator per
    mode and plane) and the others (torsion), as indices among the elastic coordinates."""
    nr = robot.n_rigid
    G = robot.model.arrays.G
    acted = np.abs(G[nr:, nr:]).sum(axis=1) > 0.0
    return np.flatnonzero(acted).astype(np.int64), np.flatnonzero(~acted).astype(np.int64)


def elastic_directions(robot):
    """D (nv, ne): the spatial speeds of a unit rate of each of the controller's elastic
    coordinates (docs/spatial_control.md §2).

    The controller's joint coordinate i is the joint angle plus the rotation of the parent's
    tip about the joint's axis, so that a link's rigid motion does not follow its parent's
    deflection: in the plane, the absolute angles of Sec. 2.1 (``PlanarEmbedding``). So
    ``v = A v_c`` with A the identity but for the joints' rows, and column k of D is
    ``A e_k``: 1 at the elastic speed k, ``-(R0 a) . psi_k`` at the joint of the link past
    it, psi_k the mode's tip rotation and R0 a the joint's axis in the tip's axes.
    """
    A, nr, L = robot.model.arrays, robot.n_rigid, robot.model.n_links
    D = np.zeros((robot.nv, robot.nv - nr))
    D[nr:, :] = np.eye(robot.nv - nr)
    for i in range(1, L + 1):
        if A.parent_flexible[i]:
            k0, n = int(A.start[i - 1]), int(A.count[i - 1])
            axis = A.rotation[i] @ A.axis[i]
            for k in range(k0, k0 + n):
                D[6 + i - 1, k] = -float(axis @ A.tip_rotation[k])
    return D


def _transform(D, nr):
    """A = [I_r-columns, D]: the spatial speeds of the controller's, ``v = A v_c``."""
    nv = D.shape[0]
    A = np.zeros((nv, nv))
    A[:, :nr] = np.eye(nv)[:, :nr]
    A[:, nr:] = D
    return A


def _weights(robot, settings, design):
    """Q and R of the DARE: q_weight per flexible link on its design coordinates, then on
    their rates (the planar scenario's rule, docs/model.md §8)."""
    d = robot.model.description
    names = robot.coordinate_names()[7 + d.n_links :]
    flexible = [i for i, lk in enumerate(d.links, start=1) if lk.flexible]
    qw = settings.q_weight
    if qw is None:
        qw = tuple([2.0e4] * len(flexible) + [1.0e4] * len(flexible))  # case 1's, Sec. 4.3
    link_of = [int(names[k][3:].rstrip("_0123456789").rstrip("yzt")) for k in design]
    f = len(flexible)
    diag_q = [qw[flexible.index(i)] for i in link_of]
    diag_v = [qw[f + flexible.index(i)] for i in link_of]
    return np.diag(np.array(diag_q + diag_v, dtype=float)), settings.r_weight * np.eye(len(design))


def constants(robot, settings, target):
    """The PoseConstants of a run of `robot` under `settings` tracking `target`."""
    nr = robot.n_rigid
    rigid = list(robot.speed_names()[:nr])
    pre = settings.prescribed if settings.prescribed is not None else default_prescribed(robot)
    prescribed, free = tracking.index_arrays(list(pre), rigid)
    design, hidden = design_coordinates(robot)
    D = elastic_directions(robot)
    rows = np.r_[np.arange(nr), nr + design]
    G_a = (_transform(D, nr).T @ robot.model.arrays.G)[rows, :]
    Qw, Rw = _weights(robot, settings, design)
    change = settings.bang_bang_change
    change = np.zeros(len(pre)) if change is None else np.asarray(change, dtype=float)
    axis = np.asarray(target.axis, dtype=float)
    f = np.asarray
    return PoseConstants(
        law=ORIGINAL if settings.law == "original" else MODIFIED,
        beta=float(settings.beta), eps=float(settings.eps), t_s=float(settings.t_s),
        delta=f(settings.delta, dtype=float), prescribed=prescribed, free=free,
        redundancy=1 if settings.redundancy == "bang-bang" else 0,
        t_f=float(settings.bang_bang_time), change=change,
        tip_acceleration=1 if settings.tip_acceleration == "measured" else 0,
        offset=f(target.offset, dtype=float), amplitude=f(target.amplitude, dtype=float),
        frequency=f(target.frequency, dtype=float), phase=f(target.phase, dtype=float),
        rate=f(target.rate, dtype=float), Q0=f(target.attitude, dtype=float),
        axis=axis / np.linalg.norm(axis), spin=float(target.spin),
        vibration=vibration.LAWS[settings.vibration], full=int(settings.modification == "full"),
        design=design, hidden=hidden, Qw=Qw, Rw=Rw, G_inv=np.linalg.inv(G_a), D=D,
        period=float(settings.period), warm_start=int(settings.riccati == "warm"),
        newton_tol=float(settings.newton_tol), riccati_tol=float(settings.riccati_tol),
        riccati_max_iter=int(settings.riccati_max_iter),
        residual_tol=float(settings.residual_tol), check_gain=int(settings.check_gain),
    )  # fmt: skip


class PoseController:
    """The spatial Chapter 4 scheme as a law of the spatial simulator: its constants and
    workspace, built once; ``spacerobot.simulation.spatial.SpatialSimulator`` runs it in
    its compiled loop (no Python in a sample).

    Parameters
    ----------
    robot : Robot
        A spatial ``spacerobot.Robot``.
    settings : PoseSettings, optional
    target : SpatialTarget, optional
    """

    compiled = True

    def __init__(self, robot, settings=None, target=None):
        self.robot = robot
        self.settings = settings or PoseSettings()
        self.target = target or SpatialTarget()
        self.constants = constants(robot, self.settings, self.target)
        m = self.constants.design.shape[0]
        self.workspace = PoseWorkspace.allocate(robot.nq, robot.nv, robot.n_rigid, m, robot.model)

    def __repr__(self):
        s = self.settings
        return f"PoseController({self.robot.key}, law={s.law!r}, vibration={s.vibration!r})"


def from_planar_scenario(scenario, robot):
    """(settings, target, q0) of a planar Chapter 4 scenario on `robot`, the spatial form of
    its planar robot (``SpatialDescription.from_planar``): the target in the plane z = 0
    turning about z, the same laws and weights, the planar prescribed angles th_k as the
    controller's ``wz`` and ``th{k}d`` (the controller's joint coordinates are the planar
    absolute angles' differences, docs/spatial_control.md §2)."""
    import math as _math

    from spacerobot.model.spatial.embedding import PlanarEmbedding

    sc = scenario
    planar = sc.robot  # its Description
    embed = PlanarEmbedding(planar, robot.description)
    xi = np.full(planar.n - planar.n_rigid, sc.initial.xi)
    q0 = embed.configuration(np.r_[sc.initial.q_r, xi])
    tg, tr, vb = sc.target, sc.tracking, sc.vibration
    z = (0.0,)
    target = SpatialTarget(
        offset=(*tg.offset[:2], *z), amplitude=(*tg.amplitude[:2], *z),
        frequency=(*tg.frequency[:2], *z), phase=(*tg.phase[:2], *z), rate=(*tg.rate[:2], *z),
        attitude=(_math.cos(tg.offset[2] / 2), 0.0, 0.0, _math.sin(tg.offset[2] / 2)),
        spin=float(tg.rate[2]),
    )  # fmt: skip
    names = {"th0": "wz", **{f"th{k}": f"th{k}d" for k in range(1, 10)}, "x0": "vx", "y0": "vy"}
    settings = PoseSettings(
        law=tr.law, beta=tr.beta, eps=tr.eps, t_s=tr.t_s, delta=tuple(tr.delta) * 2,
        prescribed=tuple(names[n] for n in tr.prescribed), q_weight=tuple(vb.q_weight),
        r_weight=vb.r_weight, vibration=vb.law, modification=vb.modification,
        period=sc.simulation.period,
    )  # fmt: skip
    return settings, target, q0
