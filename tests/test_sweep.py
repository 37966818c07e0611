"""Parameter sweeps on Dask: the spec, the table, serial against a LocalCluster, kill and resume,
a dying worker."""

import os
import signal
import subprocess
import sys
import time

import cloudpickle
import numpy as np
import pytest

from spacerobot.cli import sweep as sweep_cli
from spacerobot.errors import ScenarioError
from spacerobot.studies import sweep
from spacerobot.studies.sweep import SweepSpec, read_table, run_one, run_sweep

SPEC = """
name = "small"
base = "unknown-case2"
seed = 7
draws = 2

[set]
"robot.n_modes" = 3
"tracking.tip_acceleration" = "none"
"simulation.duration" = {duration}
"noise.q_r" = 1e-5

[[axis]]
key = "plant.EI"
values = [0.5, 1.0]

[[axis]]
key = ["target.amplitude[0]", "target.amplitude[1]"]
label = "amplitude"
uniform = [2.0, 15.0]

[[axis]]
key = "plant.payload"
values = [1.0, 2.0]
"""
N_RUNS = 8


def _spec(tmp_path, duration=1.0, name="spec.toml"):
    path = tmp_path / name
    path.write_text(SPEC.format(duration=duration))
    return path


def _stable(rows):
    """The rows without the columns that differ between executions (wall time)."""
    return [{k: v for k, v in r.items() if k not in sweep.VOLATILE} for r in rows]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The spec's table computed serially in this process."""
    folder = tmp_path_factory.mktemp("serial")
    spec = SweepSpec.from_file(_spec(folder))
    result = run_sweep(spec, folder / "out", workers=0)
    assert result.complete and result.success, result.message
    return folder, spec, result


# --- the spec ---------------------------------------------------------------


def test_runs_are_the_grid_times_the_draws(serial):
    _, spec, _ = serial
    runs = spec.runs()
    assert len(runs) == N_RUNS
    grid = [(r.values["plant.EI"], r.values["plant.payload"]) for r in runs]
    assert sorted(set(grid)) == [(0.5, 1.0), (0.5, 2.0), (1.0, 1.0), (1.0, 2.0)]
    assert all(grid.count(g) == 2 for g in set(grid))
    amplitudes = [r.values["amplitude"] for r in runs]
    assert len(set(amplitudes)) == N_RUNS and all(2.0 <= a <= 15.0 for a in amplitudes)
    # a list of keys sets the same value into each; the axes reach the scenario
    for r in runs:
        sc = r.scenario
        assert sc.target.amplitude[:2] == (r.values["amplitude"],) * 2
        assert sc.plant.EI == r.values["plant.EI"] and sc.plant.payload == r.values["plant.payload"]
        assert sc.robot.n_modes == 3 and sc.simulation.duration == 1.0
    # every run draws its own sensor noise
    assert len({r.scenario.noise.seed for r in runs}) == N_RUNS


def test_run_values_depend_only_on_the_seed_and_the_run(tmp_path, serial):
    _, spec, _ = serial
    again = SweepSpec.from_file(_spec(tmp_path))
    assert [r.values for r in again.runs()] == [r.values for r in spec.runs()]
    assert again.fingerprint() == spec.fingerprint()
    other = SweepSpec.from_dict({**again.document, "seed": 8}, source="other")
    assert [r.values["amplitude"] for r in other.runs()] != [
        r.values["amplitude"] for r in spec.runs()
    ]
    assert other.fingerprint() != spec.fingerprint()


@pytest.mark.parametrize(
    "change, field",
    [
        ({"axis": [{"key": "plant.EI"}]}, "axis[0]: expected exactly one of values"),
        ({"axis": [{"key": "plant.EI", "uniform": [2.0, 1.0]}]}, "axis[0].uniform = [2.0, 1.0]"),
        ({"axis": [{"key": "plant.EI", "values": [1.0, -1.0]}]}, "plant.EI = -1.0"),
        ({"axis": [{"key": "plant.mass", "values": [1.0]}]}, "'mass'"),
        ({"axis": [{"key": "EI", "values": [1.0]}]}, "axis[0].key = 'EI'"),
        ({"axis": [{"key": "target.amplitude[7]", "values": [1.0]}]}, "target.amplitude[7]"),
        ({"axis": []}, "axis = []"),
        ({"draws": 0}, "draws = 0"),
        ({"base": "no-such-case"}, "base = 'no-such-case'"),
        ({"set": {"robot.m1": 0.0}}, "set.robot.m1 = 0.0"),
        ({"bogus": 1}, "unknown key 'bogus'"),
    ],
)
def test_a_malformed_spec_names_the_field(change, field, serial):
    _, spec, _ = serial
    doc = {**spec.document, **change}
    with pytest.raises(ScenarioError) as info:
        SweepSpec.from_dict(doc, source="bad.toml")
    message = str(info.value)
    assert "bad.toml" in message and field in message and "\n" not in message


# --- serial against Dask ----------------------------------------------------------


def test_the_table_has_a_row_per_run_with_the_outcome(serial):
    folder, spec, result = serial
    rows = read_table(folder / "out" / "results.csv")
    assert [r["run"] for r in rows] == [r.id for r in spec.runs()]
    assert list(rows[0]) == list(spec.columns)
    assert rows == result.rows
    for r in rows:
        assert r["status"] == "finished" and float(r["t_end"]) == 1.0
        assert float(r["max_tip_deflection_m"]) > 0 and float(r["max_force_N"]) > 0
        assert float(r["wall_time"]) > 0
    # the table's final errors are the true ones: without noise they equal the logged errors
    run = spec.runs()[0]
    quiet = sweep.Run(run.index, run.values, run.scenario.override("noise.q_r", 0.0))
    from spacerobot.simulation import simulate

    logged = simulate(quiet.scenario).e[-1]
    row = run_one(quiet, spec.success)
    assert np.allclose(
        [float(row[k]) for k in ("e_x", "e_y", "e_th")], logged, rtol=1e-9, atol=1e-12
    )


def test_a_local_cluster_gives_the_serial_table(serial, tmp_path):
    _, spec, reference = serial
    result = run_sweep(spec, tmp_path / "dask", workers=2)
    assert result.complete, result.message
    assert sorted(result.ran) == [r.id for r in spec.runs()]
    assert _stable(read_table(tmp_path / "dask" / "results.csv")) == _stable(reference.rows)


def test_a_killed_sweep_resumes_with_only_the_missing_runs(serial, tmp_path):
    _, _, reference = serial
    path = _spec(tmp_path, duration=1.0)
    out = tmp_path / "killed"
    table = out / "results.csv"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "spacerobot.sweep",
            str(path),
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-plots",
        ],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 240
    try:
        while time.monotonic() < deadline and len(read_table(table)) < 2:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its workers, at once
        proc.wait()
    before = read_table(table)
    assert 2 <= len(before) < N_RUNS, f"{len(before)} rows when killed"
    spec = SweepSpec.from_file(path)
    result = run_sweep(spec, out, workers=2, resume=True)
    assert result.complete, result.message
    kept = [r["run"] for r in before]
    assert sorted(result.skipped) == kept
    assert sorted(result.ran) == sorted(set(r.id for r in spec.runs()) - set(kept))
    after = read_table(table)
    assert [r for r in after if r["run"] in kept] == before  # wall times too: not rerun
    assert _stable(after) == _stable(reference.rows)


def _foreign_handler(signum, frame):
    """A SIGINT handler a library might leave installed: it raises an error of its own."""
    raise RuntimeError("a library's own SIGINT handler")


@pytest.mark.parametrize(
    "before", [signal.default_int_handler, _foreign_handler], ids=["default", "foreign"]
)
def test_ctrl_c_that_a_run_turns_into_an_error_still_stops_the_sweep(
    serial, tmp_path, before, without_gc
):
    """A library inside a run may catch Ctrl-C's KeyboardInterrupt and raise an error of its
    own: the sweep stops after that run all the same and leaves it missing for --resume,
    whatever SIGINT handler was installed before the sweep (the test owns it: another test or
    library may have left one in this process). The previous handler is chained to, and
    restored after."""
    _, spec, reference = serial
    rows = {r["run"]: r for r in reference.rows}
    previous = signal.signal(signal.SIGINT, before)
    chained = []

    def runner(run, success, save_dir):
        if run.index == 2:
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)  # the handler raises here
            except (KeyboardInterrupt, RuntimeError) as exc:
                chained.append(type(exc))
                return {**rows[run.id], "status": "error", "message": f"ValueError: {exc!r}"}
        return rows[run.id]

    try:
        result = run_sweep(spec, tmp_path / "swallowed", workers=0, runner=runner)
        assert signal.getsignal(signal.SIGINT) is before
    finally:
        signal.signal(signal.SIGINT, previous)
    assert chained == [KeyboardInterrupt if before is signal.default_int_handler else RuntimeError]
    assert not result.complete and result.message.startswith(
        f"interrupted after 2 of {N_RUNS} runs"
    )
    assert [r["run"] for r in result.rows] == [r.id for r in spec.runs()[:2]]


def test_resume_refuses_a_changed_spec_and_a_fresh_sweep_an_used_folder(serial, tmp_path):
    folder, spec, _ = serial
    changed = SweepSpec.from_file(_spec(tmp_path, duration=0.5))
    with pytest.raises(ScenarioError, match="fingerprint"):
        run_sweep(changed, folder / "out", workers=0, resume=True)
    with pytest.raises(ScenarioError, match="already holds"):
        run_sweep(spec, folder / "out", workers=0)


# --- a dying worker ---------------------------------------------------------------


def crash_on_run_1(run, success, save_dir):
    """A runner whose worker process dies on run r00001 (as on a segfault or the OOM killer)."""
    if run.index == 1:
        os._exit(13)
    return run_one(run, success, save_dir)


def test_a_dying_worker_marks_its_run_lost_and_the_sweep_goes_on(serial, tmp_path):
    _, spec, reference = serial
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        result = run_sweep(spec, tmp_path / "crash", workers=2, runner=crash_on_run_1)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert not result.complete and "lost" in result.message and "r00001" in result.message
    rows = {r["run"]: r for r in read_table(tmp_path / "crash" / "results.csv")}
    assert len(rows) == N_RUNS
    assert rows["r00001"]["status"] == "lost" and "KilledWorker" in rows["r00001"]["message"]
    assert all(r["status"] == "finished" for k, r in rows.items() if k != "r00001")
    # resuming runs the lost run only
    again = run_sweep(spec, tmp_path / "crash", workers=0, resume=True)
    assert again.complete and again.ran == ["r00001"]
    assert _stable(again.rows) == _stable(reference.rows)


# --- the command line and the plots ---------------------------------------------------


def test_the_command_line_writes_table_and_plot(tmp_path, capsys):
    """On a LocalCluster, as a user runs it."""
    path = _spec(tmp_path, duration=0.2)
    out = tmp_path / "cli"
    assert sweep_cli.main([str(path), "--workers", "2", "--out", str(out)]) == 0
    assert (out / "sweep.png").stat().st_size > 10_000
    assert len(read_table(out / "results.csv")) == N_RUNS
    assert "8 runs done" in capsys.readouterr().out
    assert sweep_cli.main([str(path), "--workers", "0", "--out", str(out)]) == 2  # used folder
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "already holds" in err and "Traceback" not in err


@pytest.mark.parametrize("name", ["mismatch", "docking"])
def test_the_shipped_specs_load(name):
    spec = SweepSpec.from_file(name)
    runs = spec.runs()
    assert len(runs) >= 20
    assert all(r.scenario.robot.n_modes == 5 for r in runs)  # the shipped defaults
    assert all(r.scenario.vibration.modification == "full" for r in runs)


def test_a_sweep_runs_on_a_spatial_scenario(tmp_path):
    """A sweep whose base is a spatial scenario: each run is the spatial Chapter 4 loop, its
    row the columns a spatial run has (the position error's x, y, the attitude error's norm,
    the peak base force and torque)."""
    path = tmp_path / "spatial.toml"
    path.write_text(
        'name = "spatial"\nbase = "dock-tilted-arms"\n'
        '[set]\n"simulation.duration" = 0.02\n'
        '[[axis]]\nkey = "tracking.beta"\nvalues = [10.0, 20.0]\n'
    )
    spec = SweepSpec.from_file(path)
    result = run_sweep(spec, tmp_path / "out", workers=0)
    assert result.complete, result.message
    rows = read_table(tmp_path / "out" / "results.csv")
    assert [r["status"] for r in rows] == ["finished", "finished"], rows
    assert all(float(r["max_force_N"]) > 0 and r["e_th"] != "nan" for r in rows)
    assert rows[0]["e_x"] != rows[1]["e_x"]  # beta changed the run
