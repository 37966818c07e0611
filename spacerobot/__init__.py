"""spacerobot: a planar space robot with a rigid base, two flexible arms and a
rigid end-effector, tracking and docking with a moving target.

The equations of motion are derived symbolically (``derive/``) and shipped
as compiled kernels (``spacerobot.generated``); this package is the runtime
over them. Start with :class:`Robot`::

    import spacerobot
    robot = spacerobot.Robot()          # dissertation defaults, N = 5
    M = robot.mass_matrix(q)
"""

from spacerobot import cache as _cache

_cache.configure_numba()

from spacerobot.model.parameters import Parameters  # noqa: E402
from spacerobot.model.robot import Model, Robot, Workspace  # noqa: E402
from spacerobot.version import __version__  # noqa: E402

__all__ = ["Robot", "Model", "Workspace", "Parameters", "__version__"]
