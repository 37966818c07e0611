"""The shipped spatial examples (docs/spatial.md §6): a robot, a start and a pose to hold.

Each example starts its robot at rest in a pose with its flexible links deflected in both
planes (as after a capture or a slew), and `joint_pd` takes the joints to a pose a little
away and holds it, the piezo actuators damping the booms. The base floats free: it turns
and drifts as the arm moves, in three dimensions.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError

# the robot and the simulator (Numba's) are imported where an example is built or run, so
# that the examples' names (a command's --help) load neither

__all__ = [
    "SpatialExample",
    "EXAMPLES",
    "run_example",
    "check_example",
    "substeps_for",
    "OMEGA_H",
    "SAMPLE_PERIOD",
]


@dataclass(frozen=True)
class SpatialExample:
    """A spatial robot, where it starts and the pose its joint-space PD holds.

    Attributes
    ----------
    robot : str
        A shipped spatial description.
    start, pose : tuple of float
        The joint angles at t = 0 and the pose to hold [rad].
    tip_deflection : float
        Each flexible link starts bent: its first mode in each plane is set so that its tip
        is this far off its axis, along y and along z [m].
    duration : float
        [s]
    bandwidth, damping : float
        `joint_pd_params`: the joints' closed-loop frequency [rad/s] and damping ratio.
    piezo : float
        The piezo rate-feedback gain [N m s].
    """

    robot: str
    start: tuple
    pose: tuple
    tip_deflection: float
    duration: float
    bandwidth: float = 0.5
    damping: float = 1.0
    piezo: float = 0.0
    about: str = ""

    def initial_state(self, robot):
        q = robot.zero_configuration()
        L = robot.model.n_links
        q[7 : 7 + L] = self.start
        A = robot.model.arrays
        for i, lk in enumerate(robot.description.links, start=1):
            if not lk.flexible:
                continue
            k0 = A.start[i]
            for axis, plane in ((1, lk.bending_y), (2, lk.bending_z)):
                if plane:  # the plane's first mode, scaled to the wanted tip deflection
                    q[7 + L + k0] = self.tip_deflection / A.tip_deflection[k0, axis]
                    k0 += plane.modes
        return q, np.zeros(robot.nv)

    def params(self, robot, piezo=None):
        from spacerobot.simulation.spatial import joint_pd_params

        return joint_pd_params(
            robot, self.pose, self.bandwidth, self.damping, self.piezo if piezo is None else piezo
        )


#: The shipped examples by name.
EXAMPLES = {
    "spatial-dissertation": SpatialExample(
        robot="spatial-dissertation",
        start=(0.6, -1.2, 0.6),
        pose=(0.9, -1.5, 0.8),
        tip_deflection=0.5,
        duration=20.0,
        bandwidth=0.3,
        piezo=200.0,
        about="the dissertation's robot made spatial: arms bent 0.5 m in and out of the "
        "plane, joints taken 0.2-0.3 rad and held",
    ),
    "seven-joint-booms": SpatialExample(
        robot="seven-joint-booms",
        start=(0.0, 0.3, -0.6, 1.2, -0.6, 0.2, 0.0),
        pose=(0.2, 0.4, -0.8, 1.4, -0.5, 0.0, 0.1),
        tip_deflection=0.05,
        duration=20.0,
        bandwidth=0.3,
        piezo=300.0,
        about="a seven-joint arm with two flexible booms on a free-flying base: booms bent "
        "5 cm in both planes, joints taken up to 0.2 rad and held",
    ),
}


def _example(name):
    if name not in EXAMPLES:
        raise ParameterError(
            f"example {name!r}: expected one of {', '.join(repr(k) for k in EXAMPLES)}"
        )
    return EXAMPLES[name]


#: The examples' sample period [s] (``simulate``'s default).
SAMPLE_PERIOD = 1e-3


def check_example(name, duration=None, limits=None, names=("duration", "dt")):
    """Refuse a run of example `name` beyond `limits` before it starts; its estimated
    seconds (``spacerobot.simulation.limits.check_spatial_run``).

    The memory of its logs is checked from the description, before anything is built; the
    time once the robot is (its RK4 steps a sample follow its fastest free mode,
    `substeps_for`). `names` name the duration and the sample period in the messages.

    Raises
    ------
    ParameterError
    """
    from spacerobot.model.robot import Robot
    from spacerobot.model.spatial.description import load_spatial
    from spacerobot.simulation.limits import check_spatial_run

    ex = _example(name)
    duration = ex.duration if duration is None else duration
    check_spatial_run(load_spatial(ex.robot), duration, SAMPLE_PERIOD, 1, limits, names)
    robot = Robot(description=ex.robot)
    steps = substeps_for(robot, ex.initial_state(robot)[0], SAMPLE_PERIOD)
    _, seconds = check_spatial_run(robot.description, duration, SAMPLE_PERIOD, steps, limits, names)
    return seconds


def run_example(name, duration=None, piezo=None, robot=None, progress=None, limits=None):
    """Run example `name` (`EXAMPLES`); returns (robot, SpatialResult).

    `progress(done, total)` is called between chunks of samples; `limits` (``RunLimits``)
    bound the run's memory and time (``simulation.spatial.simulate``).
    """
    from spacerobot.model.robot import Robot
    from spacerobot.simulation.spatial import joint_pd, simulate

    ex = _example(name)
    if duration is not None:
        ex = dataclasses.replace(ex, duration=float(duration))
    robot = robot or Robot(description=ex.robot)
    q0, v0 = ex.initial_state(robot)
    steps = substeps_for(robot, q0)
    result = simulate(
        robot, joint_pd, ex.duration, ex.params(robot, piezo), q0=q0, v0=v0, substeps=steps,
        progress=progress, limits=limits,
    )  # fmt: skip
    return robot, result


#: RK4 steps resolve the fastest free motion with omega h at most this (docs/spatial.md §6).
OMEGA_H = 0.5


def substeps_for(robot, q, dt=1e-3):
    """RK4 steps per sample of `dt` so that the highest free frequency w has w h <= OMEGA_H."""
    w = float(robot.natural_frequencies(q, locked=False).max(initial=0.0))
    return max(1, math.ceil(w * dt / OMEGA_H))
