"""Settings and timing of the benchmark: repetition counts, the clocks, the median
of repeated calls, single-threaded BLAS; the command line of a benchmark of one N.

Part of ``python -m benchmarks.bench`` (``benchmarks/bench.py``).
"""

from __future__ import annotations

import argparse
import ctypes
import math
import os
import statistics
import time
from pathlib import Path

from numba import types

i8, f8 = types.int64, types.float64

# ---------------------------------------------------------------------------
# settings, timing
# ---------------------------------------------------------------------------

FULL = dict(
    repeats=7,
    target=0.1,
    naive_target=0.3,
    naive_horizon=0.1,
    whole_repeats=3,
    sample_at=200,
    sweep_horizon=0.2,
    sweep_repeats=5,
    cached_repeats=3,
    one_off=True,
    reference_digits=40,
    whole_duration=None,
    python_samples=300,
    modes=tuple(range(1, 9)),
)
QUICK = dict(
    repeats=3,
    target=0.01,
    naive_target=0.005,
    naive_horizon=0.005,
    whole_repeats=1,
    sample_at=20,
    sweep_horizon=0.01,
    sweep_repeats=1,
    cached_repeats=1,
    one_off=False,
    reference_digits=0,
    whole_duration=0.05,
    python_samples=20,
    modes=(1, 3, 5),  # a smoke test: every kernel of N = 2, 4, 6..8 compiles as these do
)


#: The clock of the per-call and per-part figures: the process's CPU time (default) or wall
#: time. The code timed is single-threaded (BLAS limited to one thread), so on an idle machine
#: both agree; on a shared one the CPU time is not inflated by waiting for a core.
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
CLOCK = [time.process_time]


def clock():
    """The clock chosen for the run (CLOCKS)."""
    return CLOCK[0]()


def median_us(run, cfg, naive=False):
    """Median seconds per call (in us) of ``run(count)``, which performs `count` calls.

    One warm-up call, then the count is calibrated so that one repetition takes
    about the target time; the median over ``cfg["repeats"]`` repetitions, on the
    clock chosen for the run (CLOCKS).
    """
    clock = CLOCK[0]
    target = cfg["naive_target" if naive else "target"]
    run(1)  # warm-up: compilation or loading from the cache, first calls
    count = 1
    while True:
        t = time.perf_counter()
        run(count)
        dt = time.perf_counter() - t
        if dt >= target / 8 or count >= 1 << 26:
            break
        count *= 8
    count = max(1, int(round(count * target / max(dt, 1e-12))))
    times = []
    for _ in range(cfg["repeats"]):
        t = clock()
        run(count)
        times.append((clock() - t) / count)
    return statistics.median(times) * 1e6


def py(f):
    """``run(count)`` for a Python callable."""

    def run(count):
        for _ in range(count):
            f()

    return run


def ratio(a, b):
    return a / b if b > 0 else math.inf


_BLAS_SET = (
    "scipy_openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "openblas_set_num_threads",
)
_BLAS_GET = (
    "scipy_openblas_get_num_threads64_",
    "scipy_openblas_get_num_threads",
    "openblas_get_num_threads64_",
    "openblas_get_num_threads",
)
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _openblas_handles():
    """(name, set, get) of every OpenBLAS loaded in this process (numpy's and scipy's)."""
    try:
        with open("/proc/self/maps") as f:
            libs = sorted(
                {
                    line.split()[-1]
                    for line in f
                    if "openblas" in line.lower() and line.split()[-1].startswith("/")
                }
            )
    except OSError:
        return []
    out = []
    for lib in libs:
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        setter = next((getattr(handle, n) for n in _BLAS_SET if hasattr(handle, n)), None)
        getter = next((getattr(handle, n) for n in _BLAS_GET if hasattr(handle, n)), None)
        if setter is not None and getter is not None:
            out.append((Path(lib).name, setter, getter))
    return out


def limit_blas_threads(n=1):
    """Run every OpenBLAS of this process with n threads (and subprocesses, by environment).

    Returns (library names, restore): ``restore()`` puts the previous thread
    counts and environment back.
    """
    env = {v: os.environ.get(v) for v in _THREAD_VARS}
    for v in _THREAD_VARS:
        os.environ[v] = str(n)
    handles = _openblas_handles()
    before = [(setter, int(getter())) for _, setter, getter in handles]
    for _, setter, _ in handles:
        setter(ctypes.c_int(n))

    def restore():
        for setter, k in before:
            setter(ctypes.c_int(k))
        for v, value in env.items():
            if value is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = value

    return [name for name, _, _ in handles], restore


def load():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def modes_from_command_line(prog, argv=None):
    """N, the modes per arm, from the command line of a benchmark of one N (`prog`): one
    optional argument, 1..8, 5 when left out."""
    parser = argparse.ArgumentParser(prog=prog)
    parser.add_argument("n", nargs="?", type=int, default=5, choices=range(1, 9), metavar="N",
                        help="modes per arm, 1..8 (default 5)")  # fmt: skip
    return parser.parse_args(argv).n
