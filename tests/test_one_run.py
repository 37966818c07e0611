"""One result type, one law type and one simulator API for planar and spatial runs."""

import signal
import time

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.codes import Status
from spacerobot.control.law import Law
from spacerobot.errors import ParameterError
from spacerobot.simulation import simulate as simulate_planar
from spacerobot.simulation.limits import RunLimits
from spacerobot.simulation.result import Result, run_to_end
from spacerobot.simulation.scenario import load_scenario
from spacerobot.simulation.spatial import SpatialSimulator, joint_pd
from spacerobot.simulation.spatial import simulate as simulate_spatial
from spacerobot.studies.spatial import EXAMPLES

RESULT_NAMES = ("coordinates", "speeds", "inputs", "tips")


@pytest.fixture(scope="module")
def spatial():
    ex = EXAMPLES["spatial-dissertation"]
    robot = Robot(description=ex.robot)
    q0, v0 = ex.initial_state(robot)
    return robot, Law(joint_pd, ex.params(robot)), q0, v0


@pytest.fixture(scope="module")
def planar_result():
    sc = load_scenario("unknown-case2").override("robot.n_modes", 3)
    return simulate_planar(sc.override("simulation.duration", 0.02))


def test_both_kinds_return_one_result_type(spatial, planar_result):
    """t, q, v, inputs, tips, names, status, message, success, wall_time on either kind,
    each named as the robot names its coordinates, speeds, inputs and tips."""
    robot, law, q0, v0 = spatial
    spatial_result = simulate_spatial(robot, law, 0.02, q0=q0, v0=v0)
    planar_robot = Robot(n_modes=3)
    for r, rb in ((planar_result, planar_robot), (spatial_result, robot)):
        assert isinstance(r, Result) and r.success and r.status == Status.FINISHED
        assert r.t.shape == (21,) and r.wall_time > 0 and r.message
        assert r.q.shape == (21, rb.nq) and r.v.shape == (21, rb.nv)
        assert r.inputs.shape[1] == rb.nu and r.tips.shape == (21, len(rb.tip_names()))
        expected = (rb.coordinate_names(), rb.speed_names(), rb.input_names(), rb.tip_names())
        assert tuple(tuple(r.names[k]) for k in RESULT_NAMES) == tuple(map(tuple, expected))
        for k in (0, 20):
            np.testing.assert_allclose(r.tips[k], rb.tip_deflections(r.q[k]), atol=1e-14)
        name = rb.tip_names()[0]
        np.testing.assert_array_equal(r.tip(name), r.tips[:, 0])
        with pytest.raises(KeyError, match="expected one of"):
            r.tip("u99")
    assert planar_result.inputs is planar_result.F and planar_result.v is planar_result.qd


def test_the_old_result_names_warn(spatial, planar_result):
    robot, law, q0, v0 = spatial
    r = simulate_spatial(robot, law, 0.005, q0=q0, v0=v0)
    with pytest.warns(FutureWarning, match="use result.tips"):
        np.testing.assert_array_equal(planar_result.u, planar_result.tips)
    with pytest.warns(FutureWarning, match="use result.v"):
        np.testing.assert_array_equal(r.nu, r.v)
    with pytest.warns(FutureWarning, match="use result.wall_time"):
        assert r.wall == r.wall_time
    with pytest.warns(FutureWarning, match="use v0"):
        old = simulate_spatial(robot, law, 0.005, None, q0, v0)
    np.testing.assert_array_equal(old.x, r.x)


def test_a_spatial_run_in_chunks_is_the_run_in_one(spatial):
    """advance() in chunks of 7 samples gives the bits of one whole call; a result asked for
    in the middle holds the samples done so far."""
    robot, law, q0, v0 = spatial
    whole = simulate_spatial(robot, law, 0.05, q0=q0, v0=v0, chunk=10**6)
    sim = SpatialSimulator(robot, law, 0.05, q0=q0, v0=v0)
    assert sim.advance(7) == Status.RUNNING and sim.k == 7
    middle = sim.result()
    assert middle.status == Status.RUNNING and middle.t.size == 8 and middle.u.shape[0] == 7
    while sim.advance(7) == Status.RUNNING:
        pass
    chunked = sim.result()
    assert chunked.success and np.array_equal(chunked.x, whole.x)
    assert np.array_equal(chunked.u, whole.u) and sim.advance(7) == Status.FINISHED


def test_ctrl_c_stops_a_compiled_spatial_run_and_keeps_its_samples(spatial, without_gc):
    """SIGINT during a long compiled run: the run stops within a chunk, interrupted, with
    every sample it did (finite, consistent)."""
    robot, law, q0, v0 = spatial
    assert simulate_spatial(robot, law, 0.002, q0=q0, v0=v0).success  # compiled before timing
    sim = SpatialSimulator(robot, law, 600.0, q0=q0, v0=v0)  # a minute of work or so
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    old_alarm = signal.signal(signal.SIGALRM, lambda *a: signal.raise_signal(signal.SIGINT))
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        t0 = time.perf_counter()
        r = run_to_end(sim, chunk=1000)
        wall = time.perf_counter() - t0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old_alarm)
        signal.signal(signal.SIGINT, previous)
    assert r.status == Status.INTERRUPTED and not r.success
    assert r.message.startswith("interrupted at t = ")
    assert 0 < r.u.shape[0] < 600_000 and r.t.size == r.u.shape[0] + 1
    assert np.all(np.isfinite(r.x)) and np.all(np.isfinite(r.u))
    assert wall < 20.0  # stopped within a chunk of the signal, not at the run's end


def test_ctrl_c_in_a_python_law_keeps_the_samples_before_it(spatial):
    robot, law, q0, v0 = spatial

    def interrupted(t, meas, params, u):
        if t > 0.0115:
            raise KeyboardInterrupt
        joint_pd.py_func(t, meas, params, u)

    r = simulate_spatial(robot, Law(interrupted, law.params), 0.1, q0=q0, v0=v0)
    assert r.status == Status.INTERRUPTED and r.message == "interrupted at t = 0.012 s"
    assert r.u.shape == (12, robot.nu) and np.all(np.isfinite(r.x))


def test_a_spatial_failure_says_what_failed_in_spatial_terms(spatial):
    robot, _, q0, v0 = spatial

    def pushes_too_hard(t, meas, params, u):
        u[6] = 1e300 if t > 0.002 else 0.0

    r = simulate_spatial(robot, pushes_too_hard, 0.05, q0=q0, v0=v0)
    assert r.status in (Status.DIVERGED, Status.SINGULAR)
    assert "mass matrix M(q)" in r.message or "state is not finite" in r.message, r.message
    assert "tracking system" not in r.message


@pytest.mark.parametrize(
    "options, match",
    [
        (dict(duration=1e5), r"duration = 100000.0 at dt = 0.001: the logs of 1e\+08 samples"),
        (dict(duration=1e300), "more than the limit"),
        (dict(duration=1.0, dt=1e-300), "dt = 1e-300"),
        (dict(duration=1.0, substeps=10**9), r"RK4 steps would take about .* years"),
        (dict(duration=float("nan")), "duration = nan: expected a positive number"),
        (dict(duration="1"), "duration = '1': expected a positive number"),
        (dict(duration=1.0, dt=2.0), "dt = 2.0: expected a sample period at most duration"),
        (dict(duration=1.0, substeps=0), "substeps = 0: expected an int >= 1"),
        (dict(duration=1.0, law=None), "law = None: expected a Law"),
        (dict(duration=1.0, law=Law(joint_pd, writes="Q")), "writes = 'Q': a spatial robot"),
    ],
)
def test_a_spatial_run_beyond_its_limits_is_refused_before_it_starts(spatial, options, match):
    robot, law, q0, v0 = spatial
    options = {"law": law, **options}
    with pytest.raises(ParameterError, match=match):
        SpatialSimulator(robot, **options)


def test_the_limits_can_be_raised(spatial):
    robot, law, q0, v0 = spatial
    with pytest.raises(ParameterError, match="more than the limit 1 MiB"):
        SpatialSimulator(robot, law, 10.0, limits=RunLimits(memory_bytes=2**20))
    raised = RunLimits(memory_bytes=2**30)
    assert SpatialSimulator(robot, law, 10.0, limits=raised).n_samples == 10**4


def test_a_planar_robot_is_refused_by_the_spatial_simulator():
    with pytest.raises(ParameterError, match="expected a spatial spacerobot.Robot"):
        SpatialSimulator(Robot(n_modes=1), joint_pd, 0.01)


@pytest.mark.parametrize(
    "module, old, new",
    [
        ("spacerobot.control.vibration", "VibrationBuffers", "VibrationWorkspace"),
        ("spacerobot.control.tracking", "TrackingBuffers", "TrackingWorkspace"),
        ("spacerobot.simulation.workspace", "RiccatiBuffers", "GainWorkspace"),
        ("spacerobot.simulation.workspace", "IntegratorBuffers", "IntegratorWorkspace"),
        ("spacerobot.simulation.workspace", "ModelData", "ModelConstants"),
        ("spacerobot.simulation.workspace", "PlantData", "PlantConstants"),
        ("spacerobot.simulation.workspace", "FaultData", "FaultWorkspace"),
        ("spacerobot.model.held", "RobotData", "HeldRobot"),
        ("spacerobot.studies.convergence", "RestModel", "RestLinearisation"),
    ],
)
def test_one_suffix_per_role_and_the_old_names_warn(module, old, new):
    """Buffers are a Workspace, constants Constants; the old names answer for a release."""
    import importlib

    mod = importlib.import_module(module)
    with pytest.warns(FutureWarning, match=f"{old} is deprecated: use {module}.{new}"):
        assert getattr(mod, old) is getattr(mod, new)
    with pytest.raises(AttributeError, match="has no attribute 'NoSuchName'"):
        mod.NoSuchName  # noqa: B018


def test_no_buffer_type_is_named_buffers_or_data():
    """Every NamedTuple of buffers or constants in the package ends in Workspace or
    Constants (Settings, Logs and the others named for what they are aside)."""
    import ast
    from pathlib import Path

    import spacerobot

    bad = []
    for path in Path(spacerobot.__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name.endswith(("Buffers", "Data")):
                bad.append(f"{path.name}: {node.name}")
    assert not bad, bad
