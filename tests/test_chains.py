"""The Chapter 4 scheme on robots other than the dissertation's: scenarios whose [robot] is a
description (spacerobot/robots/), the closed loop on any chain, and the refusals where a
description does not fit a tool."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import spacerobot
from spacerobot.cli.sim import main
from spacerobot.control import Law, station_keeping, station_keeping_gains
from spacerobot.errors import ScenarioError
from spacerobot.model.description import load_planar
from spacerobot.simulation import simulate
from spacerobot.simulation.results import summarize
from spacerobot.simulation.scenario import Scenario, load_scenario

EXAMPLES = {
    "dock-one-flexible-arm": ("F3-R", ("u12",)),
    "dock-three-link": ("R-F3-R", ("u23",)),
    "dock-heavy-payload": ("F3-F3-R", ("u12", "u23")),
}


@pytest.fixture(scope="module")
def docked():
    """{scenario: (result, summary)} of each example at N = 3 over its whole 5 s."""
    out = {}
    for name in EXAMPLES:
        r = simulate(load_scenario(name).override("robot.n_modes", 3))
        out[name] = r, summarize(r)
    return out


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_each_example_robot_docks(docked, name):
    """The Chapter 4 scheme (modified tracking, full modification) docks every example robot
    at N = 3: the run finishes, the output point meets the docking tolerances after t_s
    (spacerobot.simulation.metrics.Docking) and the tips have settled below 1 cm (observed
    1.4-5.4 mm)."""
    r, s = docked[name]
    key, tips = EXAMPLES[name]
    assert r.scenario.robot.chain.key == key
    assert r.success, r.message
    assert s["docked"] is True
    assert r.tip_names == tips and r.tips.shape == (r.t.size, len(tips))
    assert max(s["max_tip_deflection_after_settle_m"]) < 0.01
    assert s["inside_eps_after_settle"] or max(s["max_error_after_settle"]) < 1e-2


def test_tip_deflections_are_the_flexible_links_tips(docked):
    r, _ = docked["dock-three-link"]
    d = r.scenario.robot
    from spacerobot import Robot

    robot = Robot(description=d)
    for k in (0, 1000, 4000):
        np.testing.assert_allclose(r.tips[k], robot.tip_deflections(r.q[k]), atol=1e-14)
    assert r.u23 is not None and np.array_equal(r.u23, r.tips[:, 0])
    with pytest.raises(AttributeError):
        r.u12  # noqa: B018  (link 1 of this robot is rigid)


def test_the_heavy_payload_description_runs_as_its_parameters():
    """A description of the dissertation's structure is the same run as its Parameters:
    bitwise-equal logs."""
    sc = load_scenario("dock-heavy-payload").override("robot.n_modes", 2)
    sc = sc.override("simulation.duration", 0.05)
    sc = sc.override("vibration.law", "none")  # N = 2 default actuators: G is singular
    params = sc.robot.to_parameters()
    a, b = simulate(sc), simulate(sc.replace(robot=params))
    for key, value in a.arrays().items():
        assert np.array_equal(value, b.arrays()[key]), key


def _zero_law(t, meas, params, Q):
    Q[:] = 0.0


def test_the_plant_factors_act_on_a_description():
    """[plant] scales the description's fields, so it works on every chain: under zero forces
    the mismatched plant moves as the model whose description has the scaled values."""
    sc = load_scenario("dock-one-flexible-arm").override("robot.n_modes", 2)
    sc = sc.override("simulation.duration", 0.05)
    sc = sc.override("vibration.law", "none")  # N = 2 default actuators: G is singular
    mismatched = sc.override("plant.EI", 2.0).override("plant.payload", 1.5)
    plant = mismatched.plant.plant_of(sc.robot)
    arm, ee = plant.links[0], plant.links[-1]
    assert arm.EI == 2.0 * sc.robot.links[0].EI and arm.mass == sc.robot.links[0].mass
    assert (
        ee.mass == 1.5 * sc.robot.links[-1].mass and ee.inertia == 1.5 * sc.robot.links[-1].inertia
    )
    a = simulate(mismatched, law=Law(_zero_law))
    b = simulate(sc.replace(robot=plant), law=Law(_zero_law))
    assert a.success and np.array_equal(a.q, b.q)
    assert not np.array_equal(a.q, simulate(sc, law=Law(_zero_law)).q)


def test_scenario_with_a_description_round_trips(tmp_path):
    sc = load_scenario("dock-one-flexible-arm").override("robot.n_modes", 4)
    assert sc.to_dict()["robot"] == {"description": "one-flexible-arm", "n_modes": 4}
    again = Scenario.from_dict(tomllib.loads(sc.to_toml()))
    assert again == sc and again.robot.modes() == (4,)


def test_set_robot_description_replaces_the_preset(tmp_path):
    """``--set robot.description=...`` on a scenario of the preset robot: that robot, its
    own modes, the stiffening kept (the preset's values were refused before)."""
    sc = load_scenario("unknown-case2").override("robot.stiffening", True)
    other = sc.override("robot.description", "heavy-payload")
    assert other.robot == load_planar("heavy-payload").with_stiffening()
    robot = tmp_path / "orthonormal.toml"
    shipped = Path(spacerobot.__file__).parent / "robots" / "dissertation.toml"
    robot.write_text(
        shipped.read_text().replace('shapes = "quasi-comparison"', 'shapes = "orthonormal"')
    )
    mine = load_scenario("unknown-case2").override("robot.description", str(robot))
    assert {lk.shapes for lk in mine.robot.links if lk.flexible} == {"orthonormal"}
    assert not mine.robot.stiffening and mine.robot.modes() == (5, 5)
    with pytest.raises(ScenarioError, match="robot.m1 = 10.0: with robot.description"):
        mine.override("robot.m1", 10.0)


def test_a_description_file_relative_to_the_scenario(tmp_path):
    (tmp_path / "robots").mkdir()
    text = load_scenario("dock-one-flexible-arm").to_toml()
    robot = tmp_path / "robots" / "mine.toml"
    src = load_planar("one-flexible-arm")
    robot.write_text(
        "[base]\nmass = 40.0\ninertia = 83.333\nmount = 2.5\n"
        '[[link]]\ntype = "flexible"\nmass = 150.0\nlength = 15.0\nEI = 2.0e4\nmodes = 3\n'
        '[[link]]\ntype = "rigid"\nmass = 2.0\nlength = 2.0\n'
    )
    path = tmp_path / "run.toml"
    path.write_text(
        text.replace('description = "one-flexible-arm"', 'description = "robots/mine.toml"')
    )
    sc = load_scenario(path)
    assert sc.robot.source == str(robot.resolve())
    assert sc.robot.links[0].EI == src.links[0].EI and sc.robot.modes() == (5,)  # n_modes = 5


def test_the_cli_runs_an_example_and_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["dock-three-link", "--modes", "3", "--duration", "0.3", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == 0 and s["scenario"]["robot"] == {
        "description": "three-link",
        "n_modes": 3,
    }
    assert len(s["max_torque_Nm"]) == 4 and len(s["final_tip_deflection_m"]) == 1
    assert s["peak_forces"]["actuator"]["channel"].startswith("tau2_")
    for name in ("timelapse", "errors_x", "errors_y", "errors_th", "tips", "forces_rigid"):
        assert (out / f"{name}.png").stat().st_size > 1000
    with np.load(out / "results.npz") as d:
        assert "u23" in d.files and "u12" not in d.files and d["q"].shape[1] == 9


def test_a_law_of_ones_own_on_another_chain():
    """station_keeping reads the layout of any chain (n_r rigid coordinates, f tips)."""
    sc = load_scenario("dock-one-flexible-arm").override("robot.n_modes", 3)
    sc = sc.override("simulation.duration", 0.3)
    r = simulate(sc, law=Law(station_keeping, station_keeping_gains(sc), writes="Q"))
    assert r.success, r.message
    # held near its start: the rigid coordinates move by less than 5 cm / 0.05 rad
    assert np.abs(r.q[:, :5] - r.q[0, :5]).max() < 0.05


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"initial.q_r": [0.0] * 6}, "initial.q_r = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]: expected a "
         "list of 5 numbers (robot.description = 'one-flexible-arm', chain F5-R)"),
        ({"tracking.prescribed": ["th0", "th1", "th2"]}, "expected two different coordinates"),
        ({"tracking.prescribed": ["th0", "th3"]}, "tracking.prescribed[1] = 'th3': expected one "
         "of 'x0', 'y0', 'th0', 'th1', 'th2'"),
        ({"tracking.prescribed": ["th0", "th2"]}, "th2 is the output angle th_e"),
        ({"vibration.q_weight": [1.0, 1.0, 1.0, 1.0]}, "expected a list of 2 numbers"),
        ({"tracking.redundancy": "bang-bang"}, "tracking.bang_bang_change = "),
        ({"plant.I3": 1e-6}, "plant.I3 = 1e-06: expected factors giving a valid plant, got the "
         "plant's link 'end-effector': inertia = "),
        ({"robot.m1": 50.0}, "robot.m1 = 50.0: with robot.description = 'one-flexible-arm' only"),
        ({"robot.n_modes": 9}, "n_modes = 9: expected an int in 1..8"),
        ({"robot.description": "no-such-robot"}, "expected a description file or one of"),
        ({"faults.torque_limit": [1.0, 2.0, 3.0, 4.0]}, "expected one limit or a list of 3"),
        ({"faults.failed_actuator": "tau2_1"}, "one of Fx, Fy, M0, M1, M2, tau1_1"),
    ],
)  # fmt: skip
def test_scenario_refusals_for_a_description(changes, expected):
    sc = load_scenario("dock-one-flexible-arm")
    with pytest.raises(ScenarioError) as info:
        for key, value in changes.items():
            sc = sc.override(key, value)
    assert expected in str(info.value) and "\n" not in str(info.value)


def test_cli_refusals_for_another_chain(capsys):
    assert main(["dock-one-flexible-arm", "--animate"]) == 2
    assert "--animate: dock-one-flexible-arm runs the chain F5-R" in capsys.readouterr().err
    assert main(["dock-one-flexible-arm", "--diagnose", "0.1"]) == 2
    assert "the loop diagnosis is written for the dissertation's two arms" in (
        capsys.readouterr().err
    )


def test_a_known_target_file_refuses_a_one_link_description(tmp_path):
    """The Chapter 3 planner resolves a redundancy: one link after the base has none."""
    from spacerobot.studies.known_target import KnownScenario

    robot = tmp_path / "one-link.toml"
    robot.write_text(
        "[base]\nmass = 40.0\ninertia = 83.333\nmount = 2.5\n"
        '[[link]]\ntype = "flexible"\nmass = 100.0\nlength = 10.0\nEI = 1.0e4\nmodes = 3\n'
    )
    doc = {"kind": "known-target", "robot": {"description": str(robot)}}
    with pytest.raises(ScenarioError, match="resolves the redundancy of at least two links"):
        KnownScenario.from_dict(doc, source="k.toml")
