"""The closed-loop simulator: the full nonlinear plant (Eq. 2.19) under on-line control.

The plant is integrated with fixed-step RK4, ``substeps`` steps per sampling
period T. The controller (Sec. 4.1-4.2) runs in discrete time with a
zero-order hold (default), or in continuous time: evaluated at every RK4
stage, its LQR gain refreshed once per period.

What the controller sees (Sec. 4.1.2, conditions 1-5): q_r, qd_r; the tip
deflections u12, u23, their rates and accelerations (the accelerations are the
plant's at the sample instant under the held input); the elastic state
[q_e; qd_e] for the LQR (Sec. 4.2.2); the target's y_t, yd_t, ydd_t.

Model mismatch (the scenario's ``[plant]``): the plant integrates its own
constants, the controller keeps the ``[robot]`` model. Sensor noise
(``[noise]``): the controller sees the state plus a per-sample draw, held over
the sample; the plant and the logged states are the true ones, the logged
errors e, ed those the controller saw.

Every sample runs in compiled code on the buffers of one
:class:`LoopWorkspace`; Python only hands over chunks of samples (for the
progress bar and Ctrl-C) and collects the logs.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, types

from spacerobot.control import controller
from spacerobot.control import riccati
from spacerobot.control import tracking
from spacerobot.control import vibration
from spacerobot.control import zoh
from spacerobot.model.dynamics import forward_dynamics
from spacerobot.errors import ParameterError
from spacerobot.model.kernels import SIGNATURES
from spacerobot.model.robot import Model
from spacerobot.scenario import RIGID_NAMES, Scenario

__all__ = ["simulate", "SimulationResult", "Simulator", "STATUS"]

#: Kernels the loop calls, in the order of the kernel tuple.
LOOP_KERNELS = ("mass_matrix", "velocity_term", "tracking_kinematics", "partition_rigid",
                "partition_coupling", "partition_elastic")
KERNEL_TUPLE = types.Tuple([SIGNATURES[k] for k in LOOP_KERNELS] + [controller.LAW_SIGNATURE])
#: tracking law codes (LoopWorkspace.config[C_TRACKING])
ORIGINAL, MODIFIED, USER_COMPILED, USER_PYTHON = 0, 1, 2, 3

# status codes of a run (messages in STATUS)
RUNNING, FINISHED, DIVERGED, RICCATI_FAILED, SINGULAR, INTERRUPTED = -1, 0, 1, 2, 3, 4
STATUS = {
    FINISHED: "reached the end of the simulation",
    DIVERGED: "the state diverged",
    RICCATI_FAILED: "the Riccati solver did not converge",
    SINGULAR: "a mass matrix or the tracking system was singular",
    INTERRUPTED: "interrupted",
}

# integer configuration (LoopWorkspace.config)
(C_TRACKING, C_VIBRATION, C_FULL, C_CONTINUOUS, C_REDUNDANCY, C_SUBSTEPS, C_MAX_ITER, C_TIP_ACC,
 C_WARM, C_HAVE_X, C_CHECK_GAIN, C_NOISE, C_FREEZE_SGN) = range(13)
# float configuration (LoopWorkspace.constants)
F_PERIOD, F_BETA, F_EPS, F_TS, F_TF, F_BOUND, F_TOL, F_NEWTON_TOL, F_GAIN_ERROR = range(9)


class LoopWorkspace(NamedTuple):
    """Every buffer of the loop (one Numba named tuple: attribute access in compiled code)."""

    config: np.ndarray      # int64 (13,), see C_* indices
    constants: np.ndarray   # float64 (9,), see F_* indices
    p: np.ndarray           # constant vector of the kernels (the controller's model)
    K: np.ndarray           # stiffness (n, n) (the controller's model)
    p_plant: np.ndarray     # the plant's constants and stiffness (differ under model mismatch)
    K_plant: np.ndarray
    noise: np.ndarray       # (K+1, 2n+2) measurement noise per sample (one zero row if none)
    xm: np.ndarray          # (2n,) measured state, x plus noise
    G_inv: np.ndarray       # (n, n), F = G^-1 Q
    tip1: np.ndarray        # Phi_1(L1) (N,)
    tip2: np.ndarray        # Phi_2(L2) (N,)
    target: np.ndarray      # (5, 3): offset, amplitude, frequency, phase, rate
    delta: np.ndarray       # (3,)
    change: np.ndarray      # (3,) bang-bang D
    prescribed: np.ndarray  # int64 (3,)
    free: np.ndarray        # int64 (3,)
    Qw: np.ndarray          # LQR Q (4N, 4N)
    Rw: np.ndarray          # LQR R (2N, 2N)
    # state and measurement
    x: np.ndarray           # plant state [q; qd] (2n,)
    Q: np.ndarray           # held generalized force (n,)
    qdd: np.ndarray         # measured acceleration (n,)
    u: np.ndarray           # [u12, u23]
    ud: np.ndarray
    udd: np.ndarray
    y_t: np.ndarray         # target output and derivatives (3,)
    yd_t: np.ndarray
    ydd_t: np.ndarray
    y_e: np.ndarray         # end-effector output (3,)
    Jdot_qd: np.ndarray     # (3,)
    e: np.ndarray
    ed: np.ndarray
    z: np.ndarray
    sgn: np.ndarray         # (3,) sgn(z_i) of Eq. (4.30) (held fixed when C_FREEZE_SGN is set)
    V: np.ndarray           # (3,) V_i (modified) or V in V[0] (original, sum kept in all)
    alpha: np.ndarray       # (3,) decay rates (modified); alpha[0] for the original law
    u_r: np.ndarray         # (6,) commanded rigid acceleration
    u_pre: np.ndarray       # (3,) prescribed components
    s3: np.ndarray
    b3: np.ndarray
    piv3: np.ndarray        # int64 (3,)
    Q_r: np.ndarray         # (6,)
    Q_er: np.ndarray        # (2N,)
    Q_ec: np.ndarray        # (2N,)
    xe: np.ndarray          # (4N,) elastic state for the LQR
    meas: np.ndarray        # measurements handed to a user law (spacerobot.control.controller)
    law_params: np.ndarray  # the user law's parameters
    col: np.ndarray         # scratch (max(2N, 6),)
    # matrices
    M: np.ndarray           # (n, n) forward-dynamics buffers
    L: np.ndarray
    h: np.ndarray           # (n,)
    kst: np.ndarray         # (4, 2n) RK4 slopes
    xs: np.ndarray          # (2n,) RK4 stage state
    J_r: np.ndarray         # (3, 6)
    J_u: np.ndarray         # (3, 2)
    A3: np.ndarray
    LU3: np.ndarray
    M_r: np.ndarray         # (6, 6)
    C_r: np.ndarray
    M_re: np.ndarray
    M_er: np.ndarray
    C_re: np.ndarray
    K_re: np.ndarray
    C_er: np.ndarray
    M_e: np.ndarray
    C_e: np.ndarray
    K_e: np.ndarray
    L_r: np.ndarray
    Y: np.ndarray
    Ms: np.ndarray
    Cs: np.ndarray
    Ks: np.ndarray
    L_s: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Ad: np.ndarray
    Bd: np.ndarray
    X: np.ndarray
    Kd: np.ndarray
    X_ref: np.ndarray       # fully converged solution, when the gain is checked
    Kd_ref: np.ndarray
    disc: zoh.DiscretizeWorkspace
    ric: riccati.RiccatiWorkspace
    status: np.ndarray      # int64 (3,): status, sample reached, state index
    # logs, one row per sample
    log_q: np.ndarray       # (K+1, n)
    log_qd: np.ndarray
    log_F: np.ndarray       # (K+1, n) total real forces
    log_F_rigid: np.ndarray
    log_F_dist: np.ndarray
    log_F_lqr: np.ndarray
    log_out: np.ndarray     # (K+1, 19): e, ed, y_t, y_e, V, [u12, u23, riccati iterations, gain error]


# ---------------------------------------------------------------------------
# compiled loop
# ---------------------------------------------------------------------------

@njit(cache=True)
def _target(w, t):
    tg = w.target
    for i in range(3):
        arg = tg[2, i] * t + tg[3, i]
        a, om = tg[1, i], tg[2, i]
        w.y_t[i] = tg[0, i] + a * math.sin(arg) + tg[4, i] * t
        w.yd_t[i] = a * om * math.cos(arg) + tg[4, i]
        w.ydd_t[i] = -a * om * om * math.sin(arg)


@njit(cache=True)
def _tip(tip1, tip2, v, out):
    N = tip1.shape[0]
    a = 0.0
    b = 0.0
    for k in range(N):
        a += tip1[k] * v[k]
        b += tip2[k] * v[N + k]
    out[0] = a
    out[1] = b


@njit(cache=True)
def _sense_tips(w, x):
    """Tip deflections u12, u23 and their rates at x, accelerations from w.qdd (Eq. 2.9)."""
    n = x.shape[0] // 2
    _tip(w.tip1, w.tip2, x[6:n], w.u)
    _tip(w.tip1, w.tip2, x[n + 6:], w.ud)
    _tip(w.tip1, w.tip2, w.qdd[6:], w.udd)
    if w.config[C_TIP_ACC] == 0:
        w.udd[0] = 0.0
        w.udd[1] = 0.0


@njit(cache=True)
def _measure(kern, w, x, Q):
    """Plant accelerations at x under Q, and the tip deflections with rates and accelerations."""
    n = x.shape[0] // 2
    ok = forward_dynamics(kern[0], kern[1], x[:n], x[n:], Q, w.p_plant, w.K_plant, w.M, w.h, w.L,
                          w.qdd)
    _sense_tips(w, x)
    return ok


@njit(cache=True)
def _add_noise(w, x, k):
    """The state the controller sees at sample k: x itself, or x plus that sample's noise in w.xm
    (the tip deflections, rates and accelerations in w.u, w.ud, w.udd made noisy to match)."""
    if w.config[C_NOISE] == 0:
        return x
    m2 = x.shape[0]
    for i in range(m2):
        w.xm[i] = x[i] + w.noise[k, i]
    _sense_tips(w, w.xm)
    w.udd[0] += w.noise[k, m2]
    w.udd[1] += w.noise[k, m2 + 1]
    return w.xm


@njit(cache=True)
def _riccati(w):
    """Solve the DARE (4.47) for w.X at this sample. False if it failed.

    Warm start (default): Newton-Hewer steps from the previous sample's X, each
    a Stein equation solved by doubling, until X changes by less than the
    Newton tolerance. Cold start (first sample, a failed warm start, or
    ``riccati = "sda"``): structure-preserving doubling, which alone is
    accurate to about 1e-6 on this robot (its early doublings lose digits),
    then one Newton step (about 1e-11, see spacerobot.control.riccati).
    """
    cfg, cst = w.config, w.constants
    if cfg[C_WARM] == 1 and cfg[C_HAVE_X] == 1:
        ok, _, stein, _ = riccati.newton_dare(w.Ad, w.Bd, w.Qw, w.Rw, w.X, w.ric, cst[F_NEWTON_TOL],
                                              4, cst[F_TOL], cfg[C_MAX_ITER])
        w.status[2] = stein
        if ok:
            return True
    ok, iters, _ = riccati.sda(w.Ad, w.Bd, w.Qw, w.Rw, w.X, w.ric, cst[F_TOL], cfg[C_MAX_ITER])
    w.status[2] = iters
    cfg[C_HAVE_X] = 0
    if not ok:
        return False
    _, _, stein, change = riccati.newton_dare(w.Ad, w.Bd, w.Qw, w.Rw, w.X, w.ric, cst[F_TOL], 1,
                                              cst[F_TOL], cfg[C_MAX_ITER])
    w.status[2] += stein
    if not math.isfinite(change):
        return False
    cfg[C_HAVE_X] = 1
    return True


@njit(cache=True)
def _gain_error(w):
    """max |Kd - Kd_ref| / max |Kd_ref| against a fully converged solution (SDA + 2 Newton steps)."""
    cst, cfg = w.constants, w.config
    ok, _, _ = riccati.sda(w.Ad, w.Bd, w.Qw, w.Rw, w.X_ref, w.ric, cst[F_TOL], cfg[C_MAX_ITER])
    riccati.newton_dare(w.Ad, w.Bd, w.Qw, w.Rw, w.X_ref, w.ric, 0.0, 2, cst[F_TOL], cfg[C_MAX_ITER])
    riccati.dare_gain(w.Ad, w.Bd, w.Rw, w.X_ref, w.Kd_ref, w.ric)
    big, diff = 0.0, 0.0
    for i in range(w.Kd.shape[0]):
        for j in range(w.Kd.shape[1]):
            big = max(big, abs(w.Kd_ref[i, j]))
            diff = max(diff, abs(w.Kd[i, j] - w.Kd_ref[i, j]))
    return diff / big if ok and big > 0.0 else np.inf


@njit(cache=True)
def _control(kern, w, t, x, update_gain, first):
    """Generalized forces Q (into w.Q) from the measurements at state x and time t.

    Returns a status code (RUNNING when all went well).
    """
    n = x.shape[0] // 2
    cfg, cst = w.config, w.constants
    q_r, qd_r = x[:6], x[n:n + 6]
    _target(w, t)
    kern[2](q_r, qd_r, w.u, w.ud, w.p, w.y_e, w.J_r, w.J_u, w.Jdot_qd)
    tracking.tracking_errors(w.y_t, w.yd_t, w.y_e, w.J_r, w.J_u, qd_r, w.ud, cst[F_BETA],
                             w.e, w.ed, w.z)
    if first:
        # decay rates alpha = ln(V0 / eps) / t_s (Eq. 4.3), from the initial errors
        Vt = 0.0
        for i in range(3):
            Vi = 0.5 * w.z[i] * w.z[i]
            Vt += Vi
            w.alpha[i] = max(math.log(Vi / cst[F_EPS]), 0.0) / cst[F_TS] if Vi > 0.0 else 0.0
        if cfg[C_TRACKING] == ORIGINAL:
            w.alpha[0] = max(math.log(Vt / cst[F_EPS]), 0.0) / cst[F_TS] if Vt > 0.0 else 0.0
    if cfg[C_TRACKING] >= USER_COMPILED:
        controller.fill_measurements(x, w.u, w.ud, w.udd, w.y_t, w.yd_t, w.ydd_t, w.meas)
        if cfg[C_TRACKING] == USER_COMPILED:
            kern[6](t, w.meas, w.law_params, w.Q)
        # (a Python law has written w.Q already, see Simulator._advance_python)
        m = n - 6
        for i in range(6):
            w.Q_r[i] = w.Q[i]
        for i in range(m):
            w.Q_er[i] = 0.0
            w.Q_ec[i] = w.Q[6 + i]
        return RUNNING
    kern[3](q_r, qd_r, w.p, w.M_r, w.C_r)
    if cfg[C_TRACKING] == ORIGINAL:
        Vt = tracking.original_law(w.z, w.ed, w.ydd_t, w.Jdot_qd, w.J_r, cst[F_BETA], w.alpha[0], w.u_r)
        w.V[0] = Vt
        w.V[1] = 0.0
        w.V[2] = 0.0
    else:
        tracking.prescribed_acceleration(t, cfg[C_REDUNDANCY], cst[F_TF], w.change, w.u_pre)
        if cfg[C_FREEZE_SGN] == 0:
            tracking.signs(w.z, w.sgn)
        if not tracking.modified_law(w.z, w.sgn, w.ed, w.ydd_t, w.Jdot_qd, w.J_r, w.J_u, w.udd,
                                     cst[F_BETA], w.alpha, w.delta, w.prescribed, w.free,
                                     w.u_pre, w.s3, w.A3, w.LU3, w.piv3, w.b3, w.u_r, w.V):
            return SINGULAR
    # Q_r = M_r u_r + C_r qd_r (Eqs. 4.4, 4.17)
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += w.M_r[i, j] * w.u_r[j] + w.C_r[i, j] * qd_r[j]
        w.Q_r[i] = s
        w.Q[i] = s
    law = cfg[C_VIBRATION]
    m = n - 6
    if law == vibration.NONE:
        for i in range(m):
            w.Q_er[i] = 0.0
            w.Q_ec[i] = 0.0
            w.Q[6 + i] = 0.0
        return RUNNING
    # qdd*: measured rigid acceleration (naive, Eq. 4.43) or commanded u_r (modified, Eq. 4.50)
    qdd_star = w.qdd[:6] if law == vibration.NAIVE else w.u_r
    kern[4](q_r, qd_r, qdd_star, w.p, w.M_re, w.M_er, w.C_re, w.K_re, w.C_er)
    vibration.disturbance_rejection(w.M_er, w.C_er, qdd_star, qd_r, w.Q_er)
    if update_gain:
        kern[5](q_r, qd_r, qdd_star, w.p, w.M_e, w.C_e, w.K_e)
        if not vibration.system_matrices(law, cfg[C_FULL] == 1, w.M_r, w.M_re, w.C_re, w.K_re,
                                         w.M_e, w.C_e, w.K_e, w.L_r, w.Y, w.Ms, w.Cs, w.Ks,
                                         w.L_s, w.col, w.A, w.B):
            return SINGULAR
        zoh.discretize(w.A, w.B, cst[F_PERIOD], w.Ad, w.Bd, w.disc)
        if not _riccati(w):
            return RICCATI_FAILED
        if not riccati.dare_gain(w.Ad, w.Bd, w.Rw, w.X, w.Kd, w.ric):
            return RICCATI_FAILED
        if cfg[C_CHECK_GAIN] == 1:
            w.constants[F_GAIN_ERROR] = _gain_error(w)
    for i in range(m):
        w.xe[i] = x[6 + i]
        w.xe[m + i] = x[n + 6 + i]
    vibration.feedback(w.Kd, w.xe, w.Q_ec)
    for i in range(m):
        w.Q[6 + i] = w.Q_er[i] + w.Q_ec[i]
    return RUNNING


@njit(cache=True)
def _log(w, k, x):
    n = x.shape[0] // 2
    m = n - 6
    Gi = w.G_inv
    for i in range(n):
        w.log_q[k, i] = x[i]
        w.log_qd[k, i] = x[n + i]
        f = 0.0
        fr = 0.0
        fd = 0.0
        fl = 0.0
        for j in range(6):
            fr += Gi[i, j] * w.Q_r[j]
        for j in range(m):
            fd += Gi[i, 6 + j] * w.Q_er[j]
            fl += Gi[i, 6 + j] * w.Q_ec[j]
        for j in range(n):
            f += Gi[i, j] * w.Q[j]
        w.log_F[k, i] = f
        w.log_F_rigid[k, i] = fr
        w.log_F_dist[k, i] = fd
        w.log_F_lqr[k, i] = fl
    o = w.log_out
    for i in range(3):
        o[k, i] = w.e[i]
        o[k, 3 + i] = w.ed[i]
        o[k, 6 + i] = w.y_t[i]
        o[k, 9 + i] = w.y_e[i]
        o[k, 12 + i] = w.V[i]
    o[k, 15] = w.u[0]
    o[k, 16] = w.u[1]
    o[k, 17] = w.status[2]
    o[k, 18] = w.constants[F_GAIN_ERROR]


@njit(cache=True)
def _check(w, x):
    """Index of the first state entry that is not finite or beyond the bound, or -1."""
    bound = w.constants[F_BOUND]
    for i in range(x.shape[0]):
        if not (abs(x[i]) <= bound):
            return i
    return -1


@njit(cache=True)
def _plant_period(kern, w, sample):
    """Advance the plant over one period from sample `sample`: RK4 substeps with the input held
    (discrete) or recomputed at every stage (continuous). Returns a status code."""
    x, xs, k = w.x, w.xs, w.kst
    t = sample * w.constants[F_PERIOD]
    m2 = x.shape[0]
    n = m2 // 2
    cfg = w.config
    steps = cfg[C_SUBSTEPS]
    dt = w.constants[F_PERIOD] / steps
    c = (0.0, 0.5, 0.5, 1.0)
    continuous = cfg[C_CONTINUOUS] == 1
    for j in range(steps):
        for s in range(4):
            for i in range(m2):
                xs[i] = x[i] if s == 0 else x[i] + c[s] * dt * k[s - 1, i]
            if continuous and (j > 0 or s > 0):
                # the controller at this stage, with the accelerations of the previous stage
                _sense_tips(w, xs)
                code = _control(kern, w, t + (j + c[s]) * dt, _add_noise(w, xs, sample), False, False)
                if code != RUNNING:
                    return code
            if not forward_dynamics(kern[0], kern[1], xs[:n], xs[n:], w.Q, w.p_plant, w.K_plant,
                                    w.M, w.h, w.L, w.qdd):
                return SINGULAR
            for i in range(n):
                k[s, i] = xs[n + i]
                k[s, n + i] = w.qdd[i]
        for i in range(m2):
            x[i] += dt / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    return RUNNING


@njit(cache=True)
def _sample_begin(kern, w, k):
    """Measure at sample k and compute the control (a Python law acts in between). Status code."""
    t = k * w.constants[F_PERIOD]
    if not _measure(kern, w, w.x, w.Q):
        return SINGULAR
    return _control(kern, w, t, _add_noise(w, w.x, k), True, k == 0)


@njit(cache=True)
def _sample_end(kern, w, k, n_samples):
    """Log sample k and advance the plant to k + 1. Status code (RUNNING to go on)."""
    _log(w, k, w.x)
    if k == n_samples:
        return FINISHED
    code = _plant_period(kern, w, k)
    bad = _check(w, w.x)
    w.status[2] = bad if bad >= 0 else w.status[2]
    if code != RUNNING:
        return code
    return DIVERGED if bad >= 0 else RUNNING


def _run_samples_impl(kern, w, k0, k1, n_samples):
    """Samples k0..k1-1 of the loop: measure, control, log, plant (compiled by _run_samples).

    On a failure the rows up to the failing sample are complete and w.x holds the
    state reached; w.status = [status, last sample logged, offending state index].
    """
    for k in range(k0, k1):
        code = _sample_begin(kern, w, k)
        if code != RUNNING:
            _log(w, k, w.x)
        else:
            code = _sample_end(kern, w, k, n_samples)
        if code != RUNNING:
            w.status[0] = code
            w.status[1] = k
            return code
    w.status[0] = RUNNING
    w.status[1] = k1
    return RUNNING


def _measure_impl(kern, w):
    """Measure at the current state w.x under the held input w.Q (the loop diagnosis' entry)."""
    return RUNNING if _measure(kern, w, w.x, w.Q) else SINGULAR


def _control_impl(kern, w, k, first):
    """The controller alone at sample k on the measurements in w (the loop diagnosis' entry)."""
    return _control(kern, w, k * w.constants[F_PERIOD], w.x, True, first)


def _sample_map_impl(kern, w, k, first):
    """One sample of the closed loop, (x_k, a_k) -> (x_k+1, a_k+1), in place (the loop
    diagnosis' entry). x is w.x; a the measured accelerations w.qdd[:6] and w.udd (under the
    input held before the sample). Control, the plant over the period, then the measurement at
    the new state under the new input. Nothing is logged. Status code."""
    n = w.x.shape[0] // 2
    _tip(w.tip1, w.tip2, w.x[6:n], w.u)
    _tip(w.tip1, w.tip2, w.x[n + 6:], w.ud)
    code = _control(kern, w, k * w.constants[F_PERIOD], w.x, True, first)
    if code != RUNNING:
        return code
    code = _plant_period(kern, w, k)
    if code != RUNNING:
        return code
    return RUNNING if _measure(kern, w, w.x, w.Q) else SINGULAR


# ---------------------------------------------------------------------------
# Python driver
# ---------------------------------------------------------------------------

def _zeros_workspace(model: Model, n_samples: int, law_params=None, plant: Model = None,
                     noise=None):
    N, n = model.n_modes, model.n
    m, nx = 2 * N, 4 * N
    z = np.zeros
    zi = lambda k: np.zeros(k, dtype=np.int64)  # noqa: E731
    rows = n_samples + 1
    plant = model if plant is None else plant
    return LoopWorkspace(
        config=zi(13), constants=z(9), p=np.ascontiguousarray(model.p), K=np.ascontiguousarray(model.K),
        p_plant=np.ascontiguousarray(plant.p), K_plant=np.ascontiguousarray(plant.K),
        noise=z((1, 2 * n + 2)) if noise is None else np.ascontiguousarray(noise), xm=z(2 * n),
        G_inv=z((n, n)) if model.G_inv is None else np.ascontiguousarray(model.G_inv),
        tip1=np.ascontiguousarray(model.arms[0].tip), tip2=np.ascontiguousarray(model.arms[1].tip),
        target=z((5, 3)), delta=z(3), change=z(3), prescribed=zi(3), free=zi(3),
        Qw=z((nx, nx)), Rw=z((m, m)),
        x=z(2 * n), Q=z(n), qdd=z(n), u=z(2), ud=z(2), udd=z(2),
        y_t=z(3), yd_t=z(3), ydd_t=z(3), y_e=z(3), Jdot_qd=z(3), e=z(3), ed=z(3), z=z(3), sgn=z(3), V=z(3),
        alpha=z(3), u_r=z(6), u_pre=z(3), s3=z(3), b3=z(3), piv3=zi(3),
        Q_r=z(6), Q_er=z(m), Q_ec=z(m), xe=z(nx), meas=z(controller.measurement_size(N)),
        law_params=z(max(len(law_params), 1)) if law_params is not None else z(1), col=z(max(m, 6)),
        M=z((n, n)), L=z((n, n)), h=z(n), kst=z((4, 2 * n)), xs=z(2 * n),
        J_r=z((3, 6)), J_u=z((3, 2)), A3=z((3, 3)), LU3=z((3, 3)),
        M_r=z((6, 6)), C_r=z((6, 6)), M_re=z((6, m)), M_er=z((m, 6)), C_re=z((6, m)),
        K_re=z((6, m)), C_er=z((m, 6)), M_e=z((m, m)), C_e=z((m, m)), K_e=z((m, m)),
        L_r=z((6, 6)), Y=z((6, m)), Ms=z((m, m)), Cs=z((m, m)), Ks=z((m, m)), L_s=z((m, m)),
        A=z((nx, nx)), B=z((nx, m)), Ad=z((nx, nx)), Bd=z((nx, m)), X=z((nx, nx)), Kd=z((m, nx)),
        X_ref=z((nx, nx)), Kd_ref=z((m, nx)),
        disc=zoh.DiscretizeWorkspace.allocate(nx, m), ric=riccati.RiccatiWorkspace.allocate(nx, m),
        status=zi(3),
        log_q=z((rows, n)), log_qd=z((rows, n)), log_F=z((rows, n)), log_F_rigid=z((rows, n)),
        log_F_dist=z((rows, n)), log_F_lqr=z((rows, n)), log_out=z((rows, 19)),
    )


def _example_workspace():
    from spacerobot.model.parameters import Parameters
    return _zeros_workspace(Model(Parameters(n_modes=1)), 1)


_COMPILED = {}


def _entry(name):
    """A loop entry point compiled with an explicit signature (cached for every N)."""
    if name not in _COMPILED:
        kern, ws = KERNEL_TUPLE, numba.typeof(_example_workspace())
        i8 = types.int64
        b1 = types.boolean
        table = {"run": (_run_samples_impl, types.int64(kern, ws, i8, i8, i8)),
                 "begin": (_sample_begin.py_func, types.int64(kern, ws, i8)),
                 "end": (_sample_end.py_func, types.int64(kern, ws, i8, i8)),
                 "measure": (_measure_impl, types.int64(kern, ws)),
                 "control": (_control_impl, types.int64(kern, ws, i8, b1)),
                 "map": (_sample_map_impl, types.int64(kern, ws, i8, b1))}
        f, sig = table[name]
        _COMPILED[name] = njit(sig, cache=True)(f)
    return _COMPILED[name]


@dataclass
class SimulationResult:
    """Outcome of a run, as ``scipy.integrate.solve_ivp`` reports one.

    Attributes
    ----------
    t : (K+1,) sample times [s]
    q, qd : (K+1, n) states at the samples
    F, F_rigid, F_disturbance, F_lqr : (K+1, n) real forces and their parts
    e, ed, y_t, y_e, V : (K+1, 3)
    u12, u23 : (K+1,) tip deflections [m]
    riccati_iterations : (K+1,) doublings of the Riccati solver per sample
    gain_error : (K+1,) relative gain error per sample (zero unless check_gain)
    final_state : (2n,) the last plant state [q; qd] (past the last row if the run diverged)
    status : int (0 finished, 1 diverged, 2 Riccati failure, 3 singular, 4 interrupted)
    message : str
    success : bool
    wall_time : float [s]; realtime_factor : simulated over wall time
    scenario : Scenario
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    F: np.ndarray
    F_rigid: np.ndarray
    F_disturbance: np.ndarray
    F_lqr: np.ndarray
    e: np.ndarray
    ed: np.ndarray
    y_t: np.ndarray
    y_e: np.ndarray
    V: np.ndarray
    u12: np.ndarray
    u23: np.ndarray
    riccati_iterations: np.ndarray
    gain_error: np.ndarray
    status: int
    message: str
    wall_time: float
    final_state: np.ndarray
    scenario: Scenario = field(repr=False)

    @property
    def success(self):
        return self.status == FINISHED

    @property
    def realtime_factor(self):
        return (self.t[-1] - self.t[0]) / self.wall_time if self.wall_time > 0 else math.inf

    def arrays(self):
        """The arrays saved in results.npz."""
        keys = ("t", "q", "qd", "F", "F_rigid", "F_disturbance", "F_lqr", "e", "ed", "y_t", "y_e",
                "V", "u12", "u23", "riccati_iterations", "final_state")
        return {k: getattr(self, k) for k in keys}


class Simulator:
    """A configured run of one scenario: model, workspace, compiled loop.

    Parameters
    ----------
    scenario : Scenario
    law : callable, optional
        A control law of one's own, ``law(t, meas, params, Q)`` writing the
        generalized forces Q (see ``spacerobot.control.controller``); it replaces the
        scenario's tracking and vibration control. A Numba-compiled law runs
        inside the compiled loop at full speed; a plain Python function is
        called once per sample from Python (discrete time only).
    law_params : array_like, optional
        The ``params`` vector handed to the law.
    check_gain : bool
        Also solve every sample's Riccati equation to full convergence and log
        the relative gain error of the solution the loop uses (``gain_error``).
    """

    def __init__(self, scenario: Scenario, law=None, law_params=None, check_gain=False):
        self.scenario = sc = scenario
        self.model = model = Model(sc.robot)
        if sc.vibration.law != "none" and model.G_inv is None:
            raise ParameterError(
                f"G is singular (condition {model.G_condition:.1e}) with the actuators of "
                f"N = {model.n_modes}: the real forces F = G^-1 Q are undefined; choose other "
                "actuator abscissae ([robot] actuators1, actuators2)")
        sim = sc.simulation
        self.n_samples = int(round(sim.duration / sim.period))
        law_params = None if law_params is None else np.ascontiguousarray(law_params, dtype=float)
        # model mismatch ([plant]) and sensor noise ([noise])
        self.plant = model if sc.plant.matches else Model(sc.plant.parameters(sc.robot))
        noise = sc.noise.draw(model.n_modes, self.n_samples + 1) if sc.noise.active else None
        self.w = w = _zeros_workspace(model, self.n_samples, law_params, self.plant, noise)
        if law_params is not None:
            w.law_params[:len(law_params)] = law_params
        self.python_law = None
        if law is None:
            compiled_law, code = controller.no_law, ORIGINAL if sc.tracking.law == "original" else MODIFIED
        elif controller.is_compiled(law):
            compiled_law, code = law, USER_COMPILED
        elif callable(law):
            if sim.continuous:
                raise ParameterError("a Python control law runs in discrete time only: "
                                     "compile it with numba.njit for --continuous")
            compiled_law, code, self.python_law = controller.no_law, USER_PYTHON, law
        else:
            raise TypeError(f"law = {law!r}: expected a function law(t, meas, params, Q)")
        N, n = model.n_modes, model.n
        tr, vb = sc.tracking, sc.vibration
        w.config[:] = [code, vibration.LAWS[vb.law],
                       1 if vb.modification == "full" else 0, 1 if sim.continuous else 0,
                       0 if tr.redundancy == "zero" else 1, sim.substeps, vb.riccati_max_iter,
                       1 if tr.tip_acceleration == "measured" else 0,
                       1 if vb.riccati == "warm" else 0, 0, 1 if check_gain else 0,
                       1 if noise is not None else 0, 0]
        w.constants[:] = [sim.period, tr.beta, tr.eps, tr.t_s, tr.bang_bang_time,
                          sim.divergence_bound, vb.riccati_tol, vb.newton_tol, 0.0]
        tg = sc.target
        w.target[:] = [tg.offset, tg.amplitude, tg.frequency, tg.phase, tg.rate]
        w.delta[:] = tr.delta
        w.change[:] = tr.bang_bang_change
        pre, free = tracking.index_arrays(tr.prescribed, RIGID_NAMES)
        w.prescribed[:] = pre
        w.free[:] = free
        qw = vb.q_weight
        w.Qw[:] = np.diag(np.concatenate([np.full(N, qw[0]), np.full(N, qw[1]),
                                          np.full(N, qw[2]), np.full(N, qw[3])]))
        w.Rw[:] = vb.r_weight * np.eye(2 * N)
        ini = sc.initial
        w.x[:6] = ini.q_r
        w.x[6:n] = ini.xi
        w.x[n:n + 6] = ini.qd_r
        w.x[n + 6:] = ini.xi_rate
        self.kernels = tuple(getattr(model.kernels, k) for k in LOOP_KERNELS) + (compiled_law,)
        self.k = 0
        self.status = RUNNING
        self.wall_time = 0.0

    def advance(self, samples):
        """Run up to `samples` more samples; returns the status code (RUNNING if not done)."""
        if self.status != RUNNING:
            return self.status
        k1 = min(self.k + samples, self.n_samples + 1)
        t = time.perf_counter()
        if self.python_law is None:
            code = _entry("run")(self.kernels, self.w, self.k, k1, self.n_samples)
        else:
            code = self._advance_python(k1)
        self.wall_time += time.perf_counter() - t
        self.k = int(self.w.status[1])
        self.status = int(code)
        return self.status

    def _advance_python(self, k1):
        """The loop with a Python law: compiled measurement and plant, the law in between."""
        w, kern, law = self.w, self.kernels, self.python_law
        begin, end = _entry("begin"), _entry("end")
        T = self.scenario.simulation.period
        for k in range(self.k, k1):
            code = begin(kern, w, k)
            if code == RUNNING:
                law(k * T, w.meas, w.law_params, w.Q)
                w.Q_r[:] = w.Q[:6]          # its parts, for the logs
                w.Q_ec[:] = w.Q[6:]
            if code == RUNNING:
                code = end(kern, w, k, self.n_samples)
            if code != RUNNING:
                w.status[0], w.status[1] = code, k
                return code
        w.status[0], w.status[1] = RUNNING, k1
        return RUNNING

    def interrupt(self):
        if self.status == RUNNING:
            self.status = INTERRUPTED

    def message(self):
        sc, w = self.scenario, self.w
        T = sc.simulation.period
        if self.status == FINISHED:
            return f"{STATUS[FINISHED]} (t = {self.n_samples * T:.3f} s)"
        t = self.k * T
        if self.status == DIVERGED:
            t = (self.k + 1) * T
            i = int(w.status[2])
            names = self.model.coordinates
            n = self.model.n
            name = names[i] if i < n else names[i - n] + "_d"
            value = float(w.x[i])
            return (f"{STATUS[DIVERGED]} at t = {t:.4f} s: {name} = {value:.6g} "
                    f"(bound {sc.simulation.divergence_bound!r})")
        if self.status == RICCATI_FAILED:
            return (f"{STATUS[RICCATI_FAILED]} at t = {t:.4f} s (after {int(w.status[2])} "
                    f"doublings, cap {sc.vibration.riccati_max_iter})")
        if self.status in STATUS:
            return f"{STATUS[self.status]} at t = {t:.4f} s"
        return f"running (t = {t:.4f} s)"

    def result(self):
        """The result so far (rows up to the last sample reached)."""
        w = self.w
        # finished or failed at sample k: rows 0..k are logged; running or
        # interrupted: k is the next sample to compute
        done = self.status not in (RUNNING, INTERRUPTED)
        rows = max(1, min(self.k + 1 if done else self.k, self.n_samples + 1))
        o = w.log_out[:rows]
        T = self.scenario.simulation.period
        return SimulationResult(
            t=np.arange(rows) * T, q=w.log_q[:rows].copy(), qd=w.log_qd[:rows].copy(),
            F=w.log_F[:rows].copy(), F_rigid=w.log_F_rigid[:rows].copy(),
            F_disturbance=w.log_F_dist[:rows].copy(), F_lqr=w.log_F_lqr[:rows].copy(),
            e=o[:, 0:3].copy(), ed=o[:, 3:6].copy(), y_t=o[:, 6:9].copy(), y_e=o[:, 9:12].copy(),
            V=o[:, 12:15].copy(), u12=o[:, 15].copy(), u23=o[:, 16].copy(),
            riccati_iterations=o[:, 17].copy(), gain_error=o[:, 18].copy(),
            status=self.status, message=self.message(), wall_time=self.wall_time,
            final_state=w.x.copy(), scenario=self.scenario)


def simulate(scenario: Scenario, chunk=250, progress=None, law=None, law_params=None,
             check_gain=False):
    """Run a scenario to its end (or until it fails) and return a SimulationResult.

    Parameters
    ----------
    scenario : Scenario
    chunk : int
        Samples per compiled call between progress reports.
    progress : callable(done_samples, total_samples) or None
    law, law_params : optional
        A control law of one's own and its parameters (see ``Simulator`` and
        ``spacerobot.control.controller``).

    Notes
    -----
    Ctrl-C stops the run between chunks; the result then has status 4
    (interrupted) and holds every sample computed so far.
    """
    sim = Simulator(scenario, law=law, law_params=law_params, check_gain=check_gain)
    total = sim.n_samples + 1
    try:
        while sim.advance(chunk) == RUNNING:
            if progress is not None:
                progress(sim.k, total)
    except KeyboardInterrupt:
        sim.interrupt()
    if progress is not None:
        progress(sim.k, total)
    return sim.result()
