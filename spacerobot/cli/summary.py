"""``python -m spacerobot``: a summary of the model (sizes, frequencies, kernel timings)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from spacerobot.cli.common import Parser, count, run_reporting_errors

if TYPE_CHECKING:  # the robot (Numba's) is imported where one is built: --help loads neither
    from spacerobot.model.robot import Robot

__all__ = ["main", "time_kernels"]


def _per_call(f, count):
    f()
    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(count):
            f()
        best = min(best, (time.perf_counter() - t) / count)
    return best * 1e6


def start_configuration(robot: Robot):
    """q at rest with the arm angles of the Sec. 4.3 start (0.5 pi, 0.4775 pi, 0.25 pi, ...)."""
    q = np.zeros(robot.n)
    q[3 : robot.n_rigid] = np.resize([0.5 * np.pi, 0.4775 * np.pi, 0.25 * np.pi], robot.n_rigid - 3)
    return q


def time_kernels(robot: Robot, count=2000):
    """Per-call times in microseconds of M, C qd (Python call of the kernel) and forward dynamics
    (inside a compiled loop, so without Python's call overhead)."""
    from spacerobot.model.dynamics import repeat_forward_dynamics

    m, d, k = robot.model, robot.data, robot.model.kernels
    q = start_configuration(robot)
    q[robot.n_rigid :] = 0.01
    qd = np.full(robot.n, 0.1)
    Q = np.zeros(robot.n)
    args = (q, qd, Q, m.p, m.K, d.M, d.h, d.L, d.qdd)
    repeat_forward_dynamics(k.mass_matrix, k.velocity_term, *args, 1)
    t = time.perf_counter()
    repeat_forward_dynamics(k.mass_matrix, k.velocity_term, *args, 100 * count)
    fd = (time.perf_counter() - t) / (100 * count) * 1e6
    return {
        "mass_matrix_us": _per_call(lambda: k.mass_matrix(q, m.p, d.M), count),
        "velocity_term_us": _per_call(lambda: k.velocity_term(q, qd, m.p, d.h), count),
        "forward_dynamics_us": fd,
    }


def main(argv=None):
    ap = Parser(
        prog="python -m spacerobot",
        description=__doc__.splitlines()[0],
        expected="a command (convergence, spatial, spinup, stiffening, warmup) or the options "
        "of --help",
    )
    ap.add_argument("--modes", type=count, default=None, help="modes per arm (default 5)")
    ap.add_argument(
        "--robot",
        metavar="NAME|FILE",
        help="a robot description (a shipped name or a file) instead of the dissertation's",
    )
    ap.add_argument("--debug", action="store_true", help="show tracebacks")
    args = ap.parse_args(argv)
    return run_reporting_errors(lambda: _main(args), args.debug, compiles=True)


def _main(args):
    from spacerobot.model.parameters import check_n_modes
    from spacerobot.model.robot import Robot

    t = time.perf_counter()
    if args.modes is not None:
        check_n_modes(args.modes, "--modes")
    if args.robot is not None:
        # (a spatial robot's first use says what compiles as it happens: its description
        # is refused, when it must be, before anything compiles)
        robot = Robot(n_modes=args.modes, description=args.robot)
    else:
        robot = Robot(n_modes=5 if args.modes is None else args.modes)
    if robot.spatial:
        return _spatial_summary(robot, t)
    timing = time_kernels(robot)
    start = time.perf_counter() - t
    if args.robot is None:
        print(f"spacerobot model: N = {robot.n_modes} modes per arm, n = {robot.n} coordinates")
    else:
        d = robot.description
        print(f"spacerobot model: {d.name}, chain {robot.chain.key}, n = {robot.n} coordinates")
    print("  q = [" + ", ".join(robot.model.coordinates) + "]")
    if args.robot is None:
        P = robot.description.to_parameters()
        print(
            f"  masses m0..m3 = {P.m0}, {P.m1}, {P.m2}, {P.m3} kg; lengths L0..L3 = "
            f"{P.L0}, {P.L1}, {P.L2}, {P.L3} m; EI = {P.EI1:g}, {P.EI2:g} N m^2"
        )
    else:
        for lk in robot.description.links:
            kind = (
                f"flexible, EI {lk.EI:g} N m^2, {lk.n_modes} {lk.shapes}"
                if lk.flexible
                else "rigid"
            )
            print(f"  {lk.name}: {lk.mass} kg, {lk.length} m, {kind}")
    q0 = start_configuration(robot)
    print(
        f"  cond M at the Sec. 4.3 start = {np.linalg.cond(robot.mass_matrix(q0)):.2e}, "
        f"cond G = {robot.model.G_condition:.2e}"
    )
    w = robot.natural_frequencies(q0)
    print(
        "  natural frequencies, rigid coordinates locked [rad/s]: "
        + ", ".join(f"{x:.3f}" for x in w)
    )
    if args.robot is not None:
        w = robot.natural_frequencies(q0, locked=False)
        print("  natural frequencies, free [rad/s]: " + ", ".join(f"{x:.3f}" for x in w))
    print(
        f"  kernels: M {timing['mass_matrix_us']:.2f} us, C qd {timing['velocity_term_us']:.2f} us "
        f"(Python calls); forward dynamics {timing['forward_dynamics_us']:.2f} us (compiled loop)"
    )
    print(f"  start-up incl. loading/compiling kernels and timing: {start:.1f} s")
    return 0


def _spatial_summary(robot: Robot, t0, count=2000):
    """The summary of a spatial robot: its sizes and names (the protocol), links, frequencies
    and the facade's per-call times from Python."""
    d, q = robot.description, robot.zero_configuration()
    v, u = np.full(robot.nv, 0.1), np.zeros(robot.nu)
    timing = {
        "M": _per_call(lambda: robot.mass_matrix(q), count),
        "h": _per_call(lambda: robot.velocity_term(q, v), count),
        "forward dynamics": _per_call(lambda: robot.forward_dynamics(q, v, u), count),
    }
    start = time.perf_counter() - t0
    print(
        f"spacerobot model: {d.name}, spatial chain {robot.key}, nq = {robot.nq}, "
        f"nv = {robot.nv}, nu = {robot.nu}"
    )
    print("  q = [" + ", ".join(robot.coordinate_names()) + "]")
    print("  u = [" + ", ".join(robot.input_names()) + "]")
    for lk in d.links:
        if lk.flexible:
            planes = [
                f"{tag} {plane.modes}"
                for tag, plane in (
                    ("bending_y", lk.bending_y),
                    ("bending_z", lk.bending_z),
                    ("torsion", lk.torsion),
                )  # fmt: skip
                if plane
            ]
            kind = "flexible, modes " + ", ".join(planes)
        else:
            kind = "rigid"
        print(f"  {lk.name}: {lk.mass} kg, {lk.length} m, {kind}")
    print(f"  cond M at the zero configuration = {np.linalg.cond(robot.mass_matrix(q)):.2e}")
    for locked, words in ((True, "base and joints held"), (False, "free")):
        w = robot.natural_frequencies(q, locked=locked)
        print(f"  natural frequencies, {words} [rad/s]: " + ", ".join(f"{x:.3f}" for x in w))
    print(
        "  from Python: "
        + ", ".join(f"{k} {us:.2f} us" for k, us in timing.items())
        + " (the recursion)"
    )
    print(f"  start-up incl. loading/compiling and timing: {start:.1f} s")
    return 0
