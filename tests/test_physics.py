"""First-principles checks of the equations of motion (docs/model.md §1, §4).

Every check compares the model with something computed another way, from the
kinematics and mechanics alone:

1. the kinetic energy ``1/2 qd' M qd`` against a direct sum of ``1/2 m |V|^2``
   over the bodies, the arms integrated by Gauss quadrature of the hand-made
   velocity field of ``root_i + C_i^T [x, w_i(x)]``;
2. M symmetric positive definite;
3. ``Mdot - 2C`` skew-symmetric (C in Christoffel form), Mdot by differences;
4. energy conserved by the free motion, the RK4 drift falling at order 4;
5. linear and angular momentum conserved under internal torques, the angular
   momentum formula ``p_phi`` first checked against ``sum m r x V``;
6. very stiff arms reproduce the rigid robot;
7. arm 1 with the rest locked against the exact clamped-free beam with a tip
   mass.

Checks 1-6 run on the asymmetric dissertation robot and on every shipped
description (``spacerobot/robots/``: other chains, a payload), N = 3 per link.
"""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from numpy.polynomial.legendre import leggauss
from scipy.optimize import brentq

import spacerobot
from spacerobot.model.description import SHIPPED, load_planar
from spacerobot.model.dynamics import Stages, rk4_run
from spacerobot.model.modes import shape_functions

N_MODES = 3


# Parameters with every body different from its neighbour (arm 1 != arm 2,
# nonzero base first moment), so that a swapped index or a dropped term shows.
@pytest.fixture(scope="module")
def robot():
    """Dissertation parameters, N = 3."""
    return spacerobot.Robot(n_modes=N_MODES)


@pytest.fixture(scope="module")
def asym(asymmetric):
    """Asymmetric parameters (conftest.ASYMMETRIC), N = 3."""
    params = spacerobot.Parameters(n_modes=N_MODES, **asymmetric)
    return spacerobot.Robot(params=params)


@pytest.fixture(scope="module", params=("asymmetric",) + SHIPPED)
def body(request, asymmetric):
    """Each robot the checks run on: the asymmetric dissertation robot and every shipped
    description (spacerobot/robots/), N = 3 modes on each flexible link."""
    if request.param == "asymmetric":
        return spacerobot.Robot(params=spacerobot.Parameters(n_modes=N_MODES, **asymmetric))
    return spacerobot.Robot(description=request.param, n_modes=N_MODES)


def random_state(rng, n, xi_scale=0.05, rate_scale=0.3, n_rigid=6):
    """A state with angles anywhere, deflections of order xi_scale."""
    ne, na = n - n_rigid, n_rigid - 2
    q = np.concatenate(
        [rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, na), xi_scale * rng.standard_normal(ne)]
    )
    qd = np.concatenate(
        [rate_scale * rng.standard_normal(n_rigid), xi_scale * rng.standard_normal(ne)]
    )
    return q, qd


def robot_state(rng, robot, **kw):
    return random_state(rng, robot.n, n_rigid=robot.n_rigid, **kw)


# ------------------------------------------------------------ kinematics by hand


def rot(th):
    """C^T(th): body axes to inertial axes (docs/model.md §1)."""
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


SKEW = np.array([[0.0, -1.0], [1.0, 0.0]])  # d/dth rot(th) = SKEW rot(th)


def rigid_points(m, S, I):
    """Two point masses (body axes) with mass m, first moment S and moment of inertia I.

    Masses m/2 at a +- b with a = S/m, |b|^2 = I/m - |a|^2 give sum m = m,
    sum m r = S and sum m |r|^2 = I: in the plane these three numbers fix the
    kinetic energy and angular momentum of a rigid body.
    """
    a = np.asarray(S, float) / m
    b2 = I / m - a @ a
    assert b2 > 0, "a rigid body needs I >= |S|^2 / m"
    b = np.array([0.3, 0.8]) / np.hypot(0.3, 0.8) * math.sqrt(b2)
    return np.array([m / 2, m / 2]), np.array([a + b, a - b])


def mass_points(robot, q, qd, nodes=80):
    """Masses, inertial positions and velocities of a discretisation of the robot.

    Rigid bodies are replaced by point masses with the same m, S, I; each flexible
    link by the Gauss-Legendre nodes of its length, weighted by rho * w_k (the
    quadrature of int rho (...) dx). Velocities are differentiated by hand from
    R + C0^T [0, L0] (joint 1), root_i + C_i^T [x, w_i(x)] (flexible links),
    root_i + C_i^T r (rigid links), joint i + 1 at x = L_i. A payload is two more
    point masses at the far end of the last link. Any chain, read from
    ``robot.description``.
    """
    d = robot.description
    nr = robot.n_rigid
    R, Rd = q[0:2], qd[0:2]
    th, thd = q[2:nr], qd[2:nr]
    C = [rot(t) for t in th]
    slices = robot.chain.elastic_slices()

    masses, pos, vel = [], [], []

    def rigid(m, S, I, ref, refd, k):
        mk, rk = rigid_points(m, S, I)
        for mm, r in zip(mk, rk):
            masses.append(mm)
            pos.append(ref + C[k] @ r)
            vel.append(refd + thd[k] * SKEW @ C[k] @ r)

    b = d.base
    rigid(b.mass, list(b.first_moment), b.inertia, R, Rd, 0)

    root = R + C[0] @ np.array([0.0, b.mount])
    rootd = Rd + thd[0] * SKEW @ C[0] @ np.array([0.0, b.mount])
    t, w = leggauss(nodes)
    for k, link in enumerate(d.links, start=1):
        L = link.length
        if not link.flexible:
            rigid(link.mass, [link.first_moment, 0.0], link.inertia, root, rootd, k)
            end, endd = np.array([L, 0.0]), np.zeros(2)
        else:
            N, shapes = link.n_modes, link.shapes
            xi, xid = q[slices[k]], qd[slices[k]]
            x = 0.5 * L * (t + 1.0)
            wx = 0.5 * L * w * (link.mass / L)
            phi = shape_functions(N, x, L, family=shapes)  # (N, nodes)
            defl, defld = xi @ phi, xid @ phi  # w(x), dw/dt(x)
            body = np.stack([x, defl])  # body-axes positions (2, nodes)
            bodyd = np.stack([np.zeros_like(x), defld])
            masses.extend(wx)
            pos.extend((root[:, None] + C[k] @ body).T)
            vel.extend((rootd[:, None] + thd[k] * SKEW @ C[k] @ body + C[k] @ bodyd).T)
            tip = shape_functions(N, L, L, family=shapes)[:, 0]
            end, endd = np.array([L, xi @ tip]), np.array([0.0, xid @ tip])
        if k == len(d.links) and d.payload is not None:
            p = d.payload
            rigid(p.mass, [p.mass * L, 0.0], p.inertia + p.mass * L * L, root, rootd, k)
        # next root: the far end of this link
        root, rootd = root + C[k] @ end, rootd + thd[k] * SKEW @ C[k] @ end + C[k] @ endd
    return np.array(masses), np.array(pos), np.array(vel)


def kinematic_energy(robot, q, qd):
    m, _, v = mass_points(robot, q, qd)
    return 0.5 * np.sum(m * np.sum(v * v, axis=1))


def kinematic_momenta(robot, q, qd):
    """Linear momentum sum m V and angular momentum about O, sum m (r x V)."""
    m, r, v = mass_points(robot, q, qd)
    lin = (m[:, None] * v).sum(axis=0)
    ang = np.sum(m * (r[:, 0] * v[:, 1] - r[:, 1] * v[:, 0]))
    return lin, ang


def model_momenta(robot, q, qd):
    """Momenta from the model: p = M qd; p_phi conjugate to a rotation of everything.

    Rotating the whole system by dphi about O moves R by dphi SKEW R
    (dx0 = -y0 dphi, dy0 = x0 dphi) and turns every absolute angle by dphi;
    the body-frame deflections xi do not change. Hence
    p_phi = sum_j p_j dq_j/dphi = x0 p_y0 - y0 p_x0 + p_th0 + ... + p_th3 (to th_L).
    """
    p = robot.mass_matrix(q) @ qd
    return p[0:2], q[0] * p[1] - q[1] * p[0] + p[2 : robot.n_rigid].sum()


# ----------------------------------------------------------------- 1. energy


def test_kinetic_energy_from_kinematics(body):
    """1/2 qd' M qd = sum 1/2 m |V|^2 from the kinematics (docs/model.md §1, §6).

    Tolerance 1e-12 relative: T is a sum of positive terms (no cancellation),
    the quadrature (80 nodes, integrands e^(2 lambda_3 x / L) times trig) is
    converged to ~1e-15 and the shape functions are accurate to a few ulp, so
    only rounding (~1e-15) is left; observed 5e-16.
    """
    rng = np.random.default_rng(1)
    errors = []
    for _ in range(5):
        q, qd = robot_state(rng, body, xi_scale=0.3, rate_scale=1.0)
        T_model = body.kinetic_energy(q, qd)
        T_kin = kinematic_energy(body, q, qd)
        errors.append(abs(T_model - T_kin) / T_kin)
    assert max(errors) < 1e-12, errors


def test_kinetic_energy_each_rate(body):
    """The same, one rate at a time and in pairs: every diagonal entry and
    every off-diagonal coupling of M is checked, not just one quadratic form."""
    rng = np.random.default_rng(2)
    q, _ = robot_state(rng, body, xi_scale=0.3)
    n = body.n
    M = body.mass_matrix(q)
    eye = np.eye(n)
    # T(e_i) = M_ii / 2, T(e_i + e_j) = (M_ii + M_jj)/2 + M_ij.
    Mk = np.empty((n, n))
    diag = np.array([2 * kinematic_energy(body, q, eye[i]) for i in range(n)])
    for i in range(n):
        for j in range(n):
            Mk[i, j] = (
                diag[i]
                if i == j
                else (kinematic_energy(body, q, eye[i] + eye[j]) - 0.5 * (diag[i] + diag[j]))
            )
    # Entries are compared to the scale of their row and column
    # (sqrt(M_ii M_jj) bounds |M_ij| for an SPD M). The polarisation
    # T(e_i + e_j) - T(e_i) - T(e_j) cancels up to the larger diagonal, so
    # rounding is ~1e-15 of sqrt(M_ii M_jj) times the diagonal ratio; 1e-10.
    scale = np.sqrt(np.outer(np.diag(Mk), np.diag(Mk)))
    err = np.abs(M - Mk) / scale
    assert err.max() < 1e-10, np.unravel_index(err.argmax(), err.shape)


# ----------------------------------------------------------------- 2. M SPD


def test_mass_matrix_symmetric_positive_definite(robot, body):
    rng = np.random.default_rng(3)
    for r in (robot, body):
        for _ in range(10):
            q, _ = robot_state(rng, r, xi_scale=0.2)
            M = r.mass_matrix(q)
            # Each entry is printed from one expression per (i, j) pair or
            # mirrored; asymmetry beyond rounding (1e-14 of max|M|) is a bug.
            assert np.abs(M - M.T).max() <= 1e-14 * np.abs(M).max()
            lam = np.linalg.eigvalsh(M)
            # T > 0 for every nonzero rate: the smallest eigenvalue must be
            # positive and well above eigvalsh's rounding (~1e-16 max|lam|).
            assert lam.min() > 1e-10 * lam.max(), lam


# ----------------------------------------------------------------- 3. Mdot - 2C


def test_mdot_minus_2c_skew(robot, body):
    """With C in Christoffel form, Mdot - 2C is skew-symmetric.

    Mdot = dM/dq . qd by central differences with step h along qd:
    truncation error h^2/6 M''' ~ 1e-8 |M| for h = 1e-4 (M is trigonometric in
    the angles and quadratic in xi, with rates of order 1), rounding
    eps |M| / h ~ 1e-12 |M|. Tolerance 1e-6 |Mdot|. Also C qd = velocity_term.
    """
    rng = np.random.default_rng(4)
    h = 1e-4
    for r in (robot, body):
        for _ in range(5):
            q, qd = robot_state(rng, r, xi_scale=0.2, rate_scale=1.0)
            Mdot = (r.mass_matrix(q + h * qd) - r.mass_matrix(q - h * qd)) / (2 * h)
            C = r.coriolis_matrix(q, qd)
            S = Mdot - 2 * C
            assert np.abs(S + S.T).max() < 1e-6 * np.abs(Mdot).max()
            # and Mdot is C + C^T (the Christoffel identity), again to O(h^2)
            assert np.abs(Mdot - C - C.T).max() < 1e-6 * np.abs(Mdot).max()
            hv = r.velocity_term(q, qd)
            assert np.abs(C @ qd - hv).max() <= 1e-12 * np.abs(hv).max()


def test_velocity_term_from_lagrange(body):
    """h = Mdot qd - dT/dq (Lagrange), both terms by differences of M.

    dT/dq_k = 1/2 qd' dM/dq_k qd; central differences with h = 1e-5,
    truncation ~1e-10 relative; tolerance 1e-7 of max|Mdot qd|.
    """
    rng = np.random.default_rng(5)
    h = 1e-5
    n = body.n
    for _ in range(3):
        q, qd = robot_state(rng, body, xi_scale=0.2, rate_scale=1.0)
        Mdot = (body.mass_matrix(q + h * qd) - body.mass_matrix(q - h * qd)) / (2 * h)
        dT = np.empty(n)
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            dM = (body.mass_matrix(q + e) - body.mass_matrix(q - e)) / (2 * h)
            dT[k] = 0.5 * qd @ dM @ qd
        expected = Mdot @ qd - dT
        got = body.velocity_term(q, qd)
        assert np.abs(got - expected).max() < 1e-7 * np.abs(Mdot @ qd).max()


# ----------------------------------------------------------------- integration helpers


def integrate(robot, q0, qd0, F, dt, t_end):
    """RK4 with constant real forces F; returns the states (steps+1, 2n) including x0."""
    k = robot.model.kernels
    n = robot.n
    steps = int(round(t_end / dt))
    x = np.concatenate([q0, qd0]).astype(np.float64)
    out = np.empty((steps + 1, 2 * n))
    out[0] = x
    Q = robot.generalized_forces(F)
    st = Stages(n)
    taken = rk4_run(
        k.mass_matrix,
        k.velocity_term,
        x,
        Q,
        robot.model.p,
        robot.model.K,
        dt,
        steps,
        out[1:],
        *st.args(),
    )
    assert taken == steps
    return out


def free_state(robot):
    """A moving state with small deflections (angles 0.1, 0.4, -0.3, 0.2, ... by link)."""
    nr, ne = robot.n_rigid, robot.n - robot.n_rigid
    angles = np.resize([0.1, 0.4, -0.3, 0.2], nr - 2)
    rates = np.resize([0.1, -0.2, 0.15, 0.3], nr - 2)
    q = np.concatenate([[0.3, -0.2], angles, np.full(ne, 0.01)])
    qd = np.concatenate([[0.05, -0.03], rates, np.zeros(ne)])
    return q, qd


# ----------------------------------------------------------------- 4. energy conservation


def highest_frequency(robot, q):
    """Largest omega of K x = omega^2 M(q) x (the unlocked, free-floating model)."""
    return math.sqrt(
        scipy.linalg.eigh(robot.model.K, robot.mass_matrix(q), eigvals_only=True).max()
    )


DTS = (0.005, 0.0025, 0.00125)


def test_energy_conservation_rk4_order(body):
    """Free motion (F = 0) conserves T + V; RK4's drift falls ~16-32x per halving.

    The highest frequency of the free N = 3 model is ~100 rad/s, so the dts
    give omega dt = 0.5, 0.25, 0.125 (bodyptotic regime; asserted). The drift
    there (1e-4 .. 1e-7 of E) is far above rounding (~1e-16 E per step, a
    few hundred steps). Ratio > 10 required: order 4 gives 16 (32 for the
    linear part, whose RK4 energy error per step is (omega dt)^6 / 72);
    order 3 would give 8.
    """
    assert_energy_drift_order_4(body)


def assert_energy_drift_order_4(robot):
    """The free motion from `free_state` over 0.5 s at each of `DTS`: the relative energy
    drift measurable, below 1e-3, and falling more than 10x per halving of dt."""
    n = robot.n
    q0, qd0 = free_state(robot)
    assert highest_frequency(robot, q0) * DTS[0] < 0.55
    E0 = robot.energy(q0, qd0)
    drifts = []
    for dt in DTS:
        out = integrate(robot, q0, qd0, np.zeros(n), dt, 0.5)
        E = np.array([robot.energy(x[:n], x[n:]) for x in out])
        drifts.append(np.abs(E - E0).max() / E0)
    ratios = [drifts[i] / drifts[i + 1] for i in range(len(drifts) - 1)]
    print("energy drift", drifts, "ratios", ratios)
    assert drifts[-1] > 1e-11, "drift at the smallest dt is at rounding: choose larger dts"
    assert drifts[0] < 1e-3
    assert min(ratios) > 10, (drifts, ratios)


# ----------------------------------------------------------------- 5. momentum


def test_momentum_formulas_from_kinematics(body):
    """(M qd)[0:2] = sum m V and p_phi = sum m r x V, at random states.

    Tolerance 1e-10 relative to the size of each momentum: same argument as
    the kinetic energy check.
    """
    rng = np.random.default_rng(6)
    for _ in range(5):
        q, qd = robot_state(rng, body, xi_scale=0.3, rate_scale=1.0)
        lin_k, ang_k = kinematic_momenta(body, q, qd)
        lin_m, ang_m = model_momenta(body, q, qd)
        m, r, v = mass_points(body, q, qd)
        scale_lin = np.sum(m * np.linalg.norm(v, axis=1))
        scale_ang = np.sum(m * np.linalg.norm(r, axis=1) * np.linalg.norm(v, axis=1))
        assert np.abs(lin_k - lin_m).max() < 1e-10 * scale_lin
        assert abs(ang_k - ang_m) < 1e-10 * scale_ang


def internal_forces(robot):
    """Constant motor torques (40, -25, 8, 12, ... N m) and piezo moments (3, -2, ...)."""
    nr, ne = robot.n_rigid, robot.n - robot.n_rigid
    return np.concatenate([[0, 0, 0], np.resize([40.0, -25.0, 8.0, 12.0], nr - 3),
                           np.resize([3.0, -2.0], ne)])  # fmt: skip


def test_momentum_conservation_internal_torques(body):
    """Joint torques and piezo moments are internal: momenta stay constant.

    Fx = Fy = M0 = 0 and M1, M2, M3, tau constant. The drift of each momentum,
    relative to a momentum scale, must fall at RK4's order: ratio > 10 per
    halving of dt.
    """
    n, nr = body.n, body.n_rigid
    q0, qd0 = free_state(body)
    F = internal_forces(body)
    # The generalized forces sum to zero along a translation and a rotation
    # of everything (they do no work in a rigid motion).
    Q = body.generalized_forces(F)
    assert abs(Q[0]) < 1e-14 and abs(Q[1]) < 1e-14 and abs(Q[2:nr].sum()) < 1e-12
    lin0, ang0 = model_momenta(body, q0, qd0)
    m, r, v = mass_points(body, q0, qd0)
    scale_lin = np.sum(m * np.linalg.norm(v, axis=1))
    scale_ang = np.sum(m * np.linalg.norm(r, axis=1) * np.linalg.norm(v, axis=1))
    drift_lin, drift_ang = [], []
    for dt in DTS:
        out = integrate(body, q0, qd0, F, dt, 0.5)
        lin, ang = zip(*(model_momenta(body, x[:n], x[n:]) for x in out))
        drift_lin.append(np.abs(np.array(lin) - lin0).max() / scale_lin)
        drift_ang.append(np.abs(np.array(ang) - ang0).max() / scale_ang)
    print("linear momentum drift", drift_lin, "angular", drift_ang)
    for d in (drift_lin, drift_ang):
        assert d[0] < 1e-4
        assert d[-1] > 1e-12, "drift at rounding level: choose larger dts"
        assert min(d[i] / d[i + 1] for i in range(len(d) - 1)) > 10, d
    # The torques do move the system: the rigid rates change by O(1).
    assert np.abs(out[-1, n + 2 : n + nr] - qd0[2:nr]).max() > 0.05


# ----------------------------------------------------------------- 6. rigid limit


def rigid_dynamics(robot, qr, qdr, Qr):
    """Accelerations of the rigid robot M0 qdd + C0 qd = Q_r (partition_rigid)."""
    nr = robot.n_rigid
    M0 = np.zeros((nr, nr))
    C0 = np.zeros((nr, nr))
    robot.model.kernels.partition_rigid(qr, qdr, robot.model.p, M0, C0)
    return np.linalg.solve(M0, Qr - C0 @ qdr)


def rigid_rk4(robot, qr, qdr, Qr, dt, t_end):
    """RK4 of the rigid robot; the states at every step, the initial one included."""
    x = np.concatenate([qr, qdr])
    out = [x]
    for _ in range(int(round(t_end / dt))):

        def f(x):
            nr = robot.n_rigid
            return np.concatenate([x[nr:], rigid_dynamics(robot, x[:nr], x[nr:], Qr)])

        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


STIFF = (1, 1e4, 1e6)
SAMPLE = 1e-3  # the rigid reference's step and the times compared


@pytest.fixture(scope="module", params=SHIPPED)
def stiff_robots(request):
    """{factor: robot} of one shipped description with every EI times the factor, N = 3."""
    d = load_planar(request.param).with_modes(N_MODES)

    def stiffer(f):
        links = tuple(
            dataclasses.replace(lk, EI=lk.EI * f) if lk.flexible else lk for lk in d.links
        )
        return spacerobot.Robot(description=dataclasses.replace(d, links=links))

    return {f: stiffer(f) for f in STIFF}


def joint_torques(robot):
    """Motor torques 30, -20, 10, 15, ... N m on joints 1..L, nothing else."""
    nr = robot.n_rigid
    return np.concatenate(
        [[0, 0, 0], np.resize([30.0, -20.0, 10.0, 15.0], nr - 3), np.zeros(robot.n - nr)]
    )


def rigid_state(robot):
    nr = robot.n_rigid
    qr = np.concatenate([[0.3, -0.2, 0.1], np.resize([0.7, -0.4, 0.5], nr - 3)])
    qdr = np.concatenate([[0.05, -0.03, 0.2], np.resize([-0.3, 0.25, 0.4], nr - 3)])
    return qr, qdr


def test_stiff_arms_quasistatic_accelerations(stiff_robots):
    """At the quasi-static deflection, stiff arms give the rigid accelerations.

    At q_e = 0 the stiffness does not act (K q = 0): the accelerations there do
    not depend on EI at all (checked first, exactly), and qdd_e is O(1) whatever
    EI, so the rigid limit is not reached at q_e = 0. It is reached at the
    deflection that makes qdd_e = 0 to first order,
    q_e* = K_e^-1 (Q_e - h_e - M_er qdd_r0) = O(1/EI): there the flexible model's
    qdd_r differs from the rigid robot's qdd_r0 by O(|q_e*|) = O(1/EI). Checked:
    relative error < 1e-4 at EI x 1e6 and falling ~100x from EI x 1e4 to 1e6.
    """
    soft = stiff_robots[1]
    nr, ne = soft.n_rigid, soft.n - soft.n_rigid
    qr, qdr = rigid_state(soft)
    F = joint_torques(soft)
    q0 = np.concatenate([qr, np.zeros(ne)])
    qd0 = np.concatenate([qdr, np.zeros(ne)])
    # at q_e = 0, EI is invisible
    a_soft = soft.forward_dynamics(q0, qd0, F)
    errs = {}
    for f, r in stiff_robots.items():
        if f == 1:
            continue
        assert np.array_equal(r.mass_matrix(q0), soft.mass_matrix(q0))
        np.testing.assert_allclose(r.forward_dynamics(q0, qd0, F), a_soft, rtol=1e-9, atol=1e-12)
        Q = r.generalized_forces(F)
        a0 = rigid_dynamics(r, qr, qdr, Q[:nr])
        M = r.mass_matrix(q0)
        h = r.velocity_term(q0, qd0)
        Ke = r.model.K[nr:, nr:]
        qe = np.linalg.solve(Ke, Q[nr:] - h[nr:] - M[nr:, :nr] @ a0)
        a = r.forward_dynamics(np.concatenate([qr, qe]), qd0, F)
        errs[f] = (
            np.abs(a[:nr] - a0).max() / np.abs(a0).max(),
            np.abs(a[nr:]).max() / np.abs(a_soft[nr:]).max(),
        )
    print("quasi-static rigid limit: rel err of qdd_r, |qdd_e| / |qdd_e(EI)|", errs)
    lo, hi = STIFF[1:]
    assert errs[hi][0] < 1e-4 and errs[hi][1] < 1e-4
    assert errs[lo][0] / errs[hi][0] > 30 and errs[lo][1] / errs[hi][1] > 30


def test_stiff_arms_follow_rigid_motion(stiff_robots):
    """Over 0.1 s from q_e = 0, the rigid coordinates of stiff arms track the rigid robot.

    Released from q_e = 0, a stiff arm oscillates about its quasi-static
    deflection at omega ~ sqrt(EI): q_e = O(1/EI), and the rigid coordinates
    feel it through O(1) accelerations at frequency omega, i.e. O(1/omega^2)
    = O(1/EI) in position and O(1/omega) in rate. The errors are the largest
    over the samples every 1 ms (an oscillating error read at one instant can
    hit a node). Checked: position error < 1e-5 of the rigid displacement at
    EI x 1e6, falling > 30x from 1e4 to 1e6; the rate error falls > 5x
    (O(1/sqrt(EI)) gives 10x). RK4 step omega_max dt <= 0.5, omega_max the
    highest frequency of the free model at the start (5.2e3 rad/s at EI x 1e4,
    5.2e4 at EI x 1e6 for the dissertation's robot).
    """
    t_end = 0.1
    errs = {}
    for f, r in stiff_robots.items():
        if f == 1:
            continue
        n, nr = r.n, r.n_rigid
        qr, qdr = rigid_state(r)
        F = joint_torques(r)
        q0 = np.concatenate([qr, np.zeros(n - nr)])
        w_max = highest_frequency(r, q0)
        substeps = math.ceil(SAMPLE * w_max / 0.5)
        out = integrate(r, q0, np.concatenate([qdr, np.zeros(n - nr)]), F,
                        SAMPLE / substeps, t_end)[::substeps]  # fmt: skip
        xr = rigid_rk4(r, qr, qdr, r.generalized_forces(F)[:nr], SAMPLE, t_end)
        disp = np.abs(xr[-1, :nr] - qr).max()
        errs[f] = (
            np.abs(out[:, :nr] - xr[:, :nr]).max() / disp,
            np.abs(out[:, n : n + nr] - xr[:, nr:]).max() / np.abs(xr[-1, nr:] - qdr).max(),
        )
    print("rigid-motion tracking: rel err of q_r, qd_r", errs)
    lo, hi = STIFF[1:]
    assert errs[hi][0] < 1e-5
    assert errs[lo][0] / errs[hi][0] > 30
    assert errs[lo][1] / errs[hi][1] > 5


# ----------------------------------------------------------------- 7. frequencies


def clamped_tip_mass_roots(mass_ratio, count):
    """Roots of 1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0, mu = M_t / m.

    Divided by cosh l so the function stays O(1): the roots are bracketed by
    a fine scan for sign changes and refined with brentq.
    """

    def g(l):
        return (
            1.0 / math.cosh(l)
            + math.cos(l)
            + mass_ratio * l * (math.cos(l) * math.tanh(l) - math.sin(l))
        )

    grid = np.linspace(1e-3, 40.0, 40001)
    vals = np.array([g(l) for l in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if fa * fb < 0:
            roots.append(brentq(g, a, b, xtol=1e-15, rtol=1e-15))
            if len(roots) == count:
                return np.array(roots)
    raise AssertionError("not enough roots")


@pytest.fixture(scope="module")
def frequency_robots():
    return {N: spacerobot.Robot(n_modes=N) for N in (1, 3, 5)}


def test_arm1_block_is_beam_plus_tip_mass(frequency_robots):
    """The xi1-xi1 block of M is rho int Phi Phi' + (m2 + m3) Pt Pt', whatever q_r.

    With th1 fixed, joint 2 moves by C1^T [0, u12d]; with th2, th3 and xi2
    fixed, arm 2 and body 3 translate with it (mass m2 + m3, no rotation, so
    no rotary inertia); the base and angles do not enter the xi1d xi1d
    coefficient (|C1^T v| = |v|). Checked against shape functions integrated
    here (96 nodes), to 1e-12 of the block's largest entry.
    """
    for N, r in frequency_robots.items():
        P = r.description.to_parameters()
        t, w = leggauss(96)
        x = 0.5 * P.L1 * (t + 1)
        phi = shape_functions(N, x, P.L1)
        tip = shape_functions(N, P.L1, P.L1)[:, 0]
        expected = (P.m1 / P.L1) * (phi * (0.5 * P.L1 * w)) @ phi.T + (P.m2 + P.m3) * np.outer(
            tip, tip
        )
        rng = np.random.default_rng(7)
        for q in [np.zeros(r.n), np.concatenate([rng.uniform(-2, 2, 6), np.zeros(2 * N)])]:
            block = r.mass_matrix(q)[6 : 6 + N, 6 : 6 + N]
            assert np.abs(block - expected).max() < 1e-12 * np.abs(expected).max()


def test_arm1_frequencies_clamped_beam_with_tip_mass(frequency_robots):
    """sqrt(eig(K_11, M_11)) against the exact clamped-free beam with a tip mass.

    Arm 1 clamped at joint 1 (base, th1 locked), carrying at its tip arm 2 and
    body 3, which translate with it (th2, th3, xi2 locked): M_t = m2 + m3 and
    no rotary inertia (previous test). Exact: omega = l^2 sqrt(EI / (rho L^4)).
    Rayleigh-Ritz gives upper bounds that fall as N grows. Tolerances from
    the observed convergence (N = 1, 3, 5: omega_1 errors 1e-2, 7e-4, 3.4e-6;
    omega_2 errors 1e-2 (N = 3), 4.8e-5 (N = 5)): with N = 3 within 2e-3 and
    2e-2, with N = 5 within 1e-5 and 1e-4, and each error falls > 10x from
    N = 3 to N = 5 (a wrong tip mass or a missing term would stall at a
    fixed error instead of converging to the exact value).
    """
    P = frequency_robots[1].description.to_parameters()
    rho = P.m1 / P.L1
    roots = clamped_tip_mass_roots((P.m2 + P.m3) / P.m1, 2)
    exact = roots**2 * math.sqrt(P.EI1 / (rho * P.L1**4))
    errors = {}
    for N, r in frequency_robots.items():
        M = r.mass_matrix(np.zeros(r.n))[6 : 6 + N, 6 : 6 + N]
        K = r.model.K[6 : 6 + N, 6 : 6 + N]
        w = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real))
        k = min(N, 2)
        assert np.all(w[:k] >= exact[:k] * (1 - 1e-12)), (w, exact)  # Ritz upper bounds
        errors[N] = (w[:k] - exact[:k]) / exact[:k]
    print("exact", exact, "Ritz relative errors", errors)
    assert errors[3][0] < 2e-3 and errors[3][1] < 2e-2
    assert errors[5][0] < 1e-5 and errors[5][1] < 1e-4
    assert errors[3][0] < errors[1][0]
    assert np.all(errors[5] * 10 < errors[3])
