"""The bounded docking law of a scenario (``[tracking] law = "bounded"``, docs/bounded.md):
its checks, its plan and the law that tracks it."""

from __future__ import annotations

import functools
import math

import numpy as np

from spacerobot.control.bounded import BoundedLaw, BoundedWeights
from spacerobot.errors import ScenarioError, SolverError
from spacerobot.model.robot import Robot
from spacerobot.planning.approach import plan_approach

__all__ = ["bounded_law", "check"]


def check(scenario):
    """ScenarioError if the bounded law cannot run `scenario`, from its numbers alone (builds
    and compiles nothing, so that a command refuses it before any work): a limit not
    finite, a continuous run, or ``bounded.t_dock`` not within the run. Nothing for a
    scenario of another law (a known scenario, a spatial one)."""
    sc = scenario
    if getattr(getattr(sc, "tracking", None), "law", None) != "bounded":
        return
    for key in ("force", "torque", "piezo"):
        value = getattr(sc.limits, key)
        if not math.isfinite(value):
            raise ScenarioError(
                f"limits.{key} = {value!r}: the bounded law plans within its limits, "
                "expected a finite limit in [limits]"
            )
    if sc.simulation.continuous:
        raise ScenarioError(
            "tracking.law = 'bounded': a Python law runs in discrete time only, expected "
            "simulation.continuous = false"
        )
    if sc.bounded.t_dock >= sc.simulation.duration:
        raise ScenarioError(
            f"bounded.t_dock = {sc.bounded.t_dock!r}: expected less than "
            f"simulation.duration = {sc.simulation.duration!r}"
        )


def bounded_law(scenario):
    """The bounded law of a scenario with ``tracking.law = "bounded"``: its approach planned
    (``bounded.t_dock`` over the whole duration, ``bounded.plan_step``) within
    ``[limits]`` on the scenario's robot, the delay of ``[faults]`` predicted over when
    ``bounded.predict`` is true, the position weights and the arms' reference rates from
    ``[bounded]``.

    Raises
    ------
    ScenarioError
        If a limit is not finite, the run is continuous, or t_dock is not within the run
        (:func:`check`).
    SolverError
        If IPOPT finds no plan (its status named).
    """
    sc = scenario
    check(sc)
    robot = Robot(description=sc.robot)
    limits = sc.limits.vector(sc.robot)
    tr, nr = sc.bounded, robot.n_rigid
    plan = _plan(
        sc.robot, tuple(sc.initial.q_r), tuple(sc.initial.qd_r), sc.target, tr.t_dock,
        sc.simulation.duration, tr.plan_step, tuple(limits[:nr]), tr.plan_share,
    )  # fmt: skip
    if not plan.success:
        raise SolverError(
            f"the approach plan failed: IPOPT {plan.message} after {plan.iterations} "
            f"iterations (bounded.t_dock = {tr.t_dock}, simulation.duration = "
            f"{sc.simulation.duration})"
        )
    delay = sc.faults.delay if tr.predict else 0
    weights = BoundedWeights(position=tr.position, docked_position=tr.docked_position)
    return BoundedLaw(
        robot, plan, sc.target.evaluate, limits, sc.simulation.period, weights=weights,
        delay=delay, quasi_static_rate=tr.quasi_static_rate,
    )  # fmt: skip


@functools.lru_cache(maxsize=8)
def _plan(description, q0, v0, target, t_dock, horizon, step, limits, share):
    """The approach plan of these inputs, solved once per process: the runs of a sweep over
    the plant, the noise or the delay share their model's plan (its arrays read-only)."""
    plan = plan_approach(
        Robot(description=description), q0, v0, target.evaluate, t_dock=t_dock,
        horizon=horizon, step=step, limits=np.array(limits), bound=share,
    )  # fmt: skip
    for name in ("t", "q", "v", "a", "F"):
        getattr(plan, name).flags.writeable = False
    return plan
