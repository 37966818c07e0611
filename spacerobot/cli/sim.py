"""``python -m spacerobot.sim SCENARIO``: simulate tracking and docking, write results and figures.

``SCENARIO`` is a shipped scenario (``--list``), a scenario file, or ``case1`` /
``case2``, which run the known-target scenario of Chapter 3 and then every
variant of the Sec. 4.3 example (``spacerobot.studies.reproduction.VARIANTS``), each
against the outcome the dissertation expects of it. Any value of a scenario
can be overridden with ``--set section.key=value`` (TOML syntax for the value:
``--set tracking.beta=10`` or ``--set 'tracking.law="original"'``).
``--diagnose TIMES`` linearises the closed loop at those times instead of
running the whole scenario (``spacerobot.studies.diagnosis``).

A spatial scenario (its ``[robot] description`` a spatial robot,
``spacerobot.simulation.spatial_scenario``) runs the spatial Chapter 4 loop and is judged
against its ``[docking]`` tolerances; ``--diagnose`` linearises its loop
(``spacerobot.studies.spatial_diagnosis``: the spectrum, without the measured-acceleration
loop's gain).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from datetime import UTC, datetime
from pathlib import Path

from spacerobot.cli.common import (
    Parser,
    add_limits,
    compile_ahead,
    count,
    limits_of,
    output_folder,
    parse_value,
    run_reporting_errors,
)
from spacerobot.cli.progress import Compiling, Progress
from spacerobot.errors import ParameterError, ScenarioError, SolverError
from spacerobot.studies import reproduction
from spacerobot.studies.known_scenario import KnownScenario, load_any

__all__ = [
    "main",
    "run_scenario",
    "run_spatial_scenario",
    "run_known_target",
    "warm_up",
    "EXIT_STATUS",
]

#: The exit status, as ``--help`` states it.
EXIT_STATUS = """exit status: for one scenario, 0 when the run reached its end and 1 when it
diverged or a solver failed (the partial results are written), a spatial scenario
whether or not it docks; for case1 /
case2, 0 when the project's own defaults (the known-target run and both
full-modification runs) meet their expectations and every variant ran to an
outcome, whether or not the other outcomes agree with the dissertation (the
table shows each), and 1 when a default fails or a run could not be carried
out; with --diagnose, 0 when every time was diagnosed; 2 for bad input."""


def _apply_overrides(scenario, overrides, origins=None):
    """Apply (key, value) overrides; `origins` labels each (``--period 10.0``) for its errors."""
    for k, (key, value) in enumerate(overrides):
        scenario = scenario.override(key, value, source=origins[k] if origins else "--set")
    return scenario


def run_scenario(
    scenario,
    out_dir,
    plots=True,
    animate=False,
    case=None,
    progress=True,
    limits=None,
    figures=None,
):
    """Simulate one scenario (or a run prepared from one) and write its outputs; returns
    (result, summary).

    `limits` (a :class:`~spacerobot.simulation.limits.RunLimits`) bounds the
    memory and the estimated time the run may need (a prepared run was checked already).
    `figures` (a :class:`~spacerobot.plots.run.FigureWriter`) draws the figures in its
    workers; without it they are drawn here before returning.
    """
    from spacerobot.simulation import simulate
    from spacerobot.simulation.results import write_results

    bar = Progress(scenario.name) if progress else None
    try:
        result = simulate(scenario, progress=bar, limits=limits)
    finally:
        if bar:
            bar.close()
    summary = write_results(result, out_dir)
    if plots and len(result.t) > 1:
        args = (result.arrays(), result.scenario.robot, out_dir, case or 1, animate)
        if figures is None:
            from spacerobot.plots.run import write_run_figures

            write_run_figures(*args)
        else:
            figures.submit(*args)
    return result, summary


def _columns(summary):
    """The closing table's figures of a Chapter 4 run's summary."""
    pk = summary["peak_forces"]["force"]
    return {
        "t_end [s]": f"{summary['t_final']:.3f}",
        "max|F| [N] (at t)": f"{pk['max']:.3g} ({pk['t']:.3f} s)",
        "max|F| after 0.1 s": f"{pk['max_after_start']:.3g}",
        "wall [s]": f"{summary['wall_time_s']:.2f}",
    }


def _table(rows):
    """The closing table of single runs (no expectations)."""
    head = (
        "run",
        "status",
        "docked",
        "|e| final",
        "max|e| after t_s",
        "max|F| [N] (at t)",
        "max|F| after 0.1 s",
        "max|u| after t_s [m]",
        "wall [s]",
    )
    lines = [head]
    for label, s in rows:
        if "final_error" not in s:  # a known-target run: plan and first-order design
            nl = s.get("nonlinear", {})
            lines.append(
                (
                    label,
                    "ok" if s["success"] else f"failed ({s['status']})",
                    "-",
                    f"cost {s['plan']['cost']:.4g}",
                    "-",
                    "-",
                    "-",
                    f"{nl.get('max_mismatch_elastic', float('nan')):.3g} (vs 1st order)",
                    f"{s['wall_time_s']:.2f}",
                )
            )
            continue
        e = max(abs(v) for v in s["final_error"])
        ea = max(s["max_error_after_settle"])
        pk = s["peak_forces"]["force"]
        u = max(s["max_tip_deflection_after_settle_m"])
        lines.append(
            (
                label,
                "ok" if s["success"] else f"failed ({s['status']})",
                "yes" if s["docked"] else "no",
                f"{e:.2e}",
                f"{ea:.2e}",
                f"{pk['max']:.3g} ({pk['t']:.3f} s)",
                f"{pk['max_after_start']:.3g}",
                f"{u:.3g}",
                f"{s['wall_time_s']:.2f}",
            )
        )
    widths = [max(len(str(r[i])) for r in lines) for i in range(len(head))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in lines)


def _known_overrides(overrides):
    """The overrides that apply to a known-target scenario (the others are Chapter 4's)."""
    mapping = {
        "robot": "robot",
        "simulation.period": "simulation.period",
        "simulation.substeps": "simulation.substeps",
    }
    out = []
    for key, value in overrides:
        if key.startswith(("robot.", "plan.", "control.")) or key in mapping:
            out.append((key, value))
    return out


# Option values are read here and checked by the scenario (errors name the option).


def _seconds(text):
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of seconds") from None


def _times(text):
    try:
        times = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected times in seconds separated by commas, e.g. 0.1,0.5"
        ) from None
    for t in times:
        if not (t >= 0.0 and t < float("inf")):
            raise argparse.ArgumentTypeError(f"{text!r}: time {t!r}: expected times >= 0 [s]")
    return times


def _build_parser():
    ap = Parser(
        prog="python -m spacerobot.sim",
        description=__doc__.splitlines()[0],
        epilog=EXIT_STATUS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("scenario", nargs="?", help="scenario name, scenario file, or case1/case2")
    ap.add_argument("--list", action="store_true", help="list the shipped scenarios and exit")
    ap.add_argument("--config", metavar="FILE", help="a scenario file (instead of SCENARIO)")
    ap.add_argument("--tracking", choices=["original", "modified", "bounded"])
    ap.add_argument("--vibration", choices=["none", "naive", "modified"])
    ap.add_argument("--continuous", action="store_true", help="controller in continuous time")
    ap.add_argument("--duration", type=_seconds, metavar="S")
    ap.add_argument("--period", type=_seconds, metavar="S")
    ap.add_argument("--substeps", type=count, metavar="K")
    ap.add_argument("--modes", type=count, metavar="N")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override any scenario value, e.g. tracking.beta=10",
    )
    ap.add_argument(
        "--out",
        type=output_folder,
        metavar="DIR",
        help="output folder (default runs/<scenario>-<UTC time>/)",
    )
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--animate", action="store_true", help="also write animation.gif")
    ap.add_argument(
        "--diagnose",
        type=_times,
        metavar="T[,T...]",
        help="instead of the whole run: the spectrum of the linearised sampled-data "
        "loop and (planar scenarios) the measured-acceleration loop gain at these "
        "times [s] (diagnosis.json)",
    )
    add_limits(ap)
    ap.add_argument(
        "--dry-run",
        action="store_true",
        help="check the scenario and list the runs and what they would compile, run nothing",
    )
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    return ap


def _check_flags(args):
    """ScenarioError for options that contradict each other."""
    if args.animate and args.no_plots:
        raise ScenarioError(
            "--animate with --no-plots: expected one of them (the animation is a plot)"
        )
    if args.diagnose and (args.animate or args.no_plots):
        flag = "--animate" if args.animate else "--no-plots"
        raise ScenarioError(
            f"{flag} with --diagnose: expected --diagnose alone (it writes diagnosis.json "
            "and runs no simulation to plot)"
        )


def _overrides(args):
    out = []
    if args.tracking:
        out.append(("tracking.law", args.tracking))
    if args.vibration:
        out.append(("vibration.law", args.vibration))
    if args.continuous:
        out.append(("simulation.continuous", True))
    for flag, key in (
        ("duration", "simulation.duration"),
        ("period", "simulation.period"),
        ("substeps", "simulation.substeps"),
        ("modes", "robot.n_modes"),
    ):
        if getattr(args, flag) is not None:
            out.append((key, getattr(args, flag)))
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"--set {item!r}: expected KEY=VALUE, e.g. tracking.beta=10")
        out.append((key.strip(), parse_value(value.strip())))
    return out


def _check_actuators(sc, source):
    """ScenarioError, before any run, if the run needs F = G^-1 Q and G is singular.

    Both chapters' runs need G^-1 (Chapter 4 unless ``vibration.law = "none"``);
    with the default actuators and n_modes = 2, G is singular (``Parameters``). The rule is
    the description's (``Description.singular_actuators``: G's block of a flexible link
    singular), so the check builds nothing.
    """
    if not isinstance(sc, KnownScenario) and sc.vibration.law == "none":
        return
    singular = sc.robot.singular_actuators()
    if not singular:
        return
    condition = max(c for _, c in singular)
    r = sc.robot
    if not r.preset:
        shown = ", ".join(
            f"{lk.name} actuators {list(map(float, lk.actuator_positions()))!r}"
            for lk in r.links
            if lk.flexible
        )
        raise ScenarioError(
            f"{source}: robot.description = {r.source!r} with {shown}: expected actuator "
            f"abscissae giving an invertible input matrix G (its condition is {condition:.1e})"
        )
    shown = ", ".join(
        f"robot.actuators{i} = {list(map(float, lk.actuator_positions()))!r}"
        + (" (the default)" if lk.actuators is None else "")
        for i, lk in enumerate(r.links[:2], start=1)
    )
    raise ScenarioError(
        f"{source}: robot.n_modes = {r.modes()[0]} with {shown}: expected actuator "
        f"abscissae giving an invertible input matrix G (its condition is "
        f"{condition:.1e})"
    )


def _origins(args):
    """The option behind each entry of ``_overrides(args)``, in the same order."""
    out = [
        f"--{flag} {getattr(args, flag)}"
        for flag in ("tracking", "vibration")
        if getattr(args, flag)
    ]
    if args.continuous:
        out.append("--continuous")
    out += [
        f"--{flag} {getattr(args, flag)}"
        for flag in ("duration", "period", "substeps", "modes")
        if getattr(args, flag) is not None
    ]
    return out + ["--set"] * len(args.set)


def main(argv=None):
    warnings.filterwarnings("ignore", message="First-class function type feature is experimental")
    ap = _build_parser()
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug)


def _main(args):
    from spacerobot.simulation.scenario import list_scenarios, load_scenario
    from spacerobot.simulation.spatial_scenario import is_spatial_source

    if args.list:
        shipped = list_scenarios()
        width = max(map(len, shipped)) + 1
        for name, description in shipped.items():
            print(f"{name:<{width}} {description}")
        for case in ("case1", "case2"):
            print(
                f"{case:<{width}} known-{case}, then every variant of unknown-{case} against "
                f"the dissertation: {', '.join(v.label for v in reproduction.VARIANTS)}"
            )
        return 0
    _check_flags(args)
    if args.config and args.scenario:
        raise ScenarioError(
            f"--config {args.config} and SCENARIO {args.scenario}: expected one scenario, not both"
        )
    source = args.config or args.scenario
    if source is None:
        raise ScenarioError(
            "no scenario given: expected a scenario name (see --list), a scenario "
            "file or --config FILE"
        )
    overrides = _overrides(args)
    origins = _origins(args)
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    if source not in ("case1", "case2") and is_spatial_source(source):
        return _spatial_main(args, source, overrides, origins, stamp)
    runs = []  # (label, scenario, output folder, variant)
    reproducing = source in ("case1", "case2")
    out_root = None  # case1 / case2: the folder of every variant's outputs
    if reproducing:
        out_root = Path(args.out or f"runs/{source}-{stamp}")
        if not args.diagnose:
            known = load_any(f"known-{source}")
            applies = _known_overrides(overrides)
            runs.append(
                (
                    reproduction.KNOWN_TARGET,
                    _apply_overrides(
                        known, applies, [o for kv, o in zip(overrides, origins) if kv in applies]
                    ),
                    out_root / reproduction.KNOWN_TARGET,
                    None,
                )
            )
        base = load_scenario(f"unknown-{source}")
        for variant in reproduction.VARIANTS:
            changes = variant.changes
            sc = _apply_overrides(
                base, list(changes.items()) + overrides, ["--set"] * len(changes) + origins
            )
            runs.append(
                (
                    variant.label,
                    sc.replace(name=f"{base.name}-{variant.label}"),
                    out_root / variant.label,
                    variant,
                )
            )
        case = int(source[-1])
    else:
        sc = load_any(source)
        if isinstance(sc, KnownScenario):
            if args.diagnose:
                raise ScenarioError(
                    f"--diagnose: {source} is a known-target scenario: expected a "
                    "Chapter 4 scenario (the loop diagnosis linearises its "
                    "on-line controller)"
                )
            # every override must apply: the options of Chapter 4 alone are errors here
            applies = _known_overrides(overrides)
            for kv, origin in zip(overrides, origins):
                if origin != "--set" and kv not in applies:
                    raise ScenarioError(
                        f"{origin}: does not apply to the known-target scenario "
                        f"{source}: expected --modes, --period, --substeps or --set "
                        "with robot., plan., control. or simulation. keys"
                    )
        sc = _apply_overrides(sc, overrides, origins)
        runs.append((sc.name, sc, Path(args.out or f"runs/{sc.name}-{stamp}"), None))
        case = (
            2
            if "case2" in sc.name
            or getattr(getattr(sc, "tracking", None), "redundancy", "") == "bang-bang"
            else 1
        )
    from spacerobot.simulation.bounded import check as check_bounded
    from spacerobot.simulation.limits import check_size
    from spacerobot.simulation.run import prepare

    limits, prepared = limits_of(args), {}
    for label, sc, _, _ in runs:
        where = source if len(runs) == 1 else sc.name
        _check_actuators(sc, where)
        try:
            check_bounded(sc)  # a bounded run's numbers, before the warm-up compiles anything
        except ScenarioError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        if not isinstance(sc, KnownScenario) and not args.diagnose:
            try:
                if args.dry_run and _derives(sc):
                    check_size(sc, limits)  # builds nothing; the run checks the rest
                else:
                    prepared[label] = prepare(sc, limits)  # checked and built once, run later
            except ParameterError as exc:
                raise ParameterError(f"{where}: {exc}") from None
    if args.animate:
        for _, sc, _, _ in runs:
            r = getattr(sc, "robot", None)
            if r is not None and not r.fits_parameters():
                raise ScenarioError(
                    f"--animate: {source} runs the chain {r.chain.key}: the animation draws "
                    "the dissertation's robot, expected no --animate (the run writes "
                    "timelapse.png)"
                )
    if args.diagnose:
        for _, sc, _, _ in runs:
            if sc.robot.chain.dissertation_modes() is None:
                raise ScenarioError(
                    f"--diagnose: {source} runs the chain {sc.robot.chain.key}: the loop "
                    "diagnosis is written for the dissertation's two arms (F<N>-F<N>-R), "
                    "expected such a robot"
                )
            late = [t for t in args.diagnose if t > sc.simulation.duration]
            if late:
                raise ScenarioError(
                    f"--diagnose {late[0]!r}: expected times within the duration "
                    f"{sc.simulation.duration!r} s of {sc.name}"
                )
    if args.dry_run:
        return _dry_run(runs)
    with Compiling() as compiling:
        warm_up(runs, compiling)
        return _run_all(args, runs, reproducing, case, limits, out_root, prepared)


def _spatial_main(args, source, overrides, origins, stamp):
    """A spatial scenario (``spacerobot.simulation.spatial_scenario``): checked, then run,
    written and judged against its docking tolerances (or, with --dry-run, listed)."""
    from spacerobot.simulation.limits import check_spatial_run
    from spacerobot.simulation.spatial_scenario import load_spatial_scenario

    sc = _apply_overrides(load_spatial_scenario(source), overrides, origins)
    out = Path(args.out or f"runs/{sc.name}-{stamp}")
    s, limits = sc.simulation, limits_of(args)
    if args.diagnose:
        late = [t for t in args.diagnose if t > s.duration]
        if late:
            raise ScenarioError(
                f"--diagnose {late[0]!r}: expected times within the duration "
                f"{s.duration!r} s of {sc.name}"
            )
    try:
        check_spatial_run(sc.robot, s.duration, s.period, s.substeps, limits)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    samples = int(round(s.duration / s.period))
    robot_name = sc.robot.source or sc.robot.name
    if args.dry_run:
        what = (
            f"the loop linearised at t = {', '.join(f'{t:g}' for t in args.diagnose)} s"
            if args.diagnose
            else f"{samples} samples"
        )
        print(
            f"{sc.name}: spatial Chapter 4 run of {robot_name} ({sc.robot.key}), {what} "
            f"({s.duration:g} s at T = {s.period:g} s), outputs into {out}"
        )
        print(
            "compiled code: the spatial Chapter 4 loop compiles on its first use (about 2 "
            "minutes on a 2-core machine), then comes from the cache"
        )
        return 0
    if args.diagnose:
        with Compiling():
            return _spatial_diagnose(sc, out, args.diagnose)
    from spacerobot.simulation import warmup

    compile_ahead(warmup.spatial_chapter4_parts())  # on a first use, in parallel
    with Compiling():
        result, summary = run_spatial_scenario(
            sc, out, plots=not args.no_plots, animate=args.animate, limits=limits
        )
    if result.success:
        print(f"{sc.name}: {result.message}; outputs in {out}", flush=True)
    else:
        print(
            f"{sc.name}: run failed: {result.message}; the partial result "
            f"({summary['samples']} samples) is in {out}",
            flush=True,
        )
    print()
    print(_spatial_table(sc.name, summary))
    return 0 if result.success else 1


def _spatial_diagnose(sc, out, times):
    """``--diagnose`` of a spatial scenario: the spectrum of its sampled-data loop at
    `times` (``spatial_diagnosis.spatial_loop_spectrum``), printed and in diagnosis.json."""
    import json

    from spacerobot.simulation.results import write_text
    from spacerobot.studies.diagnosis import format_spectrum
    from spacerobot.studies.spatial_diagnosis import spatial_loop_spectrum

    spectra = spatial_loop_spectrum(sc, times)
    for spec in spectra:
        print(format_spectrum(spec, None, sc.name), flush=True)
    records = [spec.to_dict() for spec in spectra]
    write_text(
        Path(out) / "diagnosis.json",
        json.dumps({"scenario": sc.name, "times": records}, indent=2) + "\n",
    )
    print(f"{sc.name}: outputs in {out}", flush=True)
    return 0 if all(spec.success for spec in spectra) else 1


def run_spatial_scenario(scenario, out_dir, plots=True, animate=False, progress=True, limits=None):
    """Simulate a spatial scenario and write results.npz, summary.json, scenario.toml and
    (with `plots`) its figures into `out_dir`; returns (result, summary)."""
    from spacerobot.simulation.results import write_text
    from spacerobot.simulation.spatial_scenario import docking_summary, input_groups, run

    bar = Progress(scenario.name) if progress else None
    try:
        robot, result = run(scenario, progress=bar, limits=limits)
    finally:
        if bar:
            bar.close()
    summary = {
        "scenario": scenario.name,
        **docking_summary(result, scenario.docking, robot),
        "expected": "docks within the [docking] tolerances",
        "faults": scenario.faults.active(),
    }
    result.save(out_dir, extra=summary)
    write_text(Path(out_dir) / "scenario.toml", scenario.to_toml())
    summary = {"status": result.status.name, "message": result.message, **summary}
    if plots and len(result.t) > 1:
        from spacerobot.plots.spatial import write_pose_figures

        write_pose_figures(
            robot, result, input_groups(robot), out_dir, title=scenario.name, animate=animate
        )
    return result, summary


def _spatial_table(label, s):
    """The closing table of a spatial run: what is expected of it against what it did."""
    if "final_position_error" in s:
        observed = (
            f"{'yes' if s['docked'] else 'no'}"
            + (f" (from t = {s['docking_time']:.3f} s)" if s["docked"] else "")
            + f"; at t = {s['final_time']:.3f} s |e_p| = {s['final_position_error']:.2e} m, "
            f"|e_att| = {s['final_attitude_error']:.2e} rad, max|ed| = {s['max_rate_error']:.2e}"
        )
    else:
        observed = "no (no sample done)"
    if s["status"] != "FINISHED":
        observed += f"; {s['status'].lower()}: {s['message']}"
    rows = [("run", "expected", "observed: docked"), (label, "docks within tolerance", observed)]
    widths = [max(len(r[i]) for r in rows) for i in range(2)]
    return "\n".join(
        f"{r[0].ljust(widths[0])}  {r[1].ljust(widths[1])}  {r[2]}".rstrip() for r in rows
    )


def run_known_target(sc, out_dir, plots=True, figures=None):
    """``spacerobot.studies.known_target.run_known_target`` (imported when a run needs it)."""
    from spacerobot.studies.known_target import run_known_target as run

    return run(sc, out_dir, plots=plots, figures=figures)


def warm_up(runs, compiling):
    """Compile ahead, in parallel, what the runs need and the cache does not hold yet."""
    from spacerobot.simulation import warmup
    from spacerobot.studies.known_scenario import compile_parts_of as parts_of

    parts = [part for _, sc, _, _ in runs for part in parts_of(sc)]
    warmup.ensure(parts, report=compiling.report, progress=compiling.progress)


def _derives(sc):
    """Whether a run of `sc` derives the kernels of a chain first (its robot's or plant's)."""
    from spacerobot.simulation import warmup
    from spacerobot.studies.known_scenario import compile_parts_of as parts_of

    return bool(warmup.derivations(parts_of(sc)))


def _dry_run(runs):
    """``--dry-run``: each run checked and listed, with what it would derive and compile;
    nothing built, compiled or run."""
    from spacerobot.simulation import warmup
    from spacerobot.studies.known_scenario import compile_parts_of as parts_of

    parts = []
    for label, sc, out, _ in runs:
        print(f"{label}: {sc.name}, outputs into {out}")
        parts += parts_of(sc)
    derived = warmup.derivations(parts)
    for key, seconds in derived.items():
        print(
            f"would derive first: the kernels of the chain {key} (about {seconds:.0f} s on a "
            "2-core machine; the initial energy is checked once they are built)"
        )
    todo = warmup.pending(parts)
    if todo:
        seconds, source = warmup.estimate(todo, warmup.workers_for(todo))
        print(
            f"would compile first: {', '.join(p.key for p in todo)} (about {seconds:.0f} s on "
            f"{source}{', with the derivations' if derived else ''})"
        )
    else:
        print("compiled code: all in the cache")
    return 0


def _run_all(args, runs, reproducing, case, limits, out_root, prepared):
    """Run every run of the command (or diagnose it) and print the closing table; `prepared`
    holds the runs already prepared (``spacerobot.simulation.run.prepare``) by label."""
    if args.diagnose:
        return _diagnose(runs, args.diagnose)
    # matplotlib is loaded here, by a run that draws: --help, --list and bad input answer
    # without it
    from spacerobot.plots.run import FigureWriter, write_force_comparison

    drawing = not args.no_plots and len(runs) > 1
    with FigureWriter() if drawing else contextlib.nullcontext() as figures:
        rows, results, judged, extra = _run_each(
            args, runs, reproducing, case, limits, prepared, figures
        )
        if not args.no_plots and {"original-discrete", "original-continuous"} <= results.keys():
            both = (results["original-continuous"].arrays(), results["original-discrete"].arrays())
            if figures is None:
                write_force_comparison(*both, out_root / "fig4_1.png")
            else:
                figures.submit_call(write_force_comparison, *both, out_root / "fig4_1.png")
        if figures is not None:
            figures.wait()
    print()
    if reproducing:
        print(reproduction.format_table(judged, extra))
        status = reproduction.exit_status(judged)
        print()
        print(
            "defaults met their expectations; every variant ran to an outcome"
            if status == 0
            else "a default did not meet its expectation or a run could not be carried out"
        )
        return status
    print(_table(rows))
    for label, s in rows:  # a run within [limits]: from when it docked, and at its limits
        if s.get("share_at_limit") is not None:
            t = s["docked_from_s"]
            docked = f"docked from t = {t:.3f} s" if t is not None else "not docked at the end"
            print(f"{label}: {docked}; {s['share_at_limit']:.2%} of the samples at a limit")
    return 0 if all(s["success"] for _, s in rows) else 1


def _run_each(args, runs, reproducing, case, limits, prepared, figures):
    """Run each run of the command in turn (its figures drawn by `figures`, a
    :class:`~spacerobot.plots.run.FigureWriter`, or in place when None); returns the closing
    table's rows, the results, the judgements and their extra columns."""
    rows, results, judged, extra = [], {}, [], {}
    for label, sc, out, variant in runs:
        if isinstance(sc, KnownScenario):
            summary = run_known_target(sc, out, plots=not args.no_plots, figures=figures).summary
            _print_known(summary)
            rows.append((label, summary))
            judged.append(reproduction.judge_known(summary))
            extra[label] = {"wall [s]": f"{summary['wall_time_s']:.2f}"}
            print(f"{label}: {summary['message']}; outputs in {out}", flush=True)
            continue
        try:
            result, summary = run_scenario(
                prepared.get(label, sc),
                out,
                plots=not args.no_plots,
                animate=args.animate,
                case=case,
                limits=limits,
                figures=figures,
            )
        except SolverError as exc:
            if not reproducing:
                raise
            judged.append(
                reproduction.Judgement(
                    label,
                    variant.expected,
                    variant.claim,
                    f"could not run: {exc}",
                    False,
                    variant.default,
                    ran=False,
                )
            )
            print(f"{label}: could not run: {exc}", flush=True)
            continue
        rows.append((label, summary))
        results[label] = result
        if variant is not None:
            judged.append(reproduction.judge(variant, result))
            extra[label] = _columns(summary)
        print(f"{label}: {result.message}; outputs in {out}", flush=True)
    return rows, results, judged, extra


def _print_known(summary):
    """The plan and the nonlinear check of a known-target run, a line each."""
    plan = summary["plan"]
    if summary["status"] == 0:
        print(
            f"  plan: cost {plan['cost']:.6g}, output error {plan['output_error']:.1e}, "
            f"{plan['method']} nfev {plan['nfev']} njev {plan['njev']}",
            flush=True,
        )
    nl = summary.get("nonlinear")
    if nl:
        print(
            f"  nonlinear: {nl['message']}; |q - (q0 + q1)| rigid {nl['max_mismatch_rigid']:.2e}, "
            f"elastic {nl['max_mismatch_elastic']:.2e}",
            flush=True,
        )


def _diagnose(runs, times):
    """``--diagnose``: the loop diagnosis of each Chapter 4 run at `times`; diagnosis.json."""
    import json

    from spacerobot.simulation.results import write_text
    from spacerobot.studies import diagnosis

    status = 0
    for label, sc, out, _ in runs:
        spectra = diagnosis.loop_spectrum(sc, times)
        records = []
        for spec in spectra:
            gain = diagnosis.acceleration_loop_gain(sc, spec.t) if spec.success else None
            print(diagnosis.format_spectrum(spec, gain, label), flush=True)
            records.append(
                {**spec.to_dict(), "acceleration_loop": gain.to_dict() if gain else None}
            )
            status = status if spec.success else 1
        write_text(
            Path(out) / "diagnosis.json",
            json.dumps({"scenario": sc.name, "times": records}, indent=2) + "\n",
        )
        print(f"{label}: outputs in {out}", flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
