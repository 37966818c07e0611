"""A run prepared in one place: the scenario read once, its models built once.

:func:`prepare` checks a scenario against the run limits and builds the controller's
model of its robot and, under a ``[plant]`` mismatch, the simulated plant's
(``spacerobot.model.kinds.build_model``: once per description). The simulator, the
checks of ``spacerobot.simulation.limits`` and the run metrics take the :class:`Run`, so
nothing downstream builds a model or reads the scenario's robot again; the scenario's
sections size themselves from the model (its protocol: ``n_rigid``, ``nv``,
``tip_names()``, ``input_names()``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

from spacerobot.model.kinds import build_model
from spacerobot.simulation.limits import RunLimits, check_run
from spacerobot.simulation.scenario import Scenario

__all__ = ["Run", "prepare"]


@dataclass(frozen=True, eq=False)
class Run:
    """A scenario with its models.

    Attributes
    ----------
    scenario : Scenario
    model : Model
        The controller's model of ``scenario.robot``.
    plant : Model
        The simulated plant's: ``model`` itself unless ``[plant]`` sets a mismatch.
    """

    scenario: Scenario
    model: object = field(repr=False)
    plant: object = field(repr=False)

    @property
    def name(self):
        """The scenario's name."""
        return self.scenario.name

    @property
    def description(self):
        """The controller's robot (``scenario.robot``)."""
        return self.model.description

    @functools.cached_property
    def plant_robot(self):
        """The facade over the plant's model (its own buffers), for the run's metrics."""
        from spacerobot.model.robot import Robot

        return Robot(description=self.plant.description)


def prepare(scenario: Scenario, limits: RunLimits | None = None) -> Run:
    """The :class:`Run` of `scenario`, checked against `limits` (``check_run``).

    Raises
    ------
    ParameterError
        If the run would not fit the limits or overflows (``check_run``, which checks its
        memory, time and step from the description before it builds the model: a chain not
        built yet is not derived for a run refused anyway).
    """
    check_run(scenario, limits)
    model = build_model(scenario.robot)  # the one check_run built (build_model keeps it)
    if scenario.plant.matches:
        return Run(scenario, model, model)
    return Run(scenario, model, build_model(scenario.plant.plant_of(scenario.robot)))
