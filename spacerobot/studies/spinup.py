"""The spin-up benchmark: a cantilever beam on a hub whose rotation is prescribed.

Kane, Ryan and Banerjee (1987) showed with this case that a linear assumed-modes
model, which keeps the deflection lateral and drops its foreshortening, predicts a
divergence of a beam that in truth stays nearly straight: the centrifugal field puts the
beam in tension, and only the second-order energy of the foreshortening carries that
tension into the equations (docs/model.md §11). The case as they published it and as it
is re-used since:

- a uniform beam, ``L = 10 m``, ``rho A = 1.2 kg/m``, ``EI = 1.4e4 N m^2``
  (``EA = 2.8e7 N``, for the reference below), clamped on the hub's axis;
- the hub's angle ``theta(t) = (W/T) (t^2/2 + (T / 2 pi)^2 (cos(2 pi t / T) - 1))``
  for ``t <= T`` and ``W t - W T / 2`` after, so the rate rises smoothly from 0 to
  ``W = 6 rad/s`` in ``T = 15 s`` and stays there.

The model is a description of its own (`hub_beam`): a base (the hub, whose motion is
prescribed, so its mass plays no part) with ``mount = 0`` and one flexible link; the
link's angle is the hub's (a clamp). The elastic rows of Lagrange's equations,
``M_ee xi'' = -(M_er qdd_r + h_e + K_ee xi)``, are integrated with the rigid
coordinates prescribed (`model_response`).

The independent reference (`ancf_response`) is a finite-element beam of absolute
nodal coordinates (2-D ANCF cable elements: position and slope at each node, cubic
Hermite interpolation, Green's axial strain and the curvature ``r' x r''``, a constant
mass matrix), with the clamp's position and slope prescribed. It shares no code with
the model and no assumption of small deflection or of inextensibility.

``python -m spacerobot spinup --out DIR`` runs it and writes the table and the figure
(docs/spinup.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial.legendre import leggauss

from spacerobot.cache import njit
from spacerobot.errors import ParameterError, SolverError
from spacerobot.model import shortening
from spacerobot.model.description import Base, Description, LinkBody

__all__ = [
    "SpinUp",
    "KANE_RYAN_BANERJEE",
    "hub_beam",
    "Response",
    "model_response",
    "ancf_response",
    "reference_estimate",
    "check_study",
]


@dataclass(frozen=True)
class SpinUp:
    """The beam and the hub's prescribed rate profile (module docstring).

    Attributes
    ----------
    length, rho_A, EI, EA : float
        [m], [kg/m], [N m^2], [N].
    rate, ramp : float
        The final rate W [rad/s] and the time T of the rise [s].
    """

    length: float = 10.0
    rho_A: float = 1.2
    EI: float = 1.4e4
    EA: float = 2.8e7
    rate: float = 6.0
    ramp: float = 15.0

    def hub(self, t):
        """(theta, theta', theta'') of the hub at time t [rad, rad/s, rad/s^2]."""
        W, T = self.rate, self.ramp
        if t <= T:
            a = 2.0 * math.pi / T
            theta = W / T * (t * t / 2.0 + (math.cos(a * t) - 1.0) / (a * a))
            return theta, W / T * (t - math.sin(a * t) / a), W / T * (1.0 - math.cos(a * t))
        return W * t - W * T / 2.0, W, 0.0


#: The case of Kane, Ryan and Banerjee (1987).
KANE_RYAN_BANERJEE = SpinUp()


def hub_beam(case: SpinUp = KANE_RYAN_BANERJEE, n_modes=5, stiffening=True):
    """The description of the case: a hub (``mount = 0``) and one clamped-free beam.

    The hub's mass and inertia are placeholders: its motion is prescribed.
    """
    beam = LinkBody(
        flexible=True,
        mass=case.rho_A * case.length,
        length=case.length,
        EI=case.EI,
        n_modes=n_modes,
        shapes="clamped-free",
        name="beam",
    )
    return Description(
        base=Base(mass=1.0, inertia=1.0, mount=0.0),
        links=(beam,),
        name="spin-up beam",
        stiffening=stiffening,
    )


@dataclass(frozen=True)
class Response:
    """The beam's tip over time, in the hub's axes.

    Attributes
    ----------
    t : (k,) ndarray
    tip_deflection : (k,) ndarray
        The tip's lateral displacement from the hub's axis [m].
    tip_axial : (k,) ndarray
        The tip's position along the hub's axis minus L [m] (its foreshortening, and
        the stretch in the reference).
    label : str
    """

    t: np.ndarray
    tip_deflection: np.ndarray
    tip_axial: np.ndarray
    label: str


def _check_times(t):
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size < 2 or t[0] != 0.0 or not np.all(np.diff(t) > 0):
        raise ParameterError(
            "times: expected increasing sample times from 0 (a 1-D array of at least 2)"
        )
    return t


def model_response(description, t, case: SpinUp = KANE_RYAN_BANERJEE, rtol=1e-9,
                   first_order=False):  # fmt: skip
    """The assumed-modes model's tip with the hub's motion prescribed.

    Parameters
    ----------
    description : Description
        `hub_beam` (with or without the stiffening).
    t : (k,) array_like
        Output times from 0 [s].
    first_order : bool
        With the stiffening, leave out the foreshortening's inertia terms of third and
        fourth order in xi (those of the integrals P and Q, ``spacerobot.model.shortening``):
        the consistent first-order model, whose energy is of second order in xi.

    Returns
    -------
    Response
        ``tip_deflection`` is ``Phi(L)^T xi`` and ``tip_axial`` the foreshortening
        ``-1/2 xi^T H xi`` (zero for the linear model, which has none).
    """
    from scipy.integrate import solve_ivp

    from spacerobot.model.robot import Robot

    t = _check_times(t)
    robot = Robot(description=description)
    n, nr = robot.n, robot.n_rigid
    if nr != 4:
        raise ParameterError(
            f"robot {description.name!r}: chain {robot.chain.key}: expected a hub and one link"
        )
    K = robot.model.K[nr:, nr:]
    q, qd, qdd_r = np.zeros(n), np.zeros(n), np.zeros(nr)
    higher = shortening.link_layout(robot.chain, robot.model.kernels.constants)
    if first_order and not higher:
        raise ParameterError(
            f"robot {description.name!r}: first_order = True needs the stiffening "
            "(a linear model has no terms of higher order to leave out)"
        )

    def rates(time, state):
        th, thd, thdd = case.hub(time)
        q[2] = q[3] = th
        qd[2] = qd[3] = thd
        qdd_r[2] = qdd_r[3] = thdd
        xi, xid = state[: n - nr], state[n - nr :]
        q[nr:], qd[nr:] = xi, xid
        M = robot.mass_matrix(q)
        h = robot.velocity_term(q, qd)
        if first_order:
            M, h = M.copy(), h.copy()
            X, x = np.zeros_like(M), np.zeros_like(h)
            for args in higher:
                shortening.add_mass_matrix(q, robot.model.p, X, *args)
                shortening.add_velocity_term(q, qd, robot.model.p, x, *args)
            M -= X
            h -= x
        rhs = -(M[nr:, :nr] @ qdd_r + h[nr:] + K @ xi)
        return np.concatenate([xid, np.linalg.solve(M[nr:, nr:], rhs)])

    sol = solve_ivp(
        rates, (0.0, t[-1]), np.zeros(2 * (n - nr)), "DOP853", t_eval=t, rtol=rtol, atol=1e-12
    )
    if not sol.success:
        raise SolverError(f"spin-up: the integration failed: {sol.message}")
    arm = robot.model.arms[0]
    xi = sol.y[: n - nr]
    if description.stiffening:
        axial = -0.5 * np.einsum("ik,ij,jk->k", xi, arm.slopes, xi)
    else:
        axial = np.zeros(xi.shape[1])
    label = "assumed modes, " + ("stiffened" if description.stiffening else "linear")
    label += ", first order" if first_order else ""
    return Response(sol.t, arm.tip @ xi, axial, f"{label} (N = {robot.modes[0]})")


# ------------------------------------------------------------------ the reference

#: Gauss points per element of the reference's elastic forces.
GAUSS_POINTS = 5


def _hermite(xi, h):
    """Cubic Hermite shape functions on [0, h] and their first two x-derivatives at xi = x/h."""
    S = np.array([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                  h * (-(xi**2) + xi**3)])  # fmt: skip
    S1 = np.array([-6 * xi + 6 * xi**2, h * (1 - 4 * xi + 3 * xi**2), 6 * xi - 6 * xi**2,
                   h * (-2 * xi + 3 * xi**2)]) / h  # fmt: skip
    S2 = np.array([-6 + 12 * xi, h * (-4 + 6 * xi), 6 - 12 * xi, h * (-2 + 6 * xi)]) / h**2
    return S, S1, S2


@njit(cache=True)
def _elastic_forces(e, n_el, S1, S2, w, EA, EI, Q):
    """-dU/de of the cable: U = 1/2 int EA eps^2 + EI kappa^2 dx, eps = (r'.r' - 1)/2,
    kappa = r' x r''. e holds [r, r'] per node (4 per node); Q is overwritten."""
    Q[:] = 0.0
    for el in range(n_el):
        base = 4 * el
        for g in range(w.shape[0]):
            r1x = r1y = r2x = r2y = 0.0
            for k in range(4):
                ex, ey = e[base + 2 * k], e[base + 2 * k + 1]
                r1x += S1[g, k] * ex
                r1y += S1[g, k] * ey
                r2x += S2[g, k] * ex
                r2y += S2[g, k] * ey
            eps = 0.5 * (r1x * r1x + r1y * r1y - 1.0)
            kap = r1x * r2y - r1y * r2x
            a, b = w[g] * EA * eps, w[g] * EI * kap
            for k in range(4):
                i = base + 2 * k
                Q[i] -= a * S1[g, k] * r1x + b * (S1[g, k] * r2y - S2[g, k] * r1y)
                Q[i + 1] -= a * S1[g, k] * r1y + b * (-S1[g, k] * r2x + S2[g, k] * r1x)


@njit(cache=True)
def _ancf_run(e, ed, n_el, S1, S2, w, EA, EI, Minv_ff, M_fp, hub, dt, every, out):
    """RK4 on the free coordinates (from index 4) with the clamp prescribed by `hub`
    (theta, theta', theta'' at each half step, 2 per step); writes [tip r, theta] every
    `every` steps into out."""
    nf = e.shape[0] - 4
    Q = np.zeros(e.shape[0])
    k1 = np.zeros((2, nf))
    k2 = np.zeros((2, nf))
    k3 = np.zeros((2, nf))
    k4 = np.zeros((2, nf))
    x = np.zeros(e.shape[0])
    ep = np.zeros(4)
    n_steps = (hub.shape[0] - 1) // 2

    def accel(x, th, thd, thdd, k):
        _elastic_forces(x, n_el, S1, S2, w, EA, EI, Q)
        c, s = math.cos(th), math.sin(th)
        ep[0] = 0.0
        ep[1] = 0.0
        ep[2] = -s * thdd - c * thd * thd
        ep[3] = c * thdd - s * thd * thd
        for i in range(nf):
            acc = 0.0
            for m in range(nf):
                rhs = Q[4 + m]
                for p in range(4):
                    rhs -= M_fp[m, p] * ep[p]
                acc += Minv_ff[i, m] * rhs
            k[1, i] = acc

    row = 0
    for step in range(n_steps):
        if step % every == 0:
            out[row, 0] = e[-4]
            out[row, 1] = e[-3]
            out[row, 2] = hub[2 * step, 0]
            row += 1
        th0, thd0, thdd0 = hub[2 * step, 0], hub[2 * step, 1], hub[2 * step, 2]
        thh, thdh, thddh = hub[2 * step + 1, 0], hub[2 * step + 1, 1], hub[2 * step + 1, 2]
        th1, thd1, thdd1 = hub[2 * step + 2, 0], hub[2 * step + 2, 1], hub[2 * step + 2, 2]
        # stage 1
        x[:] = e
        accel(x, th0, thd0, thdd0, k1)
        k1[0, :] = ed[4:]
        # stage 2
        for i in range(nf):
            x[4 + i] = e[4 + i] + 0.5 * dt * k1[0, i]
        x[2], x[3] = math.cos(thh), math.sin(thh)
        accel(x, thh, thdh, thddh, k2)
        for i in range(nf):
            k2[0, i] = ed[4 + i] + 0.5 * dt * k1[1, i]
        # stage 3
        for i in range(nf):
            x[4 + i] = e[4 + i] + 0.5 * dt * k2[0, i]
        accel(x, thh, thdh, thddh, k3)
        for i in range(nf):
            k3[0, i] = ed[4 + i] + 0.5 * dt * k2[1, i]
        # stage 4
        for i in range(nf):
            x[4 + i] = e[4 + i] + dt * k3[0, i]
        x[2], x[3] = math.cos(th1), math.sin(th1)
        accel(x, th1, thd1, thdd1, k4)
        for i in range(nf):
            k4[0, i] = ed[4 + i] + dt * k3[1, i]
        for i in range(nf):
            e[4 + i] += dt / 6.0 * (k1[0, i] + 2 * k2[0, i] + 2 * k3[0, i] + k4[0, i])
            ed[4 + i] += dt / 6.0 * (k1[1, i] + 2 * k2[1, i] + 2 * k3[1, i] + k4[1, i])
        e[2], e[3] = math.cos(th1), math.sin(th1)
        ed[2], ed[3] = -math.sin(th1) * thd1, math.cos(th1) * thd1
    if n_steps % every == 0:
        out[row, 0] = e[-4]
        out[row, 1] = e[-3]
        out[row, 2] = hub[2 * n_steps, 0]
    return row + 1


def ancf_response(duration, case: SpinUp = KANE_RYAN_BANERJEE, elements=10, dt=2.5e-5,
                  every=400):  # fmt: skip
    """The reference: `elements` ANCF cable elements, RK4 with step `dt` [s].

    Returns
    -------
    Response
        Sampled every ``every * dt`` seconds up to `duration`.
    """
    elements = _check_elements(elements)
    n_steps = int(round(duration / dt))
    if n_steps < 1 or abs(n_steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ParameterError(f"duration = {duration!r}: expected a positive multiple of dt = {dt}")
    L, h = case.length, case.length / elements
    n_dof = 4 * (elements + 1)
    tg, wg = leggauss(GAUSS_POINTS)
    xg = 0.5 * (tg + 1.0)
    S, S1, S2 = (np.ascontiguousarray(a.T) for a in _hermite(xg, h))  # (points, 4)
    w = 0.5 * h * wg
    # constant mass matrix: int rho A S^T S dx per element, 2-D (x and y alike)
    Me = case.rho_A * (S.T * w) @ S  # (4, 4) on one direction
    M = np.zeros((n_dof, n_dof))
    for el in range(elements):
        idx = np.array([4 * el + 2 * k + d for k in range(4) for d in (0, 1)])
        blk = np.kron(Me, np.eye(2))
        M[np.ix_(idx, idx)] += blk
    Minv_ff = np.linalg.inv(M[4:, 4:])
    M_fp = np.ascontiguousarray(M[4:, :4])
    # straight beam along the x axis at rest
    e = np.zeros(n_dof)
    for node in range(elements + 1):
        e[4 * node] = node * h
        e[4 * node + 2] = 1.0
    ed = np.zeros(n_dof)
    hub = np.array([case.hub(k * dt / 2.0) for k in range(2 * n_steps + 1)])
    out = np.zeros((n_steps // every + 1, 3))
    rows = _ancf_run(e, ed, elements, S1, S2, w, case.EA, case.EI, Minv_ff, M_fp, hub, dt,
                     every, out)  # fmt: skip
    out = out[:rows]
    t = np.arange(rows) * every * dt
    bad = ~np.isfinite(out).all(axis=1)
    if bad.any():
        raise SolverError(
            f"elements = {elements}: the ANCF reference diverged by t = {t[bad.argmax()]:g} s: "
            f"its RK4 step dt = {dt:g} s does not resolve the fastest mode of {elements} "
            "elements; expected fewer elements (40 run)"
        )
    c, s = np.cos(out[:, 2]), np.sin(out[:, 2])
    along = c * out[:, 0] + s * out[:, 1]
    lateral = -s * out[:, 0] + c * out[:, 1]
    return Response(t, lateral, along - L, f"reference: {elements} ANCF elements")


def _check_elements(elements, name="elements"):
    if isinstance(elements, bool) or not isinstance(elements, int) or elements < 1:
        raise ParameterError(f"{name} = {elements!r}: expected an int >= 1")
    return elements


#: Seconds per RK4 step of the reference with E elements: ``a + b E + c (4 E)^2`` (the
#: elastic forces, then the solve with the constant mass matrix), measured on the project's
#: 2-core machine at E = 10, 20, 40, 60 and 120 (within 30 %).
_STEP_COST = (1e-5, 5.7e-7, 4.3e-9)

#: The reference's RK4 step [s] in the study.
REFERENCE_STEP = 2.5e-5


def reference_estimate(elements, duration=20.0, dt=REFERENCE_STEP):
    """(bytes, seconds) the ANCF reference of `elements` elements needs over `duration`:
    its dense mass matrix and inverse, the hub's prescribed motion at every half step, and
    ``duration / dt`` RK4 steps at `_STEP_COST`."""
    steps = duration / dt
    n = 4.0 * (elements + 1)
    memory = 3 * n * n * 8 + (2 * steps + 1) * 3 * 8
    a, b, c = _STEP_COST
    return memory, steps * (a + b * elements + c * (4.0 * elements) ** 2)


# ------------------------------------------------------------------ the study

#: The table's times [s].
TABLE_TIMES = tuple(float(k) for k in range(0, 21, 2))


@dataclass(frozen=True)
class SpinUpStudy:
    """The reference and the model with and without the stiffening on common times.

    Attributes
    ----------
    reference, stiffened, linear : Response
    first_order : Response
        The stiffened model without its inertia terms of third and fourth order in xi
        (`model_response`, ``first_order=True``).
    """

    reference: Response
    stiffened: Response
    linear: Response
    first_order: Response

    def max_difference(self, model="stiffened"):
        """max |`model` - reference| of the tip deflection [m] (`model` one of the
        attributes), and max |reference|."""
        d = np.abs(getattr(self, model).tip_deflection - self.reference.tip_deflection)
        return float(d.max()), float(np.abs(self.reference.tip_deflection).max())

    def table(self):
        """A markdown table of the tip deflections at `TABLE_TIMES`, and of the tip's axial
        motion (the reference's foreshortening and stretch, the model's foreshortening)."""
        t = self.reference.t
        rows = [
            "| t [s] | reference [m] | stiffened [m] | first order [m] | linear [m] "
            "| reference axial [m] | stiffened axial [m] |",
            "|---|---|---|---|---|---|---|",
        ]
        for time in TABLE_TIMES:
            k = int(np.argmin(np.abs(t - time)))
            if abs(t[k] - time) > 1e-9:
                continue
            rows.append(
                f"| {time:g} | {self.reference.tip_deflection[k]:.4f} | "
                f"{self.stiffened.tip_deflection[k]:.4f} | "
                f"{self.first_order.tip_deflection[k]:.4f} | {self.linear.tip_deflection[k]:.4g} | "
                f"{self.reference.tip_axial[k]:.2e} | {self.stiffened.tip_axial[k]:.2e} |"
            )
        return "\n".join(rows)


def check_study(n_modes=5, elements=10, duration=20.0, limits=None, names=("n_modes", "elements")):
    """Refuse a study that cannot run, before any work; returns its (bytes, seconds) estimate.

    Parameters
    ----------
    n_modes, elements, duration
        As `spinup_study`.
    limits : RunLimits, optional
        ``spacerobot.simulation.limits.check_budget``: the reference's estimate
        (`reference_estimate`) against them.
    names : (str, str)
        How the messages name `n_modes` and `elements` (``"--modes"``, ``"--elements"``).

    Raises
    ------
    ParameterError
    """
    from spacerobot.model.parameters import check_n_modes
    from spacerobot.simulation.limits import check_budget

    check_n_modes(n_modes, names[0])
    E = _check_elements(elements, names[1])
    memory, seconds = reference_estimate(E, duration)
    check_budget(
        memory,
        seconds,
        limits,
        f"{names[1]} = {E}: the matrices of the ANCF reference",
        f"{names[1]} = {E}: the ANCF reference of {duration / REFERENCE_STEP:.3g} RK4 steps",
    )
    return memory, seconds


def spinup_study(duration=20.0, n_modes=5, elements=10, case: SpinUp = KANE_RYAN_BANERJEE):
    """Run the reference and the three models (`SpinUpStudy`), sampled every 0.1 s."""
    reference = ancf_response(duration, case, elements=elements, dt=REFERENCE_STEP, every=4000)
    t = reference.t
    stiffened = model_response(hub_beam(case, n_modes, stiffening=True), t, case)
    linear = model_response(hub_beam(case, n_modes, stiffening=False), t, case)
    first = model_response(hub_beam(case, n_modes), t, case, first_order=True)
    return SpinUpStudy(reference, stiffened, linear, first)


#: N of the model in `convergence_rows`.
CONVERGENCE_MODES = (3, 5, 8)


def convergence_rows(duration=10.0, modes=CONVERGENCE_MODES, elements=(10, 20)):
    """How far the numbers are converged, over the first `duration` s (the peak is at 7 s).

    Returns
    -------
    reference_change : float
        max |tip deflection| difference of the references with ``elements[0]`` and
        ``elements[1]`` elements [m].
    rows : list of (N, max |stiffened - finer reference|) [m]
    """
    coarse = ancf_response(duration, elements=elements[0], every=4000)
    fine = ancf_response(duration, elements=elements[1], every=4000)
    change = float(np.abs(coarse.tip_deflection - fine.tip_deflection).max())
    rows = []
    for N in modes:
        m = model_response(hub_beam(n_modes=N), fine.t)
        rows.append((N, float(np.abs(m.tip_deflection - fine.tip_deflection).max())))
    return change, rows
