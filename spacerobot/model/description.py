"""A robot description: a planar chain of rigid and flexible links on a floating base.

A description is a TOML file with a ``[base]`` table, one ``[[link]]`` table
per body after the base (from the base to the output point) and an optional
``[payload]``::

    name = "one flexible arm"

    [base]
    mass = 40.0            # kg
    inertia = 83.333       # kg m^2, about the base's origin o0
    first_moment = [0, 0]  # kg m, S0x, S0y in base axes (default: o0 at the mass centre)
    mount = 2.5            # m, L0: joint 1 at [0, L0] in base axes

    [[link]]
    type = "flexible"      # a uniform Euler-Bernoulli beam
    mass = 100.0
    length = 10.0
    EI = 1.0e4             # N m^2
    modes = 5              # N, 1..8
    shapes = "quasi-comparison"   # or "clamped-free", "orthonormal"
    actuators = [2, 4, 6, 8, 10]  # N abscissae in (0, length]; default j length / N

    [[link]]
    type = "rigid"
    mass = 2.0
    length = 2.0           # from its joint to its far end (the output point if last)
    first_moment = 2.0     # kg m about its joint, along the link (default m length / 2)
    inertia = 2.667        # kg m^2 about its joint (default m length^2 / 3)

    [payload]              # optional, fixed at the far end of the last (rigid) link
    mass = 50.0
    inertia = 5.0          # about its own mass centre

A top-level ``stiffening = true`` adds each flexible link's foreshortening and the
geometric stiffening it brings (docs/model.md §11; default false, the dissertation's
linear arms). The base's ``mount`` may be 0 (joint 1 at the base's origin, a hub).

The derivation reads only the structure (`chain`: which links are flexible,
with how many modes); the numbers become the constant vector of the kernels.
The dissertation's robot is a preset, :meth:`Description.dissertation` (the values of
Sec. 3.4 as `spacerobot.model.parameters.Parameters` keys, e.g. ``m1``, ``EI2``,
``n_modes``): a scenario's ``[robot]`` table of those keys becomes it. The same robot is
also the shipped description ``dissertation``.
Shipped descriptions live in ``spacerobot/robots/``; `SHIPPED` lists them.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError, SingularInputWarning
from spacerobot.model.chain import MAX_LINKS, Chain, Link
from spacerobot.model.modes import FAMILIES, ModalIntegrals, default_actuators, modal_integrals
from spacerobot.model.parameters import Parameters, check_n_modes
from spacerobot.model.tables import (
    abscissae,
    check_inertia,
    link_tables,
    load_named,
    number,
    only,
    read_description_toml,
    shipped_names,
    table,
)

__all__ = [
    "Base",
    "LinkBody",
    "Payload",
    "Description",
    "as_description",
    "load_planar",
    "SHIPPED",
]

_ROBOTS = "spacerobot.robots"

#: Condition number of G from which F = G^-1 Q is taken as undefined (docs/model.md sec. 4).
SINGULAR_G = 1e12


@dataclass(frozen=True)
class Base:
    """The floating rigid base, body 0 (Sec. 2.1).

    Attributes
    ----------
    mass, inertia : float
        m0 [kg] and I0 about the base's origin o0 [kg m^2].
    first_moment : tuple of float
        (S0x, S0y) about o0 in base axes [kg m].
    mount : float
        L0 [m]: joint 1 sits at ``[0, L0]`` in base axes.
    """

    mass: float = 40.0
    inertia: float = 83.333
    first_moment: tuple = (0.0, 0.0)
    mount: float = 2.5

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("mass", number(self.mass, "base.mass"))
        set_("inertia", number(self.inertia, "base.inertia"))
        set_("mount", number(self.mount, "base.mount", positive=False))
        if self.mount < 0.0:
            raise ParameterError(f"base.mount = {self.mount!r}: expected a number >= 0")
        S = self.first_moment
        if isinstance(S, (str, bytes)) or not hasattr(S, "__len__") or len(S) != 2:
            raise ParameterError(f"base.first_moment = {S!r}: expected two numbers [S0x, S0y]")
        S = tuple(number(v, f"base.first_moment[{k}]", positive=False) for k, v in enumerate(S))
        set_("first_moment", S)
        check_inertia("base.inertia", self.inertia, (S[0] * S[0] + S[1] * S[1]) / self.mass)


@dataclass(frozen=True)
class LinkBody:
    """One link after the base.

    Attributes
    ----------
    flexible : bool
    mass, length : float
        [kg], [m]; the link's far end is at ``[length, w(length)]`` in its axes.
    first_moment, inertia : float
        About the link's joint, along its axis [kg m], [kg m^2]. A flexible
        link is a uniform beam: ``m L / 2`` and ``m L^2 / 3``; a rigid link
        takes them given, or uniform by default.
    EI : float or None
        Bending stiffness of a flexible link [N m^2].
    n_modes : int
        N shape functions of a flexible link (0 for a rigid one).
    shapes : str
        The shape-function family (`spacerobot.model.modes.FAMILIES`).
    actuators : tuple of float or None
        The N actuator abscissae of a flexible link; None for ``j L / N``.
    name : str
    """

    flexible: bool
    mass: float
    length: float
    first_moment: float | None = None
    inertia: float | None = None
    EI: float | None = None
    n_modes: int = 0
    shapes: str = "quasi-comparison"
    actuators: tuple | None = None
    name: str = ""

    def __post_init__(self):
        who = f"link {self.name!r}" if self.name else "link"
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("mass", number(self.mass, f"{who}: mass"))
        set_("length", number(self.length, f"{who}: length"))
        m, L = self.mass, self.length
        if self.flexible:
            for key in ("first_moment", "inertia"):
                if getattr(self, key) is not None:
                    raise ParameterError(
                        f"{who}: {key} = {getattr(self, key)!r}: a flexible link is a uniform "
                        "beam (its moments are m L / 2 and m L^2 / 3); leave it out"
                    )
            if self.EI is None:
                raise ParameterError(f"{who}: EI is missing: a flexible link needs its EI [N m^2]")
            set_("EI", number(self.EI, f"{who}: EI"))
            N = check_n_modes(self.n_modes, f"{who}: modes")
            set_("n_modes", N)
            if self.shapes not in FAMILIES:
                raise ParameterError(
                    f"{who}: shapes = {self.shapes!r}: expected one of "
                    + ", ".join(repr(f) for f in FAMILIES)
                )
            set_("actuators", abscissae(self.actuators, who, int(N), L))
        else:
            for key, value in (("EI", self.EI), ("actuators", self.actuators)):
                if value is not None:
                    raise ParameterError(
                        f"{who}: {key} = {value!r}: a rigid link has no {key}; leave it out "
                        "or make the link flexible"
                    )
            if self.n_modes:
                raise ParameterError(
                    f"{who}: modes = {self.n_modes!r}: a rigid link has no modes; leave it out"
                )
            S = m * L / 2 if self.first_moment is None else self.first_moment
            I = m * L * L / 3 if self.inertia is None else self.inertia  # noqa: E741
            set_("first_moment", number(S, f"{who}: first_moment", positive=False))
            set_("inertia", number(I, f"{who}: inertia"))
            check_inertia(f"{who}: inertia", self.inertia, S * S / m)

    @property
    def S(self):
        """First moment about the joint [kg m] (``m L / 2`` for a flexible link)."""
        return self.mass * self.length / 2 if self.flexible else self.first_moment

    @property
    def I(self):  # noqa: E743
        """Moment of inertia about the joint [kg m^2] (``m L^2 / 3`` for a flexible link)."""
        # L * L, not L**2: a length of 1e200 gives inf (refused by the model), not OverflowError
        return self.mass * self.length * self.length / 3 if self.flexible else self.inertia

    def actuator_positions(self):
        """The actuator abscissae (Eq. 2.16), ``j L / N`` by default (docs/model.md §4)."""
        if self.actuators is not None:
            return np.array(self.actuators)
        return default_actuators(self.n_modes, self.length)

    def integrals(self, stiffening=False) -> ModalIntegrals:
        """The modal integrals of a flexible link (`spacerobot.model.modes`); with
        `stiffening`, those of its foreshortening too."""
        return modal_integrals(
            self.mass,
            self.length,
            self.EI,
            self.n_modes,
            self.actuator_positions(),
            family=self.shapes,
            stiffening=stiffening,
        )


@dataclass(frozen=True)
class Payload:
    """A rigid payload fixed at the far end of the last link (its mass centre there)."""

    mass: float
    inertia: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mass", number(self.mass, "payload.mass"))
        I = number(self.inertia, "payload.inertia", positive=False)  # noqa: E741
        if I < 0.0:
            raise ParameterError(f"payload.inertia = {I!r}: expected a number >= 0")
        object.__setattr__(self, "inertia", I)


@dataclass(frozen=True)
class Description:
    """A planar robot: a floating base, a chain of links, an optional payload.

    Attributes
    ----------
    base : Base
    links : tuple of LinkBody
    payload : Payload or None
        Merged into the last link, which must then be rigid.
    name : str
    stiffening : bool
        Foreshortening and geometric stiffening of the flexible links (docs/model.md §11).
    """

    base: Base
    links: tuple
    payload: Payload | None = None
    name: str = ""
    stiffening: bool = dataclasses.field(default=False, repr=False)
    #: where it was read from: a shipped name or a file path ("" if built in Python)
    source: str = dataclasses.field(default="", compare=False)
    #: built by the preset `dissertation` (its [robot] table is the preset's keys)
    preset: bool = dataclasses.field(default=False, compare=False, repr=False)

    def __post_init__(self):
        links = tuple(self.links)
        if not 1 <= len(links) <= MAX_LINKS:
            raise ParameterError(
                f"{self.name or 'robot'}: {len(links)} [[link]] tables: expected 1..{MAX_LINKS}"
            )
        object.__setattr__(self, "links", links)
        if not isinstance(self.stiffening, bool):
            raise ParameterError(f"stiffening = {self.stiffening!r}: expected true or false")
        if self.payload is not None and links[-1].flexible:
            raise ParameterError(
                f"payload on the flexible link {links[-1].name or len(links)!r}: a payload is "
                "fixed to a rigid last link; add a rigid [[link]] (the end-effector) after it"
            )

    # ----------------------------------------------------------------- structure
    # The protocol every description and model answers, planar or spatial
    # (spacerobot.model.kinds):
    # nq, nv, nu, n_rigid, key and the names of q, v, u and the tip deflections.
    @functools.cached_property
    def chain(self) -> Chain:
        """The structure the derivation reads (`spacerobot.model.chain.Chain`), built once."""
        links = tuple(Link(lk.n_modes if lk.flexible else 0) for lk in self.links)
        return Chain(links, stiffening=self.stiffening)

    @property
    def n(self):
        """Coordinates, speeds and inputs alike: a planar robot has nq = nv = nu = n."""
        return self.chain.n

    nq = nv = nu = n

    @property
    def n_rigid(self):
        return self.chain.n_rigid

    @property
    def key(self):
        """The structure's name, e.g. ``F5-F5-R`` (`Chain.key`)."""
        return self.chain.key

    def rigid_names(self):
        """Names of the rigid coordinates: x0, y0, th0, th1, ..., th_L."""
        return ("x0", "y0", "th0") + tuple(f"th{i}" for i in range(1, len(self.links) + 1))

    def coordinate_names(self):
        """Names of q: the rigid coordinates, then xi{i}_j of each flexible link i."""
        names = self.rigid_names()
        for i, lk in enumerate(self.links, start=1):
            if lk.flexible:
                names += tuple(f"xi{i}_{j}" for j in range(1, lk.n_modes + 1))
        return names

    def speed_names(self):
        """Names of v = qd: each coordinate's name with a ``d`` (``x0d``, ``xi1_1d``)."""
        return tuple(f"{name}d" for name in self.coordinate_names())

    def channel_names(self):
        """Names of the real forces F (Eq. 2.17): Fx, Fy, M0..M_L, then tau{i}_j of each
        flexible link i (the dissertation's Fx, Fy, M0..M3, tau1_1..tau1_N, tau2_1..tau2_N)."""
        names = ("Fx", "Fy") + tuple(f"M{i}" for i in range(len(self.links) + 1))
        for i, lk in enumerate(self.links, start=1):
            if lk.flexible:
                names += tuple(f"tau{i}_{j}" for j in range(1, lk.n_modes + 1))
        return names

    input_names = channel_names

    def tip_names(self):
        """Names of the flexible links' tip deflections: u12, u23, ... (u{i}{i+1}, Eq. 2.9)."""
        return tuple(f"u{i}{i + 1}" for i, lk in enumerate(self.links, start=1) if lk.flexible)

    def modes(self):
        """N of each flexible link, in order."""
        return tuple(lk.n_modes for lk in self.links if lk.flexible)

    @property
    def n_modes(self):
        """N when every flexible link has N modes (every shipped robot), else None."""
        modes = set(self.modes())
        return modes.pop() if len(modes) == 1 else None

    def with_modes(self, n_modes):
        """The same robot with N modes on every flexible link (default actuators if N changes)."""
        n_modes = check_n_modes(n_modes)
        links = []
        for lk in self.links:
            if lk.flexible and lk.n_modes != n_modes:
                lk = dataclasses.replace(lk, n_modes=n_modes, actuators=None)
            links.append(lk)
        return dataclasses.replace(self, links=tuple(links))

    def with_shapes(self, family):
        """The same robot with every flexible link on the shape-function family `family`."""
        links = tuple(
            dataclasses.replace(lk, shapes=family) if lk.flexible else lk for lk in self.links
        )
        preset = self.preset and family == "quasi-comparison"
        return dataclasses.replace(self, links=links, preset=preset)

    def with_stiffening(self, stiffening=True):
        """The same robot with the stiffening on or off (docs/model.md §11)."""
        return dataclasses.replace(self, stiffening=stiffening)

    def digest(self):
        """A short hash of every number of the description (for file names and logs)."""
        text = repr(self) + (" stiffening" if self.stiffening else "")
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def singular_actuators(self):
        """[(link index i, condition number)] of the flexible links whose actuators make G
        singular: the actuator slopes ``phi_ij'(x_ik)`` of Eq. (2.16), G's block of link i,
        have a condition number of at least `SINGULAR_G`."""
        out = []
        for i, arm in self.integrals().items():
            cond = float(np.linalg.cond(arm.actuator_slopes))
            if not cond < SINGULAR_G:
                out.append((i, cond))
        return out

    # ------------------------------------------------------------------ numbers
    def integrals(self):
        """{link index i: ModalIntegrals} of the flexible links."""
        return {
            i: lk.integrals(self.stiffening)
            for i, lk in enumerate(self.links, start=1)
            if lk.flexible
        }

    def body_values(self):
        """{name: value} of the body constants (m_i, L_i, S_i, I_i, S0x, S0y, I0, L0)."""
        b = self.base
        value = {
            "m0": b.mass,
            "L0": b.mount,
            "S0x": b.first_moment[0],
            "S0y": b.first_moment[1],
            "I0": b.inertia,
        }
        for i, lk in enumerate(self.links, start=1):
            m, S, I = lk.mass, lk.S, lk.I  # noqa: E741
            if i == len(self.links) and self.payload is not None:
                p, L = self.payload, lk.length
                m, S, I = m + p.mass, S + p.mass * L, I + p.inertia + p.mass * L * L  # noqa: E741
            value.update({f"m{i}": m, f"L{i}": lk.length, f"S{i}": S, f"I{i}": I})
        return value

    def constant_vector(self, names, integrals=None):
        """The constant vector ``p`` in the order ``names`` of the kernels' CONSTANTS."""
        value = self.body_values()
        integrals = self.integrals() if integrals is None else integrals
        table = {
            "Pm": "mass",
            "Px": "first_moment",
            "E": "mass_matrix",
            "K": "stiffness",
            "Pt": "tip",
            "Ps": "tip_slope",
            "Ga": "actuator_slopes",
            "Hf": "slopes",
            "Df": "shortening_mass",
            "Xf": "shortening_moment",
            "Pf": "shortening_deflection",
            "Qf": "shortening_square",
        }
        for i, arm in integrals.items():
            for prefix, field in table.items():
                a = getattr(arm, field)
                if a is None:  # the stiffening's, without it
                    continue
                for idx in np.ndindex(a.shape):
                    value[f"{prefix}{i}_" + "_".join(str(k + 1) for k in idx)] = a[idx]
        missing = [k for k in names if k not in value]
        if missing:
            raise ParameterError(
                f"constant {missing[0]!r} of the kernels is not in the description {self.name!r}: "
                "the kernels were built for another chain"
            )
        return np.array([value[k] for k in names], dtype=np.float64)

    # ------------------------------------------------------ the dissertation's robot
    @classmethod
    def dissertation(cls, **values):
        """The dissertation's robot (Sec. 2.1, the values of Sec. 3.4), with some values changed.

        Parameters
        ----------
        **values
            Any fields of `spacerobot.model.parameters.Parameters` (``m0`` .. ``EI2``,
            ``n_modes``, ``actuators1``, ``actuators2``); the others keep Sec. 3.4's.

        Raises
        ------
        ParameterError
            For an unknown name or an invalid value (the message starts with the name).

        Examples
        --------
        >>> Description.dissertation(n_modes=3).chain.key
        'F3-F3-R'
        """
        return cls.from_parameters(Parameters().replace(**values))

    @classmethod
    def from_parameters(cls, params: Parameters | None = None):
        """The preset `dissertation` with the values of `params` (Sec. 3.4 by default)."""
        P = params if params is not None else Parameters()
        arm = lambda i: LinkBody(  # noqa: E731
            flexible=True,
            mass=getattr(P, f"m{i}"),
            length=getattr(P, f"L{i}"),
            EI=getattr(P, f"EI{i}"),
            n_modes=P.n_modes,
            actuators=getattr(P, f"actuators{i}"),
            name=f"arm {i}",
        )
        ee = LinkBody(
            flexible=False,
            mass=P.m3,
            length=P.L3,
            first_moment=P.S3,
            inertia=P.I3,
            name="end-effector",
        )
        base = Base(mass=P.m0, inertia=P.I0, first_moment=(P.S0x, P.S0y), mount=P.L0)
        return cls(base=base, links=(arm(1), arm(2), ee), name="dissertation", preset=True)

    def fits_parameters(self):
        """Whether `to_parameters` applies: the dissertation's structure, Eq. (2.11)'s shapes."""
        return self.chain.dissertation_modes() is not None and all(
            lk.shapes == "quasi-comparison" for lk in self.links if lk.flexible
        )

    def to_parameters(self) -> Parameters:
        """The `Parameters` of a description of the dissertation's structure.

        Raises
        ------
        ParameterError
            If the structure is not two flexible arms of equal N on the
            quasi-comparison functions and a rigid end-effector (the runtime
            of Chapters 3 and 4 knows that robot only), naming what differs.
        """
        chain = self.chain
        if chain.dissertation_modes() is None:
            raise ParameterError(
                f"robot {self.name!r} is the chain {chain.key}: the Chapter 3 and 4 runtime "
                "expects the dissertation's F<N>-F<N>-R (two flexible arms of equal N and a "
                "rigid end-effector)"
            )
        a1, a2, ee = self.links
        for lk in (a1, a2):
            if lk.shapes != "quasi-comparison":
                raise ParameterError(
                    f"link {lk.name!r}: shapes = {lk.shapes!r}: the Chapter 3 and 4 runtime "
                    "uses the quasi-comparison functions of Eq. (2.11)"
                )
        v = self.body_values()
        return Parameters(
            m0=v["m0"], m1=v["m1"], m2=v["m2"], m3=v["m3"], L0=v["L0"], L1=v["L1"],
            L2=v["L2"], L3=v["L3"], S0x=v["S0x"], S0y=v["S0y"], I0=v["I0"], I3=v["I3"],
            S3=v["S3"], EI1=a1.EI, EI2=a2.EI, n_modes=a1.n_modes,
            actuators1=a1.actuators, actuators2=a2.actuators,
        )  # fmt: skip

    # ---------------------------------------------------------------------- TOML
    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """Build a description from the tables of a TOML document (see the module docstring).

        Raises
        ------
        ParameterError
            Naming `source`, the table, the key and what was expected.
        """
        try:
            return cls._from_dict(d, source)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None

    @classmethod
    def _from_dict(cls, d, source):
        if not isinstance(d, dict):
            raise ParameterError(f"expected a table, got {type(d).__name__}")
        only(d, ("name", "base", "link", "payload", "description", "stiffening"), "the top level")
        base = table(d, "base", ("mass", "inertia", "first_moment", "mount"), default={})
        links = link_tables(d)
        bodies = []
        for k, t in enumerate(links, start=1):
            kind = t.get("type")
            where = f"[[link]] {k}"
            if kind not in ("rigid", "flexible"):
                raise ParameterError(f"{where}: type = {kind!r}: expected 'rigid' or 'flexible'")
            keys = ("type", "name", "mass", "length", "first_moment", "inertia")
            if kind == "flexible":
                keys += ("EI", "modes", "shapes", "actuators")
            only(t, keys, f"{where} ({kind})")
            for key in ("mass", "length") + (("EI", "modes") if kind == "flexible" else ()):
                if key not in t:
                    raise ParameterError(f"{where}: {key} is missing")
            acts = t.get("actuators")
            bodies.append(
                LinkBody(
                    flexible=kind == "flexible",
                    mass=t["mass"],
                    length=t["length"],
                    first_moment=t.get("first_moment"),
                    inertia=t.get("inertia"),
                    EI=t.get("EI"),
                    n_modes=t.get("modes", 0),
                    shapes=t.get("shapes", "quasi-comparison"),
                    actuators=tuple(acts) if isinstance(acts, list) else acts,
                    name=str(t.get("name", f"link {k}")),
                )
            )
        payload = table(d, "payload", ("mass", "inertia"), required=("mass",))
        if payload is not None:
            payload = Payload(**payload)
        fm = base.get("first_moment", (0.0, 0.0))
        base = Base(**{**base, "first_moment": tuple(fm) if isinstance(fm, list) else fm})
        stiffening = d.get("stiffening", False)
        if not isinstance(stiffening, bool):
            raise ParameterError(f"stiffening = {stiffening!r}: expected true or false")
        return cls(
            base=base,
            links=tuple(bodies),
            payload=payload,
            name=str(d.get("name", "")),
            stiffening=stiffening,
        )

    @classmethod
    def from_toml(cls, path):
        """Read a description file (see the module docstring)."""
        return cls.from_document(read_description_toml(path), str(path))

    @classmethod
    def from_document(cls, document, source):
        """The description of a TOML document read from `source` (a file's path), warning
        when its actuators make G singular."""
        description = dataclasses.replace(cls.from_dict(document, source), source=source)
        for i, cond in description.singular_actuators():
            lk = description.links[i - 1]
            warnings.warn(
                f"{source}: link {lk.name!r}: actuators = "
                f"{[float(x) for x in lk.actuator_positions()]!r} with shapes = {lk.shapes!r} "
                f"and modes = {lk.n_modes}: G is singular (its block has condition {cond:.1e}), "
                "so the real forces F = G^-1 Q are undefined and any run with vibration control "
                "or a Chapter 3 design fails: expected abscissae where the shape functions' "
                "slopes are independent",
                SingularInputWarning,
                stacklevel=3,
            )
        return description


#: Names of the shipped descriptions (``spacerobot/robots/<name>.toml``).
SHIPPED = shipped_names(_ROBOTS)


def load_planar(name_or_path) -> Description:
    """A shipped planar description by name (`SHIPPED`) or a planar description file by path
    (``spacerobot.model.kinds.load_description`` reads either kind).

    Raises
    ------
    ScenarioError
        If `name_or_path` is neither a shipped name nor a readable file.
    """
    return load_named(name_or_path, _ROBOTS, SHIPPED, Description.from_toml)


def as_description(robot=None) -> Description:
    """The Description of `robot`: a Description as it is; N, `Parameters` or None: the preset.

    The one place where the dissertation's values (`Parameters`) or its mode count turn
    into the robot model; everything downstream sees a Description.
    """
    if isinstance(robot, Description):
        return robot
    if robot is None:
        return Description.dissertation()
    if isinstance(robot, Parameters):
        return Description.from_parameters(robot)
    if isinstance(robot, numbers.Integral) and not isinstance(robot, bool):
        return Description.dissertation(n_modes=int(robot))
    raise ParameterError(
        f"robot = {robot!r}: expected a Description, the dissertation's Parameters or its N"
    )
