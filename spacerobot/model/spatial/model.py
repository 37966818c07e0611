"""The constants of a spatial robot, as arrays for the compiled recursion (docs/spatial.md §2-§4).

:class:`SpatialModel` turns a `SpatialDescription` into the arrays that
``spacerobot.model.spatial.dynamics`` reads (a `Arrays` named tuple): each body's rigid
integrals about its origin, each elastic coordinate's integrals and tip values, each
joint's frame and axis, and the stiffness and input matrices.

Coordinates (docs/spatial.md §2)::

    q  = [r (3, inertial), quaternion [w, x, y, z] of the base, th_1..th_L, eta]
    nu = [rdot (3, inertial), omega (3, base axes), thd_1..thd_L, etad]

A flexible link's eta lists its bending_y modes, its bending_z modes, then its torsion
modes. Body 0 is the base; body i is link i.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.model.modes import (
    QUADRATURE_NODES,
    default_actuators,
    gauss_legendre,
    shape_functions,
)
from spacerobot.model.protocol import FASTEST_MODE, Described, check_fastest_mode, check_rest_mass
from spacerobot.model.spatial.description import SpatialDescription, load_spatial

__all__ = [
    "Arrays",
    "SpatialModel",
    "SampledShapes",
    "LinkShapes",
    "modal_shapes",
    "beam_integrals",
    "torsion_shapes",
    "FASTEST_MODE",
]


def _given(lk, keys):
    """``"key = value, ..."`` of a link's inputs (``"bending_y.EI"`` reads a plane's)."""
    shown = []
    for key in keys:
        obj, _, attr = key.rpartition(".")
        holder = getattr(lk, obj) if obj else lk
        if holder is not None and getattr(holder, attr, None) is not None:
            value = getattr(holder, attr)
            value = value.tolist() if isinstance(value, np.ndarray) else value
            value = list(value) if isinstance(value, tuple) else value
            shown.append(f"{key} = {value!r}")
    return ", ".join(shown)


def _check_finite(who, values):
    """ParameterError naming `who` (the body and its inputs) when a derived array of
    `values` ({what: array}) is not finite."""
    for what, a in values.items():
        a = np.asarray(a, dtype=np.float64)
        if not np.isfinite(a).all():
            bad = a[~np.isfinite(a)].flat[0]
            raise ParameterError(
                f"{who}: its {what} holds {bad}: expected values whose derived quantities "
                "(integrals, inertias, stiffnesses) are finite"
            )


def _link_keys(lk):
    if lk.flexible:
        return ("mass", "length", "bending_y.EI", "bending_z.EI", "torsion.GJ",
                "torsion.inertia")  # fmt: skip
    return ("mass", "length", "centre", "inertia")


def _check_link(lk, i, values, B=None):
    """A link's derived quantities (`values`, {what: array}) finite and, with `B` (its
    `beam_integrals`), its fastest clamped mode resolvable (`check_fastest_mode`)."""
    who = f"link {lk.name or i!r} ({_given(lk, _link_keys(lk))})"
    _check_finite(who, values)
    if B is None:
        return
    e = B["mode"][:, 3:]  # each mode's direction: mu pairs the planes, e_k . e_l parts them
    check_fastest_mode(who, B["K"], B["mu"] * (e @ e.T) + B["jj"])


#: The arrays of the compiled recursion (see `SpatialModel`).
Arrays = namedtuple(
    "Arrays",
    [
        "parent_flexible",  # int64 (L + 2,): frame i's parent is flexible (1) or rigid (0)
        "position",  # (L + 2, 3): joint i's position in the parent's axes (rigid parent)
        "rotation",  # (L + 2, 3, 3): joint i's fixed rotation in the parent's (tip) axes
        "axis",  # (L + 2, 3): joint i's axis in its frame; frame L + 1 is the output
        "rigid",  # (L + 1, 10): [m, S (3), Jxx, Jyy, Jzz, Jxy, Jxz, Jyz] about the origin
        "start",  # int64 (L + 1,): body b's first elastic coordinate in eta
        "count",  # int64 (L + 1,): body b's elastic coordinates
        "mode",  # (ne, 6): [m_k, s_k, j_k, e_k (3)]
        "tip_deflection",  # (ne, 3): the tip's displacement per unit eta_k
        "tip_rotation",  # (ne, 3): the tip's rotation angles gamma per unit eta_k
        "mu",  # (ne, ne): int phi_k phi_l dm within a link
        "jj",  # (ne, ne): int j chi_k chi_l dx within a link
        "K",  # (ne, ne): the stiffness of the elastic coordinates
        "G",  # (nv, nu): the input matrix, Q = G u
    ],
)


def torsion_shapes(n_modes, x, L, derivative=0, family="sines"):
    """N torsion shapes at the abscissae x (or their derivative), (N, n).

    ``"sines"``: the clamped-free shaft's modes ``sin((2k - 1) pi x / 2L)``, k = 1..N, each
    with zero twist rate at the tip; ``"linear"``: ``x / L`` and then the first N - 1 of
    them, so that the twist rate at the tip is free (a body beyond the tip loads it).
    """
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    sines = n_modes - 1 if family == "linear" else n_modes
    beta = (2 * np.arange(1, sines + 1) - 1) * math.pi / (2 * L)
    arg = np.outer(beta, x)
    if derivative == 0:
        out = np.sin(arg)
        linear = x[None, :] / L
    elif derivative == 1:
        out = beta[:, None] * np.cos(arg)
        linear = np.full((1, x.size), 1.0 / L)
    else:
        raise ValueError(f"derivative = {derivative!r}: expected 0 or 1")
    return np.vstack([linear, out]) if family == "linear" else out


@dataclass(frozen=True, eq=False)
class SampledShapes:
    """One set of a flexible link's shapes (a bending plane's or torsion's), sampled.

    Attributes
    ----------
    values : (n, p) ndarray
        phi_k (bending) or chi_k (torsion) at the quadrature abscissae of the `LinkShapes`.
    derivative : (n, p) ndarray
        There too: the curvature phi_k'' (bending) or the twist rate chi_k' (torsion), which
        the strain energy integrates (docs/spatial.md §3).
    tip : (n,) ndarray
        phi_k(L) or chi_k(L).
    tip_slope : (n,) ndarray or None
        phi_k'(L) (bending; None for torsion).
    actuators : (n, m) ndarray or None
        phi_k' at the plane's m actuator abscissae: the piezo columns of G (bending; None
        for torsion, which has no actuators).
    """

    values: np.ndarray
    derivative: np.ndarray
    tip: np.ndarray
    tip_slope: np.ndarray | None = None
    actuators: np.ndarray | None = None

    @property
    def n(self):
        """The elastic coordinates of this set."""
        return self.values.shape[0]


@dataclass(frozen=True, eq=False)
class LinkShapes:
    """A basis of a flexible link's deformation, sampled for quadrature (docs/spatial.md §3).

    Any basis clamped at the link's root: its modes (`modal_shapes`, what the model uses) or
    piecewise ones such as beam elements on a composite rule
    (``spacerobot.studies.spatial_convergence``). `beam_integrals` reads nothing else.

    Attributes
    ----------
    x, weights : (p,) ndarray
        Abscissae on [0, L] [m] and weights [m]: ``int f dx = weights @ f(x)``.
    bending_y, bending_z, torsion : SampledShapes or None
        The link's sets, where it has them (its eta lists them in this order).
    """

    x: np.ndarray
    weights: np.ndarray
    bending_y: SampledShapes | None = None
    bending_z: SampledShapes | None = None
    torsion: SampledShapes | None = None

    @property
    def n(self):
        """The link's elastic coordinates."""
        return sum(s.n for s in (self.bending_y, self.bending_z, self.torsion) if s is not None)


def modal_shapes(link, nodes=QUADRATURE_NODES):
    """A flexible link's own shapes (`shape_functions`, `torsion_shapes`) on a Gauss rule.

    Parameters
    ----------
    link : SpatialLink
        A flexible link: its planes' modes, families and actuators, its torsion's.
    nodes : int
        Gauss-Legendre nodes on [0, L].

    Returns
    -------
    LinkShapes
    """
    L = link.length
    t, w = gauss_legendre(int(nodes))
    x = 0.5 * L * (t + 1.0)
    w = 0.5 * L * w
    planes = {}
    for key in ("bending_y", "bending_z"):
        plane = getattr(link, key)
        if plane is None:
            continue
        N, fam = plane.modes, plane.shapes
        xa = (
            np.array(plane.actuators, dtype=np.float64)
            if plane.actuators is not None
            else default_actuators(N, L)
        )
        planes[key] = SampledShapes(
            values=shape_functions(N, x, L, 0, fam),
            derivative=shape_functions(N, x, L, 2, fam),
            tip=shape_functions(N, L, L, 0, fam)[:, 0],
            tip_slope=shape_functions(N, L, L, 1, fam)[:, 0],
            actuators=shape_functions(N, xa, L, 1, fam),
        )
    if link.torsion is not None:
        N, fam = link.torsion.modes, link.torsion.shapes
        planes["torsion"] = SampledShapes(
            values=torsion_shapes(N, x, L, 0, fam),
            derivative=torsion_shapes(N, x, L, 1, fam),
            tip=torsion_shapes(N, L, L, 0, fam)[:, 0],
        )
    return LinkShapes(x=x, weights=w, **planes)


def _check_shapes(link, shapes):
    """ParameterError unless `shapes` has exactly the link's sets, each sampled at its x."""
    p = shapes.x.shape[0]
    for key in ("bending_y", "bending_z", "torsion"):
        has, given = getattr(link, key) is not None, getattr(shapes, key)
        if has != (given is not None):
            raise ParameterError(
                f"link {link.name!r}: shapes.{key} is {'missing' if has else 'given'}: expected "
                f"the sets of the link's deformation ({key} {'given' if has else 'absent'})"
            )
        if given is not None and not given.values.shape == given.derivative.shape == (given.n, p):
            raise ParameterError(
                f"link {link.name!r}: shapes.{key}: values {given.values.shape} and derivative "
                f"{given.derivative.shape}: expected ({given.n}, {p}), one column per abscissa"
            )


def beam_integrals(link, nodes=QUADRATURE_NODES, shapes=None):
    """The integrals of one flexible link (docs/spatial.md §3), by quadrature.

    Parameters
    ----------
    link : SpatialLink
        A flexible link (mass, length, EI of each plane, GJ and inertia of its torsion).
    nodes : int
        Gauss-Legendre nodes of the link's own shapes (`modal_shapes`).
    shapes : LinkShapes, optional
        Another basis (the link's own modes by default), with the link's sets.

    Returns
    -------
    dict
        ``rigid`` (10,), ``mode`` (n, 6), ``tip_deflection`` and ``tip_rotation`` (n, 3),
        ``mu``, ``jj`` and ``K`` (n, n), ``actuators`` (n, m) (the piezo columns of G).
    """
    L, m = link.length, link.mass
    rho = m / L
    if shapes is None:
        shapes = modal_shapes(link, nodes)
    else:
        _check_shapes(link, shapes)
    x, w = shapes.x, shapes.weights
    planes = []  # (direction, EI, sampled shapes)
    if link.bending_y is not None:
        planes.append(("y", link.bending_y.EI, shapes.bending_y))
    if link.bending_z is not None:
        planes.append(("z", link.bending_z.EI, shapes.bending_z))
    n = shapes.n
    mode = np.zeros((n, 6))
    tipd = np.zeros((n, 3))
    tipr = np.zeros((n, 3))
    K = np.zeros((n, n))
    mu = np.zeros((n, n))
    jj = np.zeros((n, n))
    disp = np.zeros((0, x.size))
    act_cols = []
    k0 = 0
    for tag, EI, s in planes:
        N = s.n
        phi, phi2 = s.values, s.derivative
        e = np.array([0.0, 1.0, 0.0] if tag == "y" else [0.0, 0.0, 1.0])
        sl = slice(k0, k0 + N)
        mode[sl, 0] = rho * (phi @ w)
        mode[sl, 1] = rho * (phi @ (w * x))
        mode[sl, 3:] = e
        tipd[sl] = np.outer(s.tip, e)
        # gamma = [torsion, -w'(L), v'(L)] (derive.spatial.tip_rotation)
        if tag == "y":
            tipr[sl, 2] = s.tip_slope
        else:
            tipr[sl, 1] = -s.tip_slope
        Kp = EI * (phi2 * w) @ phi2.T
        K[sl, sl] = 0.5 * (Kp + Kp.T)
        disp = np.vstack([disp, phi])
        cols = np.zeros((n, s.actuators.shape[1]))
        cols[sl] = s.actuators
        act_cols.append(cols)
        k0 += N
    nd = k0  # displacement modes first
    if nd:
        M = rho * (disp * w) @ disp.T
        mu[:nd, :nd] = 0.5 * (M + M.T)
    if link.torsion is not None:
        tor, s = link.torsion, shapes.torsion
        chi, dchi = s.values, s.derivative
        sl = slice(k0, k0 + s.n)
        mode[sl, 2] = tor.inertia * (chi @ w)
        tipr[sl, 0] = s.tip
        J = tor.inertia * (chi * w) @ chi.T
        jj[sl, sl] = 0.5 * (J + J.T)
        Kt = tor.GJ * (dchi * w) @ dchi.T
        K[sl, sl] = 0.5 * (Kt + Kt.T)
    axial = link.torsion.inertia * L if link.torsion is not None else 0.0
    rigid = np.array([m, m * L / 2, 0, 0, axial, m * L * L / 3, m * L * L / 3, 0, 0, 0])
    actuators = np.hstack(act_cols) if act_cols else np.zeros((n, 0))
    return {
        "rigid": rigid,
        "mode": mode,
        "tip_deflection": tipd,
        "tip_rotation": tipr,
        "mu": mu,
        "jj": jj,
        "K": K,
        "actuators": actuators,
    }


def _rigid_about_origin(mass, centre, inertia):
    """[m, S, Jxx, Jyy, Jzz, Jxy, Jxz, Jyz] about the origin of a body with these values."""
    c = np.asarray(centre, dtype=np.float64)
    J = np.asarray(inertia) + mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]])


class SpatialModel(Described):
    """Constants of one spatial robot, shared by every run and never changed.

    Parameters
    ----------
    description : SpatialDescription or str
        A description, or the name of a shipped one or a file path.
    shapes : dict, optional
        {link index i (1-based): LinkShapes}: another basis of flexible link i than its
        own modes (`beam_integrals`); the elastic coordinates are then that basis's, and
        `n_elastic`, `nq`, `nv` and `nu` count them.

    Attributes
    ----------
    description : SpatialDescription
    n_links, n_elastic, nq, nv, nu : int
    arrays : Arrays
        What the compiled recursion reads.
    K : ndarray (nv, nv)
        The stiffness matrix (its elastic block ``arrays.K``).
    G : ndarray (nv, nu)
    """

    def __init__(self, description, shapes=None):
        if not isinstance(description, SpatialDescription):
            description = load_spatial(description)
        try:
            self._build(description, {} if shapes is None else dict(shapes))
        except ParameterError as exc:  # a derived quantity: the file named first
            where = description.source or description.name
            raise ParameterError(f"{where}: {exc}" if where else str(exc)) from None

    def _build(self, description, shapes):
        self.description = d = description
        L = d.n_links
        flexible = [i for i, lk in enumerate(d.links, start=1) if lk.flexible]
        if not set(shapes) <= set(flexible):
            raise ParameterError(
                f"shapes for links {sorted(shapes)}: expected flexible links, of {flexible}"
            )
        with np.errstate(all="ignore"):  # refused below, naming the link
            integrals = {i: beam_integrals(d.links[i - 1], shapes=shapes.get(i)) for i in flexible}
        ne = sum(B["mode"].shape[0] for B in integrals.values())
        self.n_links, self.n_elastic, self.nq, self.nv = L, ne, 7 + L + ne, 6 + L + ne
        parent_flexible = np.zeros(L + 2, dtype=np.int64)
        position = np.zeros((L + 2, 3))
        rotation = np.zeros((L + 2, 3, 3))
        axis = np.zeros((L + 2, 3))
        rigid = np.zeros((L + 1, 10))
        start = np.zeros(L + 1, dtype=np.int64)
        count = np.zeros(L + 1, dtype=np.int64)
        mode = np.zeros((ne, 6))
        tipd = np.zeros((ne, 3))
        tipr = np.zeros((ne, 3))
        mu = np.zeros((ne, ne))
        jj = np.zeros((ne, ne))
        K = np.zeros((ne, ne))
        b = d.base
        with np.errstate(all="ignore"):  # refused below, naming the base
            rigid[0] = _rigid_about_origin(b.mass, b.centre, b.inertia)
        _check_finite(
            f"base (mass = {b.mass!r}, centre = {list(b.centre)!r}, inertia = "
            f"{b.inertia.tolist()!r})",
            {"inertia about its origin": rigid[0]},
        )
        piezo = []
        k0 = 0
        for i, lk in enumerate(d.links, start=1):
            parent = d.links[i - 2] if i > 1 else None
            parent_flexible[i] = int(parent is not None and parent.flexible)
            if lk.joint.position is not None:
                position[i] = lk.joint.position
            elif parent is not None:
                position[i] = (parent.length, 0.0, 0.0)
            rotation[i] = lk.joint.rotation
            axis[i] = lk.joint.axis
            start[i] = k0
            if lk.flexible:
                B = integrals[i]
                _check_link(lk, i, {
                    "rigid integrals": B["rigid"], "modal integrals": B["mode"],
                    "mass matrix": B["mu"], "torsion inertia": B["jj"], "stiffness": B["K"],
                    "tip values": B["tip_deflection"], "tip rotations": B["tip_rotation"],
                    "actuator columns": B["actuators"],
                }, B)  # fmt: skip
                n = B["mode"].shape[0]
                sl = slice(k0, k0 + n)
                rigid[i] = B["rigid"]
                count[i] = n
                mode[sl], tipd[sl], tipr[sl] = B["mode"], B["tip_deflection"], B["tip_rotation"]
                mu[sl, sl], jj[sl, sl], K[sl, sl] = B["mu"], B["jj"], B["K"]
                cols = np.zeros((ne, B["actuators"].shape[1]))
                cols[sl] = B["actuators"]
                piezo.append(cols)
                k0 += n
            else:
                with np.errstate(all="ignore"):
                    rigid[i] = _rigid_about_origin(lk.mass, lk.centre, lk.inertia)
                _check_link(lk, i, {"inertia about its joint": rigid[i]})
                if i == L and d.payload is not None:
                    p = d.payload
                    with np.errstate(all="ignore"):
                        carried = _rigid_about_origin(p.mass, (lk.length, 0.0, 0.0), p.inertia)
                    _check_finite(
                        f"payload (mass = {p.mass!r}, inertia = {p.inertia.tolist()!r}) at the "
                        f"far end of link {lk.name or i!r} (length = {lk.length!r})",
                        {"inertia about the link's joint": carried},
                    )
                    rigid[i] += carried
        last = d.links[-1]
        parent_flexible[L + 1] = int(last.flexible)
        position[L + 1] = (last.length, 0.0, 0.0) if d.output is None else d.output
        rotation[L + 1] = np.eye(3)
        nr = 6 + L
        piezo = np.hstack(piezo) if piezo else np.zeros((ne, 0))
        self.nu = nr + piezo.shape[1]
        G = np.zeros((self.nv, self.nu))
        G[:nr, :nr] = np.eye(nr)
        G[nr:, nr:] = piezo
        self.K = np.zeros((self.nv, self.nv))
        self.K[nr:, nr:] = K
        self.G = G
        self.arrays = Arrays(
            parent_flexible, position, rotation, axis, rigid, start, count, mode, tipd, tipr,
            mu, jj, K, G,
        )  # fmt: skip
        for a in self.arrays:
            a.flags.writeable = False

    @property
    def n_rigid(self):
        """Generalized speeds of the rigid motion: 6 of the base and one per joint."""
        return 6 + self.n_links

    def body_of(self, k):
        """The body of speed k and its inputs, for messages: the base's six, the link a
        joint turns (and what it carries), the link an elastic coordinate deforms."""
        d, nr = self.description, self.n_rigid
        if k < 6:
            b = d.base
            return (f"base (mass = {b.mass!r}, centre = {list(b.centre)!r}, inertia = "
                    f"{b.inertia.tolist()!r})")  # fmt: skip
        if k < nr:
            i = k - 5
        else:
            e = k - nr
            i = next(
                i
                for i in range(1, self.n_links + 1)
                if self.arrays.start[i] <= e < self.arrays.start[i] + self.arrays.count[i]
            )
        lk = d.links[i - 1]
        return f"link {lk.name or i!r} ({_given(lk, _link_keys(lk))})"

    def check_rest_mass(self, data):
        """`spacerobot.model.protocol.check_rest_mass` of M at the zero configuration, by the
        compiled recursion in `data` (the facade's buffers), once per model."""
        if getattr(self, "_rest_checked", False):
            return
        from spacerobot.model.spatial import dynamics

        with np.errstate(all="ignore"):
            dynamics.mass_and_bias(self.zero_configuration(), np.zeros(self.nv), self.arrays, data)
        check_rest_mass(self, data.M)
        self._rest_checked = True

    def create_data(self):
        """New buffers for the recursion (``spacerobot.model.spatial.dynamics.workspace``)."""
        from spacerobot.model.spatial import dynamics

        return dynamics.workspace(self)

    def zero_configuration(self):
        """q at the origin, base axes inertial, every angle and deflection zero."""
        q = np.zeros(self.nq)
        q[3] = 1.0
        return q

    def __repr__(self):
        return f"SpatialModel({self.description.key!r}, nq={self.nq}, nv={self.nv})"
