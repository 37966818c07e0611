"""``python -m spacerobot convergence --out DIR``: the modal convergence study, its tables
printed and its table, results and figures written (``spacerobot.studies.convergence``,
docs/convergence.md)."""

from __future__ import annotations

import argparse
import time

from spacerobot.cli.common import (
    Parser,
    add_limits,
    count,
    limits_of,
    output_folder,
    run_reporting_errors,
)
from spacerobot.model.chain import MAX_MODES
from spacerobot.model.modes import FAMILIES

__all__ = ["main"]

#: How the study's messages name its inputs: by this command's options.
OPTIONS = {
    "robots": "--robots",
    "modes": "--modes",
    "families": "--families",
    "elements": "--elements",
}


def _modes_argument(text):
    try:
        return [int(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected integers, e.g. '1 2 3'") from None


def main(argv=None):
    """Run the study, print the tables, write the outputs; exit status 2 for bad input."""
    from spacerobot.studies import convergence as cv

    ap = Parser(
        prog="python -m spacerobot convergence",
        description="Modal convergence of the shape-function families against a "
        "finite-element reference (docs/convergence.md).",
        expected="the options of --help",
    )
    ap.add_argument(
        "--out",
        required=True,
        type=output_folder,
        help="folder for the table, results and figures",
    )
    ap.add_argument(
        "--robots",
        nargs="+",
        default=["dissertation", "one-flexible-arm"],
        help="shipped descriptions or files (default: dissertation one-flexible-arm)",
    )
    ap.add_argument(
        "--modes",
        type=_modes_argument,
        default=list(range(1, MAX_MODES + 1)),
        help=f"N values, e.g. '1 2 3' (default 1..{MAX_MODES})",
    )
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), help="shape families")
    ap.add_argument(
        "--elements",
        type=count,
        default=cv.REFERENCE_ELEMENTS,
        help=f"reference elements per flexible link (default {cv.REFERENCE_ELEMENTS})",
    )
    add_limits(ap, "the references' matrices")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug)


def _main(args):
    from spacerobot.simulation.limits import duration_text
    from spacerobot.studies import convergence as cv

    limits = limits_of(args)
    robots, modes, families, E = cv.check_study(
        args.robots, args.modes, args.families, args.elements, limits, OPTIONS
    )
    seconds = sum(cv.reference_estimate(d, E)[1] for d in robots)
    print(
        f"convergence: {len(robots)} robots, N = {', '.join(map(str, modes))}, "
        f"{len(families)} families, references of {E} elements per flexible link (about "
        f"{duration_text(seconds)} for the references)",
        flush=True,
    )
    t0 = time.perf_counter()
    results = cv.convergence_study(robots, modes, families, E, limits=limits)
    print(cv.format_table(results))
    for path in cv.write_outputs(results, args.out):
        print(f"wrote {path}")
    print(f"{time.perf_counter() - t0:.1f} s")
    return 0
