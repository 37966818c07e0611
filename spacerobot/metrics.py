"""Moved to ``spacerobot.simulation.metrics``; this name is kept so that existing code keeps working."""
from spacerobot.simulation.metrics import *  # noqa: F401,F403
from spacerobot.simulation.metrics import __all__  # noqa: F401
