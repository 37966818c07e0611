"""The compiled closed loop: measure, control, log and advance the plant, sample by sample.

Every function here runs in compiled code on the parts of one
``LoopWorkspace`` (``spacerobot.simulation.workspace``) and allocates
nothing. ``kern`` is a :class:`~spacerobot.simulation.bound.LoopKernels`: the
kernels of one N and the law of one's own (a no-op unless the run has one) as
Numba first-class functions, bound once, so one cached compilation serves every
N and entering the loop from Python costs about a microsecond.

The entry points compiled for Python (:func:`entry`) are ``run`` (samples
k0..k1-1), ``begin`` and ``end`` (one sample around a Python law) and, for the
loop diagnosis, ``measure``, ``control`` and ``map`` (one sample of plant and
controller without logging).
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
from numba import types

from spacerobot.cache import Entry, njit
from spacerobot.codes import Redundancy, SamplePart, Status, TrackingLaw
from spacerobot.control import controller, riccati, tracking, vibration, zoh
from spacerobot.model.dynamics import RK4_NODES, forward_dynamics, rk4_combine, rk4_stage_state
from spacerobot.model.linalg import COUNTS, NO, YES
from spacerobot.simulation import bound
from spacerobot.simulation.bound import LOOP_KERNELS_TYPE
from spacerobot.simulation.workspace import TargetRow

__all__ = [
    "entry",
    "RUNNING",
    "FINISHED",
    "DIVERGED",
    "RICCATI_FAILED",
    "SINGULAR",
    "INTERRUPTED",
]

# the codes as plain integers for compiled code (spacerobot.codes names them)
RUNNING = int(Status.RUNNING)
FINISHED = int(Status.FINISHED)
DIVERGED = int(Status.DIVERGED)
RICCATI_FAILED = int(Status.RICCATI_FAILED)
SINGULAR = int(Status.SINGULAR)
INTERRUPTED = int(Status.INTERRUPTED)
ORIGINAL = int(TrackingLaw.ORIGINAL)
MODIFIED = int(TrackingLaw.MODIFIED)
USER_COMPILED = int(TrackingLaw.USER_COMPILED)
USER_PYTHON = int(TrackingLaw.USER_PYTHON)
USER_COMPILED_INPUTS = int(TrackingLaw.USER_COMPILED_INPUTS)
ZERO = int(Redundancy.ZERO)
BANG_BANG = int(Redundancy.BANG_BANG)
WHOLE = int(SamplePart.WHOLE)
BEGIN = int(SamplePart.BEGIN)
END = int(SamplePart.END)
#: Cap on the warm start's Newton steps before the loop solves the sample's DARE from scratch.
#: From a stabilising start Newton-Hewer converges; SDA and one Newton step cost about as
#: much as eight steps (N = 5: 210 us against about 30 us a step). With a cap of 4 instead,
#: 1696 of the 5000 samples of unknown-case2 went to SDA; with 8, 696.
WARM_NEWTON_STEPS = 8


# ---------------------------------------------------------------------------
# measurement
# ---------------------------------------------------------------------------


# the rows of ModelConstants.target (workspace.TargetRow), as the ints compiled code indexes by
_OFFSET = int(TargetRow.OFFSET)
_AMPLITUDE = int(TargetRow.AMPLITUDE)
_FREQUENCY = int(TargetRow.FREQUENCY)
_PHASE = int(TargetRow.PHASE)
_RATE = int(TargetRow.RATE)


@njit(cache=True)
def target_motion(model, t, tr):
    """y_t, yd_t, ydd_t of Eq. (4.57) at t, into the tracking buffers."""
    tg = model.target
    for i in range(3):
        arg = tg[_FREQUENCY, i] * t + tg[_PHASE, i]
        a, om = tg[_AMPLITUDE, i], tg[_FREQUENCY, i]
        tr.y_t[i] = tg[_OFFSET, i] + a * math.sin(arg) + tg[_RATE, i] * t
        tr.yd_t[i] = a * om * math.cos(arg) + tg[_RATE, i]
        tr.ydd_t[i] = -a * om * om * math.sin(arg)


@njit(cache=True)
def tip_values(md, v, out):
    """[Phi_1(L1) . v_1, Phi_2(L2) . v_2, ...] for the elastic part v = [v_1; v_2; ...] (Eq. 2.9).

    One entry per flexible link; link k's tip values are ``md.tips[md.tip_start[k]:...[k + 1]]``.
    """
    for f in range(out.shape[0]):
        a = 0.0
        for j in range(md.tip_start[f], md.tip_start[f + 1]):
            a += md.tips[j] * v[j]
        out[f] = a


@njit(cache=True)
def sense_tips(h, x):
    """Tip deflections u12, u23 and their rates at x, accelerations from qdd (Eq. 2.9)."""
    w = h.w
    n = x.shape[0] // 2
    md, ms = w.model, w.measurement
    nr = md.n_rigid[0]
    tip_values(md, x[nr:n], ms.u)
    tip_values(md, x[n + nr :], ms.ud)
    tip_values(md, ms.qdd[nr:], ms.udd)
    if not w.settings.tip_acceleration:
        for f in range(ms.udd.shape[0]):
            ms.udd[f] = 0.0


@njit(cache=True)
def measure(kern, h, x, Q):
    """The plant's accelerations at x under Q, and the tip deflections, rates, accelerations."""
    w = h.w
    n = x.shape[0] // 2
    ib, pl = w.integrator, w.plant
    ok = forward_dynamics(
        kern.mass_matrix,
        kern.velocity_term,
        x[:n],
        x[n:],
        Q,
        pl.p,
        pl.K,
        ib.M,
        ib.h,
        ib.L,
        w.measurement.qdd,
    )
    sense_tips(h, x)
    return ok


@njit(cache=True)
def seen_state(h, x, k):
    """The state the controller sees at sample k: x itself, or x with that sample's noise and
    the sensor offsets added, or, while the sensors are stuck, the last state seen before
    (the tip deflections, rates and accelerations made to match)."""
    w = h.w
    st = w.settings
    if not (st.noise or st.bias or st.stuck_samples > 0):
        return x
    ms, noise, fd = w.measurement, w.plant.noise, w.faults
    m2 = x.shape[0]
    n = m2 // 2
    nr = w.model.n_rigid[0]
    nf = ms.udd.shape[0]
    stuck = st.stuck_start <= k < st.stuck_start + st.stuck_samples and k > 0
    if stuck:
        for i in range(m2):
            ms.xm[i] = fd.last_xm[i]
        tip_values(w.model, ms.xm[nr:n], ms.u)
        tip_values(w.model, ms.xm[n + nr :], ms.ud)
        for f in range(nf):
            ms.udd[f] = fd.last_udd[f]
        return ms.xm
    for i in range(m2):
        ms.xm[i] = x[i]
    if st.noise:
        for i in range(m2):
            ms.xm[i] += noise[k, i]
    if st.bias:
        for i in range(m2):
            ms.xm[i] += fd.bias[i]
    sense_tips(h, ms.xm)
    if st.noise:
        for f in range(nf):
            ms.udd[f] += noise[k, m2 + f]
    if st.bias:
        for f in range(nf):
            ms.udd[f] += fd.bias[m2 + f]
    for i in range(m2):
        fd.last_xm[i] = ms.xm[i]
    for f in range(nf):
        fd.last_udd[f] = ms.udd[f]
    return ms.xm


@njit(cache=True)
def apply_faults(h, k, sample_start):
    """The input that reaches the plant: state.Q becomes G F_applied, where F_applied is the
    controller's real forces F = G^-1 Q after the faults of ``[faults]`` at sample k (an
    overrun's delay and skip only at a sample's start, ``sample_start``)."""
    w = h.w
    st = w.settings
    if not st.faults:
        return
    fd, Q, Gi = w.faults, w.state.Q, w.model.G_inv
    n = Q.shape[0]
    F, out = fd.F_command, fd.F_applied
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Gi[i, j] * Q[j]
        F[i] = s
    if sample_start and st.delay > 0:
        slot = k % (st.delay + 1)
        for i in range(n):
            fd.queue[slot, i] = F[i]
        if k >= st.delay:
            src = (k - st.delay) % (st.delay + 1)
            for i in range(n):
                F[i] = fd.queue[src, i]
        else:
            for i in range(n):
                F[i] = 0.0
    if sample_start and st.skip_every > 0 and k > 0 and k % st.skip_every == 0:
        for i in range(n):
            F[i] = out[i]  # this sample's new input is lost: the previous one stays
    for i in range(n):
        lim = fd.limits[i]
        F[i] = min(max(F[i], -lim), lim)
    c = st.failed_channel
    if c >= 0:
        if k >= st.failure_sample:
            F[c] = fd.held[0] if st.failure_hold else 0.0
        elif sample_start:
            fd.held[0] = F[c]
    G = fd.G
    for i in range(n):
        out[i] = F[i]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += G[i, j] * F[j]
        Q[i] = s


# ---------------------------------------------------------------------------
# the controller
# ---------------------------------------------------------------------------


def scipy_dare(Ad, Bd, Q, R, X):
    """X of the DARE (4.47) by scipy's QZ method, in place; False if it fails (Python).

    Three scalings of the problem are tried in turn, each leaving X unchanged:
    none; the state by D from ``scipy.linalg.matrix_balance(Ad)`` (no
    permutation), x = D z; and that with the inputs scaled too, u = E v with
    e_j = ||(D^-1 Bd)_j||_1^-1/2. Scaled, the DARE is that of D^-1 Ad D,
    D^-1 Bd E, D Q D and E R E, with the solution D X D. At N = 7 and 8 the
    elastic system is badly scaled (cond Bd about 6e8: the nearly dependent
    quasi-comparison functions) and scipy fails at some samples on one
    scaling ("too far from generalized Schur form") and solves another.
    """
    import scipy.linalg

    nx, nu = Bd.shape
    try:
        _, (d, _) = scipy.linalg.matrix_balance(Ad, permute=False, separate=True)
    except (ValueError, np.linalg.LinAlgError):
        d = np.ones(nx)
    e = 1.0 / np.sqrt(np.maximum(np.abs(Bd / d[:, None]).sum(axis=0), 1e-300))
    for dz, ez in ((np.ones(nx), np.ones(nu)), (d, np.ones(nu)), (d, e)):
        try:
            sol = scipy.linalg.solve_discrete_are(
                Ad / dz[:, None] * dz[None, :],
                Bd / dz[:, None] * ez[None, :],
                Q * dz[:, None] * dz[None, :],
                R * ez[:, None] * ez[None, :],
            )
        except (ValueError, np.linalg.LinAlgError):
            continue
        sol = sol / dz[:, None] / dz[None, :]
        if np.all(np.isfinite(sol)):
            X[:, :] = 0.5 * (sol + sol.T)
            return True
    return False


@njit(cache=True)
def scipy_fallback(Ad, Bd, Q, R, X):
    """scipy_dare from compiled code (object mode: milliseconds, only where the compiled
    solvers failed)."""
    with numba.objmode(ok="boolean"):
        ok = scipy_dare(Ad, Bd, Q, R, X)
    return ok


@njit(cache=True, inline="always")
def solve_riccati(h):
    """Solve the DARE (4.47) for state.X at this sample. False if it failed.

    ``riccati.warm_dare``: Newton-Hewer steps from the last sample's solution or the one
    before's (once the sliding-mode tracking law chatters, u_r, and with it K_e and K_re of
    the full modification, Eq. 4.54c, alternates between two branches from sample to
    sample: the last sample's gain is then often not stabilising for this one, while the
    one before's is close), or from scratch (first sample, a failed warm start, or
    ``riccati = "sda"``). Where both fail, scipy's QZ method (``riccati_fallback``, counted
    in the report and the logs) before the sample is declared failed.

    Afterwards state.X is this sample's solution and state.X_older the last sample's.
    """
    w = h.w
    st, rb, md, state = w.settings, w.riccati, w.model, w.state
    steps = COUNTS[WARM_NEWTON_STEPS]  # a runtime value (linalg.COUNTS)
    ok = riccati.warm_dare(
        rb.Ad, rb.Bd, md.Qw, md.Rw, state.X, state.X_older, state.Ad_of_X,
        state.Ad_of_X_older, rb.X_swap, state.have_X, state.have_X_older, state.cold_start,
        w.report.riccati_iterations, rb.ric, st.warm_start, st.newton_tol, steps,
        st.riccati_tol, st.riccati_max_iter, st.residual_tol,
    )  # fmt: skip
    if not ok:
        if not (st.riccati_fallback and scipy_fallback(rb.Ad, rb.Bd, md.Qw, md.Rw, state.X)):
            return False
        w.report.riccati_fallbacks[0] += 1
        state.fallback[0] = 1
    state.have_X[0] = 1
    return True


@njit(cache=True, inline="always")
def gain_error(h):
    """The applied gain against a fully converged one (``riccati.gain_error``)."""
    w = h.w
    st, rb, md = w.settings, w.riccati, w.model
    return riccati.gain_error(
        rb.Ad, rb.Bd, md.Qw, md.Rw, rb.X_ref, rb.Kd, rb.Kd_ref, rb.ric, st.riccati_tol,
        st.riccati_max_iter,
    )  # fmt: skip


def update_gain(h):
    """The LQR gain of this sample (state.X and riccati.Kd) from the partitions in the
    workspace: the elastic system (Eqs. 4.44-4.46 or 4.52-4.54), held over a period (ZOH),
    its DARE (4.47) and gain (4.48). Returns a status code.

    Compiled on its own (:data:`GAIN`) and called by the controller through the function
    pointer of a ``bound.LoopControl`` (``ctl.gain``).
    """
    w = h.w
    st, md, tr, vb, rb = w.settings, w.model, w.tracking, w.vibration, w.riccati
    if not vibration.system_matrices(st.vibration, st.full_modification, tr.M_r, vb):
        return SINGULAR
    zoh.discretize(vb.A, vb.B, st.period, rb.Ad, rb.Bd, rb.disc)
    if not solve_riccati(h):
        return RICCATI_FAILED
    if not riccati.dare_gain(rb.Ad, rb.Bd, md.Rw, w.state.X, rb.Kd, rb.ric):
        return RICCATI_FAILED
    if st.check_gain:
        w.state.gain_error[0] = gain_error(h)
    return RUNNING


def control(kern, h, gain, t, x, update_gain, first):
    """Generalized forces Q (into state.Q) from the measurements at state x and time t.

    Returns a status code (RUNNING when all went well). Compiled on its own
    (:data:`CONTROL`) and called by the loop through the function pointer of a
    ``bound.LoopControl`` (``ctl.control``); it updates the gain through another
    (``gain``, :func:`update_gain`).
    """
    w = h.w
    n = x.shape[0] // 2
    st, md, tr, vb, rb, ms = w.settings, w.model, w.tracking, w.vibration, w.riccati, w.measurement
    nr = md.n_rigid[0]
    m = n - nr
    state = w.state
    Q = state.Q
    q_r, qd_r = x[:nr], x[n : n + nr]
    target_motion(md, t, tr)
    kern.tracking_kinematics(q_r, qd_r, ms.u, ms.ud, md.p, tr.y_e, tr.J_r, tr.J_u, tr.Jdot_qd)
    tracking.tracking_errors(
        tr.y_t, tr.yd_t, tr.y_e, tr.J_r, tr.J_u, qd_r, ms.ud, st.beta, tr.e, tr.ed, tr.z
    )
    alpha = state.alpha
    if first:
        # decay rates alpha = ln(V0 / eps) / t_s (Eq. 4.3), from the initial errors
        Vt = 0.0
        for i in range(3):
            Vi = 0.5 * tr.z[i] * tr.z[i]
            Vt += Vi
            alpha[i] = max(math.log(Vi / st.eps), 0.0) / st.t_s if Vi > 0.0 else 0.0
        if st.tracking == ORIGINAL:
            alpha[0] = max(math.log(Vt / st.eps), 0.0) / st.t_s if Vt > 0.0 else 0.0
    if st.tracking >= USER_COMPILED:
        controller.fill_measurements(x, nr, ms.u, ms.ud, ms.udd, tr.y_t, tr.yd_t, tr.ydd_t, ms.meas)
        if st.tracking == USER_COMPILED or st.tracking == USER_COMPILED_INPUTS:
            kern.law(t, ms.meas, tr.law_params, Q)
            if st.tracking == USER_COMPILED_INPUTS:  # it wrote u = F: Q = G F (Eq. 2.80)
                F, G = w.faults.F_command, w.faults.G
                for i in range(n):
                    F[i] = Q[i]
                for i in range(n):
                    s = 0.0
                    for j in range(n):
                        s += G[i, j] * F[j]
                    Q[i] = s
        # (a Python law has written Q already, see Simulator._advance_python)
        for i in range(nr):
            tr.Q_r[i] = Q[i]
        for i in range(m):
            vb.Q_er[i] = 0.0
            vb.Q_ec[i] = Q[nr + i]
        return RUNNING
    kern.partition_rigid(q_r, qd_r, md.p, tr.M_r, tr.C_r)
    if st.tracking == ORIGINAL:
        tr.V[0] = tracking.original_law(
            tr.z, tr.ed, tr.ydd_t, tr.Jdot_qd, tr.J_r, st.beta, alpha[0], tr.u_r
        )
        tr.V[1] = 0.0
        tr.V[2] = 0.0
    else:
        tracking.prescribed_acceleration(t, st.redundancy, st.bang_bang_time, md.change, tr.u_pre)
        if not st.freeze_sgn:
            tracking.signs(tr.z, state.sgn)
        if not tracking.modified_law(
            tr, state.sgn, ms.udd, st.beta, alpha, md.delta, md.prescribed, md.free
        ):
            return SINGULAR
    # Q_r = M_r u_r + C_r qd_r (Eqs. 4.4, 4.17)
    for i in range(nr):
        s = 0.0
        for j in range(nr):
            s += tr.M_r[i, j] * tr.u_r[j] + tr.C_r[i, j] * qd_r[j]
        tr.Q_r[i] = s
        Q[i] = s
    law = st.vibration
    if law == vibration.NONE:
        for i in range(m):
            vb.Q_er[i] = 0.0
            vb.Q_ec[i] = 0.0
            Q[nr + i] = 0.0
        return RUNNING
    # qdd*: measured rigid acceleration (naive, Eq. 4.43) or commanded u_r (modified, Eq. 4.50)
    qdd_star = ms.qdd[:nr] if law == vibration.NAIVE else tr.u_r
    kern.partition_coupling(q_r, qd_r, qdd_star, md.p, vb.M_re, vb.M_er, vb.C_re, vb.K_re, vb.C_er)
    vibration.disturbance_rejection(vb.M_er, vb.C_er, qdd_star, qd_r, vb.Q_er)
    if update_gain:
        kern.partition_elastic(q_r, qd_r, qdd_star, md.p, vb.M_e, vb.C_e, vb.K_e)
        code = gain(h)
        if code != RUNNING:
            return code
    for i in range(m):
        vb.xe[i] = x[nr + i]
        vb.xe[m + i] = x[n + nr + i]
    vibration.feedback(rb.Kd, vb.xe, vb.Q_ec)
    for i in range(m):
        Q[nr + i] = vb.Q_er[i] + vb.Q_ec[i]
    return RUNNING


# ---------------------------------------------------------------------------
# logs, checks, the plant
# ---------------------------------------------------------------------------


@njit(cache=True)
def log_sample(h, k, x):
    """Row k of the logs: the state, the real forces and their parts, errors, deflections."""
    w = h.w
    n = x.shape[0] // 2
    nr = w.model.n_rigid[0]
    m = n - nr
    Gi = w.model.G_inv
    lg, tr, vb, ms = w.logs, w.tracking, w.vibration, w.measurement
    Q = w.state.Q
    for i in range(n):
        lg.q[k, i] = x[i]
        lg.qd[k, i] = x[n + i]
        f = 0.0
        fr = 0.0
        fd = 0.0
        fl = 0.0
        for j in range(nr):
            fr += Gi[i, j] * tr.Q_r[j]
        for j in range(m):
            fd += Gi[i, nr + j] * vb.Q_er[j]
            fl += Gi[i, nr + j] * vb.Q_ec[j]
        for j in range(n):
            f += Gi[i, j] * Q[j]
        lg.F[k, i] = f
        lg.F_rigid[k, i] = fr
        lg.F_disturbance[k, i] = fd
        lg.F_lqr[k, i] = fl
    for i in range(3):
        lg.e[k, i] = tr.e[i]
        lg.ed[k, i] = tr.ed[i]
        lg.y_t[k, i] = tr.y_t[i]
        lg.y_e[k, i] = tr.y_e[i]
        lg.V[k, i] = tr.V[i]
    for f in range(ms.u.shape[0]):
        lg.tips[k, f] = ms.u[f]
    lg.riccati_iterations[k] = w.report.riccati_iterations[0]
    lg.gain_error[k] = w.state.gain_error[0]
    lg.riccati_fallback[k] = w.state.fallback[0]
    w.state.fallback[0] = 0
    lg.riccati_cold_start[k] = w.state.cold_start[0]
    w.state.cold_start[0] = 0


@njit(cache=True)
def first_bad_entry(h, x):
    """Index of the first state entry that is not finite or beyond the bound, or -1."""
    w = h.w
    bound = w.settings.divergence_bound
    for i in range(x.shape[0]):
        if not (abs(x[i]) <= bound):
            return i
    return -1


# plant_period, sample_begin and sample_end have one caller each in the loop: inlined at Numba's
# level, they are not compiled (and their callees linked and optimised again) as libraries of
# their own, which took 9 s off a cold start
@njit(cache=True, inline="always")
def plant_period(kern, h, ctl, sample):
    """Advance the plant over one period from sample `sample`: RK4 substeps with the input held
    (discrete) or recomputed at every stage (continuous). Returns a status code."""
    w = h.w
    st, ib, pl, ms = w.settings, w.integrator, w.plant, w.measurement
    x, xs, k = w.state.x, ib.xs, ib.k
    Q = w.state.Q
    t = sample * st.period
    n = x.shape[0] // 2
    dt = st.period / st.substeps
    for j in range(st.substeps):
        for s in range(4):
            rk4_stage_state(x, k, s, dt, xs)
            if st.continuous and (j > 0 or s > 0):
                # the controller at this stage, with the accelerations of the previous stage
                sense_tips(h, xs)
                stage_t = t + (j + RK4_NODES[s]) * dt
                code = ctl.control(
                    kern, h, ctl.gain, stage_t, seen_state(h, xs, sample), NO[0], NO[0]
                )
                if code != RUNNING:
                    return code
                apply_faults(h, sample, NO[0])
            if not forward_dynamics(
                kern.mass_matrix,
                kern.velocity_term,
                xs[:n],
                xs[n:],
                Q,
                pl.p,
                pl.K,
                ib.M,
                ib.h,
                ib.L,
                ms.qdd,
            ):
                return SINGULAR
            for i in range(n):
                k[s, i] = xs[n + i]
                k[s, n + i] = ms.qdd[i]
        rk4_combine(x, k, dt)
    return RUNNING


# ---------------------------------------------------------------------------
# samples
# ---------------------------------------------------------------------------


@njit(cache=True, inline="always")
def sample_begin(kern, h, ctl, k):
    """Measure at sample k and compute the control (a Python law acts in between). Status code."""
    w = h.w
    x = w.state.x
    if not measure(kern, h, x, w.state.Q):
        return SINGULAR
    return ctl.control(
        kern, h, ctl.gain, k * w.settings.period, seen_state(h, x, k), YES[0], k == 0
    )


@njit(cache=True, inline="always")
def sample_end(kern, h, ctl, k, n_samples):
    """Apply the faults, log sample k and advance the plant to k + 1. Status code."""
    w = h.w
    apply_faults(h, k, YES[0])
    log_sample(h, k, w.state.x)
    if k == n_samples:
        return FINISHED
    code = plant_period(kern, h, ctl, k)
    bad = first_bad_entry(h, w.state.x)
    w.report.state_index[0] = bad
    if code != RUNNING:
        return code
    return DIVERGED if bad >= 0 else RUNNING


def _advance(kern, h, ctl, k0, k1, n_samples, part):
    """Samples k0..k1-1 of the loop: measure, control, log, plant; or half of sample k0.

    With ``part = WHOLE`` the samples run whole. A run whose law is a Python function
    splits each sample at the law: ``BEGIN`` measures and controls sample k0 and
    returns, the law writes Q, and ``END`` applies the faults, logs sample k0 and
    advances the plant. One entry serves both kinds of run, so that the loop's code
    is compiled once.

    On a failure of whole samples the rows up to the failing sample are complete and
    state.x holds the state reached; the report holds the status, the last sample
    logged and the offending state entry. ``BEGIN`` and ``END`` return their status
    and leave the report to the caller.
    """
    w = h.w
    rep = w.report
    for k in range(k0, k1):
        code = RUNNING
        if part != END:
            code = sample_begin(kern, h, ctl, k)
            if part == BEGIN:
                return code
            if code != RUNNING:
                log_sample(h, k, w.state.x)
        if code == RUNNING:
            code = sample_end(kern, h, ctl, k, n_samples)
            if part == END:
                return code
        if code != RUNNING:
            rep.status[0] = code
            rep.sample[0] = k
            return code
    rep.status[0] = RUNNING
    rep.sample[0] = k1
    return RUNNING


def _measure_only(kern, h):
    """Measure at the current state under the held input (the loop diagnosis' entry)."""
    w = h.w
    return RUNNING if measure(kern, h, w.state.x, w.state.Q) else SINGULAR


def _control_only(kern, h, ctl, k, first):
    """The controller alone at sample k on the measurements in w (the loop diagnosis' entry)."""
    w = h.w
    return ctl.control(kern, h, ctl.gain, k * w.settings.period, w.state.x, YES[0], first)


def _sample_map(kern, h, ctl, k, first):
    """One sample of the closed loop, (x_k, a_k) -> (x_k+1, a_k+1), in place (the loop
    diagnosis' entry). x is state.x; a the measured accelerations qdd[:n_r] and udd (under the
    input held before the sample). Control, the plant over the period, then the measurement at
    the new state under the new input. Nothing is logged. Status code."""
    w = h.w
    x = w.state.x
    n = x.shape[0] // 2
    md, ms = w.model, w.measurement
    nr = md.n_rigid[0]
    tip_values(md, x[nr:n], ms.u)
    tip_values(md, x[n + nr :], ms.ud)
    code = ctl.control(kern, h, ctl.gain, k * w.settings.period, x, YES[0], first)
    if code != RUNNING:
        return code
    apply_faults(h, k, YES[0])
    code = plant_period(kern, h, ctl, k)
    if code != RUNNING:
        return code
    return RUNNING if measure(kern, h, x, w.state.Q) else SINGULAR


@functools.cache
def smallest_workspace():
    """A LoopWorkspace of one sample on the dissertation's robot with N = 1: its type is
    every run's."""
    from spacerobot.model.kinds import build_model
    from spacerobot.simulation.workspace import Settings, allocate

    return allocate(Settings.zero(), build_model(1), 1)


def held_type():
    """The Numba type of every HeldWorkspace (one for every N and every run)."""
    return bound.held_type(numba.typeof(smallest_workspace()))


def _signature(*extra, ctl=True):
    """The signature of a loop entry: int64(LoopKernels, HeldWorkspace[, LoopControl], *extra)."""

    def signature():
        held = held_type()
        control = (bound.loop_control_type(held),) if ctl else ()
        return types.int64(LOOP_KERNELS_TYPE, held, *control, *extra)

    return signature


_I8, _B1 = types.int64, types.boolean
#: The controller, compiled on its own with the signature of ``bound.control_type``.
CONTROL = Entry(control, lambda: bound.control_type(held_type()).signature)
#: Its gain update, compiled on its own with the signature of ``bound.gain_type``.
GAIN = Entry(update_gain, lambda: bound.gain_type(held_type()).signature)
#: The loop's entry points, compiled on first use with explicit signatures (cached for
#: every N); see :func:`entry`.
ENTRIES = {
    "run": Entry(_advance, _signature(_I8, _I8, _I8, _I8)),
    "measure": Entry(_measure_only, _signature(ctl=False)),
    "control": Entry(_control_only, _signature(_I8, _B1)),
    "map": Entry(_sample_map, _signature(_I8, _B1)),
}


def entry(name):
    """A loop entry point, compiled with an explicit signature (cached for every N).

    ``run(kern, h, ctl, k0, k1, n_samples, part)`` is the loop of every simulation
    (``part`` a ``codes.SamplePart``: whole samples, or the halves around a Python
    law); the loop diagnosis adds ``measure(kern, h)``, ``control(kern, h, ctl, k,
    first)`` and ``map(kern, h, ctl, k, first)``. Each returns a status code.
    ``kern`` is a LoopKernels (``bound.bind``), ``h`` the HeldWorkspace of the run's
    LoopWorkspace (``bound.hold``), ``ctl`` the controller (:func:`loop_control`):
    with all bound once, entering costs about a microsecond.
    """
    return ENTRIES[name].dispatcher


def loop_control():
    """The compiled controller bound for the loop (a ``bound.LoopControl``), once a process."""
    return bound.bind_control(CONTROL.dispatcher, GAIN.dispatcher, held_type())
