"""``python -m benchmarks.wrappers``: what the wrapper for calls from Python costs to compile.

Numba compiles every function with a wrapper that converts Python's objects into its
arguments, also one that only compiled code calls; the wrapper unboxes every array of
every argument. This prints the compile times of a one-line function taking the spatial
controller's arguments (``pose.command``'s: its constants, its workspace, the robot's
arrays and buffers) with Numba's wrappers, without the one for calls from Python, and
without the C wrapper either (``spacerobot.cache.compiled_only``), and the number of arrays and
numbers those arguments hold.
Nothing is cached; run it on a quiet machine.
"""

from __future__ import annotations

import argparse
import time


def _leaves(t):
    from numba import types

    if isinstance(t, types.BaseTuple):
        return sum(_leaves(x) for x in t.types)
    return 1


def _one_line(c, w, A, W, t, x, first, u):
    u[0] = w.q[0] + c.beta + A.K[0, 0] + W.M[0, 0]
    return 0


def run(log=print):
    """{"leaves": n, "with_wrappers_s": s, "without_python_wrapper_s": s,
    "without_wrappers_s": s}, also printed by `log`."""
    from numba import njit

    from spacerobot.cache import WITHOUT_PYTHON_WRAPPER, WITHOUT_WRAPPERS
    from spacerobot.simulation.spatial import command_signature

    sig = command_signature()
    out = {"leaves": sum(_leaves(a) for a in sig.args)}
    for key, options in (
        ("with_wrappers_s", {}),
        ("without_python_wrapper_s", WITHOUT_PYTHON_WRAPPER),
        ("without_wrappers_s", WITHOUT_WRAPPERS),
    ):
        start = time.perf_counter()
        njit(sig, **options)(_one_line)
        out[key] = time.perf_counter() - start
    log(
        f"a one-line function of pose.command's arguments ({out['leaves']} arrays and numbers) "
        f"compiles in {out['with_wrappers_s']:.2f} s with Numba's wrappers, "
        f"{out['without_python_wrapper_s']:.2f} s without the one for calls from Python "
        f"(a pointer's: cache.PointerEntry), {out['without_wrappers_s']:.2f} s without "
        "either (cache.compiled_only)"
    )
    return out


def main(argv=None):
    argparse.ArgumentParser(prog="python -m benchmarks.wrappers", description=__doc__).parse_args(
        argv
    )
    run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
