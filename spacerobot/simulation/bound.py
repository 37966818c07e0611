"""The loop's kernels bound once: a compiled record of first-class functions.

The compiled loop (``spacerobot.simulation.loop``) calls six generated kernels
of one N and, when a run has one, a compiled law of one's own. It takes them as
Numba first-class functions, so one cached compilation serves every N. Passing
them from Python as a tuple of dispatchers costs about 50 us a function every
time a compiled function is entered (Numba converts each one), which made
``Simulator.advance(1)`` and the Python-law path cost 10-30 times the loop's
own time per sample. :func:`bind` converts them once, into a Numba StructRef
whose fields are the functions: entering the loop with it costs about 1 us.
"""

from __future__ import annotations

from numba import types
from numba.experimental import structref

from spacerobot.cache import entry, njit
from spacerobot.control.controller import LAW_SIGNATURE
from spacerobot.model.kernels import SIGNATURES, by_arguments
from spacerobot.model.record import Record, define

__all__ = [
    "LoopControl",
    "gain_type",
    "control_type",
    "loop_control_type",
    "bind_control",
    "LOOP_KERNELS",
    "LoopKernels",
    "LOOP_KERNELS_TYPE",
    "bind",
    "HeldWorkspace",
    "held_type",
    "hold",
]

#: Kernels the loop calls, the fields of a LoopKernels before ``law``.
LOOP_KERNELS = (
    "mass_matrix",
    "velocity_term",
    "tracking_kinematics",
    "partition_rigid",
    "partition_coupling",
    "partition_elastic",
)


class LoopKernelsType(Record):
    """Numba type of :class:`LoopKernels`."""


class LoopKernels(structref.StructRefProxy):
    """The kernels of one N and a law, as compiled code holds them (build it with :func:`bind`)."""


define(LoopKernels, LoopKernelsType, [*LOOP_KERNELS, "law"])

#: The one Numba type of every LoopKernels (every N, every law).
LOOP_KERNELS_TYPE = LoopKernelsType(
    [(name, SIGNATURES[name]) for name in LOOP_KERNELS] + [("law", LAW_SIGNATURE)]
)


@entry(LOOP_KERNELS_TYPE(*(SIGNATURES[name] for name in LOOP_KERNELS), LAW_SIGNATURE))
def _new(mass_matrix, velocity_term, tracking_kinematics, partition_rigid, coupling, elastic, law):
    k = structref.new(LOOP_KERNELS_TYPE)
    k.mass_matrix = mass_matrix
    k.velocity_term = velocity_term
    k.tracking_kinematics = tracking_kinematics
    k.partition_rigid = partition_rigid
    k.partition_coupling = coupling
    k.partition_elastic = elastic
    k.law = law
    return k


def bind(kernels, law, plant=None):
    """The LoopKernels of `kernels` (a ``spacerobot.model.kernels.Kernels``) and a compiled law.

    Parameters
    ----------
    kernels : Kernels
        The generated kernels of one N.
    law : numba dispatcher
        A law ``law(t, meas, params, Q)`` compiled with
        ``controller.LAW_SIGNATURE`` (``controller.no_law`` when the run has none).
    plant : Kernels, optional
        The simulated plant's, when its equations differ from the model's (a plant with
        the stiffening): its ``mass_matrix`` and ``velocity_term`` integrate the plant,
        the only use the loop has for them.
    """
    plant = kernels if plant is None else plant
    chosen = {name: getattr(kernels, name) for name in LOOP_KERNELS}
    chosen["mass_matrix"], chosen["velocity_term"] = plant.mass_matrix, plant.velocity_term
    return _new(*(by_arguments(name, chosen[name]) for name in LOOP_KERNELS), law)


class HeldWorkspaceType(Record):
    """Numba type of :class:`HeldWorkspace`."""


class HeldWorkspace(structref.StructRefProxy):
    """A LoopWorkspace as compiled code holds it (build it with :func:`hold`).

    A LoopWorkspace is a tree of NamedTuples of about two hundred arrays;
    Numba unboxes every array each time a compiled function is entered with
    it, about 40 us in all. Held once, it is entered as one pointer. The
    arrays are the workspace's own: what the loop writes, Python reads in
    ``w`` and the other way round.
    """


define(HeldWorkspace, HeldWorkspaceType, ["w"])


def held_type(workspace_type):
    """The Numba type of a HeldWorkspace of a LoopWorkspace of Numba type `workspace_type`."""
    return HeldWorkspaceType([("w", workspace_type)])


@njit(cache=True)
def hold(w):
    """The HeldWorkspace of LoopWorkspace `w` (its arrays shared, not copied)."""
    return HeldWorkspace(w)


# The controller of one sample, reached through a function pointer: the loop's entry and the
# controller are then compiled (and their callees linked and optimised) as two libraries, not
# one inside the other, and can be compiled in two processes (simulation.warmup).


class LoopControlType(Record):
    """Numba type of :class:`LoopControl`."""


class LoopControl(structref.StructRefProxy):
    """The loop's controller as compiled code holds it (build it with :func:`bind_control`)."""


define(LoopControl, LoopControlType, ["control", "gain"])


def gain_type(held):
    """``gain(h) -> status`` as a first-class function type, for the HeldWorkspace type
    `held`: the controller's gain update of one sample (the system matrices, their
    discretisation and the DARE), reached from the controller through its own pointer, so
    that the two are compiled as two libraries, in two processes."""
    return types.FunctionType(types.int64(held))


def control_type(held):
    """``control(kern, h, gain, t, x, update_gain, first) -> status`` as a first-class
    function type, for the HeldWorkspace type `held` (`gain` of :func:`gain_type`)."""
    sig = types.int64(
        LOOP_KERNELS_TYPE,
        held,
        gain_type(held),
        types.float64,
        types.float64[::1],
        types.boolean,
        types.boolean,
    )
    return types.FunctionType(sig)


def loop_control_type(held):
    """The Numba type of a LoopControl for the HeldWorkspace type `held`."""
    return LoopControlType([("control", control_type(held)), ("gain", gain_type(held))])


_CONTROL = {}  # the LoopControl type and its compiled constructor, made on first use


def _new_control(f, g):
    c = structref.new(_LOOP_CONTROL_TYPE)
    c.control = f
    c.gain = g
    return c


def bind_control(control, gain, held):
    """The LoopControl of the compiled `control` and `gain` (dispatchers of
    :func:`control_type`'s and :func:`gain_type`'s signatures) for the HeldWorkspace type
    `held` (one type for every run)."""
    global _LOOP_CONTROL_TYPE
    if "new" not in _CONTROL:
        _LOOP_CONTROL_TYPE = loop_control_type(held)  # the constructor's global
        sig = _LOOP_CONTROL_TYPE(control_type(held), gain_type(held))
        _CONTROL["new"] = njit(sig, cache=True)(_new_control)
    return _CONTROL["new"](control, gain)


_LOOP_CONTROL_TYPE = None
