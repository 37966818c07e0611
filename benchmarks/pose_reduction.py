"""``python -m benchmarks.pose_reduction [--duration S] [--law L]``: the spatial Chapter 4
scheme against the planar one in the plane (docs/spatial_control.md §6).

Runs Sec. 4.3 case 1 at N = 3 on the planar robot and on the spatial dissertation robot (3
bending modes per plane) with the same law, and prints the largest in-plane difference of
the errors, the first sample at which it passes 1e-12, 1e-10 and 1e-8, the largest
out-of-plane error, and the wall time of each run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks.pose_reduction")
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--law", choices=("original", "modified"), default="modified")
    args = parser.parse_args(argv)
    from spacerobot import Robot
    from spacerobot.control.pose import PoseController, from_planar_scenario
    from spacerobot.simulation import load_scenario, simulate
    from spacerobot.simulation.spatial import simulate as simulate_spatial

    sc = load_scenario("unknown-case1").override("robot.n_modes", 3)
    sc = sc.override("tracking.law", args.law).override("simulation.duration", args.duration)
    t = time.perf_counter()
    planar = simulate(sc)
    t_planar = time.perf_counter() - t
    robot = Robot(description="spatial-dissertation")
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
    print(f"case 1, N = 3, {args.law} law, {args.duration:g} s: planar {planar.message}; "
          f"spatial {spatial.message}")  # fmt: skip
    print(f"largest in-plane difference of the errors: {d.max():.2e}")
    for threshold in (1e-12, 1e-10, 1e-8):
        over = np.flatnonzero(d > threshold)
        print(f"  first sample above {threshold:g}: "
              + (f"{over[0]} (t = {over[0] * 1e-3:.3f} s)" if over.size else "none"))  # fmt: skip
    print(f"largest out-of-plane error: {np.abs(e[:k, 2:5]).max():.1e}")
    print(f"wall time: planar {t_planar:.1f} s, spatial {t_spatial:.1f} s "
          f"({t_spatial / k * 1e3:.2f} ms a sample)")  # fmt: skip


if __name__ == "__main__":
    main()
