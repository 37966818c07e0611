"""``python -m benchmarks.linking [--loops 60]``: what a library's callers cost to compile.

Numba compiles each function as a library of its own; a caller's library links the code
of every function below it and optimises it and generates its machine code again (which
lets LLVM inline across functions). So a one-line caller of a large function costs about
as much to compile as the large function, and a call tree costs the sum, over its
libraries, of the code below each. This prints the compile times of a large leaf (a
function of `--loops` loops) and of three one-line callers stacked on it; then the same
with the middle two inlined at Numba's level (``inline="always"``: no library of their
own), and with the leaf reached through a function pointer (a first-class function
argument: not linked). Nothing is cached; run it on a quiet machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def _leaf_source(loops):
    lines = ["def leaf(a, b):", "    s = 0.0"]
    for k in range(loops):
        lines += [
            "    for i in range(a.shape[0]):",
            f"        s += a[i] * {k + 1}.0 + b[i] * a[(i + {k}) % a.shape[0]]",
        ]
    return "\n".join(lines + ["    return s", ""])


def _timed(f, *args):
    start = time.perf_counter()
    f(*args)
    return time.perf_counter() - start


def _stack(leaf, inline, a, b):
    """Compile times of `leaf` and one-line callers mid1, mid2, top stacked on it."""
    from numba import njit

    @njit(inline=inline)
    def mid1(a, b):
        return leaf(a, b) + 1.0

    @njit(inline=inline)
    def mid2(a, b):
        return mid1(a, b) + 1.0

    @njit
    def top(a, b):
        return mid2(a, b) + 1.0

    rows = [("leaf", _timed(leaf, a, b))]
    if inline == "never":
        rows += [("mid1", _timed(mid1, a, b)), ("mid2", _timed(mid2, a, b))]
    return rows + [("top", _timed(top, a, b))]


def _through_pointer(leaf):
    """Compile times of `leaf` and of a one-line caller that takes it as a function pointer
    (both with explicit signatures: compiled when decorated)."""
    from numba import njit, types

    sig = types.float64(types.float64[::1], types.float64[::1])
    start = time.perf_counter()
    njit(sig)(leaf.py_func)
    compiled = time.perf_counter()

    def caller(g, a, b):
        return g(a, b) + 1.0

    njit(types.float64(types.FunctionType(sig), *sig.args))(caller)
    return [("leaf", compiled - start), ("caller", time.perf_counter() - compiled)]


def measure(loops=60):
    """Seconds to compile each function of the three cases: {case: [(name, s), ...]}."""
    from numba import njit

    a, b = np.ones(10), np.ones(10)

    def leaf():
        namespace = {}
        exec(_leaf_source(loops), namespace)  # a fresh function: nothing compiled yet
        return njit(namespace["leaf"])

    return {
        "libraries": _stack(leaf(), "never", a, b),
        "inlined": _stack(leaf(), "always", a, b),
        "pointer": _through_pointer(leaf()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--loops", type=int, default=60, help="loops in the leaf (its size)")
    args = ap.parse_args(argv)
    if args.loops < 1:
        ap.error(f"--loops: expected a positive count, got {args.loops}")
    for kind, rows in measure(args.loops).items():
        print(f"{kind:>9}: " + ", ".join(f"{name} {s:.2f} s" for name, s in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
