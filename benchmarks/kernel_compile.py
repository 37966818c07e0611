"""``python -m benchmarks.kernel_compile [N]``: each generated kernel's cold compile.

Compiles every kernel of the dissertation's robot with N modes per arm (default 5), one
after the other, in a subprocess with an empty Numba cache, as a call from Python takes
it (``spacerobot.model.kernels.by_arguments``), and prints the process time of each and
their sum. The first kernel also pays for loading Numba's lowering (about 1 s). The
printed form of the kernels' outputs is what sets most of these times
(``derive.emit``'s docstring, docs/performance.md §Generated kernels).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

from benchmarks.timing import modes_from_command_line

_SNIPPET = """
import json, time
from spacerobot.model import kernels
k = kernels.load({n})
rows = []
for name in kernels.SIGNATURES:
    t = time.process_time()
    kernels.by_arguments(name, getattr(k, name))
    rows.append((name, time.process_time() - t))
print(json.dumps(rows))
"""


def compile_times(n_modes=5):
    """[(kernel, process seconds)] of each kernel's compile on an empty cache."""
    with tempfile.TemporaryDirectory(prefix="spacerobot-kernels-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, XDG_CACHE_HOME=cache)
        out = subprocess.run(
            [sys.executable, "-c", _SNIPPET.format(n=int(n_modes))],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    return [tuple(row) for row in json.loads(out.stdout.strip().splitlines()[-1])]


def main(argv=None):
    n = modes_from_command_line("python -m benchmarks.kernel_compile", argv)
    rows = compile_times(n)
    for name, seconds in rows:
        print(f"{name:22s} {seconds:6.1f} s")
    print(f"{'all ' + str(len(rows)) + ' kernels':22s} {sum(s for _, s in rows):6.1f} s (N = {n})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
