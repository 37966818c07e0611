"""The closed loop of ``spacerobot.simulation`` written plainly: the baseline of the benchmark.

Every element is the straightforward version of what the compiled simulator
does, so that both can be compared in accuracy and in speed
(``python -m benchmarks.bench``):

- the model is ``sympy.lambdify`` (numpy backend, ``cse=True``) of the same
  SymPy expressions the generated kernels are printed from (``derive``):
  M(q), h = C(q, qd) qd, K, G, the tracking kinematics (4.12)-(4.16) and the
  direct-partitioning matrices (Appendix C);
- the plant, Eq. (2.19), is integrated between samples by
  ``scipy.integrate.solve_ivp`` (DOP853 by default, rtol 1e-10, atol 1e-12)
  with the generalized force held over the period;
- the controller is numpy/scipy: the original (4.9)-(4.10) or modified
  (4.29)-(4.32) tracking law, the vibration control of Sec. 4.2 (none,
  naive or modified, mass or full modification), discretised by
  ``scipy.linalg.expm`` of the augmented matrix, the DARE (4.47) solved by
  ``scipy.linalg.solve_discrete_are`` at every sample, gain (4.48).

It sees the same measurements as the compiled loop: q_r, qd_r, the tip
deflections with their rates, and their accelerations taken from the plant's
accelerations at the sample instant under the held input (or none, with
``tracking.tip_acceleration = "none"``). Continuous-time control
(``simulation.continuous``) and user laws are not provided here.

Building the model derives the equations (``derive.SymbolicModel``) and lambdifies
them: about 10 s for N = 5, done once per process and N.

Example::

    from spacerobot.simulation.scenario import load_scenario
    from benchmarks.naive import simulate_naive
    sc = load_scenario("unknown-case2").override("tracking.tip_acceleration", "none")
    out = simulate_naive(sc, duration=0.05)
    out["t"], out["q"], out["F"], out["message"]
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.integrate
import scipy.linalg

import derive
from spacerobot.codes import STATUS_MESSAGES, Status
from spacerobot.errors import ParameterError
from spacerobot.model.robot import Model
from spacerobot.simulation.scenario import Scenario

__all__ = [
    "NaiveModel",
    "naive_model",
    "simulate_naive",
    "NaiveController",
    "forward_dynamics",
    "plant_period",
    "discretize",
    "solve_riccati",
    "gain",
    "tracking_law_modified",
    "tracking_law_original",
    "vibration_system",
    "PART_NAMES",
]

#: status codes of the compiled loop's (spacerobot.codes.Status)
FINISHED, DIVERGED, RICCATI_FAILED, SINGULAR = (
    Status.FINISHED,
    Status.DIVERGED,
    Status.RICCATI_FAILED,
    Status.SINGULAR,
)
STATUS = STATUS_MESSAGES

#: the parts of a sample timed by simulate_naive (keys of its "timers")
PART_NAMES = (
    "measure",
    "plant",
    "kinematics",
    "tracking",
    "vibration_system",
    "discretize",
    "riccati",
    "gain",
)


class _Singular(Exception):
    pass


def _lambdify(args, expr):
    import sympy as sp

    return sp.lambdify(args, expr, modules="numpy", cse=True)


def _listed(a):
    return a.tolist() if isinstance(a, np.ndarray) else a


class _Lambdified:
    """One kernel's outputs as one lambdified function of its argument arrays.

    The outputs are lambdified together (one common subexpression elimination
    over all of them, as in the kernel). ``f(*arrays)`` takes arrays or lists
    (arrays are passed on as lists: scalar arithmetic on Python floats is
    about twice as fast as on numpy scalars) and returns the outputs as numpy
    arrays in the kernel's shapes (vectors flattened).
    """

    def __init__(self, kernel):
        self.name = kernel.name
        self.arg_names = [a for a, _ in kernel.args]
        args = [list(syms) for _, syms in kernel.args]
        self.shapes = [o.shape for o in kernel.outputs]
        self.function = _lambdify(args, [o.value for o in kernel.outputs])

    def __call__(self, *arrays):
        values = self.function(*[_listed(a) for a in arrays])
        return [np.asarray(v, dtype=float).reshape(shape) for v, shape in zip(values, self.shapes)]


class NaiveModel:
    """The robot's equations lambdified from SymPy, with the numeric constants of ``Model``.

    Attributes
    ----------
    n_modes, n : int
    p : ndarray
        Constant vector (the order of ``derive.SymbolicModel(N).p``, checked against the kernels').
    K, G, G_inv : ndarray
        Stiffness, input matrix (lambdified) and G^-1 (None when G is singular).
    mass_matrix(q, p) -> M; velocity_term(q, qd, p) -> h
    tracking_kinematics(q_r, qd_r, u, ud, p) -> [y, J_r, J_u, Jdot_qd]
    jacobian(q, p) -> [J]
    partition_rigid(q_r, qd_r, p) -> [M_r, C_r]
    partition_coupling(q_r, qd_r, qdd_r, p) -> [M_re, M_er, C_re, K_re, C_er]
    partition_elastic(q_r, qd_r, qdd_r, p) -> [M_e, C_e, K_e]
    build_time : float
        Seconds spent deriving and lambdifying (once per process and N).
    """

    def __init__(self, n_modes: int, params=None):
        from spacerobot.model.parameters import Parameters

        params = params if params is not None else Parameters(n_modes=n_modes)
        if params.n_modes != n_modes:
            params = params.replace(n_modes=n_modes)
        self.model = model = Model(params)
        self.n_modes, self.n = n_modes, model.n
        sym, f = _lambdified(n_modes)
        if tuple(str(s) for s in sym.p) != tuple(model.kernels.constants):
            raise RuntimeError(
                "the constant order of derive/ differs from the generated kernels: "
                "regenerate generated/ (make derive)"
            )
        self.symbolic = sym
        self.build_time = f["build_time"]
        self.p = np.array(model.p, dtype=float)
        self.p_list = self.p.tolist()
        self._f_M, self._f_h = f["mass_matrix"], f["velocity_term"]
        n = self.n
        self.K = np.asarray(f["stiffness_matrix"](self.p_list), dtype=float).reshape(n, n)
        self.G = np.asarray(f["input_matrix"](self.p_list), dtype=float).reshape(n, n)
        cond = np.linalg.cond(self.G)
        self.G_inv = np.linalg.inv(self.G) if cond < 1e12 else None
        for name in _KERNELS:
            setattr(self, name, f[name])
        self.tip1 = np.array(model.arms[0].tip, dtype=float)
        self.tip2 = np.array(model.arms[1].tip, dtype=float)

    def mass_matrix(self, q, p=None):
        """M(q), (n, n)."""
        p = self.p_list if p is None else p
        return np.asarray(self._f_M(_listed(q), _listed(p)), dtype=float)

    def velocity_term(self, q, qd, p=None):
        """h = C(q, qd) qd, (n,)."""
        p = self.p_list if p is None else p
        return np.asarray(self._f_h(_listed(q), _listed(qd), _listed(p)), dtype=float).reshape(
            self.n
        )


_KERNELS = (
    "tracking_kinematics",
    "jacobian",
    "partition_rigid",
    "partition_coupling",
    "partition_elastic",
)
_SYMBOLIC = {}


def _lambdified(n_modes):
    """(derive.SymbolicModel, {name: lambdified function, "build_time": s}) for N, cached.

    The expensive part (deriving, lambdifying) depends on N only; the numeric
    constants come in through the constant vector p.
    """
    if n_modes not in _SYMBOLIC:
        t0 = time.perf_counter()
        sym = derive.SymbolicModel(n_modes)
        s, lag = sym.s, sym.lagrange
        q, qd, p = list(s.q), list(s.qd), list(sym.p)
        f = {
            "mass_matrix": _lambdify([q, p], lag.mass_matrix),
            "velocity_term": _lambdify([q, qd, p], lag.velocity_term),
            "stiffness_matrix": _lambdify([p], lag.stiffness_matrix),
            "input_matrix": _lambdify([p], lag.input_matrix),
        }
        kernels = {k.name: k for k in sym.kinematics() + sym.partition()}
        for name in _KERNELS:
            f[name] = _Lambdified(kernels[name])
        f["build_time"] = time.perf_counter() - t0
        _SYMBOLIC[n_modes] = (sym, f)
    return _SYMBOLIC[n_modes]


def naive_model(n_modes: int, params=None) -> NaiveModel:
    """A NaiveModel for N = n_modes and the given parameters (default: the dissertation's).

    The derivation and lambdification are done once per process and N (about
    10 s for N = 5); the constants are evaluated for each call.
    """
    return NaiveModel(n_modes, params)


# ---------------------------------------------------------------------------
# plant
# ---------------------------------------------------------------------------


def forward_dynamics(nm: NaiveModel, q, qd, Q):
    """qdd = M^-1 (Q - C qd - K q) (Eq. 2.19); raises _Singular if M is not positive definite."""
    M = nm.mass_matrix(q)
    rhs = Q - nm.velocity_term(q, qd) - nm.K @ q
    try:
        c = scipy.linalg.cho_factor(M, check_finite=False)
    except np.linalg.LinAlgError:
        raise _Singular from None
    return scipy.linalg.cho_solve(c, rhs, check_finite=False)


def plant_period(nm: NaiveModel, x, Q, T, method="DOP853", rtol=1e-10, atol=1e-12):
    """The state after one period T from x under the held generalized force Q (solve_ivp).

    Returns (x_next, nfev, ok); ok is False if the integrator failed.
    """
    n = nm.n

    def rhs(_t, y):
        return np.concatenate([y[n:], forward_dynamics(nm, y[:n], y[n:], Q)])

    sol = scipy.integrate.solve_ivp(
        rhs, (0.0, T), x, method=method, rtol=rtol, atol=atol, t_eval=None, dense_output=False
    )
    return sol.y[:, -1].copy(), sol.nfev, sol.status == 0


# ---------------------------------------------------------------------------
# controller pieces (Sec. 4.1, 4.2)
# ---------------------------------------------------------------------------


def tracking_law_original(z, ed, ydd_t, Jdot_qd, J_r, beta, alpha):
    """u_r of Eqs. (4.9), (4.10) with w = 0 and J = J_r; returns (u_r, V)."""
    V = 0.5 * z @ z
    h1 = z @ (ydd_t - Jdot_qd + beta * ed)
    g = J_r.T @ z
    den = g @ g
    u_r = g * ((h1 + alpha * V) / den) if den > 0.0 else np.zeros(6)
    return u_r, V


def tracking_law_modified(
    z, ed, ydd_t, Jdot_qd, J_r, J_u, udd, beta, alpha, delta, prescribed, free, u_prescribed
):
    """u_r of Eqs. (4.29)-(4.32): [J_r u_r]_i = s_i with three components prescribed.

    Returns (u_r, V) with V_i = 1/2 z_i^2; raises _Singular if J_r[:, free] is singular.
    """
    s = ydd_t - Jdot_qd + beta * ed - J_u @ udd + 0.5 * alpha * z + np.sign(z) * delta
    u_r = np.zeros(6)
    u_r[prescribed] = u_prescribed
    rhs = s - J_r[:, prescribed] @ u_prescribed
    try:
        lu = scipy.linalg.lu_factor(J_r[:, free], check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        raise _Singular from None
    if np.any(np.diag(lu[0]) == 0.0):
        raise _Singular
    u_r[free] = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
    return u_r, 0.5 * z * z


def prescribed_acceleration(t, bang_bang, t_f, change):
    """Zero (Eq. 4.58) or bang-bang (Eq. 4.59) prescribed components of u_r."""
    change = np.asarray(change, dtype=float)
    if not bang_bang or t <= 0.0 or t >= t_f:
        return np.zeros(3)
    return (4.0 if t < 0.5 * t_f else -4.0) * change / (t_f * t_f)


def vibration_system(law, full, M_r, M_re, C_re, K_re, M_e, C_e, K_e):
    """A, B of Eq. (4.39) for the naive (4.37) or modified (4.53)-(4.55) elastic system."""
    Ms, Cs, Ks = M_e.copy(), C_e.copy(), K_e.copy()
    try:
        if law == "modified":
            c = scipy.linalg.cho_factor(M_r, check_finite=False)
            Ms -= M_re.T @ scipy.linalg.cho_solve(c, M_re, check_finite=False)  # (4.54a)
            if full:
                Cs -= M_re.T @ scipy.linalg.cho_solve(c, C_re, check_finite=False)  # (4.54b)
                Ks -= M_re.T @ scipy.linalg.cho_solve(c, K_re, check_finite=False)  # (4.54c)
        Ms = 0.5 * (Ms + Ms.T)
        cs = scipy.linalg.cho_factor(Ms, check_finite=False)
    except np.linalg.LinAlgError:
        raise _Singular from None
    m = Ms.shape[0]
    A = np.zeros((2 * m, 2 * m))
    B = np.zeros((2 * m, m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -scipy.linalg.cho_solve(cs, Ks, check_finite=False)
    A[m:, m:] = -scipy.linalg.cho_solve(cs, Cs, check_finite=False)
    B[m:, :] = scipy.linalg.cho_solve(cs, np.eye(m), check_finite=False)
    return A, B


def discretize(A, B, T):
    """Ad, Bd of Eq. (4.45): expm([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]] (scipy.linalg.expm)."""
    nx, nu = B.shape
    Z = np.zeros((nx + nu, nx + nu))
    Z[:nx, :nx] = A * T
    Z[:nx, nx:] = B * T
    E = scipy.linalg.expm(Z)
    return E[:nx, :nx].copy(), E[:nx, nx:].copy()


def solve_riccati(Ad, Bd, Q, R):
    """X of the DARE (4.47) by scipy.linalg.solve_discrete_are."""
    return scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)


def gain(Ad, Bd, R, X):
    """Kd = (R + Bd' X Bd)^-1 Bd' X Ad of Eq. (4.48)."""
    XB = X @ Bd
    return np.linalg.solve(R + Bd.T @ XB, XB.T @ Ad)


class NaiveController:
    """The Chapter 4 controller of one scenario in numpy/scipy (discrete time, zero-order hold).

    ``control(t, x, qdd, first)`` returns the generalized force Q and fills
    ``last`` with the logged quantities of the sample; ``timers`` accumulates
    seconds per part (see PART_NAMES).
    """

    def __init__(self, scenario: Scenario, nm: NaiveModel):
        self.sc, self.nm = scenario, nm
        N = nm.n_modes
        tr, vb = scenario.tracking, scenario.vibration
        self.T = scenario.simulation.period
        self.law = tr.law
        self.vib = vb.law
        self.full = vb.modification == "full"
        self.beta, self.eps, self.t_s = tr.beta, tr.eps, tr.t_s
        self.delta = np.array(tr.delta, dtype=float)
        self.tip_acc = tr.tip_acceleration == "measured"
        rigid = scenario.robot.rigid_names()
        self.prescribed = np.array([rigid.index(k) for k in tr.prescribed])
        self.free = np.array([k for k in range(6) if k not in self.prescribed])
        self.bang_bang = tr.redundancy != "zero"
        self.t_f, self.change = tr.bang_bang_time, np.array(tr.bang_bang_change, dtype=float)
        qw = vb.q_weight
        self.Qw = np.diag(
            np.concatenate(
                [np.full(N, qw[0]), np.full(N, qw[1]), np.full(N, qw[2]), np.full(N, qw[3])]
            )
        )
        self.Rw = vb.r_weight * np.eye(2 * N)
        self.alpha = np.zeros(3)
        self.timers = dict.fromkeys(PART_NAMES, 0.0)
        self.last = {}

    def tips(self, x, qdd):
        """u = [u12, u23], their rates and (measured or zero) accelerations (Eq. 2.9)."""
        nm, N, n = self.nm, self.nm.n_modes, self.nm.n
        u = np.array([nm.tip1 @ x[6 : 6 + N], nm.tip2 @ x[6 + N : n]])
        ud = np.array([nm.tip1 @ x[n + 6 : n + 6 + N], nm.tip2 @ x[n + 6 + N :]])
        if self.tip_acc:
            udd = np.array([nm.tip1 @ qdd[6 : 6 + N], nm.tip2 @ qdd[6 + N :]])
        else:
            udd = np.zeros(2)
        return u, ud, udd

    def control(self, t, x, qdd, first):
        """Generalized forces Q at sample time t from the state x and measured accelerations qdd."""
        nm, n, tm = self.nm, self.nm.n, self.timers
        m = n - 6
        c0 = time.perf_counter()
        q_r, qd_r = x[:6], x[n : n + 6]
        u, ud, udd = self.tips(x, qdd)
        y_t, yd_t, ydd_t = self.sc.target.evaluate(t)
        y_e, J_r, J_u, Jdq = nm.tracking_kinematics(q_r, qd_r, u, ud, nm.p_list)
        e = y_t - y_e
        ed = yd_t - (J_r @ qd_r + J_u @ ud)
        z = ed + self.beta * e
        if first:
            Vi = 0.5 * z * z
            self.alpha = np.array(
                [max(math.log(v / self.eps), 0.0) / self.t_s if v > 0 else 0.0 for v in Vi]
            )
            if self.law == "original":
                Vt = Vi.sum()
                self.alpha[0] = max(math.log(Vt / self.eps), 0.0) / self.t_s if Vt > 0 else 0.0
        M_r, C_r = nm.partition_rigid(q_r, qd_r, nm.p_list)
        c1 = time.perf_counter()
        tm["kinematics"] += c1 - c0
        log = self.last
        log.update(e=e, ed=ed, y_t=y_t, y_e=y_e, u=u)
        if self.law == "original":
            u_r, Vt = tracking_law_original(z, ed, ydd_t, Jdq, J_r, self.beta, self.alpha[0])
            V = np.array([Vt, 0.0, 0.0])
        else:
            u_pre = prescribed_acceleration(t, self.bang_bang, self.t_f, self.change)
            u_r, V = tracking_law_modified(
                z,
                ed,
                ydd_t,
                Jdq,
                J_r,
                J_u,
                udd,
                self.beta,
                self.alpha,
                self.delta,
                self.prescribed,
                self.free,
                u_pre,
            )
        Q_r = M_r @ u_r + C_r @ qd_r  # (4.4), (4.17)
        c2 = time.perf_counter()
        tm["tracking"] += c2 - c1
        log.update(V=V, Q_r=Q_r, Q_er=np.zeros(m), Q_ec=np.zeros(m))
        Q = np.zeros(n)
        Q[:6] = Q_r
        if self.vib == "none":
            return Q
        qdd_star = qdd[:6].copy() if self.vib == "naive" else u_r  # (4.43) or (4.50)
        M_re, M_er, C_re, K_re, C_er = nm.partition_coupling(q_r, qd_r, qdd_star, nm.p_list)
        Q_er = M_er @ qdd_star + C_er @ qd_r  # (C.14)
        M_e, C_e, K_e = nm.partition_elastic(q_r, qd_r, qdd_star, nm.p_list)
        A, B = vibration_system(self.vib, self.full, M_r, M_re, C_re, K_re, M_e, C_e, K_e)
        c3 = time.perf_counter()
        tm["vibration_system"] += c3 - c2
        Ad, Bd = discretize(A, B, self.T)
        c4 = time.perf_counter()
        tm["discretize"] += c4 - c3
        try:
            X = solve_riccati(Ad, Bd, self.Qw, self.Rw)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise _RiccatiFailed(str(exc)) from None
        c5 = time.perf_counter()
        tm["riccati"] += c5 - c4
        Kd = gain(Ad, Bd, self.Rw, X)
        xe = np.concatenate([x[6:n], x[n + 6 :]])
        Q_ec = -Kd @ xe  # (4.48)
        Q[6:] = Q_er + Q_ec
        tm["gain"] += time.perf_counter() - c5
        log.update(Q_er=Q_er, Q_ec=Q_ec, A=A, B=B, Ad=Ad, Bd=Bd, X=X, Kd=Kd)
        return Q


class _RiccatiFailed(Exception):
    pass


def simulate_naive(
    scenario: Scenario,
    duration=None,
    method="DOP853",
    rtol=1e-10,
    atol=1e-12,
    model: NaiveModel | None = None,
):
    """Run a scenario through the naive pipeline; returns a dict of arrays and figures.

    Parameters
    ----------
    scenario : Scenario
        Discrete-time control only (``simulation.continuous`` must be false).
    duration : float, optional
        Simulated time [s]; the scenario's by default.
    method, rtol, atol :
        Passed to ``scipy.integrate.solve_ivp`` for each period (RK45 or DOP853).
    model : NaiveModel, optional
        A prebuilt model (``naive_model(N)`` by default, cached).

    Returns
    -------
    dict
        ``t`` (K+1,), ``q``, ``qd``, ``F``, ``F_rigid``, ``F_disturbance``,
        ``F_lqr`` (K+1, n), ``e``, ``ed``, ``y_t``, ``y_e``, ``V`` (K+1, 3),
        ``u12``, ``u23`` (K+1,), ``final_state`` (2n,), ``status`` (0
        finished, 1 diverged, 2 Riccati failure, 3 singular), ``message``,
        ``success``, ``wall_time`` [s], ``samples`` (samples computed),
        ``nfev`` (plant evaluations in solve_ivp, per sample), ``timers``
        (seconds per part, see PART_NAMES) and ``model_build_time`` [s].
    """
    sc = scenario
    sim = sc.simulation
    if sim.continuous:
        raise ParameterError(
            "simulate_naive runs the controller in discrete time only "
            "(simulation.continuous = false)"
        )
    if method not in ("RK45", "DOP853"):
        raise ValueError(f"method = {method!r}: expected 'RK45' or 'DOP853'")
    N = sc.robot.n_modes
    nm = model if model is not None else naive_model(N, sc.robot)
    if nm.n_modes != N:
        raise ValueError(f"model has N = {nm.n_modes}, the scenario N = {N}")
    if sc.vibration.law != "none" and nm.G_inv is None:
        raise ParameterError(
            f"G is singular with the actuators of N = {N}: the real forces "
            "F = G^-1 Q are undefined; choose other actuator abscissae"
        )
    T = sim.period
    duration = sim.duration if duration is None else float(duration)
    K = int(round(duration / T))
    n = nm.n
    ctrl = NaiveController(sc, nm)
    Gi = nm.G_inv if nm.G_inv is not None else np.zeros((n, n))
    ini = sc.initial
    x = np.zeros(2 * n)
    x[:6] = ini.q_r
    x[6:n] = ini.xi
    x[n : n + 6] = ini.qd_r
    x[n + 6 :] = ini.xi_rate
    Q = np.zeros(n)
    rows = K + 1
    log = {k: np.zeros((rows, n)) for k in ("q", "qd", "F", "F_rigid", "F_disturbance", "F_lqr")}
    log.update({k: np.zeros((rows, 3)) for k in ("e", "ed", "y_t", "y_e", "V")})
    log.update({k: np.zeros(rows) for k in ("u12", "u23")})
    nfev = np.zeros(rows, dtype=np.int64)
    tm = ctrl.timers
    status, message, bad = None, "", -1
    wall0 = time.perf_counter()
    last = K
    for k in range(rows):
        t = k * T
        code = None
        try:
            c = time.perf_counter()
            try:
                qdd = forward_dynamics(nm, x[:n], x[n:], Q)  # measured under the held input
            finally:
                tm["measure"] += time.perf_counter() - c
            Q = ctrl.control(t, x, qdd, k == 0)
        except _Singular:
            code = SINGULAR
        except _RiccatiFailed as exc:
            code, message = RICCATI_FAILED, str(exc)
        # log row k
        L = ctrl.last
        log["q"][k] = x[:n]
        log["qd"][k] = x[n:]
        if L:
            Q_r, Q_er, Q_ec = L["Q_r"], L["Q_er"], L["Q_ec"]
            log["F"][k] = Gi @ Q
            log["F_rigid"][k] = Gi[:, :6] @ Q_r
            log["F_disturbance"][k] = Gi[:, 6:] @ Q_er
            log["F_lqr"][k] = Gi[:, 6:] @ Q_ec
            for key in ("e", "ed", "y_t", "y_e", "V"):
                log[key][k] = L[key]
            log["u12"][k], log["u23"][k] = L["u"]
        if code is not None:
            status, last = code, k
            break
        if k == K:
            status = FINISHED
            break
        c = time.perf_counter()
        try:
            x_next, nf, ok = plant_period(nm, x, Q, T, method, rtol, atol)
            nfev[k] = nf
        except _Singular:
            ok, x_next = False, None
        tm["plant"] += time.perf_counter() - c
        if not ok:
            status, last = SINGULAR, k
            break
        x = x_next
        over = np.flatnonzero(~(np.abs(x) <= sim.divergence_bound))
        if over.size:
            status, last, bad = DIVERGED, k, int(over[0])
            break
    wall = time.perf_counter() - wall0
    if status == FINISHED:
        message = f"{STATUS[FINISHED]} (t = {K * T:.3f} s)"
    elif status == DIVERGED:
        names = nm.model.coordinates
        name = names[bad] if bad < n else names[bad - n] + "_d"
        message = (
            f"{STATUS[DIVERGED]} at t = {(last + 1) * T:.4f} s: {name} = {x[bad]:.6g} "
            f"(bound {sim.divergence_bound!r})"
        )
    else:
        message = f"{STATUS[status]} at t = {last * T:.4f} s" + (f" ({message})" if message else "")
    r = last + 1
    out = {key: v[:r].copy() for key, v in log.items()}
    out.update(
        t=np.arange(r) * T,
        final_state=x.copy(),
        status=status,
        message=message,
        success=status == FINISHED,
        wall_time=wall,
        samples=r,
        nfev=nfev[:r].copy(),
        timers=dict(tm),
        model_build_time=nm.build_time,
        method=method,
        rtol=rtol,
        atol=atol,
    )
    return out
