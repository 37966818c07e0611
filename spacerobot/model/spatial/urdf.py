"""A spatial description from a robot's URDF, and a TOML overlay that makes links flexible.

``SpatialDescription.from_urdf(path)`` reads a URDF (parsed by yourdfpy:
``pip install spacerobot[urdf]``) into a spatial description; ``load_spatial``,
``load_description`` and ``Robot(description=...)`` read an overlay file (below) as they read
a description file. This module turns either into a description's document
(`SpatialDescription.from_dict`), which checks it as it checks a TOML file's.

How a URDF becomes a description
--------------------------------
- The root link is the free-floating base; its frame is the base's.
- A fixed joint merges its child into its parent: the two are one body, in the parent's
  frame. Their masses add, the mass centre is the mass-weighted mean of the centres and the
  inertia about it sums each link's (turned into the body's axes) and its parallel-axis term;
  a moving joint leaving a merged link has its origin composed with the fixed joints' on the
  way.
- The moving joints are revolute or continuous (the same joint here: limits, damping and
  friction are not modelled). After merging, the bodies form a serial chain: one moving
  joint leaves each body. A joint's origin (xyz, rpy) gives its position and rotation in the
  parent body's axes, its axis is in the joint frame (the URDF's default ``1 0 0``), and
  the child link's frame is the description's link frame.
- A link's ``<inertial>`` gives the mass, the origin of the inertia frame (the mass centre,
  and the rpy turning the frame) and the tensor about that centre in that frame's axes,
  turned into the link's axes here.
- A rigid link's length is the distance from its joint to the next joint. The output point
  is the origin of the frame fixed to the last link (a tool frame) farthest from its joint,
  or the joint itself if none is; the last link's length is that distance.

Refused, naming the link or joint: a joint neither revolute, continuous nor fixed; a body
that two moving joints leave (a branch); a massless base or moving link.

The overlay
-----------
A TOML file with a top-level ``urdf`` (the URDF's path, relative to the TOML file) and one
``[link.NAME]`` table per link of the URDF made flexible::

    name = "ur5 with a flexible forearm"
    urdf = "ur5_robot.urdf"

    [link.forearm_link]
    type = "flexible"
    length = 0.39225                          # its next joint is 0.39225 m along its z
    beam_rpy = [0, -1.5707963267948966, 0]    # the beam's x along the link's z
    bending_y = { EI = 2e3, modes = 2 }
    bending_z = { EI = 2e3, modes = 2 }
    torsion = { GJ = 1e3, inertia = 1e-3, modes = 1 }

A flexible link is a uniform beam along its own x axis from 0 to ``length``
(`spacerobot.model.spatial.description`). A URDF link made flexible keeps its joint and its
mass, spread uniformly along the beam; the overlay gives the beam's ``length``, its axes in
the link's (``beam_rpy``, roll, pitch and yaw as a joint's rpy, default zero: the beam along
the link's x) and the flexible keys of a description's link (``bending_y``, ``bending_z``,
``torsion``, with their ``actuators``). The link's URDF inertia tensor and mass centre are
not used: the beam's are. Refused, naming the link: a name that is not a link of the URDF
or not one with its own moving joint (the root, a link merged by a fixed joint); a key the
URDF gives (``mass``, ``centre``, ``inertia``, ``joint``); a next joint away from the beam's
tip ``[length, 0, 0]`` (a flexible parent's joint sits at its tip); a link fixed to a
flexible link.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.model.spatial.rotations import matrix_rpy, rpy_matrix
from spacerobot.model.tables import number, only, vector3

__all__ = ["urdf_document", "overlay_document"]

#: The URDF joint types of the chain's joints; ``fixed`` joints are merged.
MOVING = ("revolute", "continuous")
#: The keys of an overlay's ``[link.NAME]`` table.
OVERLAY_KEYS = ("type", "length", "beam_rpy", "bending_y", "bending_z", "torsion")
#: Keys a description's link takes that the URDF gives.
FROM_URDF = ("mass", "centre", "inertia", "joint", "name")
#: How far a flexible link's next joint may be from the beam's tip, relative to its length.
TIP_TOLERANCE = 1e-9


@dataclasses.dataclass
class _Body:
    """A rigid body of the chain: a URDF link and the links fixed to it, in its frame."""

    link: str
    joint: object = None  # the yourdfpy joint into it; None for the base
    placement: np.ndarray = None  # (4, 4) that joint's frame in the parent body's frame
    members: list = dataclasses.field(default_factory=list)  # [(link name, (4, 4) frame)]


def urdf_document(path, flexible=None, name=None, source=None) -> dict:
    """The spatial description document (`SpatialDescription.from_dict`) of a URDF (module
    docstring); ``SpatialDescription.from_urdf`` reads it.

    Parameters
    ----------
    path : str or path-like
        The URDF file.
    flexible : dict, optional
        ``{link name: table}``: the links made flexible, each table an overlay's
        ``[link.NAME]`` (module docstring). None: every link rigid.
    name : str, optional
        The description's name; default the URDF's robot name.
    source : str, optional
        What errors name first; default `path`.

    Raises
    ------
    ParameterError
        Naming `source`, the link or joint and what was expected.
    """
    source = str(path) if source is None else source
    try:
        robot = _parse(path)
        return _document(robot, dict(flexible or {}), name or robot.name)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None


def overlay_document(document, source) -> dict:
    """The spatial description document of an overlay read from `source` (module docstring)."""
    try:
        only(document, ("name", "description", "urdf", "link"), "the top level")
        urdf = document["urdf"]
        if not isinstance(urdf, str):
            raise ParameterError(f"urdf = {urdf!r}: expected the URDF file's path")
        tables = document.get("link", {})
        if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
            raise ParameterError(
                f"link = {tables!r}: expected [link.NAME] tables, one per flexible link"
            )
        path = Path(source).parent / urdf
        if not path.is_file():
            raise ParameterError(f"urdf = {urdf!r}: no such file ({path})")
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    return urdf_document(path, tables, document.get("name"), source=source)


def _parse(path):
    """yourdfpy's robot of a URDF file, without its meshes."""
    try:
        import yourdfpy
    except ImportError:  # pragma: no cover - the urdf extra
        raise ParameterError(
            "reading a URDF needs yourdfpy: pip install 'spacerobot[urdf]'"
        ) from None
    try:
        urdf = yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False,
            build_collision_scene_graph=False, load_collision_meshes=False,
        )  # fmt: skip
    except Exception as exc:  # yourdfpy's parse errors are of several types
        raise ParameterError(f"not a readable URDF: {type(exc).__name__}: {exc}") from None
    return urdf.robot


def _origin(element):
    """An origin's 4 x 4 transform (the identity when it is absent)."""
    origin = getattr(element, "origin", None)
    return np.eye(4) if origin is None else np.asarray(origin, dtype=float)


def _chain(robot):
    """The bodies of the chain from the root, each a link with the links fixed to it."""
    children = {lk.name: [] for lk in robot.links}
    for j in robot.joints:
        children[j.parent].append(j)
    roots = [n for n in children if n not in {j.child for j in robot.joints}]
    if len(roots) != 1:
        raise ParameterError(f"root links {roots!r}: expected one, the free-floating base")
    bodies = [_Body(roots[0])]
    while True:
        body = bodies[-1]
        moving = _merge(body, children)
        if not moving:
            return bodies
        if len(moving) > 1:
            leaving = ", ".join(f"{j.name!r} (to {j.child!r})" for j, _ in moving)
            raise ParameterError(
                f"link {body.link!r} branches: the joints {leaving} leave it (with the links "
                "fixed to it); expected a serial chain, one moving joint per body"
            )
        joint, frame = moving[0]
        bodies.append(_Body(joint.child, joint, frame @ _origin(joint)))


def _merge(body, children):
    """Collect into `body` the links fixed to its link; return the moving joints that leave
    them, each with its parent link's frame in the body's."""
    moving, stack = [], [(body.link, np.eye(4))]
    while stack:
        link, frame = stack.pop()
        body.members.append((link, frame))
        for j in children[link]:
            if j.type == "fixed":
                stack.append((j.child, frame @ _origin(j)))
            elif j.type in MOVING:
                moving.append((j, frame))
            else:
                raise ParameterError(
                    f"joint {j.name!r}: type = {j.type!r}: expected revolute or continuous "
                    "(or fixed, merged into its parent)"
                )
    return moving


def _mass_properties(body, links):
    """Mass, mass centre and inertia about it of a body's links, in the body's axes."""
    parts = []
    for link, frame in body.members:
        inertial = links[link].inertial
        if inertial is None:
            continue
        F = frame @ _origin(inertial)
        R = F[:3, :3]
        I = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia)
        parts.append((float(inertial.mass or 0.0), F[:3, 3], R @ I @ R.T))
    mass = sum(m for m, _, _ in parts)
    if mass <= 0.0:
        return 0.0, None, None
    centre = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, I in parts:
        d = c - centre
        inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, centre, 0.5 * (inertia + inertia.T)


def _beam_axes(name, table):
    """The beam's axes in a flexible link's (3 x 3) from its overlay table, checked."""
    for key in FROM_URDF:
        if key in table:
            raise ParameterError(
                f"link {name!r}: {key} = {table[key]!r}: the URDF gives it; leave it out"
            )
    only(table, OVERLAY_KEYS, f"link {name!r}")
    if table.get("type") != "flexible":
        raise ParameterError(
            f"link {name!r}: type = {table.get('type')!r}: expected 'flexible' (a URDF link is "
            "rigid unless the overlay makes it flexible)"
        )
    if "length" not in table:
        raise ParameterError(f"link {name!r}: length is missing: the beam's length [m]")
    number(table["length"], f"link {name!r}: length")
    return rpy_matrix(vector3(table.get("beam_rpy", (0.0, 0.0, 0.0)), f"link {name!r}: beam_rpy"))


def _document(robot, flexible, name):
    """The TOML document of the spatial description (`SpatialDescription.from_dict`)."""
    links = {lk.name: lk for lk in robot.links}
    bodies = _chain(robot)
    heads = {b.link for b in bodies[1:]}
    for link in flexible:
        if link not in links:
            raise ParameterError(
                f"[link.{link}]: {link!r} is not a link of the URDF; its links: "
                + ", ".join(repr(n) for n in links)
            )
        if link not in heads:
            raise ParameterError(
                f"[link.{link}]: {link!r} has no moving joint of its own (the base, or a link "
                "merged by a fixed joint); expected a link after a revolute joint"
            )
    axes = {b.link: _beam_axes(b.link, flexible[b.link]) if b.link in flexible else np.eye(3)
            for b in bodies}  # fmt: skip

    mass, centre, inertia = _mass_properties(bodies[0], links)
    if mass <= 0.0:
        raise ParameterError(
            f"root link {bodies[0].link!r}: no mass (with the links fixed to it); the "
            "free-floating base needs an <inertial>"
        )
    document = {
        "name": name,
        "spatial": True,
        "base": {"mass": mass, "centre": centre.tolist(), "inertia": inertia.tolist()},
        "link": [],
    }
    for parent, body in zip(bodies, bodies[1:]):
        P, B = axes[parent.link], axes[body.link]
        position = P.T @ body.placement[:3, 3]
        rotation = P.T @ body.placement[:3, :3] @ B
        axis = (1.0, 0.0, 0.0) if body.joint.axis is None else body.joint.axis  # URDF default
        joint = {"axis": (B.T @ np.asarray(axis, dtype=float)).tolist(),
                 "rpy": list(matrix_rpy(rotation))}  # fmt: skip
        if parent.link in flexible:
            _check_tip(parent.link, flexible[parent.link]["length"], body.joint.name, position)
        else:
            joint["position"] = position.tolist()
        mass, centre, inertia = _mass_properties(body, links)
        if mass <= 0.0:
            raise ParameterError(
                f"link {body.link!r}: no mass (with the links fixed to it); a moving link "
                "needs an <inertial>"
            )
        if body.link in flexible:
            if len(body.members) > 1:
                raise ParameterError(
                    f"link {body.link!r} is flexible and {body.members[1][0]!r} is fixed to "
                    "it: a body fixed to a beam is not modelled; keep the link rigid"
                )
            table = {k: v for k, v in flexible[body.link].items() if k != "beam_rpy"}
            document["link"].append({**table, "name": body.link, "mass": mass, "joint": joint})
        else:
            document["link"].append({
                "type": "rigid", "name": body.link, "mass": mass, "joint": joint,
                "centre": centre.tolist(), "inertia": inertia.tolist(),
            })  # fmt: skip
    for table, body in zip(document["link"][:-1], bodies[2:]):
        if table["type"] == "rigid":
            table["length"] = float(np.linalg.norm(body.placement[:3, 3]))
    last = document["link"][-1]
    if last["type"] == "rigid":
        output = max((frame[:3, 3] for _, frame in bodies[-1].members), key=np.linalg.norm)
        last["length"] = float(np.linalg.norm(output))
        document["output"] = {"position": output.tolist()}
    return document


def _check_tip(link, length, joint, position):
    """Refuse a flexible link's next joint away from the beam's tip [length, 0, 0]."""
    tip = np.array([length, 0.0, 0.0])
    if np.abs(position - tip).max() > TIP_TOLERANCE * length:
        raise ParameterError(
            f"link {link!r} is flexible and its next joint {joint!r} sits at "
            f"{[round(float(x), 12) for x in position]} in the beam's axes: expected the tip "
            f"[length, 0, 0] = {tip.tolist()} (a flexible link's next joint sits at its tip); "
            "give the beam's length and beam_rpy so that it does"
        )
