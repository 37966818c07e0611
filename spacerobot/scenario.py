"""Moved to ``spacerobot.simulation.scenario``; this name is kept so that existing code keeps working."""
from spacerobot.simulation.scenario import *  # noqa: F401,F403
from spacerobot.simulation.scenario import __all__  # noqa: F401
