"""Moved to ``spacerobot.control.controller``; this name is kept for existing code."""

from spacerobot.control.controller import *  # noqa: F401,F403
from spacerobot.control.controller import __all__  # noqa: F401
