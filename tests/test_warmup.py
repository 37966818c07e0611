"""Compiling ahead (spacerobot.simulation.warmup) and saying what compiles (spacerobot.compiling).

The parts here are tiny compiled functions of this file, so that the checks of the
machinery (parallel worker processes, stamps, failures, the heartbeat) take seconds.
The real parts are compiled by every run of the suite through the commands.
"""

import os
import time

import pytest
from numba import njit

from spacerobot import cache as package_cache
from spacerobot.compiling import CompileLog, profile_table
from spacerobot.simulation import warmup


@njit
def _tiny(x):
    return 2.0 * x + 1.0


def compile_tiny(seed):
    """A part's target: compile a fresh function (a new one per seed, so it always compiles)."""
    f = njit(lambda x: _tiny(x) + seed)
    assert f(1.0) == 3.0 + seed


def slow_part(seconds):
    time.sleep(seconds)


def timed_part(path, seconds):
    """A part's target: sleep `seconds`, writing when it started and ended into `path`."""
    start = time.time()
    time.sleep(seconds)
    with open(path, "w") as f:
        f.write(f"{start} {time.time()}")


def failing_part():
    raise RuntimeError("this part cannot be compiled")


def _part(key, target, *args):
    return warmup.Part(key, "test", f"the part {key}", f"{__name__}:{target}", args)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of our own for the stamps and the measured times."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path


def test_parts_compile_in_worker_processes_once(cache, monkeypatch):
    monkeypatch.setattr(warmup, "RECORD_ABOVE", 0.0)  # keep the tiny parts' times too
    parts = [_part("a", "compile_tiny", 1.0), _part("b", "compile_tiny", 2.0)]
    lines = []
    result = warmup.ensure(parts, report=lines.append, parallel=True)
    assert result.success and set(result.compiled) == {"a", "b"}
    assert lines[0].startswith("compiling the part a and the part b (first use; about ")
    assert "2 processes" in lines[0] and str(cache / "numba") in lines[0]
    assert any(line.startswith("compiled the part a in") for line in lines)
    # stamped: a second call compiles nothing and says nothing
    assert warmup.pending(parts) == []
    again = []
    assert warmup.ensure(parts, report=again.append).compiled == {} and again == []
    # the measured time replaces the shipped estimate of the kind
    seconds, source = warmup.estimate([_part("c", "compile_tiny", 3.0)], 1)
    assert source == "this machine" and seconds < warmup.ESTIMATES.get("test", 20.0)


def _timed(key, seconds, tmp_path, after=()):
    path = tmp_path / f"{key}.txt"
    part = warmup.Part(
        key, "test", f"the part {key}", f"{__name__}:timed_part", (str(path), seconds), after
    )
    return part, path


def _span(path):
    return tuple(map(float, path.read_text().split()))


def test_a_part_starts_after_the_parts_it_waits_for_while_others_are_ready(cache, tmp_path):
    """On two processes: "later" waits for "first", so "alone" and "also" run beside
    "first", and "later" starts when "first" has ended, though it is queued before them."""
    first, t_first = _timed("first", 2.0, tmp_path)
    later, t_later = _timed("later", 0.1, tmp_path, after=("first",))
    alone, t_alone = _timed("alone", 1.2, tmp_path)
    also, t_also = _timed("also", 1.2, tmp_path)
    parts = [later, alone, also, first]
    assert [p.key for p in warmup.schedule(parts)] == ["first", "later", "alone", "also"]
    result = warmup.ensure(parts, parallel=True)
    assert result.success and set(result.compiled) == {"first", "later", "alone", "also"}
    assert _span(t_later)[0] >= _span(t_first)[1] > _span(t_alone)[0]


def test_a_part_waits_for_no_one_where_a_process_would_idle(cache, tmp_path):
    """On two processes and nothing else to compile, "later" starts beside "first" (it
    compiles what "first" does at the same time) rather than leave a core idle."""
    first, t_first = _timed("first", 2.0, tmp_path)
    later, t_later = _timed("later", 0.1, tmp_path, after=("first",))
    assert warmup.ensure([first, later], parallel=True).success
    assert _span(t_later)[0] < _span(t_first)[1]


def test_the_spatial_loops_and_controller_wait_for_the_recursion_they_call():
    parts = warmup.spatial_parts()
    order = [p.key for p in warmup.schedule(parts + [warmup.articulated_part()])]
    assert order[0] == "spatial recursion"
    assert {p.key for p in parts if "spatial recursion" in p.after} == {
        "spatial loop", "spatial chapter 4", "spatial controller",
    }  # fmt: skip


def test_a_part_that_fails_is_reported_and_left_to_the_run(cache):
    parts = [_part("bad", "failing_part"), _part("good", "compile_tiny", 4.0)]
    lines = []
    result = warmup.ensure(parts, report=lines.append)
    assert not result.success
    assert "RuntimeError: this part cannot be compiled" in result.failed["bad"]
    assert "not compiled ahead: bad: RuntimeError" in result.message
    assert "good" in result.compiled
    assert any("could not compile the part bad ahead" in line for line in lines)
    assert warmup.pending(parts) == [parts[0]]  # not stamped: tried again next time


def test_nothing_is_silent_for_longer_than_the_heartbeat(cache):
    lines = []
    warmup.ensure(
        [_part("slow", "slow_part", 2.5), _part("quick", "compile_tiny", 5.0)],
        report=lines.append,
        heartbeat=0.5,
    )
    # "the part slow (..." or, on a slow machine where the quick part is not done yet either,
    # both, in the order they were submitted
    said = [line for line in lines if line.startswith("still compiling ")]
    assert any("the part slow" in line for line in said), lines


def test_in_this_process_too(cache):
    lines = []
    result = warmup.ensure(
        [_part("here", "compile_tiny", 6.0)], report=lines.append, parallel=False
    )
    assert result.success and "1 process" in lines[0]
    # the compilation itself is said by the CompileLog that ensure runs it under
    assert any(
        line.startswith("compiled test_warmup.compile_tiny.<locals>.<lambda>") for line in lines
    )


def test_the_compile_log_records_and_reports_compilations():
    lines = []
    with CompileLog(report=lines.append, heartbeat=0.0) as log:
        f = njit(lambda x: _tiny(x) * 3.0)
        assert f(1.0) == 9.0
    names = [c.name for c in log.compilations]
    assert any(name.endswith("<lambda>") for name in names)
    top = [c for c in log.compilations if c.depth == 0]
    assert len(top) == 1 and log.total == pytest.approx(top[0].inclusive)
    assert all(c.exclusive <= c.inclusive + 1e-12 for c in log.compilations)
    assert lines[0].startswith("compiling ") and lines[-1].startswith("compiled ")
    rows = profile_table(log)
    assert abs(sum(share for *_, share in rows) - 1.0) < 1e-9
    # a function that is compiled already compiles nothing
    with CompileLog() as again:
        f(2.0)
    assert again.compilations == []


def _processes(scripts, tmp_path, **env):
    """Each of `scripts` run by ``python -c`` in a process of its own, one after the other,
    in `tmp_path` with Numba's cache in ``tmp_path/cache`` (and `env` added); every process
    must succeed. The completed processes."""
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), **env}
    runs = [
        subprocess.run(
            [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True
        )
        for script in scripts
    ]
    assert all(r.returncode == 0 for r in runs), [r.stderr for r in runs]
    return runs


def test_a_cached_function_with_an_objmode_block_reports_no_compiling(tmp_path):
    """A ``with numba.objmode`` block compiles at its function's first call in every
    process, never from the cache (a cached run said "compiling ... scipy_fallback" every
    time): once its function is cached, a log records that block but says nothing."""

    (tmp_path / "lifted.py").write_text(
        "import numba\n\n\n@numba.njit(cache=True)\ndef outer(x):\n"
        '    with numba.objmode(y="float64"):\n        y = float(x) + 1.0\n    return y\n'
    )
    script = (
        "from spacerobot.compiling import CompileLog\n"
        "with CompileLog(report=print) as log:\n"
        "    from lifted import outer\n"
        "    assert outer(1.0) == 2.0\n"
        "print('recorded', len(log.compilations))\n"
    )
    runs = _processes([script, script], tmp_path, PYTHONPATH=str(tmp_path))
    assert "compiling lifted.outer" in runs[0].stdout  # the first run compiles it
    assert "compiling" not in runs[1].stdout and "compiled" not in runs[1].stdout
    assert "recorded 1" in runs[1].stdout  # the block, recorded all the same


def test_kernels_bound_as_pointers_serve_calls_from_python_from_the_cache(tmp_path):
    """A kernel bound as a first-class function (here by a Robot's forward dynamics, as the
    loop binds its kernels) is cached under its argument types: a later process that calls
    it from Python loads it instead of compiling it again (Numba keys a signature with a
    return type apart from the bare arguments, spacerobot.model.kernels.by_arguments)."""
    bind = (
        "import numpy as np\nfrom spacerobot import Robot\nr = Robot(1)\n"
        "r.forward_dynamics(np.zeros(r.n), np.zeros(r.n), u=np.zeros(r.input_matrix().shape[1]))\n"
    )
    call = (
        "import numpy as np\nfrom spacerobot.compiling import CompileLog\n"
        "from spacerobot.model.kernels import load\nfrom spacerobot import Robot\n"
        "k, r = load(1), Robot(1)\nq, p = np.zeros(r.n), np.ascontiguousarray(r.model.p)\n"
        "with CompileLog() as log:\n"
        "    k.mass_matrix(q, p, np.zeros((r.n, r.n)))\n"
        "    k.velocity_term(q, q, p, np.zeros(r.n))\n"
        "print('compiled', sorted(c.name.rsplit('.', 1)[1] for c in log.compilations))\n"
    )
    runs = _processes([bind, call], tmp_path)
    assert "compiled []" in runs[1].stdout, runs[1].stdout


def test_every_run_lists_its_parts():
    """A Chapter 4 run needs the loop, the controller and its gain update, the held workspace
    and its chain's kernels; a known-target run the planner and the perturbation kernels too."""
    from spacerobot.studies.known_scenario import compile_parts_of, load_any

    ch4 = {p.key for p in compile_parts_of(load_any("unknown-case1"))}
    assert ch4 == {"loop", "control", "gain", "hold", "kernels F5-F5-R"}
    known = {p.key for p in compile_parts_of(load_any("known-case1"))}
    assert ch4 < known and {"perturbation F5-F5-R", "planner n=5 homotopy euler"} < known
    chain = {
        p.key for p in compile_parts_of(load_any("dock-three-link").override("robot.n_modes", 3))
    }
    assert "kernels R-F3-R" in chain
    # a spatial run under a law: the recursion and its loop; a spatial Chapter 4 run (the sim
    # command, a sweep): the recursion, the Chapter 4 loop and its controller
    assert {p.key for p in warmup.spatial_law_parts()} == {"spatial recursion", "spatial loop"}
    assert {p.key for p in warmup.spatial_chapter4_parts()} == {
        "spatial recursion", "spatial chapter 4", "spatial controller",
    }  # fmt: skip
    # python -m spacerobot warmup takes a spatial scenario's name too
    from spacerobot.cli.warmup import parts_of_scenarios

    assert [p.key for p in parts_of_scenarios(["spatial-case1"])] == [
        p.key for p in warmup.spatial_chapter4_parts()
    ]


def test_without_worker_processes_it_compiles_here(cache, monkeypatch):
    """Where no worker process can start (no semaphores, a process limit), the parts compile
    in this process instead, and the command says so."""
    import concurrent.futures

    def refuse(*args, **kwargs):
        raise OSError("no semaphores here")

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", refuse)
    lines = []
    parts = [_part("x", "compile_tiny", 7.0), _part("y", "compile_tiny", 8.0)]
    result = warmup.ensure(parts, report=lines.append, parallel=True)
    assert result.success and set(result.compiled) == {"x", "y"}
    assert any("cannot start worker processes (no semaphores here)" in line for line in lines)


def _plus_three(x):
    return x + 3.0


def test_the_package_cache_folder_outlives_a_changed_numba_variable(monkeypatch, tmp_path):
    """Numba reads every NUMBA_* variable again, at its next compilation, once one of them has
    changed, and so puts its cache folder back to its default: functions decorated after
    that (a chain's kernels built later, an entry point compiled on first use) would miss
    the package's folder and compile again what it holds. The fixture `cache` above changes
    such a variable; every test after it in the same process paid for it. The package's
    decorator points Numba at its folder again."""
    import numba

    folder = package_cache.configure_numba()
    if folder is None:
        pytest.skip("NUMBA_CACHE_DIR is set: Numba uses the user's folder")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    njit(lambda x: x + 1.0)(1.0)  # a compilation: Numba reads its variables again
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    njit(lambda x: x + 2.0)(1.0)
    assert numba.config.CACHE_DIR == ""  # Numba's default again: what the package undoes
    f = package_cache.njit(cache=True)(_plus_three)
    assert f._cache.cache_path.startswith(str(folder)), f._cache.cache_path
    assert numba.config.CACHE_DIR == str(folder)
