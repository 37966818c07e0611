"""The spatial model (docs/spatial.md §5) against independent references and physics.

1. The rigid limit equals Pinocchio's free-flyer model (arbitrary axes, offsets, joint
   frames and inertia tensors): M, the nonlinear effects and forward dynamics to 1e-12.
2. A spatial description of a planar robot (axes all z) equals the planar model to 1e-12,
   and a motion that starts in the plane stays there.
3. The kinetic energy and the momenta equal sums over the bodies' mass points.
4. Free motion conserves energy and both momenta at RK4's order; the quaternion stays unit.
5. A clamped flexible link's frequencies in each plane and in torsion are the exact beam's.
Plus the descriptions' TOML, bad input and the generated kernels' freshness.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from spatial_refs import (
    pinocchio_model,
    random_flexible_chain,
    random_inertia,
    random_rigid_chain,
    random_state,
    to_pinocchio,
)

from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.description import load_planar
from spacerobot.model.modes import shape_functions
from spacerobot.model.robot import Robot
from spacerobot.model.spatial.description import (
    SHIPPED_SPATIAL,
    Bending,
    Joint,
    SpatialBase,
    SpatialDescription,
    SpatialLink,
    SpatialPayload,
    Torsion,
    load_spatial,
)
from spacerobot.model.spatial.embedding import PlanarEmbedding
from spacerobot.model.spatial.model import torsion_shapes

pin = pytest.importorskip("pinocchio")

ROOT = Path(__file__).resolve().parent.parent


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


# ------------------------------------------------------------------ 1. Pinocchio


def _pinocchio_frame(robot, q, nu):
    """M, h and the map T (nu = T nu_pin) in Pinocchio's coordinates."""
    qp, vp, R = to_pinocchio(q, nu)
    T = np.eye(robot.nv)
    T[:3, :3] = R
    Tdot_v = np.zeros(robot.nv)
    Tdot_v[:3] = R @ np.cross(vp[3:6], vp[:3])
    return qp, vp, T, Tdot_v


@pytest.mark.parametrize("n_links, payload", [(1, False), (3, True), (7, False)])
def test_rigid_limit_equals_pinocchio(n_links, payload):
    """M, C nu (Pinocchio's nonlinearEffects, gravity off) and forward dynamics (aba) at
    random states: 1e-12 relative. Pinocchio's free-flyer speeds are the base's velocity
    and angular velocity in base axes; ours have the velocity in inertial axes: nu = T nu_p
    with T = diag(R, I), so M_p = T^T M T and h_p = T^T (h + M Tdot nu_p)."""
    rng = np.random.default_rng(10 + n_links)
    d = random_rigid_chain(rng, n_links)
    if payload:
        d = SpatialDescription(d.base, d.links, SpatialPayload(7.0, random_inertia(rng, 1.0)))
    robot = Robot(description=d)
    model = pinocchio_model(d)
    data = model.createData()
    worst = np.zeros(3)
    for _ in range(4):
        q, nu = random_state(rng, robot, rate=1.5)
        qp, vp, T, Tdot_v = _pinocchio_frame(robot, q, nu)
        M = robot.mass_matrix(q)
        Mp = pin.crba(model, data, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        h = robot.velocity_term(q, nu)
        hp = pin.nonLinearEffects(model, data, qp, vp)
        u = rng.normal(size=robot.nu) * 5.0
        nudot = robot.forward_dynamics(q, nu, u)
        tau_p = T.T @ u  # the base's force in its axes, torques as they are
        ap = pin.aba(model, data, qp, vp, tau_p)
        errors = (
            rel(T.T @ M @ T, Mp),
            rel(T.T @ (h + M @ Tdot_v), hp),
            rel(np.linalg.solve(T, nudot - Tdot_v), ap),
        )
        worst = np.maximum(worst, errors)
    print(f"{n_links} links: M, h, forward dynamics against Pinocchio: {worst}")
    assert np.all(worst < 1e-12), worst


def test_end_effector_and_jacobian_equal_pinocchio():
    """The output frame's pose and its LOCAL_WORLD_ALIGNED Jacobian, against a frame added
    to Pinocchio's model at the last link's far end."""
    rng = np.random.default_rng(3)
    d = random_rigid_chain(rng, 4)
    robot = Robot(description=d)
    model = pinocchio_model(d)
    fid = model.addFrame(
        pin.Frame(
            "tip", model.njoints - 1, 0, pin.SE3(np.eye(3), np.array([d.links[-1].length, 0, 0])),
            pin.FrameType.OP_FRAME,
        )
    )  # fmt: skip
    data = model.createData()
    for _ in range(3):
        q, nu = random_state(rng, robot)
        qp, vp, T, _ = _pinocchio_frame(robot, q, nu)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        Tref = data.oMf[fid].homogeneous
        assert np.abs(robot.output_frame(q) - Tref).max() < 1e-12 * max(1, np.abs(Tref).max())
        Jp = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
        J = robot.frame_jacobian(q)
        assert rel(J @ T, Jp) < 1e-12


# ------------------------------------------------------------------ 2. the plane


PLANAR_CASES = [("three-link", 3, 2), ("dissertation", 2, 2), ("one-flexible-arm", 3, None)]


@pytest.mark.parametrize("name, n_modes, out_of_plane", PLANAR_CASES)
def test_planar_description_equals_the_planar_model(name, n_modes, out_of_plane):
    """M, h = C qd, K and forward dynamics under the same forces, at random states: 1e-12
    relative after the constant map of coordinates."""
    from spacerobot import Robot

    planar = Robot(description=load_planar(name).with_modes(n_modes))
    spatial = Robot(
        description=SpatialDescription.from_planar(planar.description, out_of_plane=out_of_plane)
    )
    embed = PlanarEmbedding(planar.description, spatial.description)
    A = embed.A
    rng = np.random.default_rng(5)
    worst = np.zeros(4)
    for _ in range(3):
        p = rng.normal(size=planar.n) * 0.3
        pdot = rng.normal(size=planar.n) * 0.5
        q, nu = embed.configuration(p), embed.speeds(pdot)
        F = rng.normal(size=planar.model.G.shape[1])
        pdd = planar.forward_dynamics(p, pdot, F)
        nudot = spatial.forward_dynamics(q, nu, embed.inputs(F))
        errors = (
            rel(A.T @ spatial.mass_matrix(q) @ A, planar.mass_matrix(p)),
            rel(A.T @ spatial.velocity_term(q, nu), planar.velocity_term(p, pdot)),
            rel(A.T @ spatial.stiffness_matrix() @ A, planar.stiffness_matrix()),
            rel(nudot, A @ pdd),
        )
        worst = np.maximum(worst, errors)
    print(f"{name}: M, h, K, forward dynamics against the planar model: {worst}")
    assert np.all(worst < 1e-12), worst


def test_a_planar_motion_stays_in_the_plane():
    """0.3 s of the three-link robot with out-of-plane bending from an in-plane state under
    in-plane forces: z, the base's tilt and every out-of-plane deflection stay exactly 0,
    and the in-plane motion follows the planar model's RK4 at the same dt to 1e-10."""
    from test_physics import integrate

    from spacerobot import Robot
    from spacerobot.simulation.spatial import integrate_free

    planar = Robot(description=load_planar("three-link").with_modes(3))
    spatial = Robot(description=SpatialDescription.from_planar(planar.description, out_of_plane=2))
    embed = PlanarEmbedding(planar.description, spatial.description)
    A = embed.A
    rng = np.random.default_rng(8)
    p = rng.normal(size=planar.n) * 0.2
    pdot = rng.normal(size=planar.n) * 0.3
    F = rng.normal(size=planar.model.G.shape[1])
    dt, t_end = 1e-3, 0.3
    ref = integrate(planar, p, pdot, F, dt, t_end)
    q, nu = embed.configuration(p), embed.speeds(pdot)
    out = integrate_free(spatial, q, nu, embed.inputs(F), dt, t_end)
    nq = spatial.nq
    in_plane = np.abs(A).sum(axis=1) > 0
    assert np.all(out[:, nq:][:, ~in_plane] == 0.0)
    assert np.all(out[:, [2, 4, 5]] == 0.0)  # z, qx, qy
    nu_ref = ref[:, planar.n :] @ A.T
    assert rel(out[:, nq:], nu_ref) < 1e-10
    th0 = 2 * np.arctan2(out[:, 6], out[:, 3])
    assert np.abs(th0 - ref[:, 2]).max() < 1e-10


# ------------------------------------------------------------------ 3. mass points


def mass_points(robot, q):
    """Every body at q, independent of the kernels (the frames, the shape functions and the
    descriptions only): ("rigid", frame, m, centre, I_c) or ("beam", frame, point masses,
    points in body axes, torsion, (first torsion index, chi at the points), weights)."""
    T = robot.frames(q)
    d = robot.description
    L = d.n_links
    eta = q[7 + L :]
    bodies = [("rigid", T[0], d.base.mass, np.array(d.base.centre), d.base.inertia)]
    k0 = 0
    for i, lk in enumerate(d.links, start=1):
        if not lk.flexible:
            m, c, I = lk.mass, np.array(lk.centre), lk.inertia  # noqa: E741
            if i == L and d.payload is not None:  # one rigid body of both
                p = d.payload
                pc = np.array([lk.length, 0, 0])
                mt = m + p.mass
                ct = (m * c + p.mass * pc) / mt
                shift = lambda mm, r: mm * (r @ r * np.eye(3) - np.outer(r, r))  # noqa: E731
                I = I + shift(m, c - ct) + p.inertia + shift(p.mass, pc - ct)  # noqa: E741
                m, c = mt, ct
            bodies.append(("rigid", T[i], m, c, I))
            continue
        x, w = np.polynomial.legendre.leggauss(64)
        x = 0.5 * lk.length * (x + 1)
        w = 0.5 * lk.length * w
        r = np.zeros((x.size, 3))
        r[:, 0] = x
        k = k0
        for axis, plane in ((1, lk.bending_y), (2, lk.bending_z)):
            if plane:
                phi = shape_functions(plane.modes, x, lk.length, 0, plane.shapes)
                r[:, axis] = eta[k : k + plane.modes] @ phi
                k += plane.modes
        twist = None
        if lk.torsion:
            twist = (k, torsion_shapes(lk.torsion.modes, x, lk.length, 0, lk.torsion.shapes))
        bodies.append(("beam", T[i], w * lk.mass / lk.length, r, lk.torsion, twist, w))
        k0 += lk.n_modes
    return bodies


def point_energy_momentum(robot, q, nu, h=1e-5):
    """T, P and H from the bodies' points, velocities by central differences along q."""
    qdot = robot.configuration_rate(q, nu)
    plus, minus = mass_points(robot, q + h * qdot), mass_points(robot, q - h * qdot)
    here = mass_points(robot, q)
    L = robot.description.n_links
    etad = nu[6 + L :]
    T, P, H = 0.0, np.zeros(3), np.zeros(3)
    for b0, b1, b2 in zip(here, plus, minus):
        F0, F1, F2 = b0[1], b1[1], b2[1]
        R, o = F0[:3, :3], F0[:3, 3]
        Rdot = (F1[:3, :3] - F2[:3, :3]) / (2 * h)
        odot = (F1[:3, 3] - F2[:3, 3]) / (2 * h)
        W = R.T @ Rdot
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])  # body axes
        if b0[0] == "rigid":
            m, c, I = b0[2], b0[3], b0[4]  # noqa: E741
            xc = o + R @ c
            vc = odot + Rdot @ c
            T += 0.5 * m * vc @ vc + 0.5 * w @ I @ w
            P += m * vc
            H += m * np.cross(xc, vc) + R @ (I @ w)
        else:
            mw, r = b0[2], b0[3]
            x = o + r @ R.T
            v = b1[1][:3, 3] + b1[3] @ b1[1][:3, :3].T - b2[1][:3, 3] - b2[3] @ b2[1][:3, :3].T
            v /= 2 * h
            T += 0.5 * np.sum(mw * np.sum(v * v, axis=1))
            P += mw @ v
            H += np.sum(mw[:, None] * np.cross(x, v), axis=0)
            tor, twist = b0[4], b0[5]
            if tor is not None:
                k, chi = twist
                n, wg = tor.modes, b0[6]
                spin = w[0] + etad[k : k + n] @ chi  # the sections' rate about x
                T += 0.5 * tor.inertia * np.sum(wg * spin * spin)
                H += R @ np.array([tor.inertia * np.sum(wg * spin), 0.0, 0.0])
    return T, P, H


def test_energy_and_momenta_equal_sums_over_mass_points():
    """1/2 nu^T M nu and the momenta of `momentum` against the bodies' points (rigid bodies
    by their mass centre and tensor, the beams by 64 Gauss points with the shape functions,
    the sections' twist by its rotary inertia), velocities by central differences (h = 1e-5,
    an error of order h^2 = 1e-10 relative): 1e-8 relative."""
    rng = np.random.default_rng(21)
    robot = Robot(description=random_flexible_chain(rng))
    for _ in range(3):
        q, nu = random_state(rng, robot, rate=0.7, deflection=0.1)
        T, P, H = point_energy_momentum(robot, q, nu)
        Pm, Hm = robot.momentum(q, nu)
        errors = (
            abs(robot.kinetic_energy(q, nu) - T) / T,
            np.abs(Pm - P).max() / np.abs(P).max(),
            np.abs(Hm - H).max() / np.abs(H).max(),
        )
        print("T, P, H against the mass points:", errors)
        assert max(errors) < 1e-8, errors


def test_inverse_dynamics_is_the_mass_matrix_times_the_accelerations_plus_the_bias():
    """`dynamics.inverse_dynamics` (body by body, no M) against M vdot + h from
    `mass_and_bias`, on random chains in random states: to rounding."""
    from spacerobot.model.spatial import dynamics

    rng = np.random.default_rng(32)
    for _ in range(3):
        robot = Robot(description=random_flexible_chain(rng))
        A, W = robot.model.arrays, dynamics.workspace(robot.model)
        q, nu = random_state(rng, robot, rate=0.7, deflection=0.1)
        a, tau = rng.normal(size=robot.nv), np.empty(robot.nv)
        dynamics.mass_and_bias(q, nu, A, W)
        expected = W.M @ a + W.h
        dynamics.inverse_dynamics(q, nu, a, A, W, tau)
        assert np.abs(tau - expected).max() < 1e-13 * np.abs(expected).max()


def test_jacobian_equals_the_rate_of_the_output_frame():
    """J nu against central differences of the output frame along q (flexible last link)."""
    rng = np.random.default_rng(4)
    d = random_flexible_chain(rng)
    d = SpatialDescription(d.base, d.links[:3], name="flexible last")
    robot = Robot(description=d)
    q, nu = random_state(rng, robot, deflection=0.1)
    qdot, h = robot.configuration_rate(q, nu), 1e-6
    T1, T2 = robot.output_frame(q + h * qdot), robot.output_frame(q - h * qdot)
    R = robot.output_frame(q)[:3, :3]
    v = (T1[:3, 3] - T2[:3, 3]) / (2 * h)
    W = (T1[:3, :3] - T2[:3, :3]) / (2 * h) @ R.T
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    Jnu = robot.frame_jacobian(q) @ nu
    assert np.abs(Jnu - np.concatenate([v, w])).max() < 1e-8 * np.abs(Jnu).max()


def test_jacobian_bias_is_the_rate_of_the_jacobian_along_the_motion():
    """Jdot nu against central differences of J(q) nu along qdot (nu held), and the whole
    quaternion's rate and all)."""
    rng = np.random.default_rng(9)
    robot = Robot(description=random_flexible_chain(rng))
    q, nu = random_state(rng, robot, deflection=0.1)
    qdot, h = robot.configuration_rate(q, nu), 1e-6
    ref = (robot.frame_jacobian(q + h * qdot) - robot.frame_jacobian(q - h * qdot)) @ nu / (2 * h)
    bias = robot.frame_jacobian_bias(q, nu)
    assert np.abs(bias - ref).max() < 1e-7 * np.abs(ref).max()


# ------------------------------------------------------------------ 4. conservation


def test_free_motion_conserves_energy_and_momenta_at_rk4_order():
    """Free motion of a chain with both planes and torsion (no input): the drifts of T + V,
    P and H fall more than 10x per halving of dt (order 4 gives 16), and the quaternion's
    norm is 1 to rounding at every step. Internal inputs (joint torques, piezo moments) do
    not change the momenta (checked at the smallest dt)."""
    from spacerobot.simulation.spatial import integrate_free

    rng = np.random.default_rng(7)
    robot = Robot(description=random_flexible_chain(rng))
    q0, nu0 = random_state(rng, robot, rate=0.3, deflection=0.02)
    nq = robot.nq
    w_max = math.sqrt(
        scipy.linalg.eigh(robot.model.K, robot.mass_matrix(q0), eigvals_only=True).max()
    )
    dts = [0.6 / w_max / 2**k for k in range(3)]
    E0 = robot.energy(q0, nu0)
    P0, H0 = robot.momentum(q0, nu0)
    drifts = []
    for dt in dts:
        out = integrate_free(robot, q0, nu0, np.zeros(robot.nu), dt, 0.4)
        assert np.abs(np.linalg.norm(out[:, 3:7], axis=1) - 1).max() < 1e-14
        E = [robot.energy(x[:nq], x[nq:]) for x in out]
        PH = [np.concatenate(robot.momentum(x[:nq], x[nq:])) for x in out]
        drifts.append(
            (
                np.abs(np.array(E) - E0).max() / E0,
                np.abs(np.array(PH)[:, :3] - P0).max() / np.abs(P0).max(),
                np.abs(np.array(PH)[:, 3:] - H0).max() / np.abs(H0).max(),
            )
        )
    drifts = np.array(drifts)
    print("drifts (E, P, H) per dt", dts, drifts)
    assert drifts[0, 0] < 1e-4 and drifts[-1, 0] > 1e-13
    assert np.all(drifts[:-1, 0] / drifts[1:, 0] > 10)
    # the momenta: conserved to the integrator's order too (or to rounding)
    for j in (1, 2):
        d = drifts[:, j]
        assert np.all((d[:-1] / d[1:] > 10) | (d[1:] < 1e-12)), d
    u = np.zeros(robot.nu)
    u[6:] = rng.normal(size=robot.nu - 6) * 5.0  # joint torques and piezo moments
    out = integrate_free(robot, q0, nu0, u, dts[-1], 0.4)
    PH = np.array([np.concatenate(robot.momentum(x[:nq], x[nq:])) for x in out])
    print("momenta drift with internal inputs", np.abs(PH - np.concatenate([P0, H0])).max(0))
    assert np.abs(PH[:, :3] - P0).max() < 1e-6 * np.abs(P0).max()
    assert np.abs(PH[:, 3:] - H0).max() < 1e-6 * np.abs(H0).max()
    E = np.array([robot.energy(x[:nq], x[nq:]) for x in out])
    assert np.abs(E - E0).max() > 1e3 * drifts[-1, 0] * E0  # the inputs do work


# ------------------------------------------------------------------ 5. the beam


CLAMPED_FREE = (1.8751040687119611, 4.6940911329741746, 7.8547574382376126, 10.995540734875467)


def test_clamped_link_frequencies_in_each_plane_and_in_torsion():
    """A flexible link on a base and joint held still (``locked``): with the clamped-free
    eigenfunctions as shapes the frequencies are the exact beam's, (beta_k L)^2
    sqrt(EI / rho L^4) in each plane, and the shaft's (2k - 1) pi / 2L sqrt(GJ / j)."""
    L, m, EIy, EIz, GJ, j = 6.0, 30.0, 4e3, 9e3, 2e3, 0.25
    link = SpatialLink(
        True, m, L, Joint(axis=(0, 0, 1), position=(0, 0, 0)),
        bending_y=Bending(EIz, 4, "clamped-free"), bending_z=Bending(EIy, 4, "clamped-free"),
        torsion=Torsion(GJ, j, 3), name="link",
    )  # fmt: skip
    d = SpatialDescription(SpatialBase(mass=50.0, inertia=(10, 10, 10)), (link,))
    w = np.sort(Robot(description=d).natural_frequencies(locked=True))
    rho = m / L
    exact = [b * b * math.sqrt(E / (rho * L**4)) for b in CLAMPED_FREE for E in (EIz, EIy)]
    exact += [(2 * k - 1) * math.pi / (2 * L) * math.sqrt(GJ / j) for k in (1, 2, 3)]
    assert np.abs(w - np.sort(exact)).max() < 1e-10 * max(exact)


def _shaft_with_a_tip_body(n, family):
    """Locked frequencies of a shaft (GJ 5e3, j 0.02, L 10) on a held base with a rigid tip
    body of 0.1 kg m^2 about the shaft's axis, and the exact ones, from beta tan beta =
    j L / J_tip, w = beta / L sqrt(GJ / j)."""
    from scipy.optimize import brentq

    GJ, j, L, J_tip = 5e3, 0.02, 10.0, 0.1
    shaft = SpatialLink(True, 100.0, L, torsion=Torsion(GJ, j, n, family), name="shaft")
    tip = SpatialLink(False, 1.0, 0.2, centre=(0.1, 0, 0), inertia=(J_tip, 1, 1), name="tip")
    w = Robot(description=SpatialDescription(SpatialBase(), (shaft, tip))).natural_frequencies()
    root = lambda b: b * math.tan(b) - j * L / J_tip  # noqa: E731
    betas = [brentq(root, k * math.pi + 1e-9, (k + 0.5) * math.pi - 1e-9) for k in range(3)]
    return np.sort(w)[:3], np.array(betas) / L * math.sqrt(GJ / j)


def test_torsion_with_a_body_beyond_the_tip_converges_with_the_linear_shape():
    """The sines all have zero twist rate at the tip, which a tip body's inertia loads: the
    first frequency converges as 1/n (4e-3 too high at 8 modes). The linear family (x / L,
    then the sines) frees the tip's twist rate: 1e-6 at 3 modes, and the first three
    frequencies within 2e-5 at 8. Both from above (Rayleigh-Ritz)."""
    errors = {}
    for family in ("sines", "linear"):
        for n in (3, 8):
            w, exact = _shaft_with_a_tip_body(n, family)
            errors[family, n] = (w[:n] - exact[:n]) / exact[:n]
            assert (errors[family, n] > 0).all()
    print({k: np.round(v, 9).tolist() for k, v in errors.items()})
    assert errors["sines", 8][0] > 3e-3 and errors["sines", 8][0] > 0.3 * errors["sines", 3][0]
    assert errors["linear", 3][0] < 2e-6 and errors["linear", 8].max() < 2e-5


def test_quasi_comparison_shapes_give_the_exact_first_two_frequencies_per_plane():
    """The dissertation's functions (Eq. 2.11) hold the clamped-free eigenfunctions 1 and 2
    (its k = 1 and 3), so from N = 3 on the first two frequencies of each plane are the
    exact beam's; with N = 2 the second one is above it."""
    L, m, EI = 10.0, 100.0, 1e4
    exact = [b * b * math.sqrt(EI / (m / L * L**4)) for b in CLAMPED_FREE[:2]]
    for n in (2, 3, 5):
        link = SpatialLink(True, m, L, Joint(position=(0, 0, 0)), bending_y=Bending(EI, n),
                           bending_z=Bending(EI, n), name="arm")  # fmt: skip
        d = SpatialDescription(SpatialBase(), (link,))
        w = np.sort(Robot(description=d).natural_frequencies())
        assert abs(w[0] - w[1]) < 1e-12 * w[0]  # the two planes alike
        assert abs(w[0] - exact[0]) < 1e-10 * exact[0]
        if n >= 3:
            assert abs(w[2] - exact[1]) < 1e-10 * exact[1]
        else:
            assert w[2] > exact[1] * (1 + 1e-3)


# ------------------------------------------------------------------ descriptions


def test_every_shipped_spatial_description_loads_and_has_a_positive_mass_matrix():
    assert "spatial-dissertation" in SHIPPED_SPATIAL
    for name in SHIPPED_SPATIAL:
        robot = Robot(description=name)
        M = robot.mass_matrix(robot.zero_configuration())
        assert np.linalg.eigvalsh(M).min() > 0
        assert robot.description.source == name


def test_robot_on_a_spatial_description_is_one_robot_whatever_the_file_name(tmp_path):
    import spacerobot

    robot = spacerobot.Robot(description="spatial-dissertation")
    assert type(robot) is spacerobot.Robot and robot.spatial
    assert robot.description.key == "S-F4.4-F4.4-R"
    text = (ROOT / "spacerobot/robots/spatial/spatial-dissertation.toml").read_text()
    for name in ("mine.toml", "mine.robot"):  # the kind is read from the content
        (tmp_path / name).write_text(text)
        assert Robot.from_toml(tmp_path / name).spatial
        assert Robot(description=tmp_path / name).key == "S-F4.4-F4.4-R"
    assert Robot(description=load_spatial(tmp_path / "mine.toml")).spatial
    with pytest.raises(ParameterError, match="n_modes"):
        Robot(description="spatial-dissertation", n_modes=3)


BAD = [
    ({"spatial": True, "base": {"mass": -1}}, "base.mass = -1.0"),
    ({"spatial": True, "link": [{"type": "rigid", "mass": 1, "length": 1}]},
     "inertia is missing"),
    ({"spatial": True, "link": [{"type": "rigid", "mass": 1, "length": 1,
                                 "inertia": [1, 1, 5]}]}, "triangle inequality"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1}]},
     "needs bending_y"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1,
                                 "bending_y": {"EI": 1, "modes": 9}}]}, "modes = 9"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1,
                                 "bending_y": {"modes": 2}}]}, "EI is missing"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1,
                                 "bending_y": {"EI": 1, "modes": 2, "actuators": [0.5]}}]},
     "expected 2 abscissae"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1,
                                 "bending_y": {"EI": 1, "modes": 1}},
                                {"type": "rigid", "mass": 1, "length": 1, "inertia": [1, 1, 1],
                                 "joint": {"position": [1, 0, 0]}}]}, "leave position out"),
    ({"spatial": True, "link": [{"type": "rigid", "mass": 1, "length": 1, "inertia": [1, 1, 1],
                                 "joint": {"axis": [0, 0, 0]}}]}, "nonzero vector"),
    ({"spatial": True, "link": [{"type": "rigid", "mass": 1, "length": 1, "inertia": [1, 1, 1],
                                 "colour": "red"}]}, "unknown key 'colour'"),
    ({"link": []}, "spatial = None"),
    ({"spatial": True, "link": [{"type": "flexible", "mass": 1, "length": 1,
                                 "torsion": {"GJ": 1, "inertia": 1, "modes": 2,
                                             "shapes": "cosines"}}]},
     "shapes = 'cosines': expected one of 'sines', 'linear'"),
]  # fmt: skip


@pytest.mark.parametrize("document, message", BAD)
def test_bad_spatial_descriptions_are_refused_naming_the_value(document, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace("[", r"\[")):
        SpatialDescription.from_dict(document, "bad.toml")


def test_bad_states_are_refused_naming_the_value():
    robot = Robot(description="spatial-dissertation")
    q = robot.zero_configuration()
    with pytest.raises(ParameterError, match="unit quaternion"):
        robot.mass_matrix(np.concatenate([q[:3], [2.0, 0, 0, 0], q[7:]]))
    with pytest.raises(ValueError, match=r"expected shape \(25,\)"):
        robot.velocity_term(q, np.zeros(24))
    with pytest.raises(ScenarioError, match="spatial robot 'nowhere'"):
        load_spatial("nowhere")


# ------------------------------------------------------------------ generated


def test_the_spatial_kernels_are_fresh(tmp_path):
    """generated/spatial is what derive.spatial writes today, to the byte."""
    import sympy as sp

    import derive.spatial

    committed = ROOT / "generated" / "spatial"
    head = (committed / "bodies.py").read_text().splitlines()[:6]
    if not any(f"SymPy {sp.__version__}," in line for line in head):
        pytest.skip(f"generated/spatial was written by another SymPy than {sp.__version__}")
    derive.spatial.generate(tmp_path, log=lambda *a: None)
    for name in ("bodies.py", "__init__.py"):
        assert (tmp_path / name).read_text() == (committed / name).read_text(), (
            "generated/spatial is stale: run make derive and commit"
        )


def test_running_a_spatial_robot_imports_no_sympy():
    import subprocess

    code = (
        "import sys, numpy as np\n"
        "from spacerobot import Robot\n"
        "r = Robot(description='spatial-dissertation')\n"
        "r.mass_matrix(r.zero_configuration())\n"
        "assert 'sympy' not in sys.modules, 'sympy imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_the_rigid_limit_is_the_flexible_robot_undeformed():
    """A flexible robot at eta = 0, etad = 0 has, in its rigid rows and columns, the M, h and
    forward dynamics of its `rigid_limit` (whose Pinocchio model the benchmark times)."""
    rng = np.random.default_rng(12)
    flexible = Robot(description=random_flexible_chain(rng))
    rigid = Robot(description=flexible.description.rigid_limit())
    nr = rigid.nv
    for _ in range(2):
        q, nu = random_state(rng, flexible)
        q[rigid.nq :], nu[nr:] = 0.0, 0.0
        assert rel(flexible.mass_matrix(q)[:nr, :nr], rigid.mass_matrix(q[: rigid.nq])) < 1e-12
        h = flexible.velocity_term(q, nu)[:nr]
        assert rel(h, rigid.velocity_term(q[: rigid.nq], nu[:nr])) < 1e-12


# ------------------------------------------------------------------ the closed loop


def test_a_compiled_and_a_python_law_give_the_same_run():
    from spacerobot.simulation.spatial import joint_pd, simulate
    from spacerobot.studies.spatial import EXAMPLES

    ex = EXAMPLES["spatial-dissertation"]
    robot = Robot(description=ex.robot)
    q0, nu0 = ex.initial_state(robot)
    params = ex.params(robot)

    def python_law(t, meas, params, u):
        joint_pd.py_func(t, meas, params, u)

    a = simulate(robot, joint_pd, 0.2, params, q0, v0=nu0, substeps=2)
    b = simulate(robot, python_law, 0.2, params, q0, v0=nu0, substeps=2)
    assert a.success and b.success, (a.message, b.message)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert a.x.shape == (201, robot.nq + robot.nv) and a.u.shape == (200, robot.nu)


def test_joint_pd_holds_the_pose_and_the_piezo_damps_the_arms():
    """5 s of the spatial dissertation example: the joint errors fall, and the arms' tip
    deflections fall faster with the piezo feedback than without it."""
    from spacerobot.studies.spatial import EXAMPLES, run_example

    robot = Robot(description="spatial-dissertation")
    pose = np.array(EXAMPLES["spatial-dissertation"].pose)
    on = run_example("spatial-dissertation", duration=5.0, robot=robot)[1]
    off = run_example("spatial-dissertation", duration=5.0, piezo=0.0, robot=robot)[1]
    assert on.success and off.success
    err = np.abs(on.q[:, 7:10] - pose).max(axis=1)
    assert err[-1] < 0.6 * err[0]  # a bandwidth of 0.3 rad/s: 0.3 rad to 0.16 in 5 s
    tip_on = np.abs([robot.tip_deflections(q) for q in on.q[-500:]]).max()
    tip_off = np.abs([robot.tip_deflections(q) for q in off.q[-500:]]).max()
    assert tip_on < 0.5 * tip_off, (tip_on, tip_off)
    P, H = robot.momentum(on.q[-1], on.v[-1])  # started at rest: internal forces only
    assert np.abs(np.concatenate([P, H])).max() < 1e-6


def test_the_piezo_gain_respects_the_sample_period():
    """The sampled loop linearised at rest (base free, zero-order hold at 1 ms) tells the
    piezo gains that work: seven-joint-booms started at its pose with its booms bent loses
    its energy at 0.9 times the largest stable gain and gains it at 1.1 times; the example
    law's parameters refuse a gain above it, naming the bound (about 1580 N m s)."""
    from spacerobot.simulation.spatial import (
        _with_piezo,
        joint_pd,
        largest_stable_piezo,
        sampled_loop_radius,
        simulate,
    )
    from spacerobot.studies.spatial import EXAMPLES, substeps_for

    ex = EXAMPLES["seven-joint-booms"]
    robot = Robot(description=ex.robot)
    params = ex.params(robot)
    c_max = largest_stable_piezo(robot, _with_piezo(params, 1e4))
    assert 1450 < c_max < 1700
    with pytest.raises(ParameterError, match=r"piezo = 2000: .* expected piezo <= 1\d{3} N m s"):
        ex.params(robot, 2000)
    q0, v0 = ex.initial_state(robot)
    q0[7 : 7 + robot.model.n_links] = ex.pose

    def energy(r, k):
        return 0.5 * r.v[k] @ robot.mass_matrix(r.q[k]) @ r.v[k] + robot.strain_energy(r.q[k])

    end = {}
    for factor in (0.9, 1.1):
        law = _with_piezo(params, factor * c_max)
        r = simulate(robot, joint_pd, 0.75, law, q0, v0=v0, substeps=substeps_for(robot, q0))
        assert r.success, r.message
        end[factor] = (energy(r, -1) / energy(r, 0), sampled_loop_radius(robot, law))
    assert end[0.9][0] < 0.01 and end[0.9][1] < 1.0
    assert end[1.1][0] > 5.0 and end[1.1][1] > 1.01, end


def test_a_failing_run_says_when_and_keeps_its_samples(tmp_path):
    from spacerobot.codes import Status
    from spacerobot.simulation.spatial import simulate

    robot = Robot(description="spatial-dissertation")

    def law(t, meas, params, u):
        if t > 0.0495:
            u[6] = np.nan

    result = simulate(robot, law, 0.2)
    assert result.status == Status.DIVERGED and not result.success
    assert result.message.endswith("at t = 0.05 s"), result.message
    assert result.t.size == 51 and np.all(np.isfinite(result.x))
    result.save(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.npz", "summary.json"]
    with pytest.raises(ParameterError, match="duration = -1"):
        simulate(robot, law, -1)


def test_the_spatial_command_writes_its_files(tmp_path):
    import json
    import subprocess

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "spacerobot", "spatial", "spatial-dissertation", "--out",
           str(out), "--duration", "0.3", "--no-animation"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["response.png", "results.npz", "summary.json", "timelapse.png"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "FINISHED" and summary["samples"] == 300
    bad = subprocess.run(cmd[:4] + ["nowhere", "--out", str(out)], capture_output=True,
                         text=True, cwd=ROOT)  # fmt: skip
    assert bad.returncode == 2 and "invalid choice: 'nowhere'" in bad.stderr
