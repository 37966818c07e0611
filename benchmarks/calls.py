"""4b. Calls from Python: advance(1), a Python law, one plan.

Part of ``python -m benchmarks.bench`` (``benchmarks/bench.py``).
"""

from __future__ import annotations

import math
import statistics

from benchmarks.sample import scenario
from benchmarks.timing import clock
from spacerobot import simulation
from spacerobot.cache import njit
from spacerobot.control import controller
from spacerobot.control.law import Law

# ---------------------------------------------------------------------------
# 4b. calls from Python: advance(1), a Python law, one plan
# ---------------------------------------------------------------------------


@njit(controller.LAW_SIGNATURE.signature, cache=True)
def zero_law(t, meas, params, Q):
    """A compiled law of one's own that applies no force (the loop's cost without a law)."""
    for i in range(Q.shape[0]):
        Q[i] = 0.0


def python_zero_law(t, meas, params, Q):
    Q[:] = 0.0


def python_calls(cfg, log=print, n_modes=3):
    """Per sample [us]: ``Simulator.advance(1)`` and ``advance(250)`` with a compiled law,
    a plain-Python law, and the scenario's own laws by ``advance(1)``; unknown-case2, N = 3,
    samples 200..200 + count."""
    sc = scenario(n_modes).override("simulation.duration", 2.0)
    count = cfg["python_samples"]

    def per_sample(step, law):
        best = math.inf
        for _ in range(cfg["whole_repeats"]):
            s = simulation.Simulator(sc, law=None if law is None else Law(law, writes="Q"))
            s.advance(200)
            k0, t0 = s.k, clock()
            while s.k < k0 + count and s.advance(step) == simulation.RUNNING:
                pass
            best = min(best, (clock() - t0) / max(s.k - k0, 1) * 1e6)
        return best

    out = {
        "advance1_us": per_sample(1, zero_law),
        "advance250_us": per_sample(250, zero_law),
        "python_law_us": per_sample(1, python_zero_law),
        "own_laws_advance1_us": per_sample(1, None),
        "own_laws_advance250_us": per_sample(250, None),
        "n_modes": n_modes,
        "samples": count,
    }
    log(
        f"  N = {n_modes}, per sample: advance(1) {out['advance1_us']:.1f} us, advance(250) "
        f"{out['advance250_us']:.1f} us (a compiled law); a Python law {out['python_law_us']:.1f}"
        f" us; the scenario's laws advance(1) {out['own_laws_advance1_us']:.1f}, advance(250) "
        f"{out['own_laws_advance250_us']:.1f} us"
    )
    return out


def plan_time(cfg, log=print, case=2):
    """A warm ``Planner(CASES[case]).solve("homotopy")`` [ms] (construction included), median."""
    from spacerobot.planning import CASES, Planner

    Planner(CASES[case]).solve("homotopy")  # compiled, cached
    times = []
    for _ in range(cfg["repeats"]):
        t0 = clock()
        plan = Planner(CASES[case]).solve("homotopy")
        times.append((clock() - t0) * 1e3)
    t0 = clock()
    p = Planner(CASES[case])
    construct = (clock() - t0) * 1e3
    out = {
        "plan_ms": statistics.median(times),
        "construct_ms": construct,
        "status": int(plan.status),
        "nfev": int(plan.nfev),
        "njev": int(plan.njev),
        "n_steps": p.n_steps,
    }
    log(
        f"  plan, case {case} (homotopy): {out['plan_ms']:.1f} ms ({plan.nfev} F / {plan.njev} DF "
        f"shootings of {p.n_steps} RK4 steps; construction {construct:.2f} ms)"
    )
    return out
