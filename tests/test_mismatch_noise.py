"""Model mismatch ([plant]) and sensor noise ([noise]) in the closed-loop simulator."""

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.control import Law
from spacerobot.errors import ScenarioError
from spacerobot.simulation import simulate
from spacerobot.simulation.scenario import load_scenario


@pytest.fixture(scope="module")
def base():
    sc = load_scenario("unknown-case2")
    for key, value in (
        ("robot.n_modes", 3),
        ("tracking.tip_acceleration", "none"),
        ("simulation.duration", 0.1),
    ):
        sc = sc.override(key, value)
    return sc


def zero_law(t, meas, params, Q):
    Q[:] = 0.0


def test_neutral_mismatch_and_silent_noise_change_nothing(base):
    plain = simulate(base)
    same = simulate(base.override("plant.EI", 1.0).override("noise.seed", 5))
    np.testing.assert_array_equal(same.q, plain.q)
    np.testing.assert_array_equal(same.F, plain.F)


@pytest.mark.parametrize(
    "factor, changes",
    [
        ("EI", {"EI1": 2.0e4, "EI2": 2.0e4}),
        ("payload", {"m3": 4.0, "S3": 4.0, "I3": 666.666}),
        ("arm_mass", {"m1": 200.0, "m2": 200.0}),
    ],
)
def test_the_plant_integrates_its_own_constants(base, factor, changes):
    """Under zero forces, a plant with factor 2 moves as the model with the doubled constants."""
    mismatched = simulate(base.override(f"plant.{factor}", 2.0), law=Law(zero_law))
    robot = base.robot.to_parameters().replace(**changes)  # the preset with them
    direct = simulate(base.replace(robot=robot), law=Law(zero_law))
    np.testing.assert_array_equal(mismatched.q, direct.q)
    assert np.abs(mismatched.q - simulate(base, law=Law(zero_law)).q).max() > 1e-9


def test_the_controller_keeps_the_model(base):
    """The first control uses only the model and the initial state; the plant then departs."""
    plain = simulate(base)
    mismatched = simulate(base.override("plant.payload", 3.0))
    np.testing.assert_array_equal(mismatched.F[0], plain.F[0])
    assert np.abs(mismatched.q[-1] - plain.q[-1]).max() > 1e-6


def test_the_controller_sees_the_state_plus_the_drawn_noise(base):
    sc = base.override("noise.q_r", 1e-3).override("noise.xi", 1e-4).override("noise.seed", 11)
    noisy = simulate(sc)
    n = noisy.q.shape[1]
    draw = sc.noise.draw(sc.robot, noisy.t.size)
    robot = Robot(params=sc.robot)
    for k in (0, 40, 100):
        y_t, _, _ = sc.target.evaluate(noisy.t[k])
        seen = y_t - robot.output(noisy.q[k] + draw[k, :n])
        np.testing.assert_allclose(noisy.e[k], seen, rtol=0, atol=1e-12)
        assert np.abs(noisy.e[k] - (y_t - robot.output(noisy.q[k]))).max() > 1e-5
    # the same seed gives the same run, another seed another
    np.testing.assert_array_equal(simulate(sc).q, noisy.q)
    assert np.abs(simulate(sc.override("noise.seed", 12)).q - noisy.q).max() > 1e-9


def test_a_mismatch_that_makes_the_plant_invalid_is_refused(base):
    with pytest.raises(ScenarioError, match="plant"):
        base.override("plant.I3", 1e-4)
