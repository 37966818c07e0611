"""``python -m spacerobot warmup [SCENARIO ...]``: compile what those scenarios run, ahead.

Each part (the closed loop, the held workspace, a chain's kernels, the planner,
the perturbation kernels) is compiled in its own process, as many at once as
the machine has cores, into the Numba cache that later runs load from
(``spacerobot.simulation.warmup``). With no SCENARIO: what ``python -m
spacerobot.sim case1`` runs. A spatial scenario's parts are those of every spatial
Chapter 4 run. Parts already in the cache are skipped.
"""

from __future__ import annotations

import time

from spacerobot.cli.common import Parser, run_reporting_errors
from spacerobot.cli.progress import Compiling

__all__ = ["main", "parts_of_scenarios"]


def main(argv=None):
    ap = Parser(
        prog="python -m spacerobot warmup",
        description=__doc__.splitlines()[0],
        expected="scenario names or files and the options of --help",
    )
    ap.add_argument(
        "scenarios",
        nargs="*",
        metavar="SCENARIO",
        help="shipped scenario names, scenario files, case1 or case2 (default: case1)",
    )
    ap.add_argument("--serial", action="store_true", help="compile in this process only")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug)


def parts_of_scenarios(names):
    """The warm-up parts (``spacerobot.simulation.warmup.Part``) of the scenarios `names`:
    case1 and case2 their known-target and unknown-target runs, a spatial scenario those of
    every spatial Chapter 4 run."""
    from spacerobot.simulation import warmup
    from spacerobot.simulation.spatial_scenario import is_spatial_source
    from spacerobot.studies.known_scenario import compile_parts_of as parts_of
    from spacerobot.studies.known_scenario import load_any

    parts = []
    for name in names:
        if name in ("case1", "case2"):
            parts += parts_of(load_any(f"known-{name}")) + parts_of(load_any(f"unknown-{name}"))
        elif is_spatial_source(name):
            parts += warmup.spatial_chapter4_parts()
        else:
            parts += parts_of(load_any(name))
    return parts


def _main(args):
    from spacerobot.simulation import warmup

    names = args.scenarios or ["case1"]
    parts = parts_of_scenarios(names)
    start = time.perf_counter()
    todo = warmup.pending(parts)
    if not todo:
        print(f"warmup: everything {' '.join(names)} runs is compiled already")
        return 0
    with Compiling() as c:
        result = warmup.ensure(
            parts, report=c.report, progress=c.progress, parallel=not args.serial
        )
    for key, seconds in result.compiled.items():
        print(f"  {key}: {seconds:.1f} s")
    for key, why in result.failed.items():
        print(f"  {key}: failed ({why})")
    print(
        f"warmup: {len(result.compiled)} parts compiled in {time.perf_counter() - start:.1f} s"
        + (f", {len(result.failed)} failed" if result.failed else "")
    )
    return 0 if result.success else 1
