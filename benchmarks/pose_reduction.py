"""``python -m benchmarks.pose_reduction [--duration S] [--law L] [--off-plane]``: the
spatial Chapter 4 scheme against the planar one in the plane (docs/spatial_control.md §6).

Runs Sec. 4.3 case 1 at N = 4 on the planar robot and on the spatial dissertation robot (4
bending modes per plane) with the same law, and prints the largest in-plane difference of
the errors, the first sample at which it passes 1e-12, 1e-10 and 1e-8, the largest
out-of-plane error, and the wall time of each run.

``--off-plane`` runs the spatial robot alone off the plane instead: case 1's start with
every out-of-plane bending coordinate at 0.01 too, the target of case 1 moving 1 m along z
as well and tumbling about an axis tilted 0.5 rad from z (the test of the gain contract off
the plane, ``tests/test_pose_control.py``, over 0.1 s), the defaults of ``PoseSettings``;
it prints the errors after 1 s, the rate error's range, the peak input, the samples whose
DARE was solved from scratch, and the time a sample.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks.pose_reduction")
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--law", choices=("original", "modified"), default="modified")
    parser.add_argument("--off-plane", action="store_true", help="the spatial robot off the plane")
    args = parser.parse_args(argv)
    if args.off_plane:
        return off_plane(args.duration)
    from spacerobot import Robot
    from spacerobot.control.pose import PoseController, from_planar_scenario
    from spacerobot.simulation import load_scenario, simulate
    from spacerobot.simulation.spatial import simulate as simulate_spatial

    robot = Robot(description="spatial-dissertation")
    n = robot.description.links[0].bending_y.modes  # 4 per plane: the planar N
    sc = load_scenario("unknown-case1").override("robot.n_modes", n)
    sc = sc.override("tracking.law", args.law).override("simulation.duration", args.duration)
    t = time.perf_counter()
    planar = simulate(sc)
    t_planar = time.perf_counter() - t
    settings, target, q0 = from_planar_scenario(sc, robot)
    t = time.perf_counter()
    spatial = simulate_spatial(
        robot, PoseController(robot, settings, target), args.duration, q0=q0,
        substeps=sc.simulation.substeps,
    )  # fmt: skip
    t_spatial = time.perf_counter() - t
    e = spatial.logs["e"]
    k = min(len(e), len(planar.e))
    d = np.abs(e[:k, [0, 1, 5]] - planar.e[:k]).max(axis=1)
    print(f"case 1, N = {n}, {args.law} law, {args.duration:g} s: planar {planar.message}; "
          f"spatial {spatial.message}")  # fmt: skip
    print(f"largest in-plane difference of the errors: {d.max():.2e}")
    for threshold in (1e-12, 1e-10, 1e-8):
        over = np.flatnonzero(d > threshold)
        print(f"  first sample above {threshold:g}: "
              + (f"{over[0]} (t = {over[0] * 1e-3:.3f} s)" if over.size else "none"))  # fmt: skip
    print(f"largest out-of-plane error: {np.abs(e[:k, 2:5]).max():.1e}")
    print(f"wall time: planar {t_planar:.1f} s, spatial {t_spatial:.1f} s "
          f"({t_spatial / k * 1e3:.2f} ms a sample)")  # fmt: skip


def off_plane(duration):
    """The spatial dissertation robot off the plane (module docstring)."""
    import math

    from spacerobot import Robot
    from spacerobot.control.pose import PoseController, PoseSettings, SpatialTarget
    from spacerobot.model.spatial.embedding import PlanarEmbedding
    from spacerobot.simulation.spatial import simulate

    robot = Robot(description="spatial-dissertation")
    n = robot.description.links[0].bending_y.modes  # 4 per plane: the planar N
    embed = PlanarEmbedding(Robot(n).description, robot.description)
    q0 = embed.configuration(
        np.r_[0.0, -15.0, 0.0, 0.5 * math.pi, 1.5, 0.25 * math.pi, [0.01] * 2 * n]
    )
    names = robot.coordinate_names()
    for i, name in enumerate(names):
        if name.startswith("eta") and "z_" in name:
            q0[i] = 0.01
    target = SpatialTarget(
        offset=(0.0, 10.0, 0.0), amplitude=(10.0, 10.0, 1.0), frequency=(math.pi / 10,) * 3,
        phase=(0.0, 0.0, 0.5 * math.pi),
        axis=(math.sin(0.5), 0.0, math.cos(0.5)), spin=3 * math.pi / 20,
    )  # fmt: skip
    settings = PoseSettings(prescribed=("wz", "th1d", "th2d"))
    # one sample first: the compiled loop is loaded (or compiled) outside the timing
    simulate(robot, PoseController(robot, settings, target), 1e-3, q0=q0, substeps=4)
    t = time.perf_counter()
    result = simulate(robot, PoseController(robot, settings, target), duration, q0=q0, substeps=4)
    wall = time.perf_counter() - t
    e, ed, k = result.logs["e"], result.logs["ed"], len(result.u)
    late = result.t[:k] >= 1.0
    rate = np.abs(ed[late]).max(axis=1) if late.any() else np.zeros(1)
    print(f"off the plane, {duration:g} s: {result.message}")
    if late.any():
        print(f"after 1 s: |e_p| <= {np.linalg.norm(e[late, :3], axis=1).max():.1e} m, "
              f"|e_att| <= {np.linalg.norm(e[late, 3:], axis=1).max():.1e} rad, "
              f"max |ed| from {rate.min():.2f} to {rate.max():.2f}")  # fmt: skip
    print(
        f"peak input {np.abs(result.u).max():.2e}; DAREs solved from scratch: "
        f"{int(result.logs['cold_start'].sum())} of {k}; {wall / k * 1e3:.2f} ms a sample"
    )


if __name__ == "__main__":
    main()
