"""``python -m benchmarks.compile_profile [--json FILE] [--top K] [--module M] -- ARGS``: compile
profile.

Runs ``python -m spacerobot.sim ARGS`` in this process with an empty
Numba cache (a new temporary folder, or ``NUMBA_CACHE_DIR`` if set) and
prints every function Numba compiled, by exclusive compile time (its callees
compiled for it left out), with the wall time of the whole command and the
time spent compiling. The command's warmup in worker processes is turned
off, so that every compilation happens here, one after the other, and is
seen. For example::

    python -m benchmarks.compile_profile -- unknown-case2 --no-plots --duration 0.01
    python -m benchmarks.compile_profile -- case1 --no-plots

``--module M`` runs ``M.main(ARGS)`` instead (a benchmark, say), on the cache of
``XDG_CACHE_HOME`` as the command would use it unless ``NUMBA_CACHE_DIR`` is set::

    python -m benchmarks.compile_profile --module benchmarks.bench -- --quick --out bench.json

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
        own, command_args = argv[:cut], argv[cut + 1 :]
    else:
        own, command_args = argv, None
    parser = argparse.ArgumentParser(prog="python -m benchmarks.compile_profile")
    parser.add_argument("--json", help="write the profile to this file")
    parser.add_argument("--top", type=int, default=40, help="rows to print (default 40)")
    parser.add_argument(
        "--module",
        help="profile MODULE.main(ARGS) (a benchmark, say) on the cache a command would use, "
        "instead of the sim command on an empty one",
    )
    args = parser.parse_args(own)
    if command_args is None:  # the sim command's default run; a module's main, no arguments
        command_args = (
            ["unknown-case2", "--no-plots", "--duration", "0.01"] if args.module is None else []
        )

    if args.module is None and not os.environ.get("NUMBA_CACHE_DIR"):
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="spacerobot-numba-")
    start = time.perf_counter()

    from spacerobot.compiling import CompileLog, profile_table

    with CompileLog() as log:
        if args.module is None:
            from spacerobot.cli import sim

            sim.warm_up = lambda runs, compiling: None  # every compilation in this process
            command, main = "spacerobot.sim", sim.main
        else:
            command, main = args.module, _main_of(args.module, parser)
        try:
            code = main(command_args)
        except SystemExit as exc:
            code = exc.code
    wall = time.perf_counter() - start
    rows = profile_table(log)
    from spacerobot.cache import numba_cache_dir

    print(f"\ncompile profile of `python -m {command} {' '.join(command_args)}`")
    print(f"  cache {numba_cache_dir()}, exit status {code}")
    print(f"  wall {wall:.1f} s, compiling {log.total:.1f} s, {len(log.compilations)} compilations")
    print(f"  {'exclusive [s]':>13} {'share':>6} {'n':>3}  function")
    for name, n, ex, share in rows[: args.top]:
        print(f"  {ex:13.2f} {100 * share:5.1f}% {n:3d}  {name}")
    if args.json:
        doc = {
            "command": ["python", "-m", command, *command_args],
            "wall_s": wall,
            "compile_s": log.total,
            "functions": [{"name": name, "count": n, "exclusive_s": ex} for name, n, ex, _ in rows],
        }
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=1)
    return 0


def _main_of(module, parser):
    """`module`'s ``main`` function, or a usage error naming the module."""
    import importlib

    try:
        main = importlib.import_module(module).main
    except (ImportError, AttributeError) as exc:
        parser.error(f"--module {module!r}: expected a module with a main(argv) function ({exc})")
    return main


if __name__ == "__main__":
    sys.exit(main())
