"""The robot's model: parameters, shape functions and modal integrals, the generated kernels,
the constants (Model) and the checked facade (Robot), forward dynamics and small linear algebra.

Nothing here depends on the planner, the controllers or the simulator.

The package imports none of its modules: those that need no compiled code (chain,
description, parameters, modes) load without Numba. The facade is ``spacerobot.Robot``
(``spacerobot.model.robot``).
"""
