"""The Robot facade: shapes, consistency, bad input, property tests."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import spacerobot
from spacerobot import Parameters, Robot
from spacerobot.codes import ForwardStatus
from spacerobot.errors import DimensionError, NonFiniteError, ParameterError
from spacerobot.generated import SHIPPED_MODES


@pytest.fixture(scope="module")
def robot3():
    return Robot(n_modes=3)


def _state(robot, rng, elastic=0.02, rate=0.5):
    q = np.concatenate([rng.uniform(-3, 3, 6), rng.uniform(-elastic, elastic, 2 * robot.n_modes)])
    qd = rng.uniform(-rate, rate, robot.n)
    return q, qd


def test_default_robot_sizes():
    robot = Robot()
    assert (robot.n_modes, robot.n) == (5, 16)
    q = np.zeros(16)
    assert robot.mass_matrix(q).shape == (16, 16)
    assert robot.coriolis_matrix(q, q).shape == (16, 16)
    assert robot.stiffness_matrix().shape == (16, 16)
    assert robot.input_matrix().shape == (16, 16)
    assert robot.output(q).shape == (3,)
    assert robot.output_jacobian(q).shape == (3, 16)
    assert robot.forward_dynamics(q, q, q).shape == (16,)


@pytest.mark.parametrize("n_modes", SHIPPED_MODES)
def test_every_shipped_n_loads(n_modes):
    robot = Robot(n_modes=n_modes)
    assert robot.n == 6 + 2 * n_modes
    assert robot.model.kernels.module.N_MODES == n_modes


def test_from_toml(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text("[robot]\nm1 = 120.0\nn_modes = 3\n")
    robot = Robot.from_toml(path)
    assert robot.n_modes == 3 and robot.description.to_parameters().m1 == 120.0


def test_end_effector_matches_eq_4_12(robot3):
    """Eq. (4.12) written out, with u12, u23 the tip deflections."""
    rng = np.random.default_rng(1)
    q, _ = _state(robot3, rng)
    P = robot3.description.to_parameters()
    x0, y0, th0, th1, th2, th3 = q[:6]
    u12, u23 = robot3.tip_deflections(q)
    want = [
        x0
        - P.L0 * np.sin(th0)
        + P.L1 * np.cos(th1)
        + P.L2 * np.cos(th2)
        + P.L3 * np.cos(th3)
        - u12 * np.sin(th1)
        - u23 * np.sin(th2),
        y0
        + P.L0 * np.cos(th0)
        + P.L1 * np.sin(th1)
        + P.L2 * np.sin(th2)
        + P.L3 * np.sin(th3)
        + u12 * np.cos(th1)
        + u23 * np.cos(th2),
        th3,
    ]
    np.testing.assert_allclose(robot3.output(q), want, rtol=1e-14, atol=1e-13)
    np.testing.assert_allclose(robot3.frames(q)[1:, :2, 3][3], want[:2], rtol=1e-14, atol=1e-13)


def test_jacobian_matches_finite_differences(robot3):
    rng = np.random.default_rng(2)
    q, _ = _state(robot3, rng)
    J = robot3.output_jacobian(q)
    h = 1e-6
    for j in range(robot3.n):
        e = np.zeros(robot3.n)
        e[j] = h
        fd = (robot3.output(q + e) - robot3.output(q - e)) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, atol=1e-7)


def test_dissertation_initial_tip():
    """Sec. 3.4: both initial configurations put the tip at (15, 0) at 45 deg."""
    robot = Robot(n_modes=1)
    for x0, y0, th1, th2, th3 in [
        (-6.4142, -3.9142, 0, 0, np.pi / 4),
        (-3.4853, -10.9853, 0, np.pi / 4, np.pi / 4),
    ]:
        q = np.array([x0, y0, 0.0, th1, th2, th3, 0.0, 0.0])
        np.testing.assert_allclose(robot.output(q), [15.0, 0.0, np.pi / 4], atol=1e-4)


def test_forces_round_trip(robot3):
    rng = np.random.default_rng(3)
    F = rng.normal(size=robot3.n)
    np.testing.assert_allclose(robot3.real_forces(robot3.generalized_forces(F)), F, rtol=1e-10)


def test_singular_actuators_are_reported():
    """N = 2 with x_ij = j L / m: phi_2 has zero slope at L/2 and L, G is singular."""
    robot = Robot(n_modes=2)
    with pytest.raises(ParameterError, match="singular") as info:
        robot.real_forces(np.zeros(robot.n))
    # the actuators as plain numbers (NumPy 2 would print np.float64(5.0) for a scalar's repr)
    assert "actuators [5.0, 10.0] and [5.0, 10.0]" in str(info.value)
    assert "np.float64" not in str(info.value)


@pytest.mark.parametrize(
    "bad, exc, words",
    [
        (np.zeros(15), DimensionError, ["q", "(16,)", "(15,)"]),
        (np.zeros((16, 1)), DimensionError, ["q", "(16,)"]),
        (np.r_[np.zeros(15), np.nan], NonFiniteError, ["q", "15"]),
        (np.r_[np.inf, np.zeros(15)], NonFiniteError, ["q", "0"]),
    ],
)
def test_bad_state_is_named(bad, exc, words):
    robot = Robot()
    with pytest.raises(exc) as info:
        robot.mass_matrix(bad)
    for w in words:
        assert w in str(info.value)


def test_bad_rate_is_named():
    robot = Robot()
    with pytest.raises(DimensionError, match="v"):
        robot.coriolis_matrix(np.zeros(16), np.zeros(3))


@pytest.mark.parametrize("n_modes", [0, 9, -1])
def test_modes_out_of_range(n_modes):
    with pytest.raises(ParameterError, match="n_modes"):
        Robot(n_modes=n_modes)


@pytest.mark.parametrize("field, value", [("m1", -1.0), ("L2", 0.0), ("EI1", np.nan), ("I3", 0.0)])
def test_bad_parameters(field, value):
    with pytest.raises(ParameterError, match=field):
        Robot(params=Parameters().replace(**{field: value}))


def test_unphysical_inertia():
    with pytest.raises(ParameterError, match="I3"):
        Parameters(m3=1.0, S3=2.0, I3=1.0)


def test_actuator_outside_arm():
    with pytest.raises(ParameterError, match="actuators1"):
        Parameters(n_modes=1, actuators1=(12.0,))


# --- property tests over states and parameters ---------------------------------

params_strategy = st.builds(
    dict,
    m0=st.floats(1.0, 200.0),
    m1=st.floats(1.0, 200.0),
    m2=st.floats(1.0, 200.0),
    m3=st.floats(0.1, 20.0),
    L1=st.floats(1.0, 20.0),
    L2=st.floats(1.0, 20.0),
    EI1=st.floats(1e2, 1e6),
    I3=st.floats(0.1, 500.0),
).map(lambda d: {**d, "I3": max(d["I3"], 2.0**2 / d["m3"])})  # physical: I3 >= S3^2 / m3
state_strategy = st.lists(st.floats(-3.0, 3.0), min_size=12, max_size=12)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params_strategy, state_strategy, st.integers(0, 2**32 - 1))
def test_properties_over_states_and_parameters(pdict, rigid, seed):
    """M symmetric positive definite, energy >= 0, and forward dynamics inverts Eq. (2.19)."""
    robot = Robot(params=Parameters(n_modes=3, **pdict))
    rng = np.random.default_rng(seed)
    q = np.concatenate([rigid[:6], rng.uniform(-0.05, 0.05, 6)])
    qd = np.concatenate([rigid[6:], rng.uniform(-0.5, 0.5, 6)])
    M = robot.mass_matrix(q)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    assert robot.kinetic_energy(q, qd) >= 0 and robot.strain_energy(q) >= 0
    F = rng.normal(size=robot.n) * 10
    qdd = robot.forward_dynamics(q, qd, F)
    lhs = M @ qdd + robot.coriolis_matrix(q, qd) @ qd + robot.stiffness_matrix() @ q
    rhs = robot.input_matrix() @ F
    scale = np.abs(M).max() * np.abs(qdd).max() + np.abs(rhs).max()
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(
        robot.velocity_term(q, qd),
        robot.coriolis_matrix(q, qd) @ qd,
        rtol=1e-12,
        atol=1e-12 * (1 + np.abs(robot.velocity_term(q, qd)).max()),
    )


def test_package_exports():
    assert spacerobot.Robot is Robot and spacerobot.Parameters is Parameters


@pytest.mark.parametrize("n_modes", [1, 5])
def test_the_held_forward_dynamics_is_the_runtime_one(n_modes):
    """spacerobot.model.held.forward on the bound robot is the first-class-function forward
    dynamics under Q = G F, to the bit, and the facade returns it for any input it accepts."""
    from spacerobot.model import dynamics, held

    robot = Robot(n_modes=n_modes)
    m, k, n = robot.model, robot.model.kernels, robot.n
    q, qd = _state(robot, np.random.default_rng(n_modes))
    F = np.random.default_rng(7).normal(size=n) * 100
    M, L, h, ref = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n), np.zeros(n)
    # Q = G F summed in the order held.forward sums it (NumPy's matmul may round otherwise)
    Q = np.zeros(n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += m.G[i, j] * F[j]
        Q[i] = s
    assert dynamics.forward_dynamics_entry(
        k.mass_matrix, k.velocity_term, q, qd, Q, m.p, m.K, M, h, L, ref
    )
    qdd = np.zeros(n)
    assert held.forward(robot.held, q, qd, F, qdd) == ForwardStatus.OK
    np.testing.assert_array_equal(qdd, ref)
    np.testing.assert_array_equal(robot.forward_dynamics(q, qd, F), ref)
    np.testing.assert_array_equal(robot.forward_dynamics(list(q), qd, F.tolist()), ref)
    strided = np.zeros(2 * n)
    strided[::2] = q
    np.testing.assert_array_equal(robot.forward_dynamics(strided[::2], qd, F), ref)
    assert held.forward(robot.held, q[:-1], qd, F, qdd) == ForwardStatus.BAD_LENGTH
    with pytest.raises(DimensionError, match=rf"u: expected shape \({n},\)"):
        robot.forward_dynamics(q, qd, F[:-1])
    bad = qd.copy()
    bad[3] = np.nan
    assert held.forward(robot.held, q, bad, F, qdd) == ForwardStatus.NON_FINITE
    with pytest.raises(NonFiniteError, match="v: entry 3 is nan"):
        robot.forward_dynamics(q, bad, F)


def test_the_held_rk4_is_forward_at_each_stage_combined_by_numpy():
    """spacerobot.model.held.advance is the RK4 the bounded law's prediction computed in
    Python (forward dynamics at each stage, the stages combined by numpy), to the bit; a
    state of the wrong length or not finite is refused with its code, x unchanged."""
    from spacerobot.model import held

    robot = Robot(n_modes=2)
    n = robot.n
    q, qd = _state(robot, np.random.default_rng(3))
    F = np.random.default_rng(4).normal(size=n) * 100
    h, x = 2.5e-4, np.r_[q, qd]
    ref = x.copy()
    for _ in range(3):

        def f(x):
            return np.r_[x[n:], robot.forward_dynamics(x[:n], x[n:], F)]

        k1 = f(ref)
        k2 = f(ref + h / 2 * k1)
        k3 = f(ref + h / 2 * k2)
        k4 = f(ref + h * k3)
        ref = ref + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    buffers = (np.zeros((4, 2 * n)), np.zeros(2 * n), np.zeros(n))
    assert held.advance(robot.held, x, F, h, 3, *buffers) == ForwardStatus.OK
    np.testing.assert_array_equal(x, ref)
    assert not np.array_equal(x, np.r_[q, qd])
    short = x[:-1].copy()
    assert held.advance(robot.held, short, F, h, 1, *buffers) == ForwardStatus.BAD_LENGTH
    bad = x.copy()
    bad[n + 1] = np.inf
    assert held.advance(robot.held, bad, F, h, 1, *buffers) == ForwardStatus.NON_FINITE
    assert bad[n + 1] == np.inf and np.array_equal(bad[: n + 1], x[: n + 1])
