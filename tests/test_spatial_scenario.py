"""Spatial scenario files (spacerobot.simulation.spatial_scenario) and their runs by
``python -m spacerobot.sim``: the shipped one is the planar case 1 on the spatial robot,
bad input is one line with exit status 2, a run writes its results, summary and figures."""

import json
import math
import subprocess
import sys
import tomllib
from importlib import resources

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.cli.sim import main
from spacerobot.control.pose import PoseSettings, from_planar_scenario
from spacerobot.errors import ScenarioError
from spacerobot.model.kinds import load_description
from spacerobot.simulation import load_scenario
from spacerobot.simulation.scenario import read_document
from spacerobot.simulation.spatial_scenario import (
    SpatialScenario,
    docking_summary,
    is_spatial_scenario,
    load_spatial_scenario,
    run,
)

SHIPPED = resources.files("spacerobot") / "scenarios" / "spatial-case1.toml"
TEXT = SHIPPED.read_text()


@pytest.fixture(scope="module")
def robot():
    return Robot(description="spatial-dissertation")


def test_the_shipped_scenario_is_the_planar_case_1_on_the_spatial_robot(robot):
    """Its initial state, settings and target are those ``from_planar_scenario`` makes of
    unknown-case1 at N = 4 (the spatial robot's modes per plane)."""
    sc = load_spatial_scenario("spatial-case1")
    planar = load_scenario("unknown-case1").override("robot.n_modes", 4)
    settings, target, q0 = from_planar_scenario(planar, robot)
    q, v = sc.initial_state(robot)
    assert np.abs(q - q0).max() <= 1e-15
    assert np.all(v == 0.0)
    assert sc.settings() == settings
    assert sc.target.target(robot, q) == target
    assert is_spatial_scenario(read_document("spatial-case1"))
    assert not is_spatial_scenario(read_document("unknown-case1"))


def test_the_defaults_are_pose_settings():
    """A scenario that sets nothing runs PoseSettings' defaults (the section defaults are
    written out in spatial_scenario so that reading a file loads no compiled code)."""
    sc = SpatialScenario(robot=load_description("spatial-dissertation"))
    assert sc.settings() == PoseSettings()


def test_reading_and_refusing_a_spatial_scenario_loads_no_compiled_code(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(TEXT.replace("beta = 20.0", "beta = -1.0"))
    code = (
        "import sys\nfrom spacerobot.cli.sim import main\n"
        f"a = main(['spatial-case1', '--dry-run'])\nb = main([{str(path)!r}])\n"
        "print('status', a, b, sorted(m for m in ('numba', 'sympy') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    assert "status 0 2 []" in out, out


def test_a_scenario_reads_back_from_its_toml_and_takes_overrides():
    sc = load_spatial_scenario("spatial-case1")
    assert SpatialScenario.from_dict(tomllib.loads(sc.to_toml())) == sc
    changed = sc.override("initial.q.th3", 0.3).override("tracking.beta", 10)
    assert dict(changed.initial.q)["th3"] == 0.3 and changed.tracking.beta == 10.0
    assert dict(changed.initial.q)["th1"] == dict(sc.initial.q)["th1"]
    assert changed.override("initial.v.wz", 0.1).initial.v == (("wz", 0.1),)


def test_a_relative_target_starts_at_the_end_effector(robot):
    """target.relative: the offset from the end-effector's initial point, the attitude
    composed with its initial attitude (identity: the end-effector's own)."""
    sc = load_spatial_scenario("spatial-case1")
    for key, value in (
        ("target.relative", True), ("target.offset", [0.0, 0.0, 0.5]),
        ("target.amplitude", [0.0, 0.0, 0.0]),
    ):  # fmt: skip
        sc = sc.override(key, value)
    q, _ = sc.initial_state(robot)
    target = sc.target.target(robot, q)
    frame = robot.output_frame(q)
    assert np.allclose(target.offset, frame[:3, 3] + [0.0, 0.0, 0.5], atol=1e-12)
    w, x, y, z = target.attitude
    angle = math.atan2(frame[1, 0], frame[0, 0])  # the plane: a turn about z
    assert abs(w - math.cos(angle / 2)) < 1e-12 and abs(z - math.sin(angle / 2)) < 1e-12
    assert x == pytest.approx(0.0, abs=1e-12) and y == pytest.approx(0.0, abs=1e-12)


#: (line of the shipped file, its replacement, what the one-line message says)
BAD = [
    ("[docking]", "[foo]\nx = 1\n[docking]", "unknown section [foo]"),
    ("beta = 20.0", "beta = 20.0\ngamma = 1.0", "[tracking] unknown key 'gamma'"),
    (
        "th1 = 1.5707963267948966",
        "th9 = 1.5707963267948966",
        "initial.q.th9 = 1.5707963267948966: the robot has no coordinate 'th9'",
    ),  # fmt: skip
    ("z0 = 0.0,", "qw = 1.0,", "initial.q.qw = 1.0: the base's quaternion is initial.attitude"),
    ("eta1y_1 = 0.01", "eta1x_1 = 0.01", "initial.xi.eta1x_1 = 0.01: the robot has no elastic"),
    ("v = {}", "v = { th9d = 1.0 }", "initial.v.th9d = 1.0: the robot has no speed 'th9d'"),
    ('"th2d"]', '"th7d"]', "tracking.prescribed[2] = 'th7d': the robot has no rigid speed"),
    ('"th2d"]', '"th2d", "th3d"]', "more prescribed coordinates than the redundancy allows"),
    (
        'prescribed = ["wz", "th1d", "th2d"]',
        'prescribed = ["wz", "th1d"]',
        "fewer prescribed coordinates than the redundancy needs",
    ),  # fmt: skip
    (
        "attitude = [1.0, 0.0, 0.0, 0.0]   # th_t",
        "attitude = [1.0, 0.1, 0.0, 0.0]   #",
        "target.attitude = [1.0, 0.1, 0.0, 0.0]: expected a unit quaternion",
    ),  # fmt: skip
    (
        "attitude = [1.0, 0.0, 0.0, 0.0]\n",
        "attitude = [0.5, 0.5, 0.5, 0.6]\n",
        "initial.attitude = [0.5, 0.5, 0.5, 0.6]: expected a unit quaternion",
    ),  # fmt: skip
    (
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0.0, 0.0, 0.0]",
        "target.axis = [0.0, 0.0, 0.0]: expected a nonzero axis",
    ),  # fmt: skip
    (
        "offset = [0.0, 10.0, 0.0]",
        "offset = [0.0, 10.0]",
        "target.offset = [0.0, 10.0]: expected a list of 3 numbers",
    ),  # fmt: skip
    (
        "delta = [20.0, 20.0, 20.0, 20.0, 20.0, 20.0]",
        "delta = [20.0, 20.0, 20.0]",
        "tracking.delta = [20.0, 20.0, 20.0]: expected a list of 6 numbers",
    ),  # fmt: skip
    ("spin = 0.47123889803846897", "spin = inf", "target.spin = inf: expected a finite number"),
    ("beta = 20.0", "beta = nan", "tracking.beta = nan: expected a finite number"),
    ("th2 = -0.06385521131206562", "th2 = -inf", "initial.q.th2 = -inf: expected a finite"),
    (
        "q_weight = [2e4, 1e4, 2e4, 1e4]",
        "q_weight = [2e4, 1e4]",
        "vibration.q_weight = [20000.0, 10000.0]: expected a list of 4 numbers",
    ),  # fmt: skip
    ("position = 0.01", "position = 0.0", "docking.position = 0.0: expected a positive number"),
]


def _bad_file(tmp_path, old, new):
    assert old in TEXT, old
    path = tmp_path / "bad.toml"
    path.write_text(TEXT.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_input_is_one_line_through_the_loader_and_the_command(
    tmp_path, capsys, old, new, message
):
    path = _bad_file(tmp_path, old, new)
    with pytest.raises(ScenarioError) as info:
        load_spatial_scenario(path)
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith(str(path))
    assert main([str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {text}"


def test_a_planar_robot_is_not_a_spatial_scenario(tmp_path):
    path = _bad_file(
        tmp_path, 'description = "spatial-dissertation"', 'description = "dissertation"'
    )
    with pytest.raises(ScenarioError, match="a planar robot: expected a spatial description"):
        load_spatial_scenario(path)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--set", 'tracking.prescribed=["wz"]'], "--set: tracking.prescribed = ['wz']: fewer"),
        (["--set", "target.axis=[0,0,0]"], "--set: target.axis = [0, 0, 0]: expected a nonzero"),
        (["--set", "initial.q.th9=1.0"], "the robot has no coordinate 'th9'"),
        (["--modes", "3"], "--modes 3: [robot] unknown key 'n_modes'"),
        (
            ["--diagnose", "0.1,6"],
            "--diagnose 6.0: expected times within the duration 5.0 s of spatial-case1",
        ),  # fmt: skip
    ],
)
def test_bad_options_on_a_spatial_scenario_exit_2(capsys, argv, message):
    assert main(["spatial-case1", "--dry-run", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_list_and_dry_run_show_the_spatial_scenario(capsys, tmp_path):
    assert main(["--list"]) == 0
    assert "spatial-case1" in capsys.readouterr().out
    assert main(["spatial-case1", "--dry-run", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "spatial Chapter 4 run of spatial-dissertation" in out and "5000 samples" in out
    assert not (tmp_path / "o").exists()


SUMMARY_KEYS = {
    "status", "message", "samples", "wall_s", "per_sample_ms", "docked",
    "docking_time", "final_position_error", "final_attitude_error", "max_rate_error",
    "peak_inputs", "rate_error_share", "tolerances", "expected",
}  # fmt: skip


def test_a_short_run_writes_results_and_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["spatial-case1", "--duration", "0.05", "--no-plots", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "docks within tolerance" in printed and "|e_p|" in printed
    assert {p.name for p in out.iterdir()} == {"results.npz", "summary.json", "scenario.toml"}
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= summary.keys()
    assert summary["status"] == "FINISHED" and summary["samples"] == 50
    assert summary["docked"] is False and summary["docking_time"] is None  # 0.05 s: not yet
    groups = {"base_force", "base_torque", "joint_torques", "piezo_moments"}
    assert set(summary["peak_inputs"]) == groups
    assert all(v > 0 for v in summary["peak_inputs"].values())
    with np.load(out / "results.npz") as data:
        assert data["e"].shape == (50, 6) and data["u"].shape == (50, 25)  # nu of S-F4.4-F4.4-R
        assert abs(np.linalg.norm(data["e"][-1, :3]) - summary["final_position_error"]) < 1e-12
    again = load_spatial_scenario(out / "scenario.toml")
    assert again == load_spatial_scenario("spatial-case1").override("simulation.duration", 0.05)


def test_a_run_with_figures_writes_them(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["spatial-case1", "--duration", "0.02", "--animate", "--out", str(out)]) == 0
    capsys.readouterr()
    names = ("pose_errors.png", "inputs.png", "tip_deflections.png", "timelapse.png")
    for name in (*names, "animation.gif"):
        assert (out / name).stat().st_size > 1000, name


def test_a_failing_run_says_why_and_keeps_its_result(tmp_path, capsys):
    """The DARE given one doubling step fails at the first sample: exit 1, the reason and
    the time printed, the partial result written."""
    out = tmp_path / "run"
    argv = ["spatial-case1", "--duration", "0.02", "--no-plots", "--out", str(out)]
    argv += ["--set", 'vibration.riccati="sda"', "--set", "vibration.riccati_max_iter=1"]
    assert main(argv) == 1
    printed = capsys.readouterr().out
    assert "run failed: the Riccati solver did not converge at t = 0 s" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "RICCATI_FAILED" and summary["docked"] is False
    assert (out / "results.npz").is_file()


def test_the_tilted_arms_dock_on_their_defaults():
    """dock-tilted-arms (a flexible link out of the first joint's plane, a target moving in
    3-D and tumbling): it docks within the tolerances (1 cm, 0.01 rad, 0.05) and its
    summary says so, from the logged and from the true final state."""
    sc = load_spatial_scenario("dock-tilted-arms")
    robot, result = run(sc)
    summary = docking_summary(result, sc.docking, robot)
    print({k: summary[k] for k in ("docking_time", "final_position_error", "max_rate_error")})
    assert result.success and summary["docked"]
    assert summary["final_true_position_error"] < sc.docking.position
    assert summary["final_true_attitude_error"] < sc.docking.attitude


def test_the_booms_dock_keeping_the_gain_within_1e_6_of_a_converged_dare_at_every_sample():
    """dock-seven-joint-booms on its defaults (8 s at T = 0.25 ms, torsion left out of the
    design, pose §5): it docks, and the applied gain is within 1e-6 of a converged DARE's
    at every one of its 32 000 samples (about 50-70 s on the 2-core machine)."""
    sc = load_spatial_scenario("dock-seven-joint-booms").override("vibration.check_gain", True)
    robot, result = run(sc)
    summary = docking_summary(result, sc.docking, robot)
    worst = result.logs["gain_error"].max()
    print(f"docked from {summary['docking_time']} s; worst relative gain error {worst:.1e}")
    assert result.success and len(result.u) == 32000
    assert summary["docked"] and summary["final_true_position_error"] < sc.docking.position
    assert summary["final_true_attitude_error"] < sc.docking.attitude
    assert not np.isnan(result.logs["gain_error"]).any() and worst < 1e-6
