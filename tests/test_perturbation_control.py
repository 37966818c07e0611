"""Inverse dynamics, disturbance rejection and finite-horizon LQR on the first-order system."""

import numpy as np
import pytest
import scipy.linalg

from spacerobot import Robot
from spacerobot.planning.perturbation import (
    FirstOrderSystem,
    ZeroOrderMotion,
    first_order_system,
    inverse_dynamics,
    riccati_differential,
    simulate_first_order,
    weights,
)


def _motion(T=2.0, K=201):
    t = np.linspace(0, T, K)
    s = t / T
    c = np.array([-3.4853, -10.9853, 0, 0, np.pi / 4, np.pi / 4])
    D = np.array([0.5, 0.8, 0, 0.2, 0.1, 0.3])
    sh = 10 * s**3 - 15 * s**4 + 6 * s**5
    dsh = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    ddsh = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return ZeroOrderMotion(t, c + np.outer(sh, D), np.outer(dsh, D), np.outer(ddsh, D))


@pytest.fixture(scope="module")
def setup():
    robot = Robot(n_modes=1)
    motion = _motion()
    return robot, motion, first_order_system(robot, motion)


def test_inverse_dynamics_is_the_rigid_rows_of_the_full_model(setup):
    """Q0 = M0 qdd0 + C0 qd0 (Eq. 2.22) equals f's rigid rows at q_e = 0."""
    robot, motion, _ = setup
    Q0, F0 = inverse_dynamics(robot, motion)
    n = robot.n
    for k in (0, 50, 150):
        q = np.r_[motion.q[k], np.zeros(n - 6)]
        qd = np.r_[motion.qd[k], np.zeros(n - 6)]
        qdd = np.r_[motion.qdd[k], np.zeros(n - 6)]
        f = robot.mass_matrix(q) @ qdd + robot.velocity_term(q, qd)
        np.testing.assert_allclose(Q0[k], f[:6], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(
            robot.input_matrix() @ F0[k],
            np.r_[Q0[k], np.zeros(n - 6)],
            atol=1e-8 * (1 + np.abs(Q0[k]).max()),
        )


def test_disturbance_rejection_cancels_d(setup):
    """With u_p = -d (Eq. 3.35) and no initial perturbation the first-order state stays 0;
    without it the disturbance drives it."""
    robot, motion, system = setup
    x0 = np.zeros(2 * robot.n)
    _, x, _, _ = simulate_first_order(system, x0, reject=True)
    assert np.abs(x).max() < 1e-12
    _, x, _, _ = simulate_first_order(system, x0, reject=False)
    assert np.abs(x).max() > 1e-3


def test_lqr_reduces_the_elastic_response(setup):
    """Controlled (u_p + u_c) against uncontrolled responses from every xi = 0.01 (Figs. 3.3)."""
    robot, motion, system = setup
    n = robot.n
    Qw, Rw = weights(n)
    K = riccati_differential(system, Qw, Rw)
    x0 = np.zeros(2 * n)
    x0[6:n] = 0.01
    _, xu, _, _ = simulate_first_order(system, x0, reject=False)
    _, xc, _, uc = simulate_first_order(system, x0, K=K, R=Rw)
    eu = np.sqrt((xu[:, 6:n] ** 2).sum(1))
    ec = np.sqrt((xc[:, 6:n] ** 2).sum(1))
    assert ec[-1] < 0.05 * eu[-1]
    assert (ec**2).sum() < 0.1 * (eu**2).sum()
    assert np.abs(uc).max() > 0


def test_riccati_differential_tends_to_the_algebraic_solution():
    """With frozen coefficients and a long horizon, K(0) is the stabilising CARE solution."""
    robot = Robot(n_modes=1)
    motion = _motion()
    frozen = first_order_system(
        robot,
        ZeroOrderMotion(
            motion.t[:2], motion.q[:2] * 0 + motion.q[0], np.zeros((2, 6)), np.zeros((2, 6))
        ),
    )
    A, B = frozen.A[0], frozen.B[0]
    t = np.linspace(0, 20, 401)
    system = FirstOrderSystem(
        t,
        np.repeat(A[None], len(t), 0),
        np.repeat(B[None], len(t), 0),
        np.zeros((len(t), B.shape[1])),
    )
    # heavy weights so that the slowest closed-loop pole (base rotation, about 1 rad/s
    # here) has converged over the 20 s horizon
    Qw, Rw = weights(robot.n, position=1e8, velocity=1e4)
    K = riccati_differential(system, Qw, Rw)
    X = scipy.linalg.solve_continuous_are(A, B, Qw, Rw)
    assert np.abs(K[0] - X).max() / np.abs(X).max() < 1e-6
    assert np.allclose(K[-1], 0)


def test_first_order_prediction_matches_the_nonlinear_model_to_second_order():
    """F0 + F1 applied to the full nonlinear plant (the simulator with open_loop_law): the
    response to an initial perturbation xi(0) is the first-order prediction up to terms of
    second order in xi(0). The part common to every xi(0) (the zero-order motion under a
    sampled, held Q0: about 7e-4 here) is removed by differencing against xi(0) = 0; the
    remainder falls about four times when xi(0) halves."""
    from spacerobot.control.law import Law
    from spacerobot.simulation import simulate
    from spacerobot.simulation.scenario import load_scenario
    from spacerobot.studies.known_target import open_loop_law

    robot = Robot(n_modes=1)
    n = robot.n
    motion = _motion(T=1.0, K=201)
    Q0, _ = inverse_dynamics(robot, motion)
    system = first_order_system(robot, motion)
    Qw, Rw = weights(n)
    K = riccati_differential(system, Qw, Rw)
    law = open_loop_law(motion, Q0, system, K, Rw)
    runs = {}
    for xi in (0.0, 0.01, 0.02):
        x0 = np.zeros(2 * n)
        x0[6:n] = xi
        tc, xc, _, _ = simulate_first_order(system, x0, K=K, R=Rw, dt=1e-3)
        sc = (
            load_scenario("unknown-case1")
            .override("robot.n_modes", 1)
            .override("simulation.duration", 1.0)
            .override("initial.q_r", list(motion.q[0]))
            .override("initial.xi", xi)
        )
        r = simulate(sc, law=Law(law, writes="Q"))
        assert r.success, r.message
        q1 = np.array([np.interp(r.t, tc, xc[:, i]) for i in range(n)]).T
        runs[xi] = (r.q, q1)
    base_q, base_q1 = runs[0.0]
    mismatch = [
        np.abs((runs[xi][0] - base_q) - (runs[xi][1] - base_q1)).max() for xi in (0.02, 0.01)
    ]
    size = np.abs(runs[0.02][1] - base_q1).max()
    assert mismatch[0] < 0.1 * size  # the first-order part dominates
    ratio = mismatch[0] / mismatch[1]
    assert 3.0 < ratio < 5.0, (mismatch, ratio)
