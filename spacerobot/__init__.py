"""spacerobot: a planar space robot with a rigid base, two flexible arms and a
rigid end-effector, tracking and docking with a moving target.

The equations of motion are derived symbolically (``derive/``) and shipped
as compiled kernels (``spacerobot.generated``); this package is the runtime
over them. Start with :class:`Robot`::

    import spacerobot
    robot = spacerobot.Robot()          # dissertation defaults, N = 5
    M = robot.mass_matrix(q)
"""

from spacerobot import lazy
from spacerobot.version import __version__

__all__ = [
    "Robot",
    "Model",
    "Workspace",
    "Parameters",
    "load_description",
    "build_model",
    "__version__",
]

# The model and its compiled kernels load on first use of these names: ``import spacerobot``
# stays quick and changes nothing in the process (Numba's cache is set where code compiles).
__getattr__ = lazy.exports(
    __name__,
    {
        "Robot": "spacerobot.model.robot",
        "Model": "spacerobot.model.robot",
        "Workspace": "spacerobot.model.robot",
        "Parameters": "spacerobot.model.parameters",
        "load_description": "spacerobot.model.kinds",
        "build_model": "spacerobot.model.kinds",
    },
)
