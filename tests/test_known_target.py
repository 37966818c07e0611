"""Chapter 3 end to end: plan, inverse dynamics, first-order design, nonlinear check, outputs."""

import json

import numpy as np

from spacerobot.cli.sim import load_any, main
from spacerobot.studies.known_target import KnownScenario, run_known_target


def _small(case="known-case1"):
    sc = load_any(case)
    return (
        sc.override("robot.n_modes", 1)
        .override("control.grid", 101)
        .override("control.riccati_substeps", 1)
        .override("plan.n_steps", 500)
    )


def test_known_target_run_writes_the_plan_and_compares_with_the_nonlinear_model(tmp_path):
    sc = _small()
    assert isinstance(sc, KnownScenario)
    result = run_known_target(sc, tmp_path, plots=False)
    summary = result.summary
    assert result.success and summary["success"], result.message
    assert result.status == 0 and result.figures is not None
    d = np.load(tmp_path / "results.npz")
    for key in (
        "t",
        "q_plan",
        "qd_plan",
        "qdd_plan",
        "cost",
        "Q0",
        "F0",
        "x_controlled",
        "x_uncontrolled",
        "F_rejection",
        "F_lqr",
        "q_nonlinear",
    ):
        assert key in d.files, key
    assert d["q_plan"].shape[1] == 5 and float(d["cost"]) > 0
    assert summary["plan"]["output_error"] < 1e-8
    fo = summary["first_order"]
    assert fo["final_elastic_controlled"] < 0.1 * fo["final_elastic_uncontrolled"]
    nl = summary["nonlinear"]
    assert nl["status"] == 0
    # the nonlinear response is the first-order prediction up to a fraction of its size
    assert nl["max_mismatch_rigid"] < 0.5 * nl["max_first_order_rigid"] + 1e-3
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["plan"]["cost"] == summary["plan"]["cost"]
    assert load_any(tmp_path / "scenario.toml") == sc


def test_cli_known_target(tmp_path):
    out = tmp_path / "run"
    code = main(
        [
            "known-case2",
            "--modes",
            "1",
            "--set",
            "control.grid=101",
            "--set",
            "simulation.enabled=false",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    names = {p.name for p in out.iterdir()}
    assert {
        "results.npz",
        "summary.json",
        "scenario.toml",
        "fig3_1b.png",
        "fig3_2a.png",
        "fig3_3a.png",
        "fig3_4.png",
        "fig3_5d.png",
    } <= names


def test_known_target_figures_drawn_by_the_figure_writer_are_those_drawn_in_place(tmp_path):
    """The sim CLI draws a known-target run's figures in its FigureWriter's workers while
    the next runs simulate: the same files, byte for byte, as drawn in this process."""
    from spacerobot.plots.run import FigureWriter
    from spacerobot.studies.known_target import solve_known_target, write_known_target

    result = solve_known_target(_small())
    write_known_target(result, tmp_path / "here", plots=True)
    with FigureWriter(workers=1) as writer:
        write_known_target(result, tmp_path / "there", plots=True, figures=writer)
        paths = writer.wait()
    here = sorted(p.name for p in (tmp_path / "here").glob("fig3_*.png"))
    assert len(here) == 13 and sorted(p.name for p in paths) == here
    for name in here:
        assert (tmp_path / "there" / name).read_bytes() == (tmp_path / "here" / name).read_bytes()
