"""Modal convergence of a spatial robot: its shapes against a finite-element reference.

The spatial counterpart of `spacerobot.studies.convergence` (docs/convergence.md): how many
bending shapes per plane and torsion shapes per flexible link a spatial robot needs, and
which families. For the linearised robot at rest (zero deflection, joint angles zero unless
given, no rates) the equations of motion (docs/spatial.md §4) reduce to

    M x'' + K x = 0,    M = M(q_rest) (`spacerobot.model.spatial.dynamics.mass_and_bias`),

K the stiffness of the elastic coordinates (docs/spatial.md §3), x the generalized speeds'
coordinates ``[base (6), th_1..th_L, eta]``. As in the planar study the frequencies are
those of the elastic coordinates with the rigid ones held (base held, joints locked:
``M_s = M_ee``) and free (a floating base and joints without torque: ``M_s`` the Schur
complement ``M_ee - M_er M_rr^-1 M_re``), by the planar `linear_modes`.

Bases
-----
The model's integrals take any basis of a flexible link sampled at quadrature nodes
(`spacerobot.model.spatial.model.LinkShapes`, `beam_integrals`), so one code path serves
both sides:

- the models compared: N shapes per bending plane of a family of
  `spacerobot.model.modes.FAMILIES` and N_t torsion shapes of a family of
  `TORSION_FAMILIES` (`with_counts`), the link's own modal shapes on the 64-node Gauss
  rule, i.e. exactly the model the robot runs;
- the reference (`element_shapes`): on E equal elements, cubic Hermite beam elements in
  each bending plane (the planar `hermite_basis`: nodal w and w', clamped at the root) and
  linear elements for torsion (nodal twist, clamped at the root), on 4 Gauss points per
  element, which integrate every mass and stiffness integrand exactly. It is a conforming
  Rayleigh-Ritz basis of the same kinetic and strain energies, so its frequencies converge
  from above: at order h^4 in bending and h^2 in torsion.

The reference
-------------
`spatial_reference` computes the frequencies at E/4, E/2 and E elements and extrapolates
those of (E/2, E) (`richardson`) with the order of the slowest elements (2 when a link
twists, else 4); the change of that extrapolation from (E/4, E/2) is its error estimate, as
in the planar reference. Independent checks (tests/test_spatial_convergence.py): one
flexible link clamped at a held base carrying a tip body, against the exact clamped-free
beam with a tip mass (`clamped_tip_mass_frequencies` of the planar study) in bending and
the exact clamped-free shaft with a tip rotary inertia (`clamped_tip_inertia_frequencies`)
in torsion.

The study
---------
`spatial_study` runs, per bending family and torsion family, N = 1..8 shapes per plane and
per torsion set (the table), the robot's own counts, and the grid of (N, N_t) for the
smallest counts whose first `FREQUENCIES` free frequencies are within `TOLERANCE` of the
reference (`smallest_counts`).
"""

from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError, SolverError, check_count, check_vector
from spacerobot.model.chain import MAX_MODES
from spacerobot.model.modes import FAMILIES
from spacerobot.model.spatial.description import TORSION_FAMILIES
from spacerobot.model.spatial.model import LinkShapes, SampledShapes, SpatialModel, modal_shapes
from spacerobot.studies.convergence import (
    check_families,
    check_modes,
    check_reference,
    hermite_basis,
    linear_modes,
    load_study_description,
    markdown_table,
    richardson,
    short_e,
)

__all__ = [
    "TOLERANCE",
    "element_shapes",
    "SpatialRest",
    "rest_linearisation",
    "frequencies",
    "with_counts",
    "clamped_tip_inertia_frequencies",
    "SpatialReference",
    "spatial_reference",
    "smallest_counts",
    "check_spatial_study",
    "spatial_study",
    "format_spatial_table",
]

#: Elements per flexible link of the reference (E; the meshes E/4, E/2, E).
SPATIAL_ELEMENTS = 64

#: Frequencies compared per robot (held and free).
FREQUENCIES = 5

#: The recommendation's bound on the first `FREQUENCIES` free frequencies' relative error.
TOLERANCE = 0.01

TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------- bases


def element_shapes(link, elements):
    """Finite elements on a spatial flexible link, clamped at its root.

    Parameters
    ----------
    link : SpatialLink
        A flexible link.
    elements : int
        E equal elements. A bending plane's coordinates are ``[w_1, w_1', ..., w_E, w_E']``
        at the nodes ``j L / E``, j = 1..E (the planar `hermite_basis`); torsion's are the
        twists ``[t_1, ..., t_E]`` there, linear on each element.

    Returns
    -------
    LinkShapes
        On the Hermite basis's 4 Gauss points per element. The planes have no actuator
        columns: the reference needs no inputs.
    """
    E = check_count(elements, "elements")
    beam = hermite_basis(link, E)
    planes = {
        key: SampledShapes(
            values=beam.values,
            derivative=beam.curvatures,
            tip=beam.tip,
            tip_slope=beam.tip_slope,
            actuators=np.zeros((beam.n, 0)),
        )
        for key in ("bending_y", "bending_z")
        if getattr(link, key) is not None
    }
    if link.torsion is not None:
        h = link.length / E
        element = np.repeat(np.arange(E), beam.x.size // E)  # each abscissa's element
        s = beam.x / h - element  # its local abscissa in [0, 1]
        columns = np.arange(beam.x.size)
        hats = np.zeros((E + 1, beam.x.size))  # node 0's row, clamped, dropped below
        rates = np.zeros_like(hats)
        hats[element, columns], hats[element + 1, columns] = 1.0 - s, s
        rates[element, columns], rates[element + 1, columns] = -1.0 / h, 1.0 / h
        tip = np.zeros(E)
        tip[-1] = 1.0
        planes["torsion"] = SampledShapes(values=hats[1:], derivative=rates[1:], tip=tip)
    return LinkShapes(x=beam.x, weights=beam.weights, **planes)


# --------------------------------------------------------------------- at rest


@dataclass(frozen=True, eq=False)
class SpatialRest:
    """The linearised spatial robot at rest: ``M x'' + K x = 0`` (module notes).

    Attributes
    ----------
    M, K : (nv, nv) ndarray
        The mass matrix at rest (`mass_and_bias`) and the stiffness matrix.
    n_rigid : int
        The rigid speeds (6 of the base, one per joint) come first.
    strain : (r, nv - n_rigid) ndarray
        A factor of the elastic block, ``K_e = strain^T strain``: ``sqrt(EI w_k) phi''(x_k)``
        of each plane and ``sqrt(GJ w_k) chi'(x_k)`` at the quadrature points (what
        `linear_modes` works on).
    """

    M: np.ndarray
    K: np.ndarray
    n_rigid: int
    strain: np.ndarray

    @property
    def n(self):
        return self.M.shape[0]


def _rest_configuration(model, angles):
    q = model.zero_configuration()
    if angles is not None:
        q[7 : 7 + model.n_links] = check_vector(angles, model.n_links, "angles [th_1..th_L]")
    return q


def rest_linearisation(description, shapes=None, angles=None):
    """M, K and the strain factor of a spatial robot at rest, for any bases of its links.

    Parameters
    ----------
    description : SpatialDescription
    shapes : dict, optional
        {link index i: LinkShapes} (`element_shapes`); each flexible link's own modal shapes
        (`modal_shapes`) where not given.
    angles : (L,) array_like, optional
        The joint angles of the rest configuration (zeros by default).

    Returns
    -------
    SpatialRest
    """
    from spacerobot.model.spatial import dynamics

    shapes = dict(shapes or {})
    for i, lk in enumerate(description.links, start=1):
        if lk.flexible and i not in shapes:
            shapes[i] = modal_shapes(lk)
    model = SpatialModel(description, shapes)
    W = model.create_data()
    dynamics.mass_and_bias(_rest_configuration(model, angles), np.zeros(model.nv), model.arrays, W)
    nr, A = model.n_rigid, model.arrays
    rows = []
    for i, lk in enumerate(description.links, start=1):
        if not lk.flexible:
            continue
        s, k0 = shapes[i], A.start[i]
        sets = [(s.bending_y, lk.bending_y and lk.bending_y.EI),
                (s.bending_z, lk.bending_z and lk.bending_z.EI),
                (s.torsion, lk.torsion and lk.torsion.GJ)]  # fmt: skip
        for sampled, modulus in sets:  # eta's order (docs/spatial.md §2)
            if sampled is None:
                continue
            block = np.zeros((s.x.size, model.n_elastic))
            block[:, k0 : k0 + sampled.n] = (
                np.sqrt(modulus * s.weights)[:, None] * sampled.derivative.T
            )
            rows.append(block)
            k0 += sampled.n
    M = W.M.copy()
    return SpatialRest(M=0.5 * (M + M.T), K=model.K, n_rigid=nr, strain=np.vstack(rows))


def frequencies(rest, held=True):
    """The natural frequencies [Hz] of `rest`, ascending: held (``M_s = M_ee``) or free."""
    return linear_modes(rest, locked=held).omega / TWO_PI


def with_counts(description, family, modes, torsion_family="sines", torsion_modes=None):
    """`description` with `modes` shapes of `family` per bending plane of each flexible link
    and `torsion_modes` (default `modes`) of `torsion_family` in torsion (actuators at their
    default abscissae ``j L / N``)."""
    torsion_modes = modes if torsion_modes is None else torsion_modes
    links = []
    for lk in description.links:
        if lk.flexible:
            changes = {
                key: dataclasses.replace(
                    getattr(lk, key), modes=modes, shapes=family, actuators=None
                )
                for key in ("bending_y", "bending_z")
                if getattr(lk, key) is not None
            }
            if lk.torsion is not None:
                changes["torsion"] = dataclasses.replace(
                    lk.torsion, modes=torsion_modes, shapes=torsion_family
                )
            lk = dataclasses.replace(lk, **changes)
        links.append(lk)
    return dataclasses.replace(description, links=tuple(links))


# ---------------------------------------------------------------- the reference


def clamped_tip_inertia_frequencies(link, tip_inertia, count=FREQUENCIES):
    """The first torsion frequencies of a clamped-free uniform shaft carrying a tip inertia.

    Parameters
    ----------
    link : SpatialLink
        A flexible link with torsion (GJ, inertia = rho I_p per length, length L).
    tip_inertia : float
        J_t > 0 [kg m^2], the tip body's moment of inertia about the link's x axis.
    count : int

    Returns
    -------
    (count,) ndarray
        [Hz]. The twist ``t(x) = sin(beta x)`` solves ``GJ t'' + omega^2 rho I_p t = 0`` with
        ``beta^2 = omega^2 rho I_p / GJ``, and the tip body's moment ``GJ t'(L) =
        omega^2 J_t t(L)`` gives ``beta L tan(beta L) = rho I_p L / J_t``; root k of
        ``b sin b - mu cos b`` (mu the inertia ratio) lies in ((k - 1) pi, (k - 1/2) pi),
        where it changes sign, and is refined by brentq to a few ulp.
    """
    from scipy.optimize import brentq  # SciPy: loaded by a study, not by --help

    if link.torsion is None:
        raise ParameterError(f"link {link.name!r}: expected a link with torsion, got none")
    count = check_count(count, "count")
    if isinstance(tip_inertia, bool) or not (
        isinstance(tip_inertia, (int, float, np.floating))
        and math.isfinite(tip_inertia)
        and tip_inertia > 0.0
    ):
        raise ParameterError(f"tip_inertia = {tip_inertia!r}: expected a finite J_t > 0 [kg m^2]")
    tor, L = link.torsion, link.length
    mu = tor.inertia * L / tip_inertia
    g = lambda b: b * math.sin(b) - mu * math.cos(b)  # noqa: E731
    roots = []
    for k in range(1, count + 1):
        a, b = (k - 1) * math.pi, (k - 0.5) * math.pi
        if g(a) * g(b) >= 0.0:
            raise SolverError(f"tip-inertia equation: no sign change on root {k}'s interval")
        roots.append(brentq(g, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps))
    beta = np.array(roots) / L
    return beta * math.sqrt(tor.GJ / tor.inertia) / TWO_PI


@dataclass(frozen=True, eq=False)
class SpatialReference:
    """The finite-element reference of one spatial robot (`spatial_reference`).

    Attributes
    ----------
    elements : int
        E, the finest mesh (elements per flexible link).
    order : int
        The extrapolation's order: 2 when a link twists (linear elements), else 4.
    n : int
        The E-element model's generalized speeds.
    held, free : (count,) ndarray or None
        The first frequencies [Hz], `richardson` of E/2 and E elements (None: not asked for).
    held_error, free_error : (count,) ndarray or None
        Their estimated relative error: the change of the extrapolation from (E/4, E/2).
    """

    elements: int
    order: int
    n: int
    held: np.ndarray
    free: np.ndarray
    held_error: np.ndarray
    free_error: np.ndarray


def spatial_reference(
    description, elements=SPATIAL_ELEMENTS, count=FREQUENCIES, angles=None, kinds=("held", "free")
):
    """The reference of the study: `element_shapes` at E/4, E/2 and E elements per link.

    Parameters
    ----------
    description : SpatialDescription
    elements : int
        E, a multiple of 4 (checked by the planar `check_reference`).
    count : int
        Frequencies kept, held and free.
    angles : (L,) array_like, optional
    kinds : tuple of str
        ``"held"``, ``"free"`` or both: the frequencies computed (the others are None; a
        body without inertia about its joint has no free frequencies: M_rr is singular).

    Returns
    -------
    SpatialReference
    """
    count = check_count(count, "count")
    E = check_reference(description, elements, count)
    meshes = (E // 4, E // 2, E)
    order = 2 if any(lk.flexible and lk.torsion is not None for lk in description.links) else 4
    values, n = {}, 0
    for e in meshes:
        shapes = {
            i: element_shapes(lk, e) for i, lk in enumerate(description.links, start=1)
            if lk.flexible
        }  # fmt: skip
        rest = rest_linearisation(description, shapes, angles)
        n = rest.n
        values[e] = {key: frequencies(rest, key == "held")[:count] for key in kinds}
    out = dict.fromkeys(("held", "free", "held_error", "free_error"))
    for key in kinds:
        coarse = richardson(values[meshes[0]][key], values[meshes[1]][key], order)
        fine = richardson(values[meshes[1]][key], values[E][key], order)
        out[key], out[f"{key}_error"] = fine, np.abs(fine - coarse) / fine
    return SpatialReference(elements=E, order=order, n=n, **out)


# ----------------------------------------------------------------------- study


def _errors(description, reference, angles, count):
    """(held, free) relative errors of the first `count` frequencies against `reference`."""
    rest = rest_linearisation(description, angles=angles)
    out = []
    for key in ("held", "free"):
        w = np.full(count, np.nan)
        f = frequencies(rest, key == "held")[:count]
        w[: f.size] = f
        out.append((w - getattr(reference, key)) / getattr(reference, key))
    return out


def _case(description, reference, angles, count, **counts):
    held, free = _errors(description, reference, angles, count)
    return {**counts, "held_error": _floats(held), "free_error": _floats(free)}


def _floats(a):
    return [float(v) if np.isfinite(v) else None for v in np.asarray(a, float).ravel()]


def _worst(errors):
    """The largest |error| of a case's list, infinite where a frequency is missing."""
    return max(math.inf if v is None else abs(v) for v in errors)


def smallest_counts(grid, planes, tolerance=TOLERANCE):
    """The cheapest case of `grid` whose free errors are all within `tolerance`.

    Parameters
    ----------
    grid : list of dict
        Cases of one bending and torsion family (``N``, ``N_torsion``, ``free_error``).
    planes : int
        Bending planes per link: a case's cost is ``planes N + N_torsion`` coordinates a link.

    Returns
    -------
    dict or None
        The case with the fewest coordinates, then the fewest bending shapes; None if none.
    """
    ok = [c for c in grid if _worst(c["free_error"]) <= tolerance]
    if not ok:
        return None
    return min(ok, key=lambda c: (planes * c["N"] + (c["N_torsion"] or 0), c["N"]))


def _planes(description):
    """(bending planes, twists) of the flexible links: the most of each over the links."""
    flexible = [lk for lk in description.links if lk.flexible]
    planes = max(
        sum(getattr(lk, k) is not None for k in ("bending_y", "bending_z")) for lk in flexible
    )
    return planes, any(lk.torsion is not None for lk in flexible)


def _own_counts(description):
    """The robot's own counts as a case's labels: its first flexible link's."""
    lk = next(lk for lk in description.links if lk.flexible)
    plane = lk.bending_y or lk.bending_z
    return {
        "family": plane.shapes if plane else "-",
        "N": plane.modes if plane else 0,
        "torsion": lk.torsion and lk.torsion.shapes,
        "N_torsion": lk.torsion and lk.torsion.modes,
    }


def check_spatial_study(
    robots, modes, families, torsion_families, elements=None, limits=None, names=None
):
    """The spatial study's inputs checked before any work: (descriptions, modes, families,
    torsion families, E). Every reference is checked by the planar `check_reference` (E a
    multiple of 4, enough coordinates, its estimate within `limits`). `names` maps
    ``"robots"``, ``"modes"``, ``"families"``, ``"torsion"`` and ``"elements"`` to how the
    messages name them.

    Raises
    ------
    ParameterError, ScenarioError
    """
    names = {"robots": "robots", "modes": "modes", "families": "shapes", "torsion": "torsion",
             "elements": "elements", **(names or {})}  # fmt: skip
    modes = check_modes(modes, names["modes"])
    families = check_families(families, names["families"])
    torsion_families = tuple(torsion_families)
    for f in torsion_families:
        if f not in TORSION_FAMILIES:
            raise ParameterError(
                f"{names['torsion']}: {f!r}: expected one of {', '.join(TORSION_FAMILIES)}"
            )
    if not torsion_families:
        raise ParameterError(
            f"{names['torsion']} = (): expected some of {', '.join(TORSION_FAMILIES)}"
        )
    robots = tuple(robots)
    if not robots:
        raise ParameterError(f"{names['robots']} = (): expected at least one robot description")
    descriptions = tuple(load_study_description(r, names["robots"], spatial=True) for r in robots)
    E = SPATIAL_ELEMENTS if elements is None else elements
    E = [check_reference(d, E, FREQUENCIES, limits, names["elements"]) for d in descriptions][0]
    return descriptions, modes, families, torsion_families, E


def spatial_study(
    robot,
    modes=tuple(range(1, MAX_MODES + 1)),
    families=FAMILIES,
    torsion_families=TORSION_FAMILIES,
    elements=SPATIAL_ELEMENTS,
    angles=None,
    count=FREQUENCIES,
):
    """The convergence of one spatial robot (module notes); a JSON-ready dict.

    Parameters
    ----------
    robot : SpatialDescription
    modes : sequence of int
        N values of the table, each in 1..8 (bending shapes per plane and torsion shapes).
    families : sequence of str
        Bending families (`FAMILIES`).
    torsion_families : sequence of str
        Torsion families (`TORSION_FAMILIES`), where a link twists.
    elements : int
        E of the reference.
    angles : (L,) array_like, optional
    count : int

    Returns
    -------
    dict
        ``robot``, ``key``; ``reference`` (E, order, n, held and free [Hz] with their error
        estimates); ``own``: the robot as described, labelled by its first flexible link's
        counts; ``table``: one case per family, torsion family and N; ``smallest``: per
        bending and torsion family, the `smallest_counts` of the grid N, N_t = 1..8.
    """
    d = robot
    ref = spatial_reference(d, elements, count, angles)
    planes, twists = _planes(d)
    torsions = tuple(torsion_families) if twists else (None,)
    cache = {}

    def case(family, N, torsion, Nt):
        key = (family, N, torsion, Nt)
        if key not in cache:
            dn = with_counts(d, family, N, torsion or "sines", Nt or 1)
            cache[key] = _case(dn, ref, angles, count, family=family, N=N, torsion=torsion,
                               N_torsion=Nt)  # fmt: skip
        return cache[key]

    table = [case(f, N, t, N if t else None) for f in families for t in torsions for N in modes]
    counts = range(1, MAX_MODES + 1)
    smallest = []
    for f in families:
        for t in torsions:
            grid = [
                case(f, N, t, Nt if t else None) for N in counts for Nt in (counts if t else [None])
            ]
            best = smallest_counts(grid, planes)
            smallest.append({"family": f, "torsion": t, "case": best})
    own = _case(d, ref, angles, count, **_own_counts(d))
    return {
        "robot": d.name,
        "key": d.key,
        "reference": {
            "basis": "cubic Hermite beam elements per bending plane"
            + (", linear elements in torsion" if twists else ""),
            "elements": ref.elements,
            "order": ref.order,
            "n": ref.n,
            "held": _floats(ref.held),
            "free": _floats(ref.free),
            "held_error_estimate": _floats(ref.held_error),
            "free_error_estimate": _floats(ref.free_error),
        },
        "own": own,
        "table": table,
        "smallest": smallest,
        "tolerance": TOLERANCE,
    }


# ---------------------------------------------------------------------- outputs


def _counts(c):
    t = "" if c["torsion"] is None else f", torsion {c['N_torsion']} {c['torsion']}"
    return f"{c['N']} {c['family']} per plane{t}"


def format_spatial_table(results):
    """The spatial study's tables in Markdown (printed by the command; docs/convergence.md)."""
    out = io.StringIO()
    for r in results:
        ref = r["reference"]
        k = len(ref["held"])
        print(f"\n### {r['robot']} ({r['key']})\n", file=out)
        print(
            f"Reference: {ref['basis']}, {ref['elements']} per flexible link, n = {ref['n']}; "
            f"extrapolated at order h^{ref['order']}.\n",
            file=out,
        )
        rows = []
        for key in ("held", "free"):
            rows.append([f"{key} [Hz]"] + [f"{v:.7g}" for v in ref[key]])
            rows.append([f"{key}: estimated relative error"]
                        + [short_e(v) for v in ref[f"{key}_error_estimate"]])  # fmt: skip
        markdown_table([""] + [f"f_{j + 1}" for j in range(k)], rows, out)
        head = ["bending", "N", "torsion", "N_t"]
        head += [f"held {j + 1}" for j in range(k)] + [f"free {j + 1}" for j in range(k)]

        def row(c):
            return (
                [c["family"], str(c["N"]), c["torsion"] or "-", str(c["N_torsion"] or "-")]
                + [short_e(v) for v in c["held_error"]]
                + [short_e(v) for v in c["free_error"]]
            )

        print("\nAs described (today's counts): relative error against the reference.\n", file=out)
        markdown_table(head, [row(r["own"])], out)
        print(
            f"\nThe smallest counts (per link) whose first {k} free frequencies are within "
            f"{r['tolerance']:.0%} (N, N_t in 1..{MAX_MODES}; fewest coordinates a link).\n",
            file=out,
        )
        rows = [
            row(s["case"]) if s["case"] is not None
            else [s["family"], "none", s["torsion"] or "-", "-"] + [""] * (2 * k)
            for s in r["smallest"]
        ]  # fmt: skip
        markdown_table(head, rows, out)
        print("\nFrequencies: relative error against the reference.\n", file=out)
        markdown_table(head, [row(c) for c in r["table"]], out)
    return out.getvalue()
