"""``python -m benchmarks.store_compile [COUNT ...]``: what an array access costs Numba.

For each COUNT (default 256 1024), compiles three functions of COUNT statements and prints
the seconds of each compile (no cache; Numba's lowering loaded first): COUNT stores of one
value into a matrix at literal indices (``K[i, j] = a``), the same through a flat view
(``Kf[k] = a``), and COUNT arithmetic statements (``a_k = a_(k-1) * 1.5 + 2.0``). Why the
generated kernels write their outputs as they do (``derive.emit``, docs/performance.md
§Generated kernels).
"""

from __future__ import annotations

import argparse
import sys
import time


def _source(kind, count):
    lines = ["def f(p, K):", "    a = p[0]"]
    if kind == "flat":
        lines.append("    Kf = K.reshape(K.size)")
    for k in range(count):
        i, j = divmod(k, 32)
        if kind == "matrix":
            lines.append(f"    K[{i}, {j}] = a")
        elif kind == "flat":
            lines.append(f"    Kf[{k}] = a")
        else:
            lines.append(f"    a = a * 1.5 + 2.0  # {k}")
    if kind == "arithmetic":
        lines.append("    K[0, 0] = a")
    return "\n".join(lines) + "\n"


def compile_seconds(kind, count):
    """Seconds to compile the function of `count` statements of `kind`."""
    import numba
    from numba import types

    namespace = {}
    exec(_source(kind, count), namespace)  # a new function: nothing cached
    t = time.perf_counter()
    numba.njit((types.float64[::1], types.float64[:, ::1]))(namespace["f"])
    return time.perf_counter() - t


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks.store_compile")
    parser.add_argument("counts", nargs="*", type=int, default=[256, 1024], metavar="COUNT",
                        help="statements per function, 1..1024 (default 256 1024)")  # fmt: skip
    counts = parser.parse_args(argv).counts
    bad = [c for c in counts if not 1 <= c <= 1024]
    if bad:
        parser.error(f"COUNT = {bad[0]}: expected 1..1024 (a 32 x 32 matrix's entries)")
    import numba
    from numba import types

    numba.njit((types.float64[::1],))(lambda p: p[0] + 1.0)  # load Numba's lowering
    for count in counts:
        row = {kind: compile_seconds(kind, count) for kind in ("matrix", "flat", "arithmetic")}
        print(
            f"{count:5d} statements: stores into a matrix {row['matrix']:.2f} s, "
            f"through a flat view {row['flat']:.2f} s, arithmetic {row['arithmetic']:.2f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
