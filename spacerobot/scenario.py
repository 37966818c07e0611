"""Moved to ``spacerobot.simulation.scenario``; this name is kept for existing code."""

from spacerobot.simulation.scenario import *  # noqa: F401,F403
from spacerobot.simulation.scenario import __all__  # noqa: F401
