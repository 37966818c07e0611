"""``python -m spacerobot spatial NAME --out DIR``: run a shipped spatial example
(docs/spatial.md §6) and write its results and figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spacerobot.cli.common import (
    Parser,
    add_limits,
    compile_ahead,
    limits_of,
    nonnegative_number,
    output_folder,
    positive_number,
    run_reporting_errors,
)

__all__ = ["main"]


def main(argv=None):
    """Run the example, print one line per file written, exit 1 if the run failed."""
    from spacerobot.studies.spatial import EXAMPLES

    ap = Parser(
        prog="python -m spacerobot spatial",
        description="A spatial robot held in a pose by a joint-space PD with piezo damping.",
        expected="one example and the options of --help",
    )
    ap.add_argument("example", choices=sorted(EXAMPLES), help="the shipped example")
    ap.add_argument(
        "--out",
        required=True,
        type=output_folder,
        help="folder for results, figures and animation",
    )
    ap.add_argument(
        "--duration",
        type=positive_number("seconds"),
        default=None,
        help="seconds (default the example's)",
    )
    ap.add_argument(
        "--piezo",
        type=nonnegative_number("N m s"),
        default=None,
        help="piezo gain (0: no damping)",
    )
    ap.add_argument("--no-plots", action="store_true", help="results only")
    ap.add_argument("--no-animation", action="store_true", help="no GIF (it takes a while)")
    add_limits(ap)
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _run(args), args.debug, compiles=True)


def _check(args, before_compiling=False):
    """The run's estimate against the limits, before it starts (one line: what it does);
    `before_compiling`: only what the description tells (the logs' memory, and the time
    at one RK4 step a sample), refused before anything compiles."""
    from spacerobot.model.spatial.description import load_spatial
    from spacerobot.simulation.limits import check_spatial_run, duration_text
    from spacerobot.studies.spatial import EXAMPLES, SAMPLE_PERIOD, check_example

    names = ("--duration" if args.duration is not None else "duration", "dt")
    if before_compiling:
        ex = EXAMPLES[args.example]
        duration = ex.duration if args.duration is None else args.duration
        check_spatial_run(
            load_spatial(ex.robot), duration, SAMPLE_PERIOD, 1, limits_of(args), names
        )
        return
    seconds = check_example(args.example, args.duration, limits_of(args), names)
    duration = EXAMPLES[args.example].duration if args.duration is None else args.duration
    print(
        f"{args.example}: {duration:g} s of the closed loop (about {duration_text(seconds)})",
        flush=True,
    )


def _run(args):
    from spacerobot.cli.progress import Progress
    from spacerobot.simulation import warmup
    from spacerobot.studies.spatial import EXAMPLES, run_example

    _check(args, before_compiling=True)  # the logs' memory, from the description alone
    compile_ahead(warmup.spatial_law_parts())  # the recursion and the loop, on a first use
    _check(args)
    ex = EXAMPLES[args.example]
    progress = Progress(args.example)
    try:
        robot, result = run_example(
            args.example, args.duration, args.piezo, progress=progress, limits=limits_of(args)
        )
    finally:
        progress.close()
    out = Path(args.out)
    L = robot.model.n_links
    final = result.q[-1]
    extra = {
        "example": args.example,
        "robot": robot.description.key,
        "pose": list(ex.pose),
        "final_joint_error_rad": float(np.abs(final[7 : 7 + L] - ex.pose).max()),
        "final_tip_deflection_m": float(np.abs(robot.tip_deflections(final)).max()),
        "max_base_rotation_deg": float(
            np.degrees(
                2 * np.arccos(np.clip(np.abs(result.q[:, 3:7] @ result.q[0, 3:7]), 0, 1))
            ).max()
        ),
        "final_base_drift_m": float(np.linalg.norm(final[:3] - result.q[0, :3])),
        "seconds_per_simulated_second": (
            result.wall_time / result.t[-1] if result.t[-1] > 0 else None
        ),
        "substeps": result.substeps,
    }
    result.save(out, extra)
    err, tip = extra["final_joint_error_rad"], extra["final_tip_deflection_m"]
    print(
        f"{args.example}: {result.message}; {result.t[-1]:.3g} s simulated in "
        f"{result.wall_time:.1f} s ({result.substeps} RK4 steps a sample); final joint error "
        f"{err:.2e} rad, tip deflection {tip:.2e} m"
    )
    print(f"wrote {out / 'results.npz'}")
    print(f"wrote {out / 'summary.json'}")
    if not args.no_plots and result.t.size > 1:
        from spacerobot.plots.spatial import write_animation, write_response, write_timelapse

        title = f"{args.example} ({robot.description.key})"
        print(f"wrote {write_timelapse(robot, result, out / 'timelapse.png', title=title)}")
        print(f"wrote {write_response(robot, result, ex.pose, out / 'response.png', title)}")
        if not args.no_animation:
            gif = write_animation(robot, result, out / "animation.gif", title=args.example)
            print(f"wrote {gif}")
    return 0 if result.success else 1
