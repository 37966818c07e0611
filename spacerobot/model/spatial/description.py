"""A spatial robot description: a floating base in 3-D and a chain of rigid and flexible links.

A spatial description is a TOML file with ``spatial = true``, a ``[base]`` table, one
``[[link]]`` table per body after the base and an optional ``[payload]``
(docs/spatial.md §1)::

    name = "one boom"
    spatial = true

    [base]
    mass = 40.0
    centre = [0, 0, 0]          # mass centre in base axes (default the origin)
    inertia = [80, 80, 83.3]    # about the mass centre: [Ixx, Iyy, Izz],
                                # [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] or a 3 x 3 table

    [[link]]
    name = "boom"
    type = "flexible"           # a uniform beam along its own x axis, from 0 to length
    mass = 100.0
    length = 10.0
    joint = { position = [0, 2.5, 0], axis = [0, 0, 1] }   # in the parent's axes
    bending_y = { EI = 1e4, modes = 3 }   # deflection along y (about z); the planar plane
    bending_z = { EI = 1e4, modes = 3 }   # deflection along z (about y)
    torsion = { GJ = 5e3, inertia = 0.02, modes = 1 }      # optional; inertia = rho I_p [kg m]

    [[link]]
    name = "hand"
    type = "rigid"
    mass = 2.0
    length = 2.0                # its far end [length, 0, 0]: the output point if last
    centre = [1, 0, 0]          # default [length / 2, 0, 0]
    inertia = [0.1, 0.7, 0.7]   # about the mass centre
    joint = { axis = [0, 0, 1] }  # a flexible parent's joint sits at its tip

    [output]                    # optional: the output point in the last (rigid) link's axes
    position = [2, 0.1, 0]      # default its far end [length, 0, 0]

A robot can also be read from its URDF, with a small TOML overlay making chosen links
flexible (`spacerobot.model.spatial.urdf`).

Joints are revolute. A joint's ``position`` is in the parent's axes (default: the far end
``[length, 0, 0]`` of a rigid parent, the origin of the base); ``rpy`` (default zero) turns
the joint frame in the parent's axes (roll about x, then pitch about y, then yaw about z,
``R = Rz Ry Rx``) and ``axis`` (a unit vector; default z) is in the joint frame. The link's
axes are the joint frame turned by the joint angle about the axis. A flexible parent's
joint sits at its tip and follows the tip's rotation (``position`` is not given then).

A bending plane takes the planar models' keys: ``EI`` [N m^2], ``modes`` (1..8), ``shapes``
(`spacerobot.model.modes.FAMILIES`) and ``actuators`` (the abscissae of the piezo-type
actuators, one per mode, default ``j L / N``). Torsion takes ``GJ`` [N m^2], ``inertia`` (the
sections' polar mass moment per length ``rho I_p`` [kg m]) and ``modes``; its shapes are the
clamped-free shaft's ``sin((2k - 1) pi x / 2L)``, and it has no actuators.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.model.modes import FAMILIES
from spacerobot.model.parameters import check_n_modes
from spacerobot.model.spatial.rotations import rpy_matrix
from spacerobot.model.spatial.urdf import overlay_document, urdf_document
from spacerobot.model.tables import (
    abscissae,
    link_tables,
    load_named,
    number,
    only,
    read_description_toml,
    shipped_names,
    table,
    vector3,
)

__all__ = [
    "SpatialBase",
    "Joint",
    "Bending",
    "Torsion",
    "SpatialLink",
    "SpatialPayload",
    "SpatialDescription",
    "load_spatial",
    "is_spatial_document",
    "is_urdf_overlay",
    "SHIPPED_SPATIAL",
]

_ROBOTS = "spacerobot.robots.spatial"

#: Largest number of links of a spatial chain.
MAX_SPATIAL_LINKS = 12


def _inertia(value, name):
    """A 3 x 3 symmetric tensor from 3, 6 or 3 x 3 numbers; checked physical."""
    bad = ParameterError(
        f"{name} = {value!r}: expected [Ixx, Iyy, Izz], [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] "
        "or a 3 x 3 table"
    )
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise bad
    if len(value) == 3 and all(hasattr(r, "__len__") for r in value):
        rows = [list(r) for r in value]
        if any(len(r) != 3 for r in rows):
            raise bad
        I = np.array([[number(x, f"{name}[{i}][{j}]", positive=False) for j, x in enumerate(r)]
                      for i, r in enumerate(rows)])  # fmt: skip
        if not np.allclose(I, I.T, rtol=0, atol=1e-12 * max(1.0, abs(I).max())):
            raise ParameterError(f"{name} = {value!r}: expected a symmetric tensor")
        I = 0.5 * (I + I.T)
    elif len(value) in (3, 6):
        v = [number(x, f"{name}[{k}]", positive=False) for k, x in enumerate(value)]
        xy, xz, yz = v[3:] if len(v) == 6 else (0.0, 0.0, 0.0)
        I = np.array([[v[0], xy, xz], [xy, v[1], yz], [xz, yz, v[2]]])
    else:
        raise bad
    d = np.linalg.eigvalsh(I)
    scale = max(1.0, float(abs(d).max()))
    tol = 1e-12 * scale
    if d[0] < -tol or not (d[0] + d[1] >= d[2] - tol):
        raise ParameterError(
            f"{name} = {value!r}: principal moments {[float(x) for x in d]!r}: expected "
            "moments >= 0 that satisfy the triangle inequality (a body's inertia tensor)"
        )
    I.flags.writeable = False
    return I


@dataclass(frozen=True, eq=False)
class SpatialBase:
    """The floating rigid base, body 0: mass, mass centre (base axes) and inertia about it."""

    mass: float = 40.0
    centre: tuple = (0.0, 0.0, 0.0)
    inertia: object = (83.333, 83.333, 83.333)

    def __post_init__(self):
        object.__setattr__(self, "mass", number(self.mass, "base.mass"))
        object.__setattr__(self, "centre", vector3(self.centre, "base.centre"))
        object.__setattr__(self, "inertia", _inertia(self.inertia, "base.inertia"))

    def __repr__(self):
        return (f"SpatialBase(mass={self.mass!r}, centre={self.centre!r}, "
                f"inertia={self.inertia.tolist()!r})")  # fmt: skip


@dataclass(frozen=True)
class Joint:
    """A revolute joint: position and rotation in the parent's axes, axis in its own frame.

    ``position`` None: the parent's default (module docstring).
    """

    axis: tuple = (0.0, 0.0, 1.0)
    position: tuple | None = None
    rpy: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        a = np.array(vector3(self.axis, "joint.axis"))
        scale = float(np.abs(a).max())
        if scale == 0.0:
            raise ParameterError(f"joint.axis = {self.axis!r}: expected a nonzero vector")
        a = a / scale  # first: |a| of [1e200, 0, 0] or [1e-200, 0, 0] over- or underflows
        object.__setattr__(self, "axis", tuple(float(x) for x in a / np.linalg.norm(a)))
        if self.position is not None:
            object.__setattr__(self, "position", vector3(self.position, "joint.position"))
        object.__setattr__(self, "rpy", vector3(self.rpy, "joint.rpy"))

    @property
    def rotation(self):
        """The joint frame's fixed rotation in the parent's axes (3 x 3)."""
        return rpy_matrix(self.rpy)


@dataclass(frozen=True)
class Bending:
    """One bending plane of a flexible link (the planar models' keys)."""

    EI: float
    modes: int
    shapes: str = "quasi-comparison"
    actuators: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "EI", number(self.EI, "EI"))
        object.__setattr__(self, "modes", int(check_n_modes(self.modes, "modes")))
        if self.shapes not in FAMILIES:
            raise ParameterError(
                f"shapes = {self.shapes!r}: expected one of " + ", ".join(repr(f) for f in FAMILIES)
            )


#: The torsion shape families (``spatial.model.torsion_shapes``): the clamped-free shaft's
#: modes, which all have zero twist rate at the tip, or the linear shape x/L and then them.
TORSION_FAMILIES = ("sines", "linear")


@dataclass(frozen=True)
class Torsion:
    """Torsion of a flexible link: GJ [N m^2], the polar mass moment per length [kg m], modes,
    and the shape family (`TORSION_FAMILIES`; docs/spatial.md §3)."""

    GJ: float
    inertia: float
    modes: int
    shapes: str = "sines"

    def __post_init__(self):
        object.__setattr__(self, "GJ", number(self.GJ, "GJ"))
        object.__setattr__(self, "inertia", number(self.inertia, "inertia"))
        object.__setattr__(self, "modes", int(check_n_modes(self.modes, "modes")))
        if self.shapes not in TORSION_FAMILIES:
            raise ParameterError(
                f"shapes = {self.shapes!r}: expected one of "
                + ", ".join(repr(f) for f in TORSION_FAMILIES)
            )


@dataclass(frozen=True, eq=False)
class SpatialLink:
    """One link after the base, rigid or flexible (module docstring).

    Attributes
    ----------
    flexible : bool
    mass, length : float
        Positive; a rigid link's length may be 0 (its next joint at its own).
    joint : Joint
    centre : tuple or None
        A rigid link's mass centre in its axes (default ``[length / 2, 0, 0]``).
    inertia : ndarray (3, 3) or None
        A rigid link's inertia about its mass centre.
    bending_y, bending_z : Bending or None
        A flexible link's bending planes: deflection along y (about z) and along z.
    torsion : Torsion or None
    name : str
    """

    flexible: bool
    mass: float
    length: float
    joint: Joint = Joint()
    centre: tuple | None = None
    inertia: object = None
    bending_y: Bending | None = None
    bending_z: Bending | None = None
    torsion: Torsion | None = None
    name: str = ""

    def __post_init__(self):
        who = f"link {self.name!r}" if self.name else "link"
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("mass", number(self.mass, f"{who}: mass"))
        # a rigid link may be of length 0: a joint body whose next joint sits at its own
        set_("length", number(self.length, f"{who}: length", positive=self.flexible,
                              nonnegative=True))  # fmt: skip
        if self.flexible:
            for key in ("centre", "inertia"):
                if getattr(self, key) is not None:
                    raise ParameterError(
                        f"{who}: {key} = {getattr(self, key)!r}: a flexible link is a uniform "
                        "beam along its x axis; leave it out"
                    )
            if self.bending_y is None and self.bending_z is None and self.torsion is None:
                raise ParameterError(
                    f"{who}: a flexible link needs bending_y, bending_z or torsion "
                    "(or make it rigid)"
                )
            for key in ("bending_y", "bending_z"):
                plane = getattr(self, key)
                if plane is not None and plane.actuators is not None:
                    x = abscissae(plane.actuators, f"{who}: {key}", plane.modes, self.length)
                    set_(key, dataclasses.replace(plane, actuators=x))
        else:
            for key in ("bending_y", "bending_z", "torsion"):
                if getattr(self, key) is not None:
                    raise ParameterError(
                        f"{who}: {key}: a rigid link does not bend or twist; leave it out "
                        "or make the link flexible"
                    )
            c = (self.length / 2, 0.0, 0.0) if self.centre is None else self.centre
            set_("centre", vector3(c, f"{who}: centre"))
            if self.inertia is None:
                raise ParameterError(
                    f"{who}: inertia is missing: a rigid link needs its inertia tensor about "
                    "its mass centre"
                )
            set_("inertia", _inertia(self.inertia, f"{who}: inertia"))

    def __repr__(self):
        inertia = None if self.inertia is None else self.inertia.tolist()
        return (
            f"SpatialLink(flexible={self.flexible}, mass={self.mass!r}, length={self.length!r}, "
            f"joint={self.joint!r}, centre={self.centre!r}, inertia={inertia!r}, "
            f"bending_y={self.bending_y!r}, bending_z={self.bending_z!r}, "
            f"torsion={self.torsion!r}, name={self.name!r})"
        )

    @property
    def n_modes(self):
        """The elastic coordinates: bending_y's, bending_z's and torsion's modes."""
        return sum(p.modes for p in (self.bending_y, self.bending_z, self.torsion) if p)


@dataclass(frozen=True, eq=False)
class SpatialPayload:
    """A rigid payload fixed at the far end of the last (rigid) link, its mass centre there."""

    mass: float
    inertia: object = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "mass", number(self.mass, "payload.mass"))
        object.__setattr__(self, "inertia", _inertia(self.inertia, "payload.inertia"))


@dataclass(frozen=True, eq=False)
class SpatialDescription:
    """A spatial robot: a floating base, a chain of links in series, an optional payload."""

    base: SpatialBase
    links: tuple
    payload: SpatialPayload | None = None
    name: str = ""
    source: str = dataclasses.field(default="", compare=False)
    #: the output point in the last (rigid) link's axes; None: its far end [length, 0, 0]
    output: tuple | None = None

    def __post_init__(self):
        links = tuple(self.links)
        if not 1 <= len(links) <= MAX_SPATIAL_LINKS:
            raise ParameterError(
                f"{self.name or 'robot'}: {len(links)} [[link]] tables: "
                f"expected 1..{MAX_SPATIAL_LINKS}"
            )
        object.__setattr__(self, "links", links)
        for k, lk in enumerate(links[1:], start=1):
            if links[k - 1].flexible and lk.joint.position is not None:
                raise ParameterError(
                    f"link {lk.name or k + 1!r}: joint.position = {lk.joint.position!r}: its "
                    f"parent {links[k - 1].name!r} is flexible, and the joint sits at its tip; "
                    "leave position out"
                )
        if self.payload is not None and links[-1].flexible:
            raise ParameterError(
                f"payload on the flexible link {links[-1].name or len(links)!r}: a payload is "
                "fixed to a rigid last link; add a rigid [[link]] after it"
            )
        if self.output is not None:
            output = vector3(self.output, "output.position")
            if links[-1].flexible:
                raise ParameterError(
                    f"output.position = {list(output)!r}: the last link "
                    f"{links[-1].name or len(links)!r} is flexible and its tip is the output "
                    "point; leave [output] out or add a rigid [[link]] after it"
                )
            object.__setattr__(self, "output", output)

    # structure
    @property
    def n_links(self):
        return len(self.links)

    @property
    def n_elastic(self):
        return sum(lk.n_modes for lk in self.links)

    @property
    def nq(self):
        """Length of q: position 3, quaternion 4, joint angles, elastic coordinates."""
        return 7 + self.n_links + self.n_elastic

    @property
    def nv(self):
        """Length of the generalized speeds: velocity 3, angular velocity 3, rates."""
        return 6 + self.n_links + self.n_elastic

    @property
    def n_rigid(self):
        """Generalized speeds of the rigid motion: 6 of the base and one per joint."""
        return 6 + self.n_links

    @property
    def nu(self):
        """Length of the inputs u: base force and moment 6, joint torques, piezo moments (one
        per bending mode)."""
        return self.n_rigid + sum(
            plane.modes for lk in self.links for plane in (lk.bending_y, lk.bending_z) if plane
        )

    @property
    def key(self):
        """The structure, e.g. ``S-F3.3-R``: F<y>.<z>[.<t>] for a flexible link's modes."""
        parts = []
        for lk in self.links:
            if lk.flexible:
                n = [p.modes if p else 0 for p in (lk.bending_y, lk.bending_z)]
                t = f".{lk.torsion.modes}" if lk.torsion else ""
                parts.append(f"F{n[0]}.{n[1]}{t}")
            else:
                parts.append("R")
        return "S-" + "-".join(parts)

    def coordinate_names(self):
        """Names of q: x0, y0, z0, qw, qx, qy, qz, th1..th_L, then each link's eta."""
        names = ["x0", "y0", "z0", "qw", "qx", "qy", "qz"]
        names += [f"th{i}" for i in range(1, self.n_links + 1)]
        for i, lk in enumerate(self.links, start=1):
            for tag, plane in (("y", lk.bending_y), ("z", lk.bending_z), ("t", lk.torsion)):
                if plane:
                    names += [f"eta{i}{tag}_{k}" for k in range(1, plane.modes + 1)]
        return tuple(names)

    def speed_names(self):
        """Names of the generalized speeds: vx, vy, vz (inertial), wx, wy, wz (base axes), ..."""
        q = self.coordinate_names()
        return ("vx", "vy", "vz", "wx", "wy", "wz") + tuple(f"{n}d" for n in q[7:])

    def input_names(self):
        """Names of the inputs u: Fx, Fy, Fz (inertial), Mx, My, Mz (base axes), M1..M_L,
        then tau{i}{y|z}_j of each flexible link's bending planes."""
        names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        names += [f"M{i}" for i in range(1, self.n_links + 1)]
        for i, lk in enumerate(self.links, start=1):
            for tag, plane in (("y", lk.bending_y), ("z", lk.bending_z)):
                if plane:
                    names += [f"tau{i}{tag}_{k}" for k in range(1, plane.modes + 1)]
        return tuple(names)

    def tip_names(self):
        """Names of the tip deflections, link by link: u{i}{i+1}y and u{i}{i+1}z of each
        flexible link i (along its y and z axes; the planar u12 is u12y)."""
        return tuple(
            f"u{i}{i + 1}{tag}"
            for i, lk in enumerate(self.links, start=1)
            if lk.flexible
            for tag in "yz"
        )

    def digest(self):
        """A short hash of every number of the description."""
        return hashlib.sha256(repr(self).encode()).hexdigest()[:12]

    # TOML
    @classmethod
    def from_dict(cls, d, source="<dict>"):
        """Build a spatial description from the tables of a TOML document (module docstring).

        Raises
        ------
        ParameterError
            Naming `source`, the table, the key and what was expected.
        """
        try:
            return cls._from_dict(d, source)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from None
        except TypeError as exc:  # a table of the wrong shape for a dataclass
            raise ParameterError(f"{source}: {exc}") from None

    @classmethod
    def _from_dict(cls, d, source):
        if not isinstance(d, dict):
            raise ParameterError(f"expected a table, got {type(d).__name__}")
        only(
            d,
            ("name", "description", "spatial", "base", "link", "payload", "output"),
            "the top level",
        )
        if d.get("spatial") is not True:
            raise ParameterError(
                f"spatial = {d.get('spatial')!r}: a spatial description says spatial = true"
            )
        base = SpatialBase(**table(d, "base", ("mass", "centre", "inertia"), default={}))
        links = link_tables(d)
        bodies = []
        for k, t in enumerate(links, start=1):
            where = f"[[link]] {k}"
            kind = t.get("type")
            if kind not in ("rigid", "flexible"):
                raise ParameterError(f"{where}: type = {kind!r}: expected 'rigid' or 'flexible'")
            keys = ("type", "name", "mass", "length", "joint")
            keys += (("bending_y", "bending_z", "torsion") if kind == "flexible"
                     else ("centre", "inertia"))  # fmt: skip
            only(t, keys, f"{where} ({kind})")
            for key in ("mass", "length"):
                if key not in t:
                    raise ParameterError(f"{where}: {key} is missing")
            joint = t.get("joint", {})
            if not isinstance(joint, dict):
                raise ParameterError(f"{where}: joint = {joint!r}: expected a table")
            only(joint, ("axis", "position", "rpy"), f"{where}: joint")
            name = str(t.get("name", f"link {k}"))
            try:
                joint = Joint(**joint)
                planes = {}
                for key, kind_ in (("bending_y", Bending), ("bending_z", Bending),
                                   ("torsion", Torsion)):  # fmt: skip
                    sub = t.get(key)
                    if sub is None:
                        continue
                    if not isinstance(sub, dict):
                        raise ParameterError(f"{key} = {sub!r}: expected a table")
                    allowed = [f.name for f in dataclasses.fields(kind_)]
                    only(sub, allowed, key)
                    required = [f.name for f in dataclasses.fields(kind_)
                                if f.default is dataclasses.MISSING]  # fmt: skip
                    missing = [k for k in required if k not in sub]
                    if missing:
                        raise ParameterError(f"{key}: {missing[0]} is missing")
                    if "actuators" in sub and isinstance(sub["actuators"], list):
                        sub = {**sub, "actuators": tuple(sub["actuators"])}
                    planes[key] = kind_(**sub)
            except ParameterError as exc:
                raise ParameterError(f"{where} ({name}): {exc}") from None
            bodies.append(
                SpatialLink(
                    flexible=kind == "flexible",
                    mass=t["mass"],
                    length=t["length"],
                    joint=joint,
                    centre=t.get("centre"),
                    inertia=t.get("inertia"),
                    name=name,
                    **planes,
                )
            )
        payload = table(d, "payload", ("mass", "inertia"), required=("mass",))
        if payload is not None:
            payload = SpatialPayload(**payload)
        output = table(d, "output", ("position",), required=("position",))
        return cls(
            base=base,
            links=tuple(bodies),
            payload=payload,
            name=str(d.get("name", "")),
            output=None if output is None else output["position"],
        )

    @classmethod
    def from_toml(cls, path):
        """Read a spatial description file (module docstring)."""
        return cls.from_document(read_description_toml(path), str(path))

    @classmethod
    def from_document(cls, document, source):
        """The spatial description of a TOML document read from `source` (a file's path):
        a description (``spatial = true``) or a URDF overlay (a top-level ``urdf`` key,
        `spacerobot.model.spatial.urdf`)."""
        if is_urdf_overlay(document):
            document = overlay_document(document, source)
        return dataclasses.replace(cls.from_dict(document, source), source=source)

    @classmethod
    def from_urdf(cls, path, flexible=None, name=None):
        """The spatial description of a URDF file, every link rigid but those `flexible`
        names (``{link name: table}``, each table an overlay's ``[link.NAME]``); the mapping
        is `spacerobot.model.spatial.urdf`'s docstring.

        Raises
        ------
        ParameterError
            Naming the file, the link or joint and what was expected.
        """
        return cls.from_document(urdf_document(path, flexible, name), str(path))

    def rigid_limit(self):
        """The same robot with every flexible link rigid: its beam undeformed, mass centre
        ``[L / 2, 0, 0]`` and inertia ``diag(j L, m L^2 / 12, m L^2 / 12)`` about it (j the
        torsion's polar mass moment per length, 0 without torsion). Its equations are the
        flexible robot's at eta = 0, etad = 0 without the elastic rows (tests/test_spatial.py);
        Pinocchio's model of it is the benchmark's reference."""
        links = []
        for lk in self.links:
            if lk.flexible:
                m, L = lk.mass, lk.length
                axial = lk.torsion.inertia * L if lk.torsion else 0.0
                lk = SpatialLink(False, m, L, lk.joint, centre=(L / 2, 0.0, 0.0),
                                 inertia=(axial, m * L * L / 12, m * L * L / 12),
                                 name=lk.name)  # fmt: skip
            links.append(lk)
        return dataclasses.replace(self, links=tuple(links), name=f"{self.name} (rigid limit)")

    # the planar robots in 3-D
    @classmethod
    def from_planar(cls, planar, out_of_plane=None, axial_inertia=None, name=None):
        """The spatial description of a planar one (`spacerobot.model.description`).

        The plane is the x-y plane, every joint axis is z. The planar base's mount L0 puts
        joint 1 at ``[0, L0, 0]``; a rigid link's first moment S and inertia I about its
        joint become a mass centre ``[S / m, 0, 0]`` and ``Izz = I - S^2 / m``. The moments
        the plane does not fix (Ixx, Iyy) are `axial_inertia` (default: Izz about the mass
        centre, a body as stiff to turn out of the plane as in it).

        Parameters
        ----------
        planar : spacerobot.model.description.Description
        out_of_plane : int, optional
            Modes of each flexible link's bending_z (its bending out of the plane, with the
            in-plane EI, shapes and actuators); None: in-plane bending only.
        """
        b = planar.base
        S = np.array([b.first_moment[0], b.first_moment[1], 0.0])
        c = S / b.mass
        Izz = b.inertia - b.mass * float(c @ c)
        side = Izz if axial_inertia is None else axial_inertia
        base = SpatialBase(mass=b.mass, centre=tuple(c), inertia=(side, side, Izz))
        links = []
        parent_flexible, parent_length = None, None
        for k, lk in enumerate(planar.links):
            if k == 0:
                position = (0.0, b.mount, 0.0)
            elif parent_flexible:
                position = None
            else:
                position = (parent_length, 0.0, 0.0)
            joint = Joint(axis=(0.0, 0.0, 1.0), position=position)
            if lk.flexible:
                y = Bending(EI=lk.EI, modes=lk.n_modes, shapes=lk.shapes, actuators=lk.actuators)
                z = None
                if out_of_plane:
                    z = Bending(EI=lk.EI, modes=out_of_plane, shapes=lk.shapes)
                links.append(SpatialLink(True, lk.mass, lk.length, joint, bending_y=y,
                                         bending_z=z, name=lk.name))  # fmt: skip
            else:
                m, S1, I1 = lk.mass, lk.S, lk.I
                if k == len(planar.links) - 1 and planar.payload is not None:
                    p = planar.payload
                    m, S1 = m + p.mass, S1 + p.mass * lk.length
                    I1 = I1 + p.inertia + p.mass * lk.length**2
                Icc = I1 - S1 * S1 / m
                side_ = Icc if axial_inertia is None else axial_inertia
                links.append(SpatialLink(False, m, lk.length, joint, centre=(S1 / m, 0.0, 0.0),
                                         inertia=(side_, side_, Icc), name=lk.name))  # fmt: skip
            parent_flexible, parent_length = lk.flexible, lk.length
        return cls(base=base, links=tuple(links), name=name or f"{planar.name} (spatial)")


def is_urdf_overlay(document):
    """Whether a TOML document (a dict) is a URDF overlay (a top-level ``urdf`` key)."""
    return isinstance(document, dict) and "urdf" in document


def is_spatial_document(document):
    """Whether a TOML document (a dict) is a spatial description (``spatial = true``) or a
    URDF overlay (`is_urdf_overlay`)."""
    return isinstance(document, dict) and (
        document.get("spatial") is True or is_urdf_overlay(document)
    )


#: Names of the shipped spatial descriptions (``spacerobot/robots/spatial/<name>.toml``).
SHIPPED_SPATIAL = shipped_names(_ROBOTS)


def load_spatial(name_or_path) -> SpatialDescription:
    """A shipped spatial description by name (`SHIPPED_SPATIAL`) or a file by path.

    Raises
    ------
    ScenarioError
        If `name_or_path` is neither a shipped name nor a readable file.
    """
    return load_named(
        name_or_path, _ROBOTS, SHIPPED_SPATIAL, SpatialDescription.from_toml, "spatial robot"
    )
