"""Tests of spacerobot.plots: the robot's geometry, the figures and the files.

The geometry of `robot_outline` is checked against the formulas of
docs/model.md §1 written out here independently (joints, output point,
arm lengths, tip offsets) and against the compiled kinematics of the model
(`Robot.joint_positions`, `Robot.end_effector`). The figures are built from
a synthetic result for N = 2 (a smooth rigid motion between two
configurations, small sinusoidal modal coordinates, the target of Sec. 4.3);
each must label its axes with units and name its dissertation figure. The
files must be exactly the expected ones, valid PNG / GIF, with no temporary
file left behind.
"""

import math
import re

import numpy as np
import pytest

from spacerobot import Parameters, Robot
from spacerobot.errors import DimensionError, ParameterError
from spacerobot.model.modes import shape_functions
from spacerobot.plots import (
    CHAPTER4_FIGURES,
    animate,
    arm_torques,
    docking_port,
    force_comparison,
    rigid_forces,
    robot_outline,
    time_lapse,
    tip_deflections,
    tracking_errors,
    write_chapter4_figures,
    write_figure,
)

N = 2
PARAMS = Parameters(n_modes=N, actuators1=(4.0, 8.0), actuators2=(4.0, 8.0))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
UNIT = re.compile(r"\[[^\]]+\]")  # "t [s]", "e_x [m]", ...


# --------------------------------------------------------------- helpers


def rot(theta):
    """C^T(theta): body axes to inertial axes."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def tips(params, q):
    """Tip deflections u12, u23 = Phi_i(L_i)^T xi_i."""
    n = params.n_modes
    u12 = shape_functions(n, [params.L1], params.L1)[:, 0] @ q[6 : 6 + n]
    u23 = shape_functions(n, [params.L2], params.L2)[:, 0] @ q[6 + n :]
    return u12, u23


def joints(params, q):
    """Joints 1, 2, 3 and the output point from docs/model.md §1."""
    R = q[:2]
    u12, u23 = tips(params, q)
    j1 = R + rot(q[2]) @ [0.0, params.L0]
    j2 = j1 + rot(q[3]) @ [params.L1, u12]
    j3 = j2 + rot(q[4]) @ [params.L2, u23]
    return j1, j2, j3, j3 + rot(q[5]) @ [params.L3, 0.0]


def output(params, q):
    """[x_e, y_e, th_e] of Eq. (4.12)."""
    x0, y0, th0, th1, th2, th3 = q[:6]
    u12, u23 = tips(params, q)
    L0, L1, L2, L3 = params.L0, params.L1, params.L2, params.L3
    return np.array(
        [
            x0
            - L0 * math.sin(th0)
            + L1 * math.cos(th1)
            + L2 * math.cos(th2)
            + L3 * math.cos(th3)
            - u12 * math.sin(th1)
            - u23 * math.sin(th2),
            y0
            + L0 * math.cos(th0)
            + L1 * math.sin(th1)
            + L2 * math.sin(th2)
            + L3 * math.sin(th3)
            + u12 * math.cos(th1)
            + u23 * math.cos(th2),
            th3,
        ]
    )


def synthetic_results(params=PARAMS, duration=2.0, samples=201):
    """A plausible result: q_r moving smoothly between two configurations of Sec. 4.3."""
    n = params.n_modes
    t = np.linspace(0.0, duration, samples)
    s = t / duration
    blend = s * s * (3.0 - 2.0 * s)  # smoothstep, at rest at both ends
    start = np.array([0.0, -15.0, 0.0, 0.5 * math.pi, 0.4775 * math.pi, 0.25 * math.pi])
    end = start + np.array([0.5, 0.8, math.pi / 6, math.pi / 4, -math.pi / 4, 0.3])
    q = np.zeros((samples, 6 + 2 * n))
    q[:, :6] = start + blend[:, None] * (end - start)
    for j in range(2 * n):
        q[:, 6 + j] = 0.01 * np.cos(2.0 * math.pi * (1.0 + 0.3 * j) * t) * np.exp(-t)
    qd = np.gradient(q, t, axis=0)
    y_t = np.column_stack(
        (
            10.0 * np.sin(math.pi * t / 10.0),
            10.0 + 10.0 * np.sin(math.pi * t / 10.0),
            3.0 * math.pi * t / 20.0,
        )
    )
    y_e = np.array([output(params, qi) for qi in q])
    e = y_t - y_e
    ed = np.gradient(e, t, axis=0)
    u = np.array([tips(params, qi) for qi in q])
    F_rigid = np.zeros_like(q)
    F_rigid[:, :6] = 100.0 * np.sin(np.outer(t, np.arange(1, 7)))
    F_disturbance = np.zeros_like(q)
    F_disturbance[:, 6:] = 5.0 * np.cos(np.outer(t, np.arange(1, 2 * n + 1)))
    F_lqr = np.zeros_like(q)
    F_lqr[:, 6:] = -2.0 * q[:, 6:] * 1e2
    F_lqr[:, :6] = 1.0 * np.sin(3.0 * t)[:, None]
    z = ed + 20.0 * e
    return {
        "t": t,
        "q": q,
        "qd": qd,
        "F": F_rigid + F_disturbance + F_lqr,
        "F_rigid": F_rigid,
        "F_disturbance": F_disturbance,
        "F_lqr": F_lqr,
        "e": e,
        "ed": ed,
        "y_t": y_t,
        "y_e": y_e,
        "V": 0.5 * z * z,
        "u12": u[:, 0],
        "u23": u[:, 1],
        "status": 0,
        "message": "reached the end",
    }


@pytest.fixture(scope="module")
def results():
    return synthetic_results()


def state(xi=0.0, angles=(0.3, 0.5 * math.pi, 0.4775 * math.pi, 0.25 * math.pi)):
    q = np.zeros(6 + 2 * N)
    q[:2] = [1.5, -15.0]
    q[2:6] = angles
    q[6:] = xi
    return q


def assert_labelled(fig):
    """Every data axes has x and y labels with a unit; the title names a figure."""
    assert "Fig." in fig.get_suptitle()
    for ax in fig.axes:
        assert UNIT.search(ax.get_xlabel()), f"x label without a unit: {ax.get_xlabel()!r}"
        if ax.get_label() == "<colorbar>":
            continue
        assert UNIT.search(ax.get_ylabel()), f"y label without a unit: {ax.get_ylabel()!r}"
        assert ax.get_legend() is not None and ax.get_legend().get_texts()


# -------------------------------------------------------------- geometry


ANGLES = [
    (0.0, 0.0, 0.0, 0.0),
    (0.3, 0.5 * math.pi, 0.4775 * math.pi, 0.25 * math.pi),  # q_r(0) of Sec. 4.3, base turned
    (-2.0, 3.0, 1.0, -0.7),
]


@pytest.mark.parametrize("angles", ANGLES)
def test_undeformed_arms_are_straight_and_end_at_the_joints(angles):
    q = state(0.0, angles)
    o = robot_outline(PARAMS, q, n_points=41)
    j1, j2, j3, out = joints(PARAMS, q)
    for key, root, tip, length in (("arm1", j1, j2, PARAMS.L1), ("arm2", j2, j3, PARAMS.L2)):
        arm = o[key]
        assert arm.shape == (41, 2)
        np.testing.assert_allclose(arm[0], root, atol=1e-12)
        np.testing.assert_allclose(arm[-1], tip, atol=1e-12)
        d = arm - root
        direction = (tip - root) / np.linalg.norm(tip - root)
        np.testing.assert_allclose(
            d[:, 0] * direction[1] - d[:, 1] * direction[0], 0.0, atol=1e-12
        )  # collinear
        assert np.sum(np.linalg.norm(np.diff(arm, axis=0), axis=1)) == pytest.approx(
            length, rel=1e-12
        )
    np.testing.assert_allclose(o["end_effector"], [j3, out], atol=1e-12)
    np.testing.assert_allclose(o["joints"], [j1, j2, j3, out], atol=1e-12)
    np.testing.assert_allclose(o["base_link"], [q[:2], j1], atol=1e-12)


def test_base_square_is_centred_on_R_with_side_L0():
    q = state(0.0)
    base = robot_outline(PARAMS, q)["base"]
    assert base.shape == (5, 2)
    np.testing.assert_allclose(base[0], base[-1])  # closed
    np.testing.assert_allclose(base[:4].mean(axis=0), q[:2], atol=1e-12)
    sides = np.linalg.norm(np.diff(base, axis=0), axis=1)
    np.testing.assert_allclose(sides, PARAMS.L0, rtol=1e-12)
    first = base[1] - base[0]  # along the base's x axis
    assert math.atan2(first[1], first[0]) == pytest.approx(q[2])


def test_deflected_tip_is_offset_laterally_by_u12():
    q = state(0.0)
    q[6 : 6 + N] = [0.03, -0.01]
    q[6 + N :] = [0.02, 0.005]
    u12, u23 = tips(PARAMS, q)
    assert abs(u12) > 0.01 and abs(u23) > 0.01
    o = robot_outline(PARAMS, q)
    j1, j2, j3, out = joints(PARAMS, q)
    # In arm 1's axes the tip is at [L1, u12], in arm 2's at [L2, u23].
    np.testing.assert_allclose(
        rot(q[3]).T @ (o["arm1"][-1] - o["arm1"][0]), [PARAMS.L1, u12], atol=1e-12
    )
    np.testing.assert_allclose(
        rot(q[4]).T @ (o["arm2"][-1] - o["arm2"][0]), [PARAMS.L2, u23], atol=1e-12
    )
    np.testing.assert_allclose(o["joints"], [j1, j2, j3, out], atol=1e-12)
    np.testing.assert_allclose(o["joints"][3], output(PARAMS, q)[:2], atol=1e-12)
    # Exaggeration scales the lateral offsets only.
    big = robot_outline(PARAMS, q, exaggeration=50.0)
    np.testing.assert_allclose(
        rot(q[3]).T @ (big["arm1"][-1] - big["arm1"][0]), [PARAMS.L1, 50.0 * u12], atol=1e-10
    )
    np.testing.assert_allclose(big["arm1"][0], o["arm1"][0])


def test_outline_matches_the_compiled_kinematics():
    robot = Robot(params=PARAMS)
    q = state(0.0)
    q[6:] = [0.02, -0.01, 0.015, 0.004]
    o = robot_outline(PARAMS, q)
    np.testing.assert_allclose(o["joints"], robot.frames(q)[1:, :2, 3], atol=1e-10)
    np.testing.assert_allclose(o["joints"][3], robot.output(q)[:2], atol=1e-10)


def test_outline_checks_its_inputs():
    with pytest.raises(DimensionError, match=r"q: expected shape \(10,\)"):
        robot_outline(PARAMS, np.zeros(9))
    with pytest.raises(ParameterError, match="n_points"):
        robot_outline(PARAMS, state(), n_points=1)
    with pytest.raises(ParameterError, match="exaggeration"):
        robot_outline(PARAMS, state(), exaggeration=0.0)


def test_docking_port_is_placed_and_turned():
    pose = np.array([3.0, 4.0, 0.7])
    port = docking_port(pose, 2.0)
    assert port.shape == (7, 2) and np.isnan(port[4]).all()
    np.testing.assert_allclose(port[5], pose[:2])  # the stem starts at the target point
    stem = port[6] - port[5]
    assert math.atan2(stem[1], stem[0]) == pytest.approx(0.7)
    assert np.linalg.norm(stem) == pytest.approx(1.0)


# ---------------------------------------------------------------- figures


def test_time_lapse(results):
    fig = time_lapse(results, PARAMS, n_frames=5)
    assert_labelled(fig)
    assert "4.2" in fig.get_suptitle() and "exaggerated" not in fig.get_suptitle()
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert any(line.get_linestyle() == "--" for line in ax.lines)  # target trajectory
    big = time_lapse(results, PARAMS, n_frames=3, title="Fig. 3.1a: x", exaggeration=100)
    assert big.get_suptitle().startswith("Fig. 3.1a") and "\u00d7100" in big.get_suptitle()


def test_time_lapse_rejects_a_mismatched_robot(results):
    with pytest.raises(DimensionError, match="n_modes"):
        time_lapse(results, Parameters(n_modes=3))


def test_tracking_errors(results):
    figs = tracking_errors(results, case=2)
    assert len(figs) == 3
    for fig, letter, unit in zip(figs, "abc", ("m", "m", "rad")):
        assert_labelled(fig)
        assert f"Fig. 4.3{letter}" in fig.get_suptitle() and "case 2" in fig.get_suptitle()
        assert f"[{unit}]" in fig.axes[0].get_ylabel()
        assert f"[{unit}/s]" in fig.axes[1].get_ylabel()


def test_tip_deflections(results):
    fig = tip_deflections(results)
    assert_labelled(fig)
    assert "Fig. 4.4" in fig.get_suptitle()
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), results["u12"])


def test_rigid_forces_draw_the_total_dashed_only_where_it_differs(results):
    figs = rigid_forces(results)
    assert len(figs) == 3
    for fig, letter in zip(figs, "abc"):
        assert_labelled(fig)
        assert f"Fig. 4.5{letter}" in fig.get_suptitle()
        assert [line.get_linestyle() for line in fig.axes[0].lines] == ["-", "--", "-", "--"]
    same = dict(results, F=results["F_rigid"])
    for fig in rigid_forces(same):
        assert [line.get_linestyle() for line in fig.axes[0].lines] == ["-", "-"]


@pytest.mark.parametrize("part, number", [("F_disturbance", "4.6"), ("F_lqr", "4.7")])
def test_arm_torques(results, part, number):
    fig = arm_torques(results, part)
    assert_labelled(fig)
    assert f"Fig. {number}" in fig.get_suptitle()
    assert len(fig.axes) == 2
    for arm, ax in enumerate(fig.axes):
        assert len(ax.lines) == N
        last = 6 + (arm + 1) * N - 1  # the last actuator of this arm
        np.testing.assert_allclose(ax.lines[-1].get_ydata(), results[part][:, last])


def test_arm_torques_rejects_an_unknown_part(results):
    with pytest.raises(ParameterError, match="part"):
        arm_torques(results, "tau")


def test_force_comparison(results):
    discrete = dict(results, F=results["F"] + 50.0 * np.sign(np.sin(40.0 * results["t"]))[:, None])
    fig = force_comparison(results, discrete, labels=("continuous", "discrete"))
    assert_labelled(fig)
    assert "Fig. 4.1" in fig.get_suptitle()
    assert len(fig.axes) == 6
    for ax in fig.axes:
        assert [line.get_linestyle() for line in ax.lines] == ["-", "--"]


def test_missing_or_misshapen_keys_are_named(results):
    broken = dict(results)
    del broken["u23"]
    with pytest.raises(KeyError, match="u23"):
        tip_deflections(broken)
    with pytest.raises(DimensionError, match=r"results\['e'\]"):
        tracking_errors(dict(results, e=results["e"][:, :2]))


# ------------------------------------------------------------------ files


def test_write_chapter4_figures_writes_exactly_the_expected_pngs(results, tmp_path):
    for case, skipped in ((1, "fig4_2b.png"), (2, "fig4_2a.png")):
        out = tmp_path / f"case{case}"
        paths = write_chapter4_figures(results, PARAMS, out, case)
        expected = [name for name in CHAPTER4_FIGURES if name != skipped]
        assert [p.name for p in paths] == expected
        assert sorted(p.name for p in out.iterdir()) == sorted(expected)  # no temporary files
        for p in paths:
            data = p.read_bytes()
            assert data.startswith(PNG_SIGNATURE) and len(data) > 1000
    with pytest.raises(ParameterError, match="case"):
        write_chapter4_figures(results, PARAMS, tmp_path, 3)


def test_write_figure_replaces_atomically_and_cleans_up(results, tmp_path):
    fig = tip_deflections(results)
    target = tmp_path / "fig.png"
    target.write_bytes(b"old")
    write_figure(fig, target)
    assert target.read_bytes().startswith(PNG_SIGNATURE)
    assert (target.stat().st_mode & 0o777) == 0o644

    class Broken:
        def savefig(self, *args, **kwargs):
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_figure(Broken(), target)
    assert target.read_bytes().startswith(PNG_SIGNATURE)  # the old file survives
    assert [p.name for p in tmp_path.iterdir()] == ["fig.png"]


def test_animate_writes_a_gif(tmp_path):
    short = synthetic_results(duration=0.5, samples=51)
    path = animate(short, PARAMS, tmp_path / "animation.gif", fps=8, exaggeration=20.0, dpi=40)
    data = path.read_bytes()
    assert data[:6] in (b"GIF87a", b"GIF89a")
    assert [p.name for p in tmp_path.iterdir()] == ["animation.gif"]
    from PIL import Image

    with Image.open(path) as im:
        assert im.n_frames == 5  # round(0.5 s * 8 fps) + 1


def test_figures_read_a_saved_npz(results, tmp_path):
    np.savez(tmp_path / "results.npz", **results)
    with np.load(tmp_path / "results.npz") as saved:
        fig = time_lapse(saved, PARAMS, n_frames=2)
        assert_labelled(fig)
        assert_labelled(tip_deflections(saved))


def test_figure_writer_draws_in_its_workers_what_drawing_in_place_draws(tmp_path):
    """The sim CLI's FigureWriter (spawned workers): the same files, byte for byte, as
    write_run_figures in this process; a drawing's error reaches wait()."""
    from spacerobot.plots.run import FigureWriter, write_run_figures
    from spacerobot.simulation import load_scenario

    description = load_scenario("unknown-case1").override("robot.n_modes", N).robot
    res = synthetic_results(description.to_parameters())
    here = write_run_figures(res, description, tmp_path / "here", 2)
    from spacerobot.plots.run import write_force_comparison

    with FigureWriter(workers=2) as writer:
        writer.submit(res, description, tmp_path / "a", 2)
        writer.submit(res, description, tmp_path / "b", 1)
        writer.submit_call(write_force_comparison, res, res, tmp_path / "fig4_1.png")
        paths = writer.wait()
    assert [p.name for p in paths[: len(here)]] == [p.name for p in here]
    assert len(paths) == 2 * len(here) + 1 and paths[-1] == tmp_path / "fig4_1.png"
    assert (tmp_path / "fig4_1.png").read_bytes().startswith(PNG_SIGNATURE)
    for p in here:
        assert (tmp_path / "a" / p.name).read_bytes() == p.read_bytes()
    with FigureWriter(workers=1) as writer:
        writer.submit(res, description, tmp_path / "c", 3)
        with pytest.raises(ParameterError, match="case = 3: expected 1 or 2"):
            writer.wait()
