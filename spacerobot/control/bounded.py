"""A docking law within the actuators' limits: the planned approach tracked by a discrete LQR
(docs/bounded.md).

Per sample, from the plan (:class:`spacerobot.planning.approach.ApproachPlan`):

1. the reference: the plan's rigid motion (q_r, v_r, a_r); the arms' quasi-static
   deflection under it, the piezo moments trading deflection against effort by least
   squares, and the arms at rest on it (elastic rates zero: the plan's acceleration is
   linear per interval, so its jerk, and with it the quasi-static deflection's rate, jumps
   at every node, and the elastic rate gains turn each jump into a one-sample kick,
   docs/bounded.md §2; ``quasi_static_rate=True`` keeps that rate); from t_dock - 1 s on,
   the base position and the last angle shifted so that the reference's output is exactly
   on the target (pose and rate);
2. its feedforward: the real forces of the reference by inverse dynamics (Eq. 2.80);
3. the feedback: a discrete LQR gain on the full state [q; v] (Eqs. 4.47-4.48 in form),
   linearised by differences about the measured state and redesigned every ``redesign``
   samples, weighted by Bryson's rule from the limits: ``R = diag(1 / (share F_max)^2)``,
   the output errors by ``1 / scale^2`` (the position's scale loose in the approach, which
   the plan makes feasible, and the docking tolerance from t_dock - 1 s on), the arms by
   their strain and kinetic energies;
4. the command clipped to the limits exactly; the samples where a channel is at its limit
   are counted (:attr:`BoundedLaw.at_limit`).

With ``delay = d`` (the input computed at a sample applied d samples later,
``[faults] delay``), steps 1-3 act on the state predicted d samples ahead: the measured
state integrated through the design model (RK4, 4 steps a sample) under the inputs already
sent and not yet applied.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from spacerobot.codes import ForwardStatus
from spacerobot.control.controller import measurement_layout
from spacerobot.control.law import Law
from spacerobot.control.riccati import dare
from spacerobot.control.zoh import DiscretizeWorkspace, discretize
from spacerobot.errors import ParameterError, SolverError, check_positive, check_vector
from spacerobot.model.held import advance

__all__ = ["BoundedWeights", "BoundedLaw", "rk4_stage_by_stage"]

#: Seconds before t_dock over which the reference's output is moved onto the target (step 1),
#: and from which the docked weights hold (step 3).
CLOSING = 1.0


@dataclass(frozen=True)
class BoundedWeights:
    """Bryson's-rule scales of the bounded law's LQR (docs/bounded.md).

    position, rate : the output's position [m] and rate [m/s] errors weighted as 1 in the
        approach
    docked_position : the output's position error [m] weighted as 1 from t_dock - 1 s on
        (the docking tolerance, :class:`spacerobot.simulation.metrics.Docking`)
    angle : the share of them for the output's angle [rad, rad/s]
    share : the share of each limit the feedback may use (R = 1 / (share F_max)^2)
    energy : the arms' strain and kinetic energy [J] weighted as 1
    tip : the arms' tip deflection [m] weighted as 1
    rigid : the scale of a weak pull on each rigid coordinate and rate (keeps the
        redundant self-motion stable)
    redesign : samples between two designs
    """

    position: float = 0.05
    rate: float = 0.1
    docked_position: float = 0.01
    angle: float = 1.0 / 3.0
    share: float = 0.5
    energy: float = 10.0
    tip: float = 0.1
    rigid: float = 5.0
    redesign: int = 50


class BoundedLaw:
    """The bounded docking law as a ``law(t, meas, params, out)`` writing the real forces.

    Parameters
    ----------
    robot : spacerobot.model.robot.Robot
        The design model (a planar robot).
    plan : ApproachPlan
        The planned approach and docked motion.
    target : callable
        ``target(t) -> (y_t, yd_t, ydd_t)``: the target's predicted motion.
    limits : (nu,) array_like
        The limit of each input (``robot.input_names()``), positive.
    period : float
        The sample period T [s].
    weights : BoundedWeights, optional
    delay : int, optional
        Samples between computing an input and its being applied (0: none); the state is
        predicted that far ahead (module docstring).
    quasi_static_rate : bool, optional
        The arms' reference rates: the quasi-static deflection's rate (true) or zero (false,
        the default; module docstring, step 1).

    Examples
    --------
    ``Simulator(scenario, law=BoundedLaw(robot, plan, target, limits, T).law())``
    """

    def __init__(
        self,
        robot,
        plan,
        target,
        limits,
        period,
        weights=BoundedWeights(),
        delay=0,
        quasi_static_rate=False,
    ):
        self.robot, self.plan, self.target = robot, plan, target
        self._closing = plan.t_dock - CLOSING
        n, nr = robot.n, robot.n_rigid
        self.limits = check_vector(limits, robot.nu, "limits")
        if np.any(self.limits <= 0):
            raise ParameterError(f"limits = {self.limits.tolist()}: expected positive limits")
        self.period = check_positive(period, "period")
        self.weights = weights
        if isinstance(delay, bool) or not isinstance(delay, int | np.integer) or delay < 0:
            raise ParameterError(f"delay = {delay!r}: expected a whole number of samples >= 0")
        self.delay = int(delay)
        self.quasi_static_rate = bool(quasi_static_rate)
        self._sent = [np.zeros(robot.nu) for _ in range(self.delay)]  # oldest first
        self._steps = (np.zeros((4, 2 * n)), np.zeros(2 * n), np.zeros(n))  # advance's buffers
        n_tips = len(robot.tip_deflections(np.zeros(n)))
        self.layout = measurement_layout(n_rigid=nr, n_elastic=n - nr, n_tips=n_tips)
        self.G = np.asarray(robot.input_matrix())
        K = np.asarray(robot.stiffness_matrix())
        self.K_e = K[nr:, nr:]
        tips = np.array([robot.tip_deflections(np.r_[np.zeros(nr), e]) for e in np.eye(n - nr)]).T
        self.W_e = self.K_e / weights.energy + tips.T @ tips / weights.tip**2
        # the quasi-static deflection q_e = S F_e + s0 and the piezo moments that trade it
        # against effort, F_e = -trade s0 (constant: computed once, not per sample)
        self._S = np.linalg.solve(self.K_e, self.G[nr:, nr:])
        We = np.diag(1.0 / (weights.share * self.limits[nr:]) ** 2)
        SW = self._S.T @ self.W_e
        self._trade = np.linalg.solve(SW @ self._S + We, SW)
        self._zoh = DiscretizeWorkspace.allocate(2 * n, robot.nu)
        self.samples = self.at_limit = self.designs = self.design_failures = 0
        self.peak = np.zeros(robot.nu)
        self._qe = np.zeros(n - nr)
        self._u = np.zeros(robot.nu)
        self._gain = None

    def law(self):
        """This law as a :class:`~spacerobot.control.law.Law` writing u (Python, per sample)."""
        return Law(self, np.zeros(0), writes="u")

    # -- the reference --------------------------------------------------------------------
    def reference(self, t):
        """(x_ref, F_ref): the reference state [q; v] and its real forces at t (step 1-2)."""
        r, nr = self.robot, self.robot.n_rigid
        q_r, v_r, a_r = self.plan.reference(t)
        q = np.concatenate((q_r, self._qe))
        v = np.concatenate((v_r, np.zeros(r.n - nr)))
        M, h, G = r.mass_matrix(q), r.velocity_term(q, v), self.G
        F_r = np.linalg.solve(G[:nr, :nr], M[:nr, :nr] @ a_r + h[:nr])
        s0 = np.linalg.solve(self.K_e, G[nr:, :nr] @ F_r - M[nr:, :nr] @ a_r - h[nr:])
        F_e = -self._trade @ s0
        q_e = self._S @ F_e + s0
        qd_e = np.zeros_like(q_e)
        if self.quasi_static_rate and self.samples:
            qd_e = (q_e - self._qe) / self.period
        self._qe = q_e
        q, v = np.concatenate((q_r, q_e)), np.concatenate((v_r, qd_e))
        w = min(max((t - self._closing) / CLOSING, 0.0), 1.0)
        if w > 0:  # the output onto the target: base position and last angle, pose and rate
            y_t, yd_t, _ = self.target(t)
            cols = [0, 1, nr - 1]
            J = r.output_jacobian(q)
            q[cols] += w * np.linalg.solve(J[:, cols], y_t - r.output(q))
            v[cols] += w * np.linalg.solve(J[:, cols], yd_t - J @ v)
        return np.concatenate((q, v)), np.concatenate((F_r, F_e))

    # -- the feedback ---------------------------------------------------------------------
    def design(self, q, v, docked=False):
        """The discrete LQR gain about (q, v) (step 3), with the docked weights if `docked`;
        the last gain kept if the DARE fails."""
        r, n, nr, wt = self.robot, self.robot.n, self.robot.n_rigid, self.weights
        v = v.copy()
        v[nr:] = 0.0
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        x = np.r_[q, v]
        for j in range(2 * n):
            d = np.zeros(2 * n)
            d[j] = 1e-6 * max(1.0, abs(x[j]))
            fp = r.forward_dynamics(q + d[:n], v + d[n:], self._u)
            fm = r.forward_dynamics(q - d[:n], v - d[n:], self._u)
            A[n:, j] = (fp - fm) / (2 * d[j])
        M = r.mass_matrix(q)
        B = np.zeros((2 * n, r.nu))
        B[n:] = np.linalg.solve(M, self.G)
        J = r.output_jacobian(q)
        e = np.array([1.0, 1.0, wt.angle])
        p = wt.docked_position if docked else wt.position
        Qp = J.T @ np.diag(1 / (p * e) ** 2) @ J
        Qv = J.T @ np.diag(1 / (wt.rate * e) ** 2) @ J
        Qp[:nr, :nr] += np.eye(nr) / wt.rigid**2
        Qv[:nr, :nr] += np.eye(nr) / wt.rigid**2
        Qp[nr:, nr:] += self.W_e
        Qv[nr:, nr:] += M[nr:, nr:] / wt.energy
        Rw = np.diag(1 / (wt.share * self.limits) ** 2)
        T = self.period
        Ad, Bd = np.empty((2 * n, 2 * n)), np.empty((2 * n, r.nu))
        self.designs += 1
        try:
            if discretize(A, B, T, Ad, Bd, self._zoh) < 0:
                raise ArithmeticError("the zero-order hold's exponential failed")
            _, K, _ = dare(Ad, Bd, scipy.linalg.block_diag(Qp, Qv) * T, Rw * T)
        except Exception:  # noqa: BLE001 - a failed design keeps the last gain
            self.design_failures += 1
            if self._gain is None:
                raise
            return self._gain
        return K

    def predict(self, q, v):
        """(q, v) after the inputs sent and not yet applied, through the design model (RK4, 4
        steps a sample): one compiled call a sample for a planar robot
        (``spacerobot.model.held.advance``, the same numbers), else through
        ``forward_dynamics`` stage by stage."""
        r, n, h = self.robot, self.robot.n, self.period / 4
        x = np.concatenate((q, v))
        for u in self._sent:
            if not r.spatial:
                if advance(r.held, x, u, h, 4, *self._steps) != ForwardStatus.OK:
                    raise SolverError(f"the prediction failed from q = {q!r}, v = {v!r}")
                continue
            x = rk4_stage_by_stage(r, x, u, h, 4)
        return x[:n], x[n:]

    def __call__(self, t, meas, params, out):
        lay = self.layout
        q = np.concatenate((meas[lay["q_r"]], meas[lay["q_e"]]))
        v = np.concatenate((meas[lay["qd_r"]], meas[lay["qd_e"]]))
        if self.delay:
            q, v = self.predict(q, v)
            t = t + self.delay * self.period
        x_ref, F_ref = self.reference(t)
        if self.samples % self.weights.redesign == 0:
            self._gain = self.design(q, v, docked=t >= self._closing)
        u = F_ref - self._gain @ (np.concatenate((q, v)) - x_ref)
        self.samples += 1
        if np.any(np.abs(u) >= self.limits):
            self.at_limit += 1
        u = np.clip(u, -self.limits, self.limits)
        self.peak = np.maximum(self.peak, np.abs(u))
        self._u = u
        if self.delay:
            self._sent = self._sent[1:] + [u.copy()]
        out[:] = u


def rk4_stage_by_stage(robot, x, u, h, steps):
    """x = [q; v] after `steps` classical RK4 steps of h under the input u held, each stage
    a call of ``robot.forward_dynamics`` and the stages combined by numpy (a new array).

    The bounded law's prediction for a spatial robot; for a planar one
    ``spacerobot.model.held.advance`` computes the same numbers in one compiled call.
    """
    n = robot.n

    def slope(x):
        return np.concatenate((x[n:], robot.forward_dynamics(x[:n], x[n:], u)))

    for _ in range(steps):
        k1 = slope(x)
        k2 = slope(x + h / 2 * k1)
        k3 = slope(x + h / 2 * k2)
        k4 = slope(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x
