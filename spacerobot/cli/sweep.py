"""``python -m spacerobot.sweep SPEC [--scheduler ADDRESS] [--workers K] [--out DIR] [--resume]``.

Runs a parameter sweep (``spacerobot.studies.sweep`` describes the spec and
its outputs) and writes results.csv, sweep.json and sweep.png into --out.
Exit status: 0 when every run has its row (whatever its status), 1 when runs
are missing (an interrupted sweep, lost workers: run again with --resume), 2
for bad input.
"""

from __future__ import annotations

import sys
import warnings
from datetime import UTC, datetime
from pathlib import Path

from spacerobot.cli.common import Parser, run_reporting_errors
from spacerobot.cli.progress import Progress
from spacerobot.errors import ScenarioError
from spacerobot.studies.sweep import SweepSpec, format_value, list_sweeps, run_sweep

__all__ = ["main"]


def _build_parser():
    ap = Parser(
        prog="python -m spacerobot.sweep",
        description=__doc__.splitlines()[0],
        expected="one SPEC and the options of --help",
    )
    ap.add_argument("spec", nargs="?", help="a sweep spec file, or a shipped spec (--list)")
    ap.add_argument("--list", action="store_true", help="list the shipped sweep specs and exit")
    ap.add_argument(
        "--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, tcp://host:8786"
    )
    ap.add_argument(
        "--workers",
        type=int,
        default=2,
        metavar="K",
        help="worker processes of the LocalCluster (default 2; 0 runs serially)",
    )
    ap.add_argument(
        "--out", metavar="DIR", help="output folder (default sweeps/<name>-<UTC time>/)"
    )
    ap.add_argument("--resume", action="store_true", help="complete the sweep in --out")
    ap.add_argument("--dry-run", action="store_true", help="list the runs and exit")
    ap.add_argument("--save-runs", action="store_true", help="also write every run's results")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    return ap


def main(argv=None):
    warnings.filterwarnings("ignore", message="First-class function type feature is experimental")
    args = _build_parser().parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug)


def _main(args):
    if args.list:
        for name, description in list_sweeps().items():
            print(f"{name:<12} {description}")
        return 0
    if args.spec is None:
        raise ScenarioError("no sweep spec given: pass a spec file or a shipped spec (see --list)")
    if args.workers < 0:
        raise ScenarioError(f"--workers {args.workers}: expected a number of workers >= 0")
    if args.resume and not args.out:
        raise ScenarioError("--resume: expected --out DIR, the folder of the sweep to complete")
    if args.dry_run and (args.resume or args.save_runs):
        flag = "--resume" if args.resume else "--save-runs"
        raise ScenarioError(
            f"{flag} with --dry-run: expected one of them (--dry-run lists the runs and runs none)"
        )
    spec = SweepSpec.from_file(args.spec)
    _check_runs(spec)
    if args.dry_run:
        print("\t".join(("run", *spec.labels)))
        for run in spec.runs():
            print("\t".join((run.id, *(format_value(v) for v in run.values.values()))))
        return 0
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    out = Path(args.out or f"sweeps/{spec.name}-{stamp}")
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"--out {out}: is a file: expected a folder for the sweep's outputs")
    where = args.scheduler or (
        "this process" if args.workers == 0 else f"a LocalCluster of {args.workers} workers"
    )
    print(
        f"sweep {spec.name}: {len(spec.runs())} runs on {where}; table {out / 'results.csv'}",
        flush=True,
    )
    bar = Progress(spec.name, unit="runs")
    result = run_sweep(
        spec,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=bar,
        save_runs=args.save_runs,
        log=bar.write,
    )
    bar.close()
    if not args.no_plots and result.rows:
        from spacerobot.plots.sweep import plot_sweep  # matplotlib: only when drawing

        plot_sweep(
            result.rows,
            spec.labels,
            spec.success.position,
            f"sweep {spec.name}: {len(result.rows)} runs",
            out / "sweep.png",
        )
    print(f"sweep {spec.name}: {result.message}; outputs in {out}")
    print(_summary(result.rows, spec))
    return 0 if result.complete else 1


def _check_runs(spec):
    """ParameterError, before any run, for a run beyond the limits of memory, time or range;
    ScenarioError for a bounded run the law cannot run (``simulation.bounded.check``)."""
    from spacerobot.errors import ParameterError
    from spacerobot.simulation.bounded import check as check_bounded
    from spacerobot.simulation.limits import check_run

    for run in spec.runs():
        try:
            check_bounded(run.scenario)
            check_run(run.scenario)
        except (ParameterError, ScenarioError) as exc:
            raise type(exc)(f"{spec.source}: run {run.id}: {exc}") from None


def _summary(rows, spec):
    """Counts of the statuses and the docking rate."""
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    docked = sum(r["docked"] == "true" for r in rows)
    parts = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    return f"  {len(rows)} rows: {parts}; docked {docked} of {len(rows)}"


if __name__ == "__main__":
    sys.exit(main())
