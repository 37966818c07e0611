"""Moved to ``spacerobot.simulation.metrics``; this name is kept for existing code."""

from spacerobot.simulation.metrics import *  # noqa: F401,F403
from spacerobot.simulation.metrics import __all__  # noqa: F401
