"""A control law of one's own, for a planar or a spatial robot: one type for both.

A law is a function ``law(t, meas, params, out)`` called once per sample (held over the
period) that writes ``out`` from

- ``t``: the sample time [s];
- ``meas``: what the robot's loop measures (a planar run: the Sec. 4.1.2 layout of
  ``spacerobot.control.controller.measurement_layout``; a spatial run: the state
  ``[q; v]``);
- ``params``: the law's float vector (:attr:`Law.params`).

What ``out`` is, :attr:`Law.writes` says:

- ``"u"`` (the default): the robot's inputs, named by ``Robot.input_names()``: for a
  planar robot the real forces F (base thrusts and torque, joint torques, piezo moments;
  the loop applies Q = G F, Eq. (2.80)); for a spatial robot the base force and torque,
  the joint torques and the piezo moments;
- ``"Q"``: the generalized forces Q (a planar robot only; the loop's real forces are then
  F = G^-1 Q).

A law compiled with ``numba.njit`` (:data:`LAW_SIGNATURE`) runs inside the compiled loop;
a plain Python function is called from Python once a sample (slower).

Example
-------
>>> import numpy as np
>>> from spacerobot.control.law import Law
>>> from spacerobot.control.controller import station_keeping
>>> law = Law(station_keeping, np.r_[2e3, 4e3, 50.0, np.zeros(6)], writes="Q")
>>> law.writes, law.params.size
('Q', 9)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from numba import types
from numba.core.registry import CPUDispatcher

from spacerobot.cache import njit
from spacerobot.errors import ParameterError

__all__ = ["Law", "LAW_SIGNATURE", "WRITES", "as_law", "is_compiled", "no_law"]

_VEC = types.float64[::1]
#: Numba type of a compiled law: law(t, meas, params, out) -> None.
LAW_SIGNATURE = types.FunctionType(types.void(types.float64, _VEC, _VEC, _VEC))

#: What a law may write: the inputs u, or (planar) the generalized forces Q.
WRITES = ("u", "Q")


def is_compiled(function):
    """True for a Numba-compiled function (it runs inside the compiled loop)."""
    return isinstance(function, CPUDispatcher)


@njit(cache=True)
def no_law(t, meas, params, out):
    """Placeholder when the scenario's own laws are used (never called)."""
    for i in range(out.shape[0]):
        out[i] = 0.0


@dataclass(frozen=True, eq=False)
class Law:
    """A control law of one's own: its function, its parameters and what it writes.

    Parameters
    ----------
    function : callable
        ``function(t, meas, params, out)`` (module docstring), compiled with
        ``numba.njit`` or plain Python.
    params : array_like, optional
        The float vector handed to it as ``params`` (finite).
    writes : {"u", "Q"}
        ``out`` is the robot's inputs u (the default), or (planar) its generalized forces Q.

    Raises
    ------
    ParameterError
        If `function` is not callable, `params` not a finite vector, `writes` unknown.
    """

    function: object
    params: np.ndarray = field(default_factory=lambda: np.zeros(0))
    writes: str = "u"

    def __post_init__(self):
        if not callable(self.function):
            raise ParameterError(
                f"law = {self.function!r}: expected a function law(t, meas, params, out)"
            )
        if self.writes not in WRITES:
            raise ParameterError(f"writes = {self.writes!r}: expected one of {WRITES}")
        try:
            params = np.ascontiguousarray(self.params, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ParameterError(
                f"params = {self.params!r}: expected a vector of numbers"
            ) from None
        if not np.all(np.isfinite(params)):
            raise ParameterError(f"params = {params!r}: expected finite numbers")
        object.__setattr__(self, "params", params)

    @property
    def compiled(self):
        """True when the function is compiled (it runs inside the compiled loop)."""
        return is_compiled(self.function)


def as_law(law, params=None, *, spatial):
    """The :class:`Law` a simulator was handed, or None for no law.

    A :class:`Law` is taken as it is (`params` must then be None). A bare function writes
    the inputs u of a spatial robot; of a planar robot, the generalized forces Q as it
    always has, with a FutureWarning: a later version will read a bare function as
    writing u, as for a spatial robot.

    Raises
    ------
    ParameterError
        If `law` is neither, `params` is given beside a Law, or a spatial Law writes Q.
    """
    if law is None:
        if params is not None:
            raise ParameterError("law_params given without a law: expected a law beside them")
        return None
    if isinstance(law, Law):
        if params is not None:
            raise ParameterError(
                "law_params given beside a Law: expected the parameters in Law(function, params)"
            )
    elif callable(law):
        if spatial:
            law = Law(law, () if params is None else params, "u")
        else:
            warnings.warn(
                "a bare function as law writes the generalized forces Q of a planar robot; a "
                "later version will read it as writing the inputs u (the real forces F), as "
                "for a spatial robot: pass Law(function, params, writes='Q') to keep Q, or "
                "writes='u' to write F",
                FutureWarning,
                stacklevel=3,
            )
            law = Law(law, () if params is None else params, "Q")
    else:
        raise ParameterError(
            f"law = {law!r}: expected a Law or a function law(t, meas, params, out)"
        )
    if spatial and law.writes != "u":
        raise ParameterError(
            f"writes = {law.writes!r}: a spatial robot's law writes its inputs u (writes='u')"
        )
    return law
