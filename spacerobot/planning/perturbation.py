"""Known target: inverse dynamics and vibration/perturbation control (Secs. 3.2-3.4).

Along a planned rigid motion q0(t) (the zero-order motion of Sec. 2.2):

- inverse dynamics, ``Q0 = M0(q0) qdd0 + C0(q0, qd0) qd0`` (Eq. 2.22), real
  forces ``F0 = G^-1 [Q0; 0]`` (Eq. 2.17; Figs. 3.2a-c);
- the first-order system ``M1 qdd1 + C1 qd1 + K1 q1 + d = Q1`` (Eq. 2.23) in
  state form ``xd = A x + B u + B d`` with ``x = [q1; qd1]``, ``u = Q1``, one
  input per generalized coordinate (Eqs. 3.32, 3.33);
- open-loop disturbance rejection ``u_p = -d`` (Eq. 3.35) and finite-horizon
  LQR ``u_c = -R^-1 B^T K(t) x`` with the Riccati differential equation
  (3.39) integrated backward from ``K(t_f) = H_f`` (only its upper triangle is
  integrated; K(t) is interpolated linearly between the stored points).

The matrices come from the generated perturbation kernels, evaluated on the
plan's time grid. The robot is any chain of the model (``Model.n_rigid`` = n_r
rigid coordinates ``[x0, y0, th0, th1, ..., th_L]`` first, then the elastic
ones); the dissertation's robot has n_r = 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from spacerobot.errors import DimensionError, SolverError, check_matrix

__all__ = [
    "ZeroOrderMotion",
    "FirstOrderSystem",
    "inverse_dynamics",
    "first_order_system",
    "riccati_differential",
    "simulate_first_order",
    "weights",
]


@dataclass
class ZeroOrderMotion:
    """A rigid motion on a time grid: q0, qd0, qdd0 of shape (K, n_r) (th0 included).

    n_r is the number of rigid coordinates of the robot, ``[x0, y0, th0, th1,
    ..., th_L]`` (6 for the dissertation's robot), taken from the columns of q.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    def __post_init__(self):
        K = len(self.t)
        q = np.asarray(self.q)
        n_r = q.shape[1] if q.ndim == 2 else 6
        for name in ("q", "qd", "qdd"):
            setattr(self, name, check_matrix(getattr(self, name), (K, n_r), f"zero-order {name}"))
        if K < 2 or not np.all(np.diff(self.t) > 0):
            raise DimensionError("zero-order t: expected an increasing grid of at least 2 times")


def inverse_dynamics(robot, motion: ZeroOrderMotion):
    """Q0 and F0 along the motion (Eq. 2.22, Eq. 2.17).

    Returns
    -------
    Q0 : (K, n_r) rigid generalized forces
    F0 : (K, n) real forces F0 = G^-1 [Q0; 0]
    """
    m = robot.model
    m.inverse_input_matrix()  # F0 = G^-1 Q0 needs it: refused here when G is singular
    n, n_r = robot.n, _rigid_count(robot, motion)
    M0, M1 = np.zeros((n_r, n_r)), np.zeros((n, n))
    C0, C1 = np.zeros((n_r, n_r)), np.zeros((n, n))
    Q0 = np.zeros((len(motion.t), n_r))
    for k in range(len(motion.t)):
        m.kernels.perturbation_mass(motion.q[k], m.p, M0, M1)
        m.kernels.perturbation_damping(motion.q[k], motion.qd[k], m.p, C0, C1)
        Q0[k] = M0 @ motion.qdd[k] + C0 @ motion.qd[k]
    Qfull = np.hstack([Q0, np.zeros((len(motion.t), n - n_r))])
    return Q0, Qfull @ m.G_inv.T


def _rigid_count(robot, motion):
    """The robot's n_r rigid coordinates, checked against the motion's columns."""
    n_r = robot.model.n_rigid
    if motion.q.shape[1] != n_r:
        raise DimensionError(
            f"zero-order q: expected shape ({len(motion.t)}, {n_r}) for this robot's {n_r} "
            f"rigid coordinates, got {motion.q.shape}"
        )
    return n_r


@dataclass
class FirstOrderSystem:
    """A(t), B(t), d(t) of Eq. (3.32) on the plan's grid: (K, 2n, 2n), (K, 2n, n), (K, n)."""

    t: np.ndarray
    A: np.ndarray
    B: np.ndarray
    d: np.ndarray

    def at(self, t):
        """Linear interpolation of (A, B, d) at time t (clipped to the grid)."""
        t = min(max(t, self.t[0]), self.t[-1])
        k = min(np.searchsorted(self.t, t, side="right") - 1, len(self.t) - 2)
        s = (t - self.t[k]) / (self.t[k + 1] - self.t[k])
        return tuple((1 - s) * X[k] + s * X[k + 1] for X in (self.A, self.B, self.d))


def first_order_system(robot, motion: ZeroOrderMotion):
    """A, B, d of Eqs. (3.32)-(3.33) from M1, C1, K1 and d (Eq. 2.23, Appendix B).

    Eq. (2.23) puts d on the left, ``M1 qdd1 + ... + d = Q1``, so its state form
    is ``xd = A x + B (u - d_2.23)``; the d stored here is the d of Eq. (3.32),
    ``xd = A x + B u + B d``, that is minus the kernel's, and the rejection
    u_p = -d (Eq. 3.35) supplies the maneuver's inertial loading of the arms.
    """
    m, n = robot.model, robot.n
    n_r = _rigid_count(robot, motion)
    K = len(motion.t)
    A, B, d = np.zeros((K, 2 * n, 2 * n)), np.zeros((K, 2 * n, n)), np.zeros((K, n))
    M0, M1, C0, C1, K1 = (np.zeros(s) for s in ((n_r, n_r), (n, n), (n_r, n_r), (n, n), (n, n)))
    for k in range(K):
        q, qd, qdd = motion.q[k], motion.qd[k], motion.qdd[k]
        m.kernels.perturbation_mass(q, m.p, M0, M1)
        m.kernels.perturbation_damping(q, qd, m.p, C0, C1)
        m.kernels.perturbation_stiffness(q, qd, qdd, m.p, K1)
        m.kernels.disturbance(q, qd, qdd, m.p, d[k])
        d[k] = -d[k]  # Eq. (3.32) carries +B d: minus the d of Eq. (2.23)
        c = scipy.linalg.cho_factor(M1)
        A[k, :n, n:] = np.eye(n)
        A[k, n:, :n] = -scipy.linalg.cho_solve(c, K1)
        A[k, n:, n:] = -scipy.linalg.cho_solve(c, C1)
        B[k, n:] = scipy.linalg.cho_solve(c, np.eye(n))
    return FirstOrderSystem(np.asarray(motion.t, float), A, B, d)


def weights(n, position=1.0e4, velocity=0.0, control=1.0):
    """Q = diag(position I, velocity I), R = control I of Sec. 3.4 (ii)."""
    return (np.diag(np.r_[np.full(n, position), np.full(n, velocity)]), control * np.eye(n))


def riccati_differential(system: FirstOrderSystem, Q, R, Hf=None, substeps=2):
    """K(t) of Eq. (3.39) integrated backward from K(t_f) = H_f, on the system's grid.

    The Riccati equation is the image of the linear Hamiltonian system
    ``d/dt [X; Y] = H [X; Y]``, ``H = [[A, -S], [-Q, -A^T]]``, S = B R^-1 B^T,
    with K = Y X^-1. Over each sub-interval of length h the coefficients are
    frozen at its midpoint and the step is exact:
    ``[X; Y] = expm(-H h) [I; K_next]``, ``K = Y X^-1`` (second order in h;
    an explicit integrator would need steps below 1 / |eigenvalue of H|).

    Returns
    -------
    (K, 2n, 2n) array: K at every grid time, symmetrised.
    """
    t = system.t
    nx = system.A.shape[1]
    Q = check_matrix(Q, (nx, nx), "Q")
    R = check_matrix(R, (system.B.shape[2],) * 2, "R")
    Hf = np.zeros((nx, nx)) if Hf is None else check_matrix(Hf, (nx, nx), "H_f")
    Rinv = np.linalg.inv(R)
    Ks = np.zeros((len(t), nx, nx))
    Ks[-1] = Hf
    Kn = Hf.copy()
    for k in range(len(t) - 2, -1, -1):
        h = (t[k + 1] - t[k]) / substeps
        for j in range(substeps):
            mid = t[k + 1] - (j + 0.5) * h
            A, B, _ = system.at(mid)
            S = B @ Rinv @ B.T
            H = np.block([[A, -S], [-Q, -A.T]])
            Phi = scipy.linalg.expm(-H * h)
            X = Phi[:nx, :nx] + Phi[:nx, nx:] @ Kn
            Y = Phi[nx:, :nx] + Phi[nx:, nx:] @ Kn
            Kn = np.linalg.solve(X.T, Y.T).T
            Kn = 0.5 * (Kn + Kn.T)
            if not np.isfinite(Kn).all():
                raise SolverError(
                    f"Riccati differential equation (3.39): not finite at t = {mid:.4f} s"
                )
        Ks[k] = Kn
    return Ks


def simulate_first_order(system: FirstOrderSystem, x0, K=None, R=None, reject=True, dt=None):
    """Response of Eq. (3.32) from x0 with u = u_p + u_c (Eqs. 3.34-3.38), by RK4.

    Parameters
    ----------
    system : FirstOrderSystem
    x0 : (2n,) initial first-order state [q1; qd1]
    K : (K, 2n, 2n) or None
        Riccati solution on the grid; None for no LQR feedback.
    R : (n, n), needed with K
    reject : bool
        Apply the disturbance rejection u_p = -d (Eq. 3.35).
    dt : float, optional
        RK4 step (default: the grid spacing / 4).

    Returns
    -------
    t : (S,) ; x : (S, 2n) ; u_p, u_c : (S, n)
    """
    t = system.t
    x = np.asarray(x0, float).copy()
    n = system.B.shape[2]
    if x.shape != (2 * n,):
        raise DimensionError(f"x0: expected shape ({2 * n},), got {x.shape}")
    dt = (t[1] - t[0]) / 4 if dt is None else dt
    steps = int(round((t[-1] - t[0]) / dt))
    Rinv = None if R is None else np.linalg.inv(R)

    def gain_at(s):
        k = min(np.searchsorted(t, s, side="right") - 1, len(t) - 2)
        w = (s - t[k]) / (t[k + 1] - t[k])
        return (1 - w) * K[k] + w * K[k + 1]

    def control(s, x):
        A, B, d = system.at(s)
        up = -d if reject else np.zeros(n)
        uc = np.zeros(n) if K is None else -Rinv @ B.T @ gain_at(s) @ x
        return A, B, d, up, uc

    def f(s, x):
        A, B, d, up, uc = control(s, x)
        return A @ x + B @ (up + uc + d)

    ts, xs, ups, ucs = [t[0]], [x.copy()], [], []
    for j in range(steps):
        s = t[0] + j * dt
        _, _, _, up, uc = control(s, x)
        ups.append(up)
        ucs.append(uc)
        k1 = f(s, x)
        k2 = f(s + dt / 2, x + dt / 2 * k1)
        k3 = f(s + dt / 2, x + dt / 2 * k2)
        k4 = f(s + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append(s + dt)
        xs.append(x.copy())
    _, _, _, up, uc = control(ts[-1], x)
    ups.append(up)
    ucs.append(uc)
    return np.array(ts), np.array(xs), np.array(ups), np.array(ucs)
