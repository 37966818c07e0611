"""Deprecated: a spatial robot's facade is ``spacerobot.Robot``, as a planar robot's is.

``SpatialRobot(description)`` still works, warns (FutureWarning) and returns
``spacerobot.Robot(description=description)``; its renamed methods (``end_effector``,
``jacobian``, ``jacobian_bias``, ``joint_positions``, ``n_inputs``) warn too
(``spacerobot.model.robot``).
"""

from __future__ import annotations

import warnings

from spacerobot.model.robot import Robot

__all__ = ["SpatialRobot"]


def SpatialRobot(description):  # noqa: N802 - the deprecated class name
    """Deprecated: ``spacerobot.Robot(description=description)``."""
    warnings.warn(
        "SpatialRobot is deprecated and will be removed: use spacerobot.Robot(description=...)",
        FutureWarning,
        stacklevel=2,
    )
    return Robot(description=description)
