"""The naive pipeline (benchmarks.naive) against the compiled simulator, and the benchmark.

The naive pipeline is the same closed loop written plainly: lambdified SymPy
expressions, scipy's solve_ivp (DOP853, rtol 1e-10, atol 1e-12) between
samples, scipy's expm and solve_discrete_are every sample. Agreement of the
two pipelines checks both: they share only the scenario, the constant vector
and the SymPy derivation.

Tolerance. States are compared component by component, each relative to its
own scale, the largest absolute value that component takes over the run
(positions of 15 m and elastic coordinates of 0.01 alike): max_k |x_i^fast(k)
- x_i^naive(k)| / max_k |x_i^fast(k)| < 1e-6 for every i.

The compiled plant is RK4 with `substeps` fixed steps per 1 ms sample. At N =
5 over 0.3 s of unknown-case2 its error, measured against 128 substeps, is
2.4e-6 with the scenario's 4 substeps (above the tolerance), 1.5e-7 with 8 and
9e-9 with 16 (fourth order: a factor 16 per halving). The comparison uses 16
substeps, leaving two orders of magnitude of margin; the measured agreement
is then 9e-9, the RK4 error itself (DOP853 at rtol 1e-10 is far below it).
The gains differ too, by at most about 2e-9 relative (scipy's
solve_discrete_are on this ill-conditioned problem against the loop's
Newton-refined solution), which moves the states by far less.

The scheme with measured tip accelerations diverges within 10 ms at N = 5
(README, results), so the N = 5 comparison runs without them
(tracking.tip_acceleration = "none"); the other configurations (measured tip
accelerations, original law, naive vibration control, full modification, no
vibration control) are compared at N = 3, where they run or fail at the same
sample in both pipelines.

Times on the two-core development machine (shared, loaded): the N = 5
comparison about 25 s (10 to 14 s of it deriving and lambdifying the model),
the N = 3 cases 20 s together, ``bench --quick`` 40 to 50 s; the N = 5 case
and the benchmark smoke test are marked slow.
"""

import math
import warnings

import numpy as np
import pytest

from spacerobot.simulation import FINISHED, simulate
from spacerobot.simulation.scenario import load_scenario

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")

pytest.importorskip("sympy")
naive = pytest.importorskip("benchmarks.naive")

TOL = 1e-6


def _relative_state_error(result, out):
    """max over components i of max_k |dx_i(k)| / max_k |x_i(k)| (the compiled run's scale)."""
    a = np.hstack([result.q, result.qd])
    b = np.hstack([out["q"], out["qd"]])
    assert a.shape == b.shape, (a.shape, b.shape)
    scale = np.abs(a).max(axis=0)
    scale[scale == 0.0] = 1.0
    return float((np.abs(a - b).max(axis=0) / scale).max())


@pytest.fixture(scope="module")
def case2_n5():
    sc = load_scenario("unknown-case2").override("tracking.tip_acceleration", "none")
    sc = sc.override("simulation.duration", 0.3).override("simulation.substeps", 16)
    return sc, simulate(sc), naive.simulate_naive(sc)


@pytest.mark.slow
def test_naive_and_compiled_states_agree_case2_n5(case2_n5):
    sc, fast, slow = case2_n5
    assert fast.status == FINISHED, fast.message
    assert slow["status"] == naive.FINISHED, slow["message"]
    assert len(slow["t"]) == len(fast.t) == 301
    np.testing.assert_allclose(slow["t"], fast.t, rtol=0, atol=1e-15)
    err = _relative_state_error(fast, slow)
    assert err < TOL, f"states differ by {err:.2e} relative to their scales"
    # the state at the end, and the controls and errors along the way
    scale = np.abs(np.hstack([fast.q, fast.qd])).max(axis=0)
    assert (np.abs(fast.final_state - slow["final_state"]) / scale).max() < TOL
    for key in ("F", "e", "ed", "y_e"):
        a, b = getattr(fast, key), slow[key]
        assert np.abs(a - b).max() <= TOL * np.abs(a).max(), key


@pytest.mark.slow
def test_the_elastic_state_moves(case2_n5):
    """The comparison is not trivial: the elastic coordinates change by far more than the
    tolerance over the 0.3 s (from 0.01, damped by the LQR)."""
    _, fast, _ = case2_n5
    xi = fast.q[:, 6:]
    assert np.abs(xi - xi[0]).max() > 1e3 * TOL * np.abs(xi).max()


VARIANTS = {
    "case2-measured-tip-acc": ("unknown-case2", {}),
    "case1": ("unknown-case1", {"tracking.tip_acceleration": "none"}),
    "original-law": (
        "unknown-case1",
        {"tracking.tip_acceleration": "none", "tracking.law": "original"},
    ),
    "full-modification": (
        "unknown-case1",
        {"tracking.tip_acceleration": "none", "vibration.modification": "full"},
    ),
    "naive-vibration": (
        "unknown-case1",
        {"tracking.tip_acceleration": "none", "vibration.law": "naive"},
    ),
    "no-vibration-control": (
        "unknown-case1",
        {"tracking.tip_acceleration": "none", "vibration.law": "none"},
    ),
}


@pytest.mark.parametrize("label", VARIANTS)
def test_naive_and_compiled_agree_n3(label):
    """Every law and option, N = 3, 0.1 s: same outcome at the same sample; where both run
    to the end, the same states to 1e-6 (component scales)."""
    name, changes = VARIANTS[label]
    sc = load_scenario(name).override("robot.n_modes", 3).override("simulation.duration", 0.1)
    sc = sc.override("simulation.substeps", 16)
    for key, value in changes.items():
        sc = sc.override(key, value)
    fast, slow = simulate(sc), naive.simulate_naive(sc)
    assert slow["status"] == fast.status, (fast.message, slow["message"])
    assert len(slow["t"]) == len(fast.t), (fast.message, slow["message"])
    if fast.status == FINISHED:
        assert _relative_state_error(fast, slow) < TOL
    else:
        # diverging runs: the rows before the failing period still agree
        rows = len(fast.t)
        scale = np.abs(np.hstack([fast.q, fast.qd])).max(axis=0)
        d = np.abs(np.hstack([fast.q, fast.qd]) - np.hstack([slow["q"], slow["qd"]]))[:rows]
        assert (d / scale).max() < 1e-4


def test_naive_checks_its_input():
    sc = load_scenario("unknown-case1").override("robot.n_modes", 3)
    with pytest.raises(ValueError, match="discrete time only"):
        naive.simulate_naive(sc.override("simulation.continuous", True))
    with pytest.raises(ValueError, match="RK45 or DOP853|'RK45' or 'DOP853'"):
        naive.simulate_naive(sc, duration=0.002, method="LSODA")


def test_naive_model_matches_the_kernels():
    """The lambdified model against the generated kernels at a state (1e-12 relative)."""
    from spacerobot import Robot

    nm = naive.naive_model(3)
    robot = Robot(n_modes=3)
    rng = np.random.default_rng(3)
    q = np.r_[rng.uniform(-1, 1, 6), rng.uniform(-0.05, 0.05, 6)]
    qd = rng.uniform(-1, 1, 12)
    for a, b in (
        (nm.mass_matrix(q), robot.mass_matrix(q)),
        (nm.velocity_term(q, qd), robot.velocity_term(q, qd)),
        (nm.K, robot.stiffness_matrix()),
        (nm.G, robot.input_matrix()),
        (nm.jacobian(q, nm.p)[0], robot.output_jacobian(q)),
    ):
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()


def _leaves(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _leaves(v)
    else:
        yield value


@pytest.mark.slow
def test_bench_quick(tmp_path):
    """``python -m benchmarks.bench --quick`` writes bench.json with its keys, each a finite
    positive number (or a dict of them), and the plot. No timing is asserted."""
    import json

    from benchmarks import bench

    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    for key in bench.REQUIRED_KEYS:
        assert key in doc, key
        for v in _leaves(doc[key]):
            assert isinstance(v, (int, float)) and math.isfinite(v) and v > 0, (key, v)
    assert (tmp_path / "bench_modes.png").stat().st_size > 0
    assert sorted(doc["modes"]) == [str(n) for n in bench.QUICK["modes"]]
