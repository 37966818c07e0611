"""The scenario's ``[faults]``: each alters the plant's input or the sensors as it says.

The controller is never changed: the parts of the force it computed (F_rigid,
F_disturbance, F_lqr, which add up to its command) are logged beside the real
forces F that reached the plant, so each fault shows as a relation between the two.
"""

import json

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.errors import ScenarioError
from spacerobot.simulation import load_scenario, simulate
from spacerobot.simulation.results import write_results
from spacerobot.simulation.scenario import channel_names


def _run(duration=0.1, **faults):
    sc = load_scenario("unknown-case2").override("robot.n_modes", 3)
    sc = sc.override("simulation.duration", duration)
    for key, value in faults.items():
        sc = sc.override(key.replace("__", "."), value)
    return simulate(sc)


@pytest.fixture(scope="module")
def clean():
    return _run()


def _command(r):
    return r.F_rigid + r.F_disturbance + r.F_lqr


def test_without_faults_the_plant_gets_the_command(clean):
    np.testing.assert_allclose(clean.F, _command(clean), atol=1e-6 * np.abs(clean.F).max())


@pytest.mark.parametrize(
    "key, columns, limit",
    [
        ("faults.force_limit", slice(0, 2), 3e4),
        ("faults.torque_limit", slice(2, 6), 3e5),
        ("faults.actuator_limit", slice(6, None), 5e4),
    ],
)
def test_saturation_bounds_the_real_forces(clean, key, columns, limit):
    assert np.abs(clean.F[:, columns]).max() > 2 * limit  # the limit bites
    r = _run(**{key.replace(".", "__"): limit})
    assert np.abs(r.F[:, columns]).max() <= limit * (1 + 1e-9)
    assert np.isclose(np.abs(r.F[:, columns]).max(), limit)


def test_a_limit_per_channel():
    r = _run(faults__force_limit=[5e4, 2e4])
    assert np.abs(r.F[:, 0]).max() <= 5e4 * (1 + 1e-9)
    assert np.abs(r.F[:, 1]).max() <= 2e4 * (1 + 1e-9)


@pytest.mark.parametrize("mode", ["zero", "hold"])
def test_a_failed_actuator_gives_zero_or_holds_its_last_value(mode):
    r = _run(faults__failed_actuator="M1", faults__failure_time=0.05, faults__failure_mode=mode)
    c = channel_names(3).index("M1")
    k = int(round(0.05 / 1e-3))
    after = r.F[k:, c]
    expected = 0.0 if mode == "zero" else r.F[k - 1, c]
    assert abs(r.F[k - 1, c]) > 1.0  # it was working before
    np.testing.assert_allclose(after, expected, atol=1e-6 * np.abs(r.F[:, c]).max())
    assert np.abs(_command(r)[k:, c] - expected).max() > 1.0  # while the controller asks for more


def test_a_delay_applies_the_input_late():
    d = 2
    r = _run(duration=0.03, faults__delay=d)
    cmd, F = _command(r), r.F
    scale = np.abs(F).max()
    np.testing.assert_allclose(F[:d], 0.0, atol=1e-9 * scale)
    np.testing.assert_allclose(F[d:], cmd[:-d], atol=1e-6 * scale)


def test_a_skipped_sample_keeps_the_previous_input(clean):
    r = _run(faults__skip_every=3)
    k = np.arange(len(r.t))
    lost = (k > 0) & (k % 3 == 0)
    scale = np.abs(r.F).max()
    np.testing.assert_allclose(r.F[lost], r.F[np.flatnonzero(lost) - 1], atol=1e-9 * scale)
    kept = k % 3 != 0
    np.testing.assert_allclose(r.F[kept], _command(r)[kept], atol=1e-6 * scale)


def test_a_sensor_bias_shifts_what_the_controller_sees(clean):
    b = 0.01
    r = _run(faults__bias_q_r=b)
    robot = Robot(n_modes=3)
    q0 = r.q[0].copy()
    seen = q0.copy()
    seen[:6] += b
    y_t = r.y_t[0]
    np.testing.assert_allclose(r.e[0], y_t - robot.output(seen), atol=1e-9)
    assert np.abs(r.e[0] - clean.e[0]).max() > 1e-3


def test_stuck_sensors_show_the_last_measurement(clean):
    r = _run(faults__stuck_from=0.02, faults__stuck_samples=10)
    k = 20
    frozen = np.broadcast_to(r.y_e[k - 1], (10, 3))
    np.testing.assert_allclose(r.y_e[k : k + 10], frozen, atol=1e-12)  # seen output frozen
    assert np.abs(r.y_e[k + 10] - r.y_e[k - 1]).max() > 1e-6  # and released
    assert np.abs(r.q[k + 5] - r.q[k - 1]).max() > 1e-6  # the plant moved


def test_the_summary_records_the_faults_and_when_docking_was_lost(tmp_path):
    r = _run(duration=0.05, faults__delay=1, faults__force_limit=1e6)
    s = write_results(r, tmp_path)
    d = json.loads((tmp_path / "summary.json").read_text())
    assert d["faults"] == {
        "force_limit": 1e6,
        "torque_limit": float("inf"),
        "actuator_limit": float("inf"),
        "delay": 1,
    }
    assert s["docking_lost_at_s"] is None  # the run ends before t_s
    assert ("failed_at_s" in d) and (d["failed_at_s"] is None) == r.success


@pytest.mark.parametrize(
    "key, value, words",
    [
        ("faults.failed_actuator", "M7", ["M7", "tau1_1"]),
        ("faults.torque_limit", [1e4, 1e4], ["torque_limit", "a list of 4"]),
        ("faults.force_limit", -1.0, ["force_limit", "positive"]),
        ("faults.failure_mode", "stuck", ["failure_mode", "hold"]),
    ],
)
def test_bad_faults_are_refused_naming_the_key(key, value, words):
    sc = load_scenario("unknown-case2")
    with pytest.raises(ScenarioError) as info:
        sc.override(key, value)
    for w in words:
        assert w in str(info.value)


def test_overrun_faults_need_discrete_time():
    sc = load_scenario("unknown-case2").override("simulation.continuous", True)
    with pytest.raises(ScenarioError, match="faults.delay = 2: counted in samples"):
        sc.override("faults.delay", 2)
