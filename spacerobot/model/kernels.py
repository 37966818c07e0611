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

from spacerobot import cache, generated
from spacerobot.model import build
from spacerobot.model.chain import Chain

__all__ = ["Kernels", "by_arguments", "load", "load_chain", "VEC", "MAT"]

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


def by_arguments(name, kernel):
    """`kernel`, the dispatcher of the generated kernel `name`, compiled (or loaded from the
    cache) under its argument types alone; returns `kernel`.

    That is the key under which a call from Python finds a kernel in Numba's cache. A
    first-class function's signature carries the return type too, and Numba's cache keys
    the two apart, so a kernel first compiled for a pointer is compiled again for Python
    (3-4 s for M at N = 5). Compiled under its arguments first, the kernel serves both:
    a first-class function takes the compiled overload of those arguments when there is
    one. Whatever binds kernels as first-class functions passes them through this.
    """
    kernel.compile(SIGNATURES[name].signature.args)
    return kernel


@dataclass(frozen=True)
class Kernels:
    """The generated kernels of one chain.

    Attributes
    ----------
    module : module
        ``spacerobot.generated.n{N}`` for the dissertation's robot, else a
        package built into the cache (``spacerobot.model.build``).
    n_modes : int or None
        N modes per arm of the dissertation's robot; None for another chain.
    n : int
    constants : tuple of str
        Order of the constant vector p.
    chain : Chain
        The structure (``spacerobot.model.chain``).
    """

    module: object
    n_modes: int | None
    n: int
    constants: tuple
    chain: Chain

    @property
    def n_rigid(self):
        return self.chain.n_rigid

    def compile_for_python(self, *names):
        """Compile (or load) the kernels `names` for the calls Python makes of them
        (:func:`by_arguments`)."""
        for name in names:
            by_arguments(name, getattr(self, name))

    def __getattr__(self, name):
        if name not in SIGNATURES:
            raise AttributeError(name)
        try:
            return getattr(self.module, name)
        except AttributeError:  # a later module of a built chain (spacerobot.model.build)
            return build.later_kernel(self.chain, self.module, name)


_CACHE = {}


def load(n_modes: int) -> Kernels:
    """The dissertation's kernels for N = n_modes (one of ``generated.SHIPPED_MODES``)."""
    if n_modes not in generated.SHIPPED_MODES:
        generated.load(n_modes)  # raises, naming the shipped N
    return load_chain(Chain.dissertation(n_modes))


def load_chain(chain: Chain) -> Kernels:
    """The kernels of any chain, building them into the user's cache on first use."""
    if chain not in _CACHE:
        cache.configure_numba()  # before the kernels' modules decorate their functions
        m = build.chain_module(chain)
        _CACHE[chain] = Kernels(m, m.N_MODES, m.N_COORDINATES, m.CONSTANTS, Chain.from_key(m.CHAIN))
    return _CACHE[chain]
