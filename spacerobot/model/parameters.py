"""Physical parameters of the planar flexible space robot.

The robot is a rigid base (body 0), two uniform flexible arms (bodies 1 and
2, Euler-Bernoulli beams) and a rigid end-effector (body 3); see docs/model.md
sections 1-4. The defaults are the example of Sec. 3.4 (also used in
Sec. 4.3), as read in docs/model.md §6.

Parameters are data: they can be read from a TOML file, either as the
top-level table or as a ``[robot]`` table of a scenario file::

    [robot]
    m1 = 120.0
    EI1 = 2.0e4
    n_modes = 3
    actuators1 = [2.0, 5.0, 10.0]

Keys left out keep their defaults. Units are SI throughout (kg, m, N m^2).
"""

import dataclasses
import numbers
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError, ScenarioError, check_finite, check_positive
from spacerobot.model.chain import MAX_MODES
from spacerobot.model.modes import default_actuators
from spacerobot.model.tables import abscissae, check_inertia, read_toml

__all__ = ["Parameters", "MAX_MODES", "check_n_modes"]


_POSITIVE_FIELDS = ("m0", "m1", "m2", "m3", "L0", "L1", "L2", "L3", "I0", "I3", "EI1", "EI2")
_FINITE_FIELDS = ("S0x", "S0y", "S3")
_ACTUATOR_FIELDS = ("actuators1", "actuators2")


def check_n_modes(value, name="n_modes"):
    """`value` as an int if it is a number of modes, 1..MAX_MODES, else ParameterError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(
            f"{name} = {value!r}: expected an int in 1..{MAX_MODES}, got {type(value).__name__}"
        )
    if not 1 <= value <= MAX_MODES:
        raise ParameterError(f"{name} = {value!r}: expected an int in 1..{MAX_MODES}")
    return int(value)


@dataclass(frozen=True)
class Parameters:
    """Masses, lengths, inertias and stiffnesses of the robot (Sec. 3.4).

    All numbers are stored as floats (ints are accepted and converted),
    actuator abscissae as tuples of floats. Construction validates every
    field and raises `ParameterError` naming the field, the value and what
    was expected.

    Attributes
    ----------
    m0, m1, m2, m3 : float
        Masses of the base, arm 1, arm 2 and the end-effector [kg].
    L0 : float
        Base offset: joint 1 sits at ``R + C0^T [0, L0]`` [m].
    L1, L2 : float
        Arm lengths [m].
    L3 : float
        Distance from joint 3 to the end-effector tip (output point) [m].
    S0x, S0y : float
        First moment of the base about its origin o0, in base axes [kg m].
    I0 : float
        Moment of inertia of the base about o0 [kg m^2].
    I3 : float
        Moment of inertia of the end-effector about joint 3 [kg m^2].
    S3 : float
        First moment of the end-effector about joint 3, along its x axis [kg m].
    EI1, EI2 : float
        Bending stiffnesses of the arms [N m^2].
    n_modes : int
        Number N of quasi-comparison functions per arm, Eq. (2.11); 1..8.
    actuators1, actuators2 : tuple of float or None
        Abscissae of the m = N piezoelectric actuators on each arm, each in
        ``(0, L_i]`` and distinct (Eq. 2.16). ``None`` means the project
        default ``x_ij = j L_i / m``, j = 1..m (docs/model.md §4).

    Notes
    -----
    Two defaults are kept as read although they do not fit the other
    values: I3 = 333.333 kg m^2 is far from the ``m3 L3^2 / 3 = 2.67`` of
    the uniform payload assumed for S3, and I0 = 83.333 equals
    ``m0 L0^2 / 3`` (a rod about its end) while S0 = 0 puts o0 at the
    base's mass centre.

    With the default actuator layout and ``n_modes = 2`` the input matrix
    G_i of Eq. (A.6) is singular: both actuators (at L/2 and L) sit where
    the symmetric clamped-clamped phi_2 has zero slope. Give `actuators1`,
    `actuators2` explicitly in that case.

    Examples
    --------
    >>> p = Parameters()
    >>> p.m1, p.n_modes
    (100.0, 5)
    >>> p.replace(n_modes=3).actuator_positions(1)
    array([ 3.33333333,  6.66666667, 10.        ])
    """

    # The parameter list of Sec. 3.4 as read in docs/model.md §6; "clear"
    # means the scan shows the value legibly.
    m0: float = 40.0  # Sec. 3.4; docs/model.md §6, clear
    m1: float = 100.0  # Sec. 3.4; docs/model.md §6, clear
    m2: float = 100.0  # Sec. 3.4; docs/model.md §6, clear
    m3: float = 2.0  # Sec. 3.4; docs/model.md §6, clear
    L0: float = 2.5  # Sec. 3.4; docs/model.md §6, clear
    L1: float = 10.0  # Sec. 3.4; docs/model.md §6, clear
    L2: float = 10.0  # Sec. 3.4; docs/model.md §6, clear
    L3: float = 2.0  # Sec. 3.4; docs/model.md §6, clear
    S0x: float = 0.0  # Sec. 3.4; docs/model.md §6, clear (o0 is the base's mass centre)
    S0y: float = 0.0  # Sec. 3.4; docs/model.md §6, clear
    I0: float = 83.333  # scan shows "J, = 83.333"; docs/model.md §6
    I3: float = 333.333  # scan shows "I, = 333.333", taken as the end-effector's; docs/model.md §6
    S3: float = 2.0  # not in the scan: uniform payload, m3 L3 / 2; docs/model.md §6
    EI1: float = 1.0e4  # scan shows "10*", read as 10^4; docs/model.md §6
    EI2: float = 1.0e4  # scan shows "10*", read as 10^4; docs/model.md §6
    n_modes: int = 5  # Sec. 3.4, "five quasi-comparison functions"; docs/model.md §6, clear
    actuators1: tuple[float, ...] | None = None  # not in the scan; docs/model.md §4 default
    actuators2: tuple[float, ...] | None = None  # not in the scan; docs/model.md §4 default

    def __post_init__(self):
        for name in _POSITIVE_FIELDS:
            self._set(name, check_positive(getattr(self, name), name))
        for name in _FINITE_FIELDS:
            self._set(name, check_finite(getattr(self, name), name))
        self._set("n_modes", check_n_modes(self.n_modes))
        for arm, name in enumerate(_ACTUATOR_FIELDS, start=1):
            length = self.L1 if arm == 1 else self.L2
            self._set(name, _check_actuators(getattr(self, name), name, self.n_modes, length, arm))
        # products, not powers: a huge first moment gives an infinite bound, not OverflowError
        check_inertia(
            "I0",
            self.I0,
            (self.S0x * self.S0x + self.S0y * self.S0y) / self.m0,
            "(S0x^2 + S0y^2) / m0",
        )
        check_inertia("I3", self.I3, self.S3 * self.S3 / self.m3, "S3^2 / m3")

    def _set(self, name, value):
        # The dataclass is frozen; normalised values are stored during __post_init__ only.
        object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ queries

    def actuator_positions(self, arm):
        """Abscissae of the actuators on one arm (Eq. 2.16, docs/model.md §4).

        Parameters
        ----------
        arm : {1, 2}
            The arm.

        Returns
        -------
        numpy.ndarray, shape (n_modes,)
            A new array of abscissae [m]; the default ``j L_i / m``,
            j = 1..m, when the field is ``None``.
        """
        arm = _check_arm(arm)
        given = self.actuators1 if arm == 1 else self.actuators2
        if given is not None:
            return np.array(given, dtype=np.float64)
        return default_actuators(self.n_modes, self.L1 if arm == 1 else self.L2)

    # ---------------------------------------------------------------- changes

    def replace(self, **changes):
        """Return a copy with some fields changed, validated like the constructor.

        Raises
        ------
        ParameterError
            If a name is not a field (the message lists the valid names) or
            a new value is invalid.
        """
        unknown = sorted(set(changes) - set(_field_names()))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}: valid names are {', '.join(_field_names())}"
            )
        return dataclasses.replace(self, **changes)

    # --------------------------------------------------------- dict and TOML

    def to_dict(self):
        """Return the fields as a plain dict (actuators as tuples or None)."""
        return {name: getattr(self, name) for name in _field_names()}

    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """Build parameters from a mapping; missing keys keep their defaults.

        Parameters
        ----------
        d : mapping
            Field names to values. Numbers must be int or float (bool is
            rejected), `n_modes` an int, actuators a sequence of numbers.
        source : str
            Where `d` came from (a file name), used in error messages.

        Raises
        ------
        ParameterError
            For an unknown key (naming `source`, the key and the valid keys),
            a value of the wrong type or out of range (naming `source`, the
            key, the value and what was expected).
        """
        if not isinstance(d, Mapping):
            raise ParameterError(
                f"{source}: expected a table of parameters, got {type(d).__name__}"
            )
        valid = ", ".join(_field_names())
        for key in d:
            if key not in _field_names():
                raise ParameterError(f"{source}: unknown parameter {key!r}: valid keys are {valid}")
        try:
            return cls(**dict(d))
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None

    @classmethod
    def from_toml(cls, path):
        """Read parameters from a TOML file.

        The parameters are the ``[robot]`` table if the file has one (the
        other tables of a scenario file are ignored here), else the
        top-level table.

        Parameters
        ----------
        path : str or os.PathLike
            The TOML file.

        Raises
        ------
        ParameterError
            For an unknown key or an invalid value; the message starts with
            the file name.
        ScenarioError
            If the file cannot be read, is not UTF-8 or not valid TOML, or ``robot`` is
            not a table (``tables.read_toml``).
        """
        source = str(path)
        document = read_toml(path, kind="parameters")
        if "robot" in document:
            table = document["robot"]
            if not isinstance(table, dict):
                raise ScenarioError(
                    f"{source}: 'robot' must be a table, got {type(table).__name__}"
                )
            source = f"{source} [robot]"
        else:
            table = document
        return cls.from_dict(table, source=source)

    def to_toml(self):
        """Return TOML text that `from_toml` reads back to an equal object.

        Floats are written with ``repr`` (exact round trip), actuators as
        arrays; ``None`` fields are left out (they mean the default).
        """
        lines = ["# spacerobot parameters (SI units)"]
        for name, value in self.to_dict().items():
            if value is None:
                continue
            if isinstance(value, tuple):
                text = "[" + ", ".join(repr(v) for v in value) + "]"
            else:
                text = repr(value)
            lines.append(f"{name} = {text}")
        return "\n".join(lines) + "\n"


def _field_names():
    return tuple(f.name for f in dataclasses.fields(Parameters))


def _check_arm(arm):
    if isinstance(arm, bool) or arm not in (1, 2):
        raise ParameterError(f"arm = {arm!r}: expected 1 or 2")
    return int(arm)


def _check_actuators(value, name, n_modes, length, arm):
    """One arm's actuator abscissae (``tables.abscissae``): a tuple of floats or None."""
    return abscissae(value, "", n_modes, length, name=name, length_name=f"L{arm}")
