"""The robot's model: parameters, shape functions and modal integrals, the generated kernels,
the constants (Model) and the checked facade (Robot), forward dynamics and small linear algebra.

Nothing here depends on the planner, the controllers or the simulator.
"""

from spacerobot.model.parameters import Parameters
from spacerobot.model.robot import Model, Robot, Workspace

__all__ = ["Parameters", "Model", "Robot", "Workspace"]
