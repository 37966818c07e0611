"""The spatial Chapter 4 loop (``spacerobot.control.pose``): one sample and its parts.

Part of ``python -m benchmarks.bench``; ``python -m benchmarks.spatial_control`` runs it
alone. For the spatial dissertation robot (T = 1 ms, 4 RK4 steps a sample) and
``seven-joint-booms`` (its shipped ``dock-seven-joint-booms``: T = 0.25 ms, 1 step), at a
state of a tracking run, each part of a sample is called in a compiled loop (no Python in
between) and timed per call:

- ``plant``: the plant over one sample (the RK4 steps of the recursion);
- ``measurement``: the forward dynamics under the held input (the measured accelerations);
- ``tracking``: the frames, the pose error (``attitude.pose_error``) and the modified law;
- ``partitions``: M and h at the rigid motion and the 4 m differences of the inverse
  dynamics (``pose.partitions``, m design coordinates);
- ``system``: M*, C*, K* and A, B (``vibration.system_matrices``);
- ``discretisation``: the zero-order hold (``zoh.discretize``);
- ``riccati``: the warm-started DARE (``riccati.warm_dare``) from the last sample's solution;
- ``gain``: the gain (``riccati.dare_gain``);
- ``control``: the whole controller of a sample (``pose.control``), and ``sample``: control
  and plant, from a closed-loop run of 0.3 s (its wall time per sample, compiled).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from spacerobot.cache import Entry
from spacerobot.control import attitude, riccati, tracking, vibration, zoh
from spacerobot.control import pose as _pose
from spacerobot.model.linalg import COUNTS
from spacerobot.model.spatial import dynamics as _dyn

__all__ = ["bench_spatial_control", "table", "main"]

PARTS = (
    "plant", "measurement", "tracking", "partitions", "system", "discretisation", "riccati",
    "gain", "control",
)  # fmt: skip


def _repeat(part, n, c, w, A, W, x, u, dt, substeps, command, first):
    """`part` (an index into PARTS) n times at state x under input u (period dt); `command`
    is ``pose.command`` through a pointer (``simulation.spatial.POSE_COMMAND``, as the loop
    calls it), `first` its flag of a run's first sample."""
    nq = w.q.shape[0]
    nr = w.tr.M_r.shape[0]
    xs = x.copy()
    for _ in range(n):
        if part == 0:
            xs[:] = x
            for _ in range(substeps):
                _dyn.rk4_step(xs, u, dt / substeps, A, W)
        elif part == 1:
            _dyn.forward(x[:nq], x[nq:], u, A, W, w.vdot)
        elif part == 2:
            _dyn.frames(w.q, w.v, A, W)
            attitude.pose_error(
                w.p_t, w.pd_t, w.pdd_t, w.Q_t, w.w_t, w.a_t, W.pos[nr - 5], W.R[nr - 5],
                w.J, w.Jdot_v, w.v, w.tr.e, w.c, w.tr.ydd_t, w.J_e, w.dQ,
            )  # fmt: skip
            tracking.modified_law(
                w.tr, w.sgn, w.udd, c.beta, w.alpha, c.delta, c.prescribed, c.free
            )
        elif part == 3:
            _pose.partitions(c, w, A, W, w.tr.u_r, nr)
        elif part == 4:
            vibration.system_matrices(c.vibration, c.full == 1, w.tr.M_r, w.vb)
        elif part == 5:
            zoh.discretize(w.vb.A, w.vb.B, c.period, w.Ad, w.Bd, w.disc)
        elif part == 6:
            w.X[:, :] = w.X_older  # the last sample's solution, as the loop has it
            steps = COUNTS[_pose.WARM_NEWTON_STEPS]  # as pose.control passes it
            riccati.warm_dare(
                w.Ad, w.Bd, c.Qw, c.Rw, w.X, w.X_ref, w.Ad_of_X, w.Ad_of_X_older, w.X_swap,
                w.have_X, w.have_X_older, w.cold_start, w.iterations, w.ric, True,
                c.newton_tol, steps, c.riccati_tol, c.riccati_max_iter,
                c.residual_tol,
            )  # fmt: skip
        elif part == 7:
            riccati.dare_gain(w.Ad, w.Bd, c.Rw, w.X, w.Kd, w.ric)
        elif _pose.measure(c, w, A, W, x, u):  # pose.control, with the loop's pointer
            command(c, w, A, W, 0.3, x, first, w.tp[: u.shape[0]])


def _repeat_signature():
    """`_repeat`'s types: those of the compiled controller's arguments (the same for every
    spatial robot)."""
    from numba import types

    from spacerobot.simulation.spatial import POSE_COMMAND

    sig = POSE_COMMAND.dispatcher.nopython_signatures[0]
    c, w, A, W, _, vec = sig.args[:6]
    i, f = types.int64, types.float64
    return types.void(i, i, c, w, A, W, vec, vec, f, i, types.FunctionType(sig), types.boolean)


#: Compiled with the controller's types on first use: the controller itself is reached
#: through its pointer, so this library does not compile it a second time
#: (docs/performance.md, "Why a caller costs what its callees cost").
_repeat = Entry(_repeat, _repeat_signature)


def _scenario(name):
    """A tracking run of `name`: the robot, a function that builds its controller, its
    start (q0, v0) and its period and RK4 steps per sample. ``seven-joint-booms`` is the shipped
    ``dock-seven-joint-booms`` (T = 0.25 ms: at 1 ms its loop diverges, the file says why)."""
    from spacerobot import Robot
    from spacerobot.control.pose import PoseController, PoseSettings, SpatialTarget
    from spacerobot.model.spatial.embedding import PlanarEmbedding
    from spacerobot.simulation.spatial_scenario import load_spatial_scenario

    if name == "seven-joint-booms":
        sc = load_spatial_scenario("dock-seven-joint-booms")
        robot, _, q0, v0 = sc.setup()
        s = sc.simulation
        return robot, lambda: sc.setup(robot)[1], q0, v0, s.period, s.substeps
    robot = Robot(description=name)
    if name == "spatial-dissertation":
        n = robot.description.links[0].bending_y.modes  # 4 per plane: the planar N
        embed = PlanarEmbedding(Robot(n).description, robot.description)
        q0 = embed.configuration(
            np.r_[0.0, -15.0, 0.0, 0.5 * math.pi, 1.5, 0.25 * math.pi, [0.01] * 2 * n]
        )
        target = SpatialTarget(
            offset=(0.0, 10.0, 0.0), amplitude=(10.0, 10.0, 1.0),
            frequency=(math.pi / 10,) * 3, phase=(0.0, 0.0, 0.5 * math.pi),
            axis=(math.sin(0.5), 0.0, math.cos(0.5)), spin=3 * math.pi / 20,
        )  # fmt: skip
        settings = PoseSettings(prescribed=("wz", "th1d", "th2d"))
    else:
        q0 = robot.zero_configuration()
        names = robot.coordinate_names()
        for key, value in (("th2", 0.2), ("th3", 0.3), ("th4", -0.8), ("th5", 0.5)):
            q0[names.index(key)] = value
        p = robot.output_frame(q0)[:3, 3]
        target = SpatialTarget(offset=tuple(p + [0.5, 0.3, -0.4]), amplitude=(0.5,) * 3,
                               frequency=(0.2,) * 3, axis=(0.0, 0.6, 0.8), spin=0.05)  # fmt: skip
        settings = PoseSettings(
            prescribed=("vx", "vy", "vz", "wx", "wy", "wz", "th1d"), beta=2.0, t_s=10.0,
            delta=(0.5,) * 6,
        )  # fmt: skip
    return robot, lambda: PoseController(robot, settings, target), q0, None, 1e-3, 4


def _time(call, target=0.3):
    call(1)
    n = 1
    while True:
        t0 = time.perf_counter()
        call(n)
        t = time.perf_counter() - t0
        if t > target or n > 1e5:
            return t / n
        n *= 4


def bench_spatial_control(quick=False):
    """{robot: {part: microseconds, ...}} (module docstring)."""
    from spacerobot.simulation.spatial import POSE_COMMAND, simulate

    out = {}
    for name in ("spatial-dissertation", "seven-joint-booms"):
        robot, controller, q0, v0, dt, substeps = _scenario(name)
        duration = 0.05 if quick else 0.3
        # one sample of a controller of its own first: compiling stays out of the wall time
        simulate(robot, controller(), dt, q0=q0, v0=v0, dt=dt, substeps=substeps)
        ctl = controller()
        t0 = time.perf_counter()
        run = simulate(robot, ctl, duration, q0=q0, v0=v0, dt=dt, substeps=substeps, chunk=10_000)
        wall = time.perf_counter() - t0
        k = len(run.u)
        i = k - 1 if run.success else min(k - 1, 2)  # a diverging run: near its start
        x = run.x[max(i, 0)].copy()
        u = run.u[max(i - 1, 0)].copy() if k else np.zeros(robot.nu)
        c, w = ctl.constants, ctl.workspace
        A, W = robot.model.arrays, robot.data
        cmd = POSE_COMMAND.dispatcher
        # a converged solution to warm-start from, as at a sample of the run
        _repeat(len(PARTS) - 1, 1, c, w, A, W, x, u, dt, substeps, cmd, k == 0)
        w.X_older[:, :] = w.X
        row = {
            part: 1e6 * _time(
                lambda n, i=i: _repeat(i, n, c, w, A, W, x, u, dt, substeps, cmd, False)  # noqa: B023
            )
            for i, part in enumerate(PARTS)
        }  # fmt: skip
        row["sample_us"] = 1e6 * wall / max(k, 1)
        row["samples"] = k
        row["run"] = run.message
        row["design_coordinates"] = int(c.design.shape[0])
        out[name] = row
    return out


def table(doc):
    """The rows as text, one robot a row, microseconds."""
    head = ["robot", *PARTS, "sample"]
    lines = ["  ".join(f"{h:>12}" for h in head)]
    for name, row in doc.items():
        cells = [name[:12]] + [f"{row[p]:.0f}" for p in PARTS] + [f"{row['sample_us']:.0f}"]
        lines.append("  ".join(f"{v:>12}" for v in cells))
    lines.append(
        "microseconds per call; sample = a closed-loop run's wall time per sample ("
        + "; ".join(f"{n}: {r['samples']} samples, {r['run']}" for n, r in doc.items())
        + ")"
    )
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.spatial_control",
        description="One sample of the spatial Chapter 4 loop and its parts (module docstring).",
    )
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args(argv)
    print(table(bench_spatial_control(quick=args.quick)))


if __name__ == "__main__":
    main()
