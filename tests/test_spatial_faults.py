"""[noise] and [faults] on spatial Chapter 4 runs (spacerobot.simulation.spatial_faults): the
layouts follow the spatial robot, bad values are one line, the compiled sensing and input
faults do what docs/spatial_control.md §6 says, and a run under them keeps its promises."""

import math

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.cli.sim import main
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.simulation import spatial_faults
from spacerobot.simulation.spatial import SpatialSimulator, joint_pd, joint_pd_params
from spacerobot.simulation.spatial_scenario import (
    SpatialFaults,
    SpatialNoise,
    load_spatial_scenario,
    run,
)


@pytest.fixture(scope="module")
def robot():
    return Robot(description="spatial-dissertation")


def test_the_limits_and_offsets_follow_the_spatial_inputs_and_state(robot):
    """force_limit covers Fx, Fy, Fz; torque_limit the base's three torques and the joints';
    actuator_limit the piezo moments; the offsets and the noise are laid out as
    [q_r; eta; v; etadd] (n_r, n_e, n_v, n_e)."""
    d = robot.description
    L, nr, nv, nu = d.n_links, d.n_rigid, d.nv, d.nu
    ne = nv - nr
    faults = SpatialFaults(force_limit=(1.0, 2.0, 3.0), torque_limit=5.0, actuator_limit=7.0)
    limits = faults.limit_vector(d)
    assert limits.tolist() == [1.0, 2.0, 3.0] + [5.0] * (3 + L) + [7.0] * (nu - nr)
    names = d.input_names()
    assert names[:3] == ("Fx", "Fy", "Fz") and names[3 + 3 + L - 1] == f"M{L}"
    bias = SpatialFaults(bias_q_r=1.0, bias_xi=2.0, bias_qd_r=3.0, bias_xi_rate=4.0)
    b = bias.bias_vector(d)
    assert b.size == 2 * nv + ne
    assert (b[:nr] == 1).all() and (b[nr:nv] == 2).all()
    assert (b[nv : nv + nr] == 3).all() and (b[nv + nr : 2 * nv] == 4).all()
    assert (b[2 * nv :] == 0).all()
    noise = SpatialNoise(seed=4, q_r=1.0, tip_acceleration=1.0).draw(d, 3)
    assert noise.shape == (3, 2 * nv + ne)
    assert (noise[:, nr : 2 * nv] == 0).all() and (noise[:, :nr] != 0).all()
    assert (noise[:, 2 * nv :] != 0).all()


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("faults.force_limit", "[1, 2]", "faults.force_limit = [1.0, 2.0]: expected one limit or a "
         "list of 3"),
        ("faults.torque_limit", "[1, 2, 3]", "faults.torque_limit = [1.0, 2.0, 3.0]: expected one "
         "limit or a list of 7"),
        ("faults.failed_actuator", '"Fw"', "faults.failed_actuator = 'Fw': expected none or "
         "one of Fx, Fy, Fz, Mx"),
        ("faults.delay", "-1", "faults.delay = -1"),
        ("noise.q_r", "-1e-3", "noise.q_r = -0.001"),
        ("noise.tip_acceleration", "0.1", "noise.tip_acceleration = 0.1: the controller "
         "measures no accelerations"),
        ("faults.bias_tip_acceleration", "0.1", "faults.bias_tip_acceleration = 0.1: the "
         "controller measures no accelerations"),
    ],
)  # fmt: skip
def test_bad_noise_and_faults_are_one_line_with_exit_2(capsys, key, value, message):
    assert main(["dock-tilted-arms", "--dry-run", "--set", f"{key}={value}"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_the_failed_actuator_message_names_the_spatial_robot():
    sc = load_spatial_scenario("spatial-case1")
    with pytest.raises(ScenarioError, match="robot.description = 'spatial-dissertation'"):
        sc.override("faults.failed_actuator", "M0")


def test_a_law_of_ones_own_refuses_noise_and_faults(robot):
    params = joint_pd_params(robot, np.zeros(robot.model.n_links))
    with pytest.raises(ParameterError, match="noise, faults: a law of one's own"):
        SpatialSimulator(robot, joint_pd, 0.01, params, faults=SpatialFaults(delay=1))


def _workspace(robot, n, **faults):
    return spatial_faults.workspace(robot, n, 1e-3, None, SpatialFaults(**faults))


def test_the_input_faults_delay_lose_saturate_and_fail(robot):
    """apply_faults on commands 1, 2, 3, ... per sample: one sample of delay applies the last
    sample's (0 first); a lost sample keeps the previous input; the limits clip; a failed
    channel gives 0 or its last value from its failure time."""
    nu = robot.nu
    commands = [np.full(nu, float(k + 1)) for k in range(6)]

    def applied(b):
        u, out = np.zeros(nu), []
        for k, c in enumerate(commands):
            spatial_faults.apply_faults(b, c, k, u)
            out.append(u[0])
        return out

    assert applied(_workspace(robot, 6)) == [1, 2, 3, 4, 5, 6]
    assert applied(_workspace(robot, 6, delay=1)) == [0, 1, 2, 3, 4, 5]
    assert applied(_workspace(robot, 6, delay=2)) == [0, 0, 1, 2, 3, 4]
    assert applied(_workspace(robot, 6, skip_every=2)) == [1, 2, 2, 4, 4, 6]
    assert applied(_workspace(robot, 6, force_limit=3.5)) == [1, 2, 3, 3.5, 3.5, 3.5]
    fail = {"failed_actuator": "Fx", "failure_time": 0.003}
    assert applied(_workspace(robot, 6, **fail)) == [1, 2, 3, 0, 0, 0]
    assert applied(_workspace(robot, 6, **fail, failure_mode="hold")) == [1, 2, 3, 3, 3, 3]
    b = _workspace(robot, 6, failed_actuator="Fy", failure_time=0.0)
    u = np.zeros(nu)
    spatial_faults.apply_faults(b, commands[2], 2, u)
    assert u[1] == 0 and (np.delete(u, 1) == 3).all()


def test_the_sensors_turn_the_base_and_stick(robot):
    """seen_state: a noise row turns the base's quaternion by the rotation vector it holds (a
    unit quaternion still), adds to the other coordinates, the speeds and the elastic
    accelerations; stuck sensors repeat the last state and accelerations seen."""
    nq, nv, nr = robot.nq, robot.nv, robot.n_rigid
    noise = SpatialNoise(seed=1, q_r=0.1, xi=0.01, qd_r=0.2, tip_acceleration=0.3)
    faults = SpatialFaults(stuck_from=0.002, stuck_samples=2)
    b = spatial_faults.workspace(robot, 5, 1e-3, noise, faults)
    x = np.concatenate([robot.zero_configuration(), np.zeros(nv)])
    x[3:7] = [math.cos(0.2), 0.0, 0.0, math.sin(0.2)]  # turned 0.4 rad about z
    seen = []
    for k in range(5):
        vdot = np.zeros(nv)
        s = spatial_faults.seen_state(b, x, vdot, k, nq, nr).copy()
        seen.append((s, vdot[nr:].copy()))
    s, acc = seen[1]
    d = b.noise[1]
    assert np.allclose(s[:3], x[:3] + d[:3]) and np.allclose(s[7:nq], x[7:nq] + np.r_[
        d[6:nr], d[nr:nv]])  # fmt: skip
    assert np.allclose(s[nq:], d[nv : 2 * nv]) and np.allclose(acc, d[2 * nv :])
    Q = s[3:7]
    assert abs(np.linalg.norm(Q) - 1) < 1e-15
    # Q = Q_x exp(phi / 2): the turn Q_x^-1 Q is phi (angle and axis)
    w = np.array([x[3], -x[4], -x[5], -x[6]])
    turn = np.array([
        w[0] * Q[0] - w[1] * Q[1] - w[2] * Q[2] - w[3] * Q[3],
        w[0] * Q[1] + w[1] * Q[0] + w[2] * Q[3] - w[3] * Q[2],
        w[0] * Q[2] - w[1] * Q[3] + w[2] * Q[0] + w[3] * Q[1],
        w[0] * Q[3] + w[1] * Q[2] - w[2] * Q[1] + w[3] * Q[0],
    ])  # fmt: skip
    phi = d[3:6]
    angle = 2 * math.atan2(np.linalg.norm(turn[1:]), turn[0])
    assert abs(angle - np.linalg.norm(phi)) < 1e-12
    assert np.allclose(turn[1:] / np.linalg.norm(turn[1:]), phi / np.linalg.norm(phi))
    for k in (2, 3):  # stuck: sample 1's state and accelerations again
        assert (seen[k][0] == seen[1][0]).all() and (seen[k][1] == seen[1][1]).all()
    assert not np.allclose(seen[4][0], seen[1][0])


def test_a_saturated_noisy_run_keeps_its_limits_and_its_seed():
    """spatial-case1 for 50 ms: the plain run's inputs pass 1e5 (so the limit bites); with
    every limit at 1e5 every applied input is within it and some are at it; noise of a
    seed gives the same run twice and another run than without it."""
    sc = load_spatial_scenario("spatial-case1").override("simulation.duration", 0.05)
    robot, plain = run(sc)
    assert plain.success and np.abs(plain.u).max() > 1e5
    limited = sc.override("faults.force_limit", 1e5).override("faults.torque_limit", 1e5)
    limited = limited.override("faults.actuator_limit", 1e5)
    _, r = run(limited, robot=robot)
    assert len(r.u) > 0 and np.abs(r.u).max() <= 1e5
    assert (np.abs(r.u) == 1e5).mean() > 0.05
    noisy = sc.override("noise.q_r", 1e-5).override("noise.qd_r", 1e-4).override("noise.seed", 7)
    _, a = run(noisy, robot=robot)
    _, b = run(noisy, robot=robot)
    assert a.success and (a.x == b.x).all() and (a.u == b.u).all()
    assert not np.allclose(a.u, plain.u)


def test_a_vibration_design_with_nothing_to_actuate_is_refused(tmp_path):
    """A robot whose flexible link only twists: torsion has no actuator, so a vibration law
    would control nothing; the scenario says so in one line (and runs with law "none")."""
    robot = tmp_path / "shaft.toml"
    robot.write_text(
        "spatial = true\n"
        "[[link]]\n"
        'type = "flexible"\nmass = 10.0\nlength = 2.0\n'
        "torsion = { GJ = 5e3, inertia = 0.02, modes = 2 }\n"
        "[[link]]\n"
        'type = "rigid"\nmass = 1.0\nlength = 0.2\ninertia = [0.1, 1, 1]\n'
    )
    scenario = tmp_path / "twist.toml"
    scenario.write_text(f'[robot]\ndescription = "{robot}"\n')
    with pytest.raises(ScenarioError, match="vibration.law = 'modified': the robot.s flexible"):
        load_spatial_scenario(scenario)
    scenario.write_text(scenario.read_text() + '[vibration]\nlaw = "none"\n')
    assert load_spatial_scenario(scenario).vibration.law == "none"
