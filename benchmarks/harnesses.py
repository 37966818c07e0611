"""Compiled harnesses: the loop's own functions, called `count` times inside one compiled
call, so that a figure is the function's cost and not Python's.

Part of ``python -m benchmarks.bench`` (``benchmarks/bench.py``).
"""

from __future__ import annotations

import warnings

import numba

from benchmarks.timing import f8, i8
from spacerobot.cache import njit
from spacerobot.control import riccati, tracking, vibration, zoh
from spacerobot.model.dynamics import (
    rk4_step,
)
from spacerobot.model.kernels import MAT, SIGNATURES, VEC
from spacerobot.simulation import bound, loop
from spacerobot.simulation.bound import LOOP_KERNELS_TYPE

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")

# ---------------------------------------------------------------------------
# compiled harnesses: the loop's own functions, called `count` times
# ---------------------------------------------------------------------------
# They compile through spacerobot.cache.njit: their on-disk cache sits in the folder keyed
# by the package's sources, so an edit of the code they call never leaves a stale harness.

SM, SH = SIGNATURES["mass_matrix"], SIGNATURES["velocity_term"]


@njit(f8(SIGNATURES["mass_matrix"], VEC, VEC, MAT, i8), cache=True)
def harness_vec_p_mat(f, a, p, out, count):
    """mass_matrix(q, p, M) or jacobian(q, p, J), `count` times."""
    s = 0.0
    for _ in range(count):
        f(a, p, out)
        s += out[0, 0]
    return s


@njit(f8(SH, VEC, VEC, VEC, VEC, i8), cache=True)
def harness_velocity(f, q, qd, p, h, count):
    s = 0.0
    for _ in range(count):
        f(q, qd, p, h)
        s += h[0]
    return s


@njit(
    f8(SIGNATURES["tracking_kinematics"], VEC, VEC, VEC, VEC, VEC, VEC, MAT, MAT, VEC, i8),
    cache=True,
)
def harness_tracking_kinematics(f, qr, qdr, u, ud, p, y, Jr, Ju, Jdq, count):
    s = 0.0
    for _ in range(count):
        f(qr, qdr, u, ud, p, y, Jr, Ju, Jdq)
        s += y[0]
    return s


@njit(f8(SIGNATURES["partition_rigid"], VEC, VEC, VEC, MAT, MAT, i8), cache=True)
def harness_partition_rigid(f, qr, qdr, p, Mr, Cr, count):
    s = 0.0
    for _ in range(count):
        f(qr, qdr, p, Mr, Cr)
        s += Mr[0, 0]
    return s


@njit(
    f8(SIGNATURES["partition_coupling"], VEC, VEC, VEC, VEC, MAT, MAT, MAT, MAT, MAT, i8),
    cache=True,
)
def harness_partition_coupling(f, qr, qdr, qddr, p, a, b, c, d, e, count):
    s = 0.0
    for _ in range(count):
        f(qr, qdr, qddr, p, a, b, c, d, e)
        s += a[0, 0]
    return s


@njit(f8(SIGNATURES["partition_elastic"], VEC, VEC, VEC, VEC, MAT, MAT, MAT, i8), cache=True)
def harness_partition_elastic(f, qr, qdr, qddr, p, a, b, c, count):
    s = 0.0
    for _ in range(count):
        f(qr, qdr, qddr, p, a, b, c)
        s += a[0, 0]
    return s


@njit(f8(SM, SH, VEC, VEC, VEC, VEC, MAT, f8, i8, MAT, VEC, MAT, VEC, MAT, VEC, i8), cache=True)
def harness_rk4(mass, vel, x0, x, Q, p, K, dt, steps, k, xs, M, h, L, qdd, count):
    """One sampling period of the plant (`steps` RK4 steps from x0 under Q), `count` times."""
    s = 0.0
    for _ in range(count):
        for i in range(x.shape[0]):
            x[i] = x0[i]
        for _j in range(steps):
            rk4_step(mass, vel, x, Q, p, K, dt, k, xs, M, h, L, qdd)
        s += x[0]
    return s


@njit(cache=True)
def harness_modified_law(tr, sgn, udd, beta, alpha, delta, pre, free, count):
    s = 0.0
    for _ in range(count):
        tracking.signs(tr.z, sgn)
        tracking.modified_law(tr, sgn, udd, beta, alpha, delta, pre, free)
        s += tr.u_r[0]
    return s


@njit(cache=True)
def harness_system_matrices(law, full, M_r, vb, qdd_star, qd_r, Q_er, count):
    """The vibration system (4.39) and the disturbance rejection (4.50), `count` times."""
    s = 0.0
    for _ in range(count):
        vibration.system_matrices(law, full, M_r, vb)
        vibration.disturbance_rejection(vb.M_er, vb.C_er, qdd_star, qd_r, Q_er)
        s += vb.A[-1, 0]
    return s


@njit(cache=True)
def harness_discretize(A, B, T, Ad, Bd, disc, count):
    s = 0.0
    for _ in range(count):
        zoh.discretize(A, B, T, Ad, Bd, disc)
        s += Ad[0, 0]
    return s


@njit(cache=True)
def harness_newton_warm(Ad, Bd, Q, R, X, X_prev, ric, tol, max_steps, stein_tol, max_iter, count):
    """The loop's warm start: Newton-Hewer steps from the previous sample's X, `count` times.

    Returns (steps, Stein doublings) of the last call.
    """
    steps, stein = 0, 0
    for _ in range(count):
        n, m = X.shape
        for i in range(n):
            for j in range(m):
                X[i, j] = X_prev[i, j]
        _, steps, stein, _ = riccati.newton_dare(
            Ad, Bd, Q, R, X, ric, tol, max_steps, stein_tol, max_iter
        )
    return steps, stein


@njit(cache=True)
def harness_sda(Ad, Bd, Q, R, X, ric, tol, max_iter, refine, count):
    """SDA from scratch, then `refine` Newton steps (the loop's cold start), `count` times.

    Returns (doublings, Stein doublings of the refinement) of the last call.
    """
    it, stein = 0, 0
    for _ in range(count):
        _, it, _ = riccati.sda(Ad, Bd, Q, R, X, ric, tol, max_iter)
        if refine > 0:
            _, _, stein, _ = riccati.newton_dare(Ad, Bd, Q, R, X, ric, tol, refine, tol, max_iter)
    return it, stein


@njit(cache=True)
def harness_gain(Ad, Bd, R, X, Kd, ric, count):
    s = 0.0
    for _ in range(count):
        riccati.dare_gain(Ad, Bd, R, X, Kd, ric)
        s += Kd[0, 0]
    return s


def harness_control_impl(kern, h, lc, x, Q_prev, warm, have_older, t, count):
    """Measurement and controller of one sample (the loop's measure and control), `count`
    times, each from the loop's warm starts at that sample: warm = (4, nx, nx) stack of
    X, X_older and their Ad's (``Sample.warm``)."""
    w = h.w
    s = 0.0
    st = w.state
    nx = warm.shape[1]
    for _ in range(count):
        for i in range(nx):
            for j in range(nx):
                st.X[i, j] = warm[0, i, j]
                st.X_older[i, j] = warm[1, i, j]
                st.Ad_of_X[i, j] = warm[2, i, j]
                st.Ad_of_X_older[i, j] = warm[3, i, j]
        st.have_X[0] = 1
        st.have_X_older[0] = have_older
        loop.measure(kern, h, x, Q_prev)
        code = lc.control(kern, h, lc.gain, t, x, True, False)
        s += w.state.Q[0] + code
    return s


LAZY = {}


def harness_control(h):
    """harness_control_impl compiled with an explicit signature (cached on disk, every N)."""
    if "control" not in LAZY:
        warm = numba.types.float64[:, :, ::1]
        lc = bound.loop_control_type(numba.typeof(h))
        sig = f8(LOOP_KERNELS_TYPE, numba.typeof(h), lc, VEC, VEC, warm, i8, f8, i8)
        LAZY["control"] = njit(sig, cache=True)(harness_control_impl)
    return LAZY["control"]
