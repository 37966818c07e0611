"""Moved to ``spacerobot.control.riccati``; this name is kept so that existing code keeps working."""
from spacerobot.control.riccati import *  # noqa: F401,F403
from spacerobot.control.riccati import __all__  # noqa: F401
