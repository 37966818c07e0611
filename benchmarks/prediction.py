"""``python -m benchmarks.prediction [N]``: the bounded law's delay prediction, per sample.

One sample's prediction of ``BoundedLaw.predict`` (RK4, 4 steps of T / 4 = 0.25 ms under a
held input, docs/bounded.md §2) for the dissertation's robot with N modes per arm (default
5) from the Sec. 4.3 start with 500 N of base thrust: one compiled call
(``spacerobot.model.held.advance``, what the law calls for a planar robot) and the 16
calls of ``Robot.forward_dynamics`` from Python combined by numpy (what it calls for a
spatial robot, and called for every robot before). Checks that both give the same numbers
to the bit and prints the best of 5 rounds of 200 calls of each, in microseconds.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from benchmarks.timing import modes_from_command_line


def bench_prediction(n_modes=5, rounds=5, calls=200):
    """{"compiled_us": ..., "stage_by_stage_us": ...}: one sample's prediction."""
    from spacerobot import Robot
    from spacerobot.control.bounded import rk4_stage_by_stage
    from spacerobot.model import held

    robot = Robot(n_modes=n_modes)
    n = robot.n
    x0 = np.zeros(2 * n)
    x0[1], x0[3:6] = -15.0, (0.5 * math.pi, 1.5, 0.25 * math.pi)  # Sec. 4.3's start
    x0[6:n] = 0.01
    u = np.zeros(robot.nu)
    u[0] = 500.0
    h = 1e-3 / 4
    buffers = (np.zeros((4, 2 * n)), np.zeros(2 * n), np.zeros(n))

    def compiled(x):
        x = x.copy()
        held.advance(robot.held, x, u, h, 4, *buffers)
        return x

    def stage_by_stage(x):
        return rk4_stage_by_stage(robot, x, u, h, 4)

    if not np.array_equal(compiled(x0), stage_by_stage(x0)):
        raise AssertionError("held.advance and the stage-by-stage RK4 differ")
    out = {}
    for name, f in (("compiled_us", compiled), ("stage_by_stage_us", stage_by_stage)):
        best = math.inf
        for _ in range(rounds):
            t = time.perf_counter()
            for _ in range(calls):
                f(x0)
            best = min(best, (time.perf_counter() - t) / calls)
        out[name] = 1e6 * best
    return out


def main(argv=None):
    n = modes_from_command_line("python -m benchmarks.prediction", argv)
    row = bench_prediction(n)
    print(
        f"N = {n}: one sample's prediction {row['compiled_us']:.1f} us compiled, "
        f"{row['stage_by_stage_us']:.1f} us stage by stage from Python (the same numbers)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
