"""``python -m benchmarks.compile_profile [--json FILE] [--top K] -- SIM ARGS``: compile profile.

Runs ``python -m spacerobot.sim SIM ARGS`` in this process with an empty
Numba cache (a new temporary folder, or ``NUMBA_CACHE_DIR`` if set) and
prints every function Numba compiled, by exclusive compile time (its callees
compiled for it left out), with the wall time of the whole command and the
time spent compiling. The command's warmup in worker processes is turned
off, so that every compilation happens here, one after the other, and is
seen. For example::

    python -m benchmarks.compile_profile -- unknown-case2 --no-plots --duration 0.01
    python -m benchmarks.compile_profile -- case1 --no-plots

The log is ``spacerobot.compiling.CompileLog`` (Numba's ``numba:compile`` events).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" in argv:
        cut = argv.index("--")
        own, sim_args = argv[:cut], argv[cut + 1 :]
    else:
        own, sim_args = argv, ["unknown-case2", "--no-plots", "--duration", "0.01"]
    parser = argparse.ArgumentParser(prog="python -m benchmarks.compile_profile")
    parser.add_argument("--json", help="write the profile to this file")
    parser.add_argument("--top", type=int, default=40, help="rows to print (default 40)")
    args = parser.parse_args(own)

    if not os.environ.get("NUMBA_CACHE_DIR"):
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="spacerobot-numba-")
    start = time.perf_counter()

    from spacerobot.compiling import CompileLog, profile_table

    with CompileLog() as log:
        from spacerobot.cli import sim
        from spacerobot.cli.sim import main as sim_main

        sim.warm_up = lambda runs, compiling: None  # every compilation in this process

        try:
            code = sim_main(sim_args)
        except SystemExit as exc:
            code = exc.code
    wall = time.perf_counter() - start
    rows = profile_table(log)
    print(f"\ncompile profile of `python -m spacerobot.sim {' '.join(sim_args)}`")
    print(f"  cache {os.environ['NUMBA_CACHE_DIR']}, exit status {code}")
    print(f"  wall {wall:.1f} s, compiling {log.total:.1f} s, {len(log.compilations)} compilations")
    print(f"  {'exclusive [s]':>13} {'share':>6} {'n':>3}  function")
    for name, n, ex, share in rows[: args.top]:
        print(f"  {ex:13.2f} {100 * share:5.1f}% {n:3d}  {name}")
    if args.json:
        doc = {
            "command": ["python", "-m", "spacerobot.sim", *sim_args],
            "wall_s": wall,
            "compile_s": log.total,
            "functions": [{"name": name, "count": n, "exclusive_s": ex} for name, n, ex, _ in rows],
        }
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
