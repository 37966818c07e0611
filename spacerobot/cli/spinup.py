"""``python -m spacerobot spinup --out DIR``: the spin-up benchmark (docs/spinup.md): the
table printed, the table and the figure written (``spacerobot.studies.spinup``)."""

from __future__ import annotations

import dataclasses
import time

from spacerobot.cli.common import (
    Parser,
    add_limits,
    announce_derivations,
    count,
    limits_of,
    output_folder,
    positive_number,
    run_reporting_errors,
)

__all__ = ["main"]


def main(argv=None):
    """Run the benchmark, print its table, write spinup.md and spinup.png into --out."""
    ap = Parser(
        prog="python -m spacerobot spinup",
        description="The spin-up of a cantilever beam (Kane, Ryan and Banerjee 1987): the "
        "assumed-modes model with and without the stiffening against an ANCF reference.",
        expected="the options of --help",
    )
    ap.add_argument(
        "--out", required=True, type=output_folder, help="folder for spinup.md and spinup.png"
    )
    ap.add_argument("--modes", type=count, default=5, help="N of the beam (default 5)")
    ap.add_argument("--elements", type=count, default=10, help="reference elements (default 10)")
    ap.add_argument(
        "--rate",
        type=positive_number("rad/s"),
        default=None,
        help="the hub's final rate W [rad/s] (default the case's 6, reached in 15 s)",
    )
    ap.add_argument(
        "--convergence",
        action="store_true",
        help="also the references of 10 and 20 elements and the model at N = 3, 5, 8 (10 s)",
    )
    add_limits(ap, "the reference's matrices")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug, compiles=True)


def _main(args):
    from spacerobot.plots.spinup import write_spinup_figure
    from spacerobot.simulation.limits import duration_text
    from spacerobot.simulation.results import write_text
    from spacerobot.studies import spinup

    _, seconds = spinup.check_study(
        args.modes, args.elements, limits=limits_of(args), names=("--modes", "--elements")
    )
    print(
        f"spin-up: the reference of {args.elements} ANCF elements (about "
        f"{duration_text(seconds)}) and the model at N = {args.modes}",
        flush=True,
    )
    modes = dict.fromkeys((args.modes, *(spinup.CONVERGENCE_MODES if args.convergence else ())))
    announce_derivations(
        "spin-up", [spinup.hub_beam(n_modes=N, stiffening=s) for N in modes for s in (True, False)]
    )
    start = time.perf_counter()
    case = spinup.KANE_RYAN_BANERJEE
    if args.rate is not None:
        case = dataclasses.replace(case, rate=args.rate)
    study = spinup.spinup_study(n_modes=args.modes, elements=args.elements, case=case)
    worst, peak = study.max_difference()
    first, _ = study.max_difference("first_order")
    text = (
        f"{study.table()}\n\nmax |stiffened - reference| = {worst:.2e} m, "
        f"max |first order - reference| = {first:.2e} m "
        f"(max |reference| = {peak:.4f} m), W = {case.rate:g} rad/s, N = {args.modes}, "
        f"{args.elements} elements\n"
    )
    if args.convergence:
        change, rows = spinup.convergence_rows()
        text += (
            f"\nfirst 10 s: references of 10 and 20 elements differ by {change:.1e} m; "
            "max |stiffened - 20-element reference|: "
            + ", ".join(f"N = {N}: {d:.2e} m" for N, d in rows)
            + "\n"
        )
    print(text, end="")
    out = args.out
    write_text(out / "spinup.md", text)
    print(f"wrote {out / 'spinup.md'}")
    print(f"wrote {write_spinup_figure(study, out / 'spinup.png')}")
    print(f"spin-up study in {time.perf_counter() - start:.0f} s")
    return 0
