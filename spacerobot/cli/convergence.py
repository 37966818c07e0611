"""``python -m spacerobot convergence --out DIR``: the modal convergence study, its tables
printed and its table, results and figures written (``spacerobot.studies.convergence``,
docs/convergence.md). Spatial robots (``--robots seven-joint-booms``) run the spatial study
(``spacerobot.studies.spatial_convergence``), its tables printed and, with ``--out``, its
results written."""

from __future__ import annotations

import argparse
import json
import time

from spacerobot.cli.common import (
    Parser,
    add_limits,
    count,
    limits_of,
    output_folder,
    run_reporting_errors,
)
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.chain import MAX_MODES
from spacerobot.model.modes import FAMILIES
from spacerobot.model.spatial.description import TORSION_FAMILIES

__all__ = ["main"]

#: How the study's messages name its inputs: by this command's options.
OPTIONS = {
    "robots": "--robots",
    "modes": "--modes",
    "families": "--families",
    "torsion": "--torsion",
    "elements": "--elements",
}

#: The spatial study's results, written into ``--out`` when it is given.
SPATIAL_RESULTS = "spatial_convergence_results.json"


def _modes_argument(text):
    try:
        return [int(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected integers, e.g. '1 2 3'") from None


def main(argv=None):
    """Run the study, print the tables, write the outputs; exit status 2 for bad input."""
    from spacerobot.studies import convergence as cv
    from spacerobot.studies.spatial_convergence import SPATIAL_ELEMENTS

    ap = Parser(
        prog="python -m spacerobot convergence",
        description="Modal convergence of the shape-function families against a "
        "finite-element reference (docs/convergence.md).",
        expected="the options of --help",
    )
    ap.add_argument(
        "--out",
        type=output_folder,
        help="folder for the table, results and figures (required for planar robots)",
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
        "--torsion",
        nargs="+",
        default=list(TORSION_FAMILIES),
        help="torsion shape families of spatial robots (default: sines linear)",
    )
    ap.add_argument(
        "--elements",
        type=count,
        help=f"reference elements per flexible link (default {cv.REFERENCE_ELEMENTS} planar, "
        f"{SPATIAL_ELEMENTS} spatial)",
    )
    add_limits(ap, "the references' matrices")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug)


def _main(args):
    from spacerobot.simulation.limits import duration_text
    from spacerobot.studies import convergence as cv

    limits = limits_of(args)
    if _spatial(args.robots):
        return _spatial_main(args, limits)
    if args.out is None:
        raise ParameterError(
            "--out is required for planar robots: expected a folder for the table, results and "
            "figures"
        )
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


def _spatial(robots):
    """True if the robots are spatial descriptions, False if planar (or unreadable: the
    planar study's checks name the bad one); ParameterError for both kinds at once."""
    from spacerobot.model.kinds import load_description
    from spacerobot.model.spatial.description import SpatialDescription

    kinds = {}
    for r in robots:
        try:
            kinds[r] = isinstance(load_description(r), SpatialDescription)
        except (ParameterError, ScenarioError):
            continue
    spatial = [r for r, k in kinds.items() if k]
    if spatial and len(spatial) < len(kinds):
        planar = [r for r, k in kinds.items() if not k]
        raise ParameterError(
            f"--robots: {', '.join(spatial)} spatial and {', '.join(planar)} planar: expected "
            "robots of one kind (the two studies print different tables)"
        )
    return bool(spatial)


def _spatial_main(args, limits):
    from spacerobot.simulation.results import write_text
    from spacerobot.studies import spatial_convergence as sc

    robots, modes, families, torsion, E = sc.check_spatial_study(
        args.robots, args.modes, args.families, args.torsion, args.elements, limits, OPTIONS
    )
    print(
        f"convergence (spatial): {len(robots)} robots, N = {', '.join(map(str, modes))}, "
        f"{len(families)} bending and {len(torsion)} torsion families, references of {E} "
        "elements per flexible link",
        flush=True,
    )
    t0 = time.perf_counter()
    results = [sc.spatial_study(d, modes, families, torsion, E) for d in robots]
    print(sc.format_spatial_table(results))
    if args.out is not None:
        print(f"wrote {write_text(args.out / SPATIAL_RESULTS, json.dumps(results, indent=1))}")
    print(f"{time.perf_counter() - t0:.1f} s")
    return 0
