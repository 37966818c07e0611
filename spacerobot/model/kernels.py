"""Typed handles on the generated kernels of one N.

Compiled runtime functions (forward dynamics, the simulation loop) take the
kernels they need as arguments of Numba's first-class function type. With
the explicit signatures below, one compiled runtime function serves every N
and is cached on disk (a dispatcher passed as a plain argument would make
Numba recompile it in every process).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from numba import types
from numba.core.errors import NumbaExperimentalFeatureWarning

from spacerobot import generated

__all__ = ["Kernels", "load", "VEC", "MAT"]

# Kernels passed as first-class functions are what this module is for.
warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning)

VEC = types.float64[::1]
MAT = types.float64[:, ::1]


def _fn(*args):
    return types.FunctionType(types.void(*args))


#: Signatures of the generated kernels (arguments then outputs, see generated/).
SIGNATURES = {
    "mass_matrix": _fn(VEC, VEC, MAT),
    "velocity_term": _fn(VEC, VEC, VEC, VEC),
    "coriolis_matrix": _fn(VEC, VEC, VEC, MAT),
    "stiffness_matrix": _fn(VEC, MAT),
    "input_matrix": _fn(VEC, MAT),
    "end_effector": _fn(VEC, VEC, VEC),
    "jacobian": _fn(VEC, VEC, MAT),
    "joint_positions": _fn(VEC, VEC, MAT),
    "tracking_kinematics": _fn(VEC, VEC, VEC, VEC, VEC, VEC, MAT, MAT, VEC),
    "planning_kinematics": _fn(VEC, VEC, VEC, VEC, MAT, VEC),
    "perturbation_mass": _fn(VEC, VEC, MAT, MAT),
    "perturbation_damping": _fn(VEC, VEC, VEC, MAT, MAT),
    "perturbation_stiffness": _fn(VEC, VEC, VEC, VEC, MAT),
    "disturbance": _fn(VEC, VEC, VEC, VEC, VEC),
    "partition_rigid": _fn(VEC, VEC, VEC, MAT, MAT),
    "partition_coupling": _fn(VEC, VEC, VEC, VEC, MAT, MAT, MAT, MAT, MAT),
    "partition_elastic": _fn(VEC, VEC, VEC, VEC, MAT, MAT, MAT),
    "elastic_disturbance": _fn(VEC, VEC, VEC, VEC, VEC),
}


@dataclass(frozen=True)
class Kernels:
    """The generated kernels for one number of modes.

    Attributes
    ----------
    module : module
        ``spacerobot.generated.n{N}``.
    n_modes, n : int
    constants : tuple of str
        Order of the constant vector p.
    """

    module: object
    n_modes: int
    n: int
    constants: tuple

    def __getattr__(self, name):
        if name in SIGNATURES:
            return getattr(self.module, name)
        raise AttributeError(name)


_CACHE = {}


def load(n_modes: int) -> Kernels:
    """The kernels for N = n_modes (one of ``generated.SHIPPED_MODES``)."""
    if n_modes not in _CACHE:
        m = generated.load(n_modes)
        _CACHE[n_modes] = Kernels(m, m.N_MODES, m.N_COORDINATES, m.CONSTANTS)
    return _CACHE[n_modes]
