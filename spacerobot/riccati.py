"""Moved to ``spacerobot.control.riccati``; this name is kept for existing code."""

from spacerobot.control.riccati import *  # noqa: F401,F403
from spacerobot.control.riccati import __all__  # noqa: F401
