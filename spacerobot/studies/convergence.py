"""Modal convergence: the shape-function families against a finite-element reference.

How many shape functions per flexible link does the model need, and which
family? The study answers it for the linearised robot at rest (zero
deflection, all angles zero unless given, no rates), where the equations of
motion (2.19) reduce to

    M x'' + K x = Q(t),    M = M(q_rest) (2.12),   K (2.14, 2.15),   Q = G F (2.17)

and compares, for N = 1..8 functions of each family of
`spacerobot.model.modes.FAMILIES` on every flexible link, three things
against a converged reference:

- the natural frequencies, rigid coordinates locked and free
  (`spacerobot.model.robot.Robot.natural_frequencies`);
- the linear response to a bang-bang torque on one joint (`Manoeuvre`,
  `MANOEUVRES`: switching by steps, and by ramps of 0.1 s): the tip
  deflection ``u_i = Phi_i(L_i)^T xi_i`` of each flexible link (Eq. 2.9), a
  physical quantity whatever the basis, and the output point's
  displacement;
- the conditioning of the arm mass matrix ``E_i = rho int Phi Phi^T``, of
  the elastic block M_e and of M.

The reference
-------------
:func:`assemble_rest` builds M, K and the joint-torque columns of G of the
robot at rest numerically, for any basis of each flexible link
(`LinkBasis`), from the kinematics alone (docs/model.md §1): a material
point at abscissa x of link i is at ``root_i + C_i^T [x, w_i(x)]``, joint 1 at
``R + C0^T [0, L0]``, joint i + 1 at ``root_i + C_i^T [L_i, w_i(L_i)]``, and

    M = sum_k m_k J_k^T J_k                                             (2.12)

over point masses m_k with position Jacobians J_k (2 x n, by hand at rest):
the quadrature points of each flexible link, weighted by ``rho w_k``, and
each rigid body as two point masses with its mass, first moment and moment
of inertia about its reference point (these three numbers fix a planar rigid
body's kinetic energy); the payload is such a body at the far end of the
last link. ``K = blockdiag(0, EI_i int psi_i'' psi_i''^T)`` (2.15), and the
torque M_j on joint j does the virtual work ``M_j (dth_j - dth_(j-1) -
psi_(j-1)'(L_(j-1))^T dxi_(j-1))`` (2.16): +1 on th_j, -1 on th_(j-1), minus the
tip slope on the elastic coordinates of a flexible link j - 1.

With the robot's own shape functions (:func:`modal_basis`) the assembly
reproduces ``Robot.mass_matrix(q_rest)`` and G's joint columns to rounding
(tests/test_convergence.py), an independent check of the symbolic kernels.
With cubic Hermite beam elements (:func:`hermite_basis`: nodal w and w',
clamped at the link's root) it is the reference
(:func:`finite_element_reference`): a conforming Rayleigh-Ritz basis whose
frequencies converge from above at order h^4, extrapolated from E/2 and E
elements (`richardson`), their error estimated by the change of that
extrapolation from (E/4, E/2); the response is the E-element model's, its
error estimated by the change from E/2. For a chain with one flexible link
and the rest locked the reference is also checked against the exact clamped
beam carrying a tip mass (:func:`clamped_tip_mass_frequencies`).

Linear modes and the exact response
-----------------------------------
K vanishes on the rigid coordinates, so the rigid rows
``M_rr x_r'' + M_re x_e'' = b_r u`` give x_r'' in terms of x_e'', and the
elastic coordinates obey, with no zero frequency left,

    M_s x_e'' + K_e x_e = b_s u,   M_s = M_ee - M_er M_rr^-1 M_re,   b_s = b_e - M_er M_rr^-1 b_r

(free robot; locked: ``M_s = M_ee``, ``b_s = b_e``). :func:`linear_modes`
solves it by the singular values of a factor of K_e against M_s, which keep
the lowest frequencies accurate however high the highest one of a fine mesh
is. A torque piecewise constant or piecewise linear in time has an exact
response in these modes (:func:`linear_response`), and
``x_r = M_rr^-1 (b_r U(t) - M_re x_e)`` with U the double integral of the torque
(the robot starts at rest). Only the linearised motion is compared: the
nonlinear slewing terms of (2.19) are left out on both sides.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.polynomial.legendre import leggauss

from spacerobot.errors import (
    ParameterError,
    ScenarioError,
    SolverError,
    check_count,
    check_positive,
    check_vector,
)
from spacerobot.lazy import renamed
from spacerobot.model.chain import MAX_MODES
from spacerobot.model.description import Description, LinkBody, load_planar
from spacerobot.model.kinds import load_description
from spacerobot.model.modes import FAMILIES, check_family, shape_functions
from spacerobot.simulation.results import versions, write_text

__all__ = [
    "LinkBasis",
    "modal_basis",
    "hermite_basis",
    "RestLinearisation",
    "assemble_rest",
    "robot_rest_model",
    "LinearModes",
    "linear_modes",
    "Manoeuvre",
    "MANOEUVRES",
    "Response",
    "linear_response",
    "clamped_tip_mass_frequencies",
    "reference_model",
    "richardson",
    "Reference",
    "finite_element_reference",
    "check_reference",
    "reference_estimate",
    "response_errors",
    "single_flexible_tip_mass",
    "modal_case",
    "span_check",
    "study_robot",
    "check_modes",
    "check_families",
    "load_study_description",
    "convergence_study",
    "table_rows",
    "format_table",
    "write_outputs",
]

#: Elements per flexible link of the finite-element reference.
REFERENCE_ELEMENTS = 160

#: Frequencies compared per robot (locked and free).
FREQUENCIES = 4

#: Gauss points per element of a cubic Hermite beam: the mass integrand is of degree 6.
HERMITE_POINTS = 4

#: Segments and Gauss points per segment of the modal bases' composite rule (module notes of
#: `spacerobot.model.modes`: 64 nodes on [0, L] are converged; 16 x 8 leaves a wider margin and
#: is another rule than the one the modal integrals use).
MODAL_SEGMENTS, MODAL_POINTS = 16, 8

SKEW = np.array([[0.0, -1.0], [1.0, 0.0]])  # d/dth rotation(th) = SKEW rotation(th)


def rotation(th):
    """``C^T(th)``: body axes to inertial axes (docs/model.md §1)."""
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


# --------------------------------------------------------------------------- bases


@dataclass(frozen=True, eq=False)
class LinkBasis:
    """A basis of the lateral deflection of one flexible link, sampled for quadrature.

    ``w(x) = psi(x)^T xi`` (Eq. 2.10 for shape functions; nodal values for beam
    elements), clamped at the link's root: ``w(0) = w'(0) = 0``.

    Attributes
    ----------
    name : str
        E.g. ``"quasi-comparison N=5"`` or ``"hermite 80"``.
    x, weights : (p,) ndarray
        Quadrature abscissae on [0, L] [m] and weights [m]: ``int f dx = weights @ f(x)``.
    values, curvatures : (n, p) ndarray
        psi and psi'' at `x`.
    tip, tip_slope : (n,) ndarray
        psi(L) and psi'(L): the tip deflection is ``tip @ xi`` (Eq. 2.9).
    """

    name: str
    x: np.ndarray
    weights: np.ndarray
    values: np.ndarray
    curvatures: np.ndarray
    tip: np.ndarray
    tip_slope: np.ndarray

    @property
    def n(self):
        """Number of elastic coordinates of the link."""
        return self.values.shape[0]


def _composite_gauss(length, segments, points):
    """Abscissae and weights of a composite Gauss-Legendre rule on [0, length]."""
    t, w = leggauss(points)
    h = length / segments
    left = h * np.arange(segments)
    x = (left[:, None] + 0.5 * h * (t + 1.0)[None, :]).ravel()
    return x, np.tile(0.5 * h * w, segments)


def _flexible(link, who="link"):
    if not link.flexible:
        raise ParameterError(f"{who} {link.name!r}: expected a flexible link, got a rigid one")
    return link


def modal_basis(link, n_modes=None, family=None):
    """The shape functions of a flexible link (Eq. 2.11 and the other families).

    Parameters
    ----------
    link : LinkBody
        A flexible link of a description.
    n_modes : int, optional
        N functions; the link's own by default.
    family : str, optional
        One of `FAMILIES`; the link's own by default.

    Returns
    -------
    LinkBasis
        `spacerobot.model.modes.shape_functions` on a composite Gauss rule of
        ``MODAL_SEGMENTS x MODAL_POINTS`` nodes.
    """
    _flexible(link)
    N = link.n_modes if n_modes is None else n_modes
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or not 1 <= N <= MAX_MODES:
        raise ParameterError(f"n_modes = {N!r}: expected an int in 1..{MAX_MODES}")
    family = check_family(link.shapes if family is None else family)
    L = link.length
    x, w = _composite_gauss(L, MODAL_SEGMENTS, MODAL_POINTS)
    return LinkBasis(
        name=f"{family} N={N}",
        x=x,
        weights=w,
        values=shape_functions(N, x, L, 0, family),
        curvatures=shape_functions(N, x, L, 2, family),
        tip=shape_functions(N, L, L, 0, family)[:, 0],
        tip_slope=shape_functions(N, L, L, 1, family)[:, 0],
    )


def hermite_basis(link, elements):
    """Cubic Hermite beam elements on a flexible link, clamped at its root.

    Parameters
    ----------
    link : LinkBody
        A flexible link.
    elements : int
        E equal elements; the coordinates are ``[w_1, w_1', ..., w_E, w_E']`` at
        the nodes ``j L / E``, j = 1..E (node 0 is clamped: ``w = w' = 0``).

    Returns
    -------
    LinkBasis
        With ``HERMITE_POINTS`` Gauss points per element, which integrate the
        mass (degree 6) and stiffness (degree 2) integrands exactly.
    """
    _flexible(link)
    E = check_count(elements, "elements")
    L = link.length
    h = L / E
    t, w = leggauss(HERMITE_POINTS)
    s = 0.5 * (t + 1.0)  # local abscissa in [0, 1]
    # Hermite cubics on [0, 1] and their second derivatives (d/dx = d/ds / h)
    H = np.array(
        [
            1 - 3 * s**2 + 2 * s**3,
            h * (s - 2 * s**2 + s**3),
            3 * s**2 - 2 * s**3,
            h * (-(s**2) + s**3),
        ]
    )
    H2 = np.array([-6 + 12 * s, h * (-4 + 6 * s), 6 - 12 * s, h * (-2 + 6 * s)]) / h**2
    p = HERMITE_POINTS
    values = np.zeros((2 * E + 2, E * p))  # with node 0's two rows, dropped below
    curvatures = np.zeros_like(values)
    for e in range(E):
        values[2 * e : 2 * e + 4, e * p : (e + 1) * p] = H
        curvatures[2 * e : 2 * e + 4, e * p : (e + 1) * p] = H2
    x = (h * np.arange(E)[:, None] + h * s[None, :]).ravel()
    tip = np.zeros(2 * E)
    tip[-2] = 1.0
    tip_slope = np.zeros(2 * E)
    tip_slope[-1] = 1.0
    return LinkBasis(
        name=f"hermite {E}",
        x=x,
        weights=np.tile(0.5 * h * w, E),
        values=values[2:],
        curvatures=curvatures[2:],
        tip=tip,
        tip_slope=tip_slope,
    )


# --------------------------------------------------------------------- assembly


@dataclass(frozen=True, eq=False)
class RestLinearisation:
    """The linearised robot at rest: ``M x'' + K x = B u`` (Eqs. 2.12-2.17 at q_e = 0).

    Attributes
    ----------
    M, K : (n, n) ndarray
        Mass matrix at rest and stiffness matrix.
    B : (n, L) ndarray
        Column j - 1: the generalized force of a unit torque on joint j (Eq. 2.16).
    n_rigid : int
        The rigid coordinates ``x0, y0, th0..thL`` come first.
    slices : dict
        {link index i: slice of x holding link i's elastic coordinates}.
    tips : dict
        {link index i: (n,) row}: the tip deflection ``u_i = tips[i] @ x`` (Eq. 2.9).
    output : (2, n) ndarray
        d[x_e, y_e]/dx: the output point's displacement is ``output @ x``.
    strain : (r, n - n_rigid) ndarray
        A factor of the elastic block, ``K_e = strain^T strain``: the curvatures
        ``sqrt(EI w_k) psi''(x_k)`` at the quadrature points of an assembled model,
        the Cholesky factor of K_e for a `Robot`'s (`linear_modes` works on it).
    """

    M: np.ndarray
    K: np.ndarray
    B: np.ndarray
    n_rigid: int
    slices: dict
    tips: dict
    output: np.ndarray
    strain: np.ndarray

    @property
    def n(self):
        return self.M.shape[0]


def _rigid_points(m, S, I):  # noqa: E741
    """Two point masses (body axes) with mass m, first moment S (2-vector) and inertia I.

    Masses m/2 at a +- b, ``a = S / m``, ``|b|^2 = I / m - |a|^2``: sum m = m,
    sum m r = S, sum m |r|^2 = I.
    """
    a = np.asarray(S, float) / m
    b2 = max(I / m - a @ a, 0.0)  # >= 0 by Description's checks; rounding at equality
    b = np.array([0.6, 0.8]) * math.sqrt(b2)
    return np.array([m / 2, m / 2]), np.array([a + b, a - b])


def _check_angles(angles, n_angles):
    if angles is None:
        return np.zeros(n_angles)
    return check_vector(angles, n_angles, "angles [th0..thL]")


def assemble_rest(description, bases, angles=None):
    """M, K and the joint-torque columns of G at rest, by point masses, for any bases.

    Parameters
    ----------
    description : Description
        The robot (base, links, payload); `bases` replaces the shape
        functions of its flexible links.
    bases : dict
        {link index i (1-based): LinkBasis} for every flexible link.
    angles : (L + 1,) array_like, optional
        The absolute angles ``th0..thL`` of the rest configuration (zeros by default).

    Returns
    -------
    RestLinearisation
        Coordinates ``[x0, y0, th0..thL, xi_i of each flexible link]`` (docs/model.md §1).
    """
    d = description
    links = d.links
    flexible = [i for i, lk in enumerate(links, start=1) if lk.flexible]
    if sorted(bases) != flexible:
        raise ParameterError(
            f"bases for links {sorted(bases)}: expected one LinkBasis for each flexible link "
            f"{flexible} of {d.name!r}"
        )
    nr = len(links) + 3
    th = _check_angles(angles, len(links) + 1)
    slices, start = {}, nr
    for i in flexible:
        slices[i] = slice(start, start + bases[i].n)
        start += bases[i].n
    n = start
    C = [rotation(t) for t in th]
    col = lambda k: 2 + k  # noqa: E731  th_k's index in x
    M = np.zeros((n, n))

    def add_points(m, J):
        """M += sum_k m_k J_k^T J_k, J of shape (p, 2, n)."""
        A = (np.sqrt(m)[:, None, None] * J).reshape(-1, n)
        M[...] += A.T @ A

    def rigid_body(m, S, I, J_ref, k):  # noqa: E741
        mk, rk = _rigid_points(m, S, I)
        J = np.repeat(J_ref[None], 2, axis=0)
        J[:, :, col(k)] += (SKEW @ C[k] @ rk.T).T  # d/dth_k of C_k^T r
        add_points(mk, J)

    J_ref = np.zeros((2, n))  # d R / dx
    J_ref[:, 0:2] = np.eye(2)
    b = d.base
    rigid_body(b.mass, b.first_moment, b.inertia, J_ref, 0)
    J_root = J_ref.copy()
    J_root[:, col(0)] += SKEW @ C[0] @ np.array([0.0, b.mount])  # joint 1
    K = np.zeros((n, n))
    strain = []
    B = np.zeros((n, len(links)))
    tips = {}
    normal = lambda k: C[k] @ np.array([0.0, 1.0])  # noqa: E731  body k's y axis, inertial
    for k, link in enumerate(links, start=1):
        L = link.length
        B[col(k), k - 1] += 1.0
        B[col(k - 1), k - 1] -= 1.0
        if k >= 2 and links[k - 2].flexible:
            B[slices[k - 1], k - 1] -= bases[k - 1].tip_slope
        if link.flexible:
            base_k, sl = bases[k], slices[k]
            p = base_k.x.shape[0]
            J = np.repeat(J_root[None], p, axis=0)
            J[:, :, col(k)] += (SKEW @ C[k] @ np.stack([base_k.x, np.zeros(p)])).T
            J[:, :, sl] += normal(k)[None, :, None] * base_k.values.T[:, None, :]
            add_points(link.mass / L * base_k.weights, J)
            rows = np.sqrt(link.EI * base_k.weights)[:, None] * base_k.curvatures.T
            block = np.zeros((rows.shape[0], n - nr))
            block[:, sl.start - nr : sl.stop - nr] = rows
            strain.append(block)
            K[sl, sl] = rows.T @ rows
            tips[k] = np.zeros(n)
            tips[k][sl] = base_k.tip
        else:
            rigid_body(link.mass, (link.first_moment, 0.0), link.inertia, J_root, k)
        if k == len(links) and d.payload is not None:
            pl = d.payload
            rigid_body(pl.mass, (pl.mass * L, 0.0), pl.inertia + pl.mass * L * L, J_root, k)
        # the far end of link k: the next joint (or the output point)
        J_root = J_root.copy()
        J_root[:, col(k)] += SKEW @ C[k] @ np.array([L, 0.0])
        if link.flexible:
            J_root[:, slices[k]] += np.outer(normal(k), bases[k].tip)
    return RestLinearisation(
        M=0.5 * (M + M.T),
        K=K,
        B=B,
        n_rigid=nr,
        slices=slices,
        tips=tips,
        output=J_root,
        strain=np.vstack(strain),
    )


def robot_rest_model(robot, angles=None):
    """The `RestLinearisation` of a `Robot` from its own kernels (M, K, G, tips, Jacobian).

    Parameters
    ----------
    robot : Robot
    angles : (L + 1,) array_like, optional
        ``th0..thL`` (zeros by default); the deflections are zero.
    """
    import scipy.linalg  # SciPy: loaded by a study, not by --help

    nr, L = robot.n_rigid, robot.chain.n_links
    q = np.zeros(robot.n)
    q[2:nr] = _check_angles(angles, L + 1)
    slices = robot.chain.elastic_slices()
    tips = {}
    for i, arm in robot.model.integrals.items():
        tips[i] = np.zeros(robot.n)
        tips[i][slices[i]] = arm.tip
    K = robot.stiffness_matrix()
    return RestLinearisation(
        M=robot.mass_matrix(q),
        K=K,
        B=robot.input_matrix()[:, 3 : 3 + L],  # F = [Fx, Fy, M0, M1..ML, tau]
        n_rigid=nr,
        slices=slices,
        tips=tips,
        output=robot.output_jacobian(q)[:2],
        strain=scipy.linalg.cholesky(K[nr:, nr:], lower=False),
    )


# ------------------------------------------------------------------ linear modes


@dataclass(frozen=True, eq=False)
class LinearModes:
    """The elastic modes of ``M_s x_e'' + K_e x_e = 0`` (module notes).

    Attributes
    ----------
    omega : (n_e,) ndarray
        Natural frequencies [rad/s], ascending.
    V : (n_e, n_e) ndarray
        Mode shapes in the elastic coordinates, ``V^T M_s V = I``, ``V^T K_e V = diag(omega^2)``.
    locked : bool
    """

    omega: np.ndarray
    V: np.ndarray
    locked: bool


def _reduced_mass(rest, locked):
    """M_s: M_ee (locked) or its Schur complement ``M_ee - M_er M_rr^-1 M_re`` (free)."""
    import scipy.linalg  # SciPy: loaded by a study, not by --help

    nr, M = rest.n_rigid, rest.M
    if locked:
        return M[nr:, nr:]
    X = scipy.linalg.solve(M[:nr, :nr], M[:nr, nr:], assume_a="pos")  # M_rr^-1 M_re
    Ms = M[nr:, nr:] - M[nr:, :nr] @ X
    return 0.5 * (Ms + Ms.T)


def linear_modes(rest, locked=True):
    """Natural frequencies and modes of the linearised robot at rest.

    Parameters
    ----------
    rest : RestLinearisation
        Or any object with its ``M``, ``n_rigid`` and ``strain`` (a spatial robot's
        ``spacerobot.studies.spatial_convergence.SpatialRest``).
    locked : bool, optional
        True: the rigid coordinates locked (``M_s = M_ee``); False: the free
        robot, its rigid coordinates eliminated (``M_s = M_ee - M_er M_rr^-1 M_re``),
        so that no zero frequency is left.

    Returns
    -------
    LinearModes

    Notes
    -----
    The frequencies are the singular values of ``A = strain R^-1``, ``M_s = R^T R``
    (Cholesky), ``K_e = strain^T strain``; the modes are ``R^-1 W``, W the right
    singular vectors. An eigensolver of the pencil ``(K_e, M_s)`` works on
    ``K_e``, whose condition number grows like E^4 with E beam elements per
    link: its rounding moves the lowest ``omega^2`` by up to ``eps omega_max^2``
    (measured: 6e-8 of omega_1 for one-flexible-arm locked at 80 elements,
    against the exact clamped beam with tip mass). The SVD works on the
    factor, whose condition grows like E^2, and moves each frequency by up to
    ``eps omega_max`` (measured there: the discretisation error, 1.9e-10).
    """
    import scipy.linalg  # SciPy: loaded by a study, not by --help

    Ms = _reduced_mass(rest, locked)
    try:
        R = scipy.linalg.cholesky(Ms, lower=False)
    except np.linalg.LinAlgError:
        raise ParameterError(
            "the elastic mass block M_s is not positive definite: expected an SPD mass matrix"
        ) from None
    A = scipy.linalg.solve_triangular(R, rest.strain.T, trans="T").T  # strain R^-1
    _, sigma, Wt = scipy.linalg.svd(A, full_matrices=False)
    V = scipy.linalg.solve_triangular(R, Wt.T)  # R^-1 W
    return LinearModes(omega=sigma[::-1].copy(), V=V[:, ::-1].copy(), locked=locked)


@dataclass(frozen=True)
class Manoeuvre:
    """A bang-bang torque on one joint: +T for `pulse` s, -T for `pulse` s, then 0.

    Attributes
    ----------
    joint : int
        The joint j (1..L); the torque M_j acts between bodies j - 1 and j (Eq. 2.16).
    torque : float
        T [N m]; the response is linear in it (relative errors do not depend on it).
    pulse, duration, step : float
        [s]: each half of the bang-bang, the window, and the sampling of the response.
    ramp : float
        [s]: 0 for a torque piecewise constant (steps at 0, pulse and 2 pulse);
        otherwise each switch is spread linearly over `ramp` seconds from its
        time on (a trapezoidal bang-bang, piecewise linear), which filters out
        the modes above about ``2 pi / ramp``.
    """

    joint: int = 1
    torque: float = 10.0
    pulse: float = 1.0
    duration: float = 5.0
    step: float = 1e-3
    ramp: float = 0.0

    def __post_init__(self):
        check_count(self.joint, "joint")
        for key in ("torque", "pulse", "duration", "step"):
            check_positive(getattr(self, key), key)
        if self.duration < 2 * self.pulse:
            raise ParameterError(
                f"duration = {self.duration!r}: expected at least the bang-bang's 2 pulse = "
                f"{2 * self.pulse!r} s"
            )
        if self.step > self.pulse:
            raise ParameterError(f"step = {self.step!r}: expected at most pulse = {self.pulse!r}")
        ramp = self.ramp
        if (
            isinstance(ramp, bool)
            or not isinstance(ramp, (int, float))
            or not (math.isfinite(ramp) and 0.0 <= ramp <= self.pulse)
        ):
            raise ParameterError(
                f"ramp = {ramp!r}: expected a duration in [0, pulse] = [0, {self.pulse!r}] s"
            )

    @property
    def label(self):
        """``"steps"`` or ``"ramps <ramp> s"``: how the torque switches."""
        return "steps" if self.ramp == 0.0 else f"ramps {self.ramp:g} s"

    @property
    def switches(self):
        """(times, weights): the torque is ``T sum_j weights_j H(t - times_j)`` (spread by ramp)."""
        return np.array([0.0, self.pulse, 2 * self.pulse]), np.array([1.0, -2.0, 1.0])

    def torque_at(self, t):
        """The torque [N m] at the times `t` [s]."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        for tj, cj in zip(*self.switches):
            s = t - tj
            out += cj * (s >= 0 if self.ramp == 0.0 else np.clip(s / self.ramp, 0.0, 1.0))
        return self.torque * out

    def times(self):
        """The sampling grid ``0, step, ..., duration``."""
        return self.step * np.arange(int(round(self.duration / self.step)) + 1)


@dataclass(frozen=True, eq=False)
class Response:
    """The linear response of a `RestLinearisation` to a `Manoeuvre`.

    Attributes
    ----------
    t : (nt,) ndarray
        [s].
    tips : dict
        {link index i: (nt,) tip deflection u_i(t)} [m] of each flexible link (Eq. 2.9).
    output : (2, nt) ndarray
        Displacement of the output point [m], inertial axes.
    """

    t: np.ndarray
    tips: dict
    output: np.ndarray


def linear_response(rest, manoeuvre=None, modes=None):
    """The exact response of ``M x'' + K x = b u(t)`` from rest, u piecewise constant.

    Parameters
    ----------
    rest : RestLinearisation
    manoeuvre : Manoeuvre, optional
        ``Manoeuvre()`` by default.
    modes : LinearModes, optional
        ``linear_modes(rest, locked=False)``, if already computed.

    Returns
    -------
    Response
        The free robot (no coordinate locked), in its elastic modes
        (`linear_modes`): mode r answers a unit step at t_j with
        ``(1 - cos omega_r s) / omega_r^2 = 2 sin^2(omega_r s / 2) / omega_r^2``, s = t - t_j,
        and a unit-slope ramp with ``(s - sin(omega_r s) / omega_r) / omega_r^2``; the rigid
        coordinates follow from the rigid rows (module notes). Exact at every
        sample: no time stepping.
    """
    import scipy.linalg  # SciPy: loaded by a study, not by --help

    man = Manoeuvre() if manoeuvre is None else manoeuvre
    L = rest.B.shape[1]
    if man.joint > L:
        raise ParameterError(f"joint = {man.joint!r}: expected a joint in 1..{L}")
    modes = linear_modes(rest, locked=False) if modes is None else modes
    if modes.locked:
        raise ParameterError("modes: expected the free robot's (locked=False), got the locked")
    nr = rest.n_rigid
    b = man.torque * rest.B[:, man.joint - 1]
    Mrr, Mre = rest.M[:nr, :nr], rest.M[:nr, nr:]
    rr = scipy.linalg.solve(Mrr, b[:nr], assume_a="pos")  # M_rr^-1 b_r
    f = modes.V.T @ (b[nr:] - Mre.T @ rr)  # modal forces of b_s
    t = man.times()
    eta = np.zeros((f.shape[0], t.shape[0]))
    U = np.zeros(t.shape[0])  # double integral of the unit bang-bang
    w = modes.omega[:, None]
    tau = man.ramp
    for tj, cj in zip(*man.switches):
        s = np.clip(t - tj, 0.0, None)[None, :]
        if tau == 0.0:  # a unit step: (1 - cos w s) / w^2
            eta += cj * 2.0 * np.sin(0.5 * w * s) ** 2 / w**2
            U += cj * 0.5 * s[0] ** 2
        else:  # a unit step spread over tau: (r(s) - r(s - tau)) / tau, r the ramp's response
            r = np.clip(t - tj - tau, 0.0, None)[None, :]
            eta += cj * (s - r - (np.sin(w * s) - np.sin(w * r)) / w) / (w**2 * tau)
            U += cj * (s[0] ** 3 - r[0] ** 3) / (6.0 * tau)
    x_e = modes.V @ (f[:, None] * eta)
    x_r = np.outer(rr, U) - scipy.linalg.solve(Mrr, Mre @ x_e, assume_a="pos")
    x = np.vstack([x_r, x_e])
    return Response(t=t, tips={i: row @ x for i, row in rest.tips.items()}, output=rest.output @ x)


# ---------------------------------------------------------------- the reference


def clamped_tip_mass_frequencies(link, tip_mass, count=FREQUENCIES):
    """The first natural frequencies of a clamped-free uniform beam carrying a tip mass.

    Parameters
    ----------
    link : LinkBody
        A flexible link (m, L, EI).
    tip_mass : float
        M_t >= 0 [kg], a point mass without rotary inertia at x = L.
    count : int

    Returns
    -------
    (count,) ndarray
        ``omega = l^2 sqrt(EI / (rho L^4))`` [rad/s], l the roots of
        ``1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0``, ``mu = M_t / m``,
        solved divided by cosh l (O(1) everywhere), bracketed on a fine grid
        and refined by brentq to a few ulp.
    """
    from scipy.optimize import brentq  # SciPy: loaded by a study, not by --help

    _flexible(link)
    count = check_count(count, "count")
    if isinstance(tip_mass, bool) or not (
        isinstance(tip_mass, (int, float, np.floating)) and math.isfinite(tip_mass)
    ):
        raise ParameterError(f"tip_mass = {tip_mass!r}: expected a finite mass >= 0 [kg]")
    if tip_mass < 0.0:
        raise ParameterError(f"tip_mass = {tip_mass!r}: expected a finite mass >= 0 [kg]")
    mu = tip_mass / link.mass

    def g(lam):
        hyperbolic = math.cos(lam) * math.tanh(lam) - math.sin(lam)
        return 1.0 / math.cosh(lam) + math.cos(lam) + mu * lam * hyperbolic

    # consecutive roots are about pi apart and root k lies below (k + 1/2) pi (at mu = 0,
    # (2k - 1) pi / 2; a tip mass lowers them): a grid of pi / 400 brackets each one alone
    grid = np.linspace(1e-3, (count + 1) * math.pi, 400 * (count + 1))
    values = np.array([g(v) for v in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if fa * fb < 0.0:
            roots.append(brentq(g, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps))
            if len(roots) == count:
                break
    if len(roots) < count:
        raise SolverError(f"found {len(roots)} roots of the tip-mass equation: expected {count}")
    lam = np.array(roots)
    rho = link.mass / link.length
    return lam**2 * math.sqrt(link.EI / (rho * link.length**4))


def reference_model(description, elements, angles=None):
    """The finite-element `RestLinearisation`: `hermite_basis`, E elements on each flexible link."""
    bases = {
        i: hermite_basis(lk, elements)
        for i, lk in enumerate(description.links, start=1)
        if lk.flexible
    }
    return assemble_rest(description, bases, angles)


def richardson(coarse, fine, order=4):
    """The h^p extrapolation ``fine + (fine - coarse) / (2^p - 1)`` of values at E/2 and E
    elements (p = `order`: 4 for the frequencies of cubic Hermite beam elements, 15 the divisor;
    2 for linear elements)."""
    fine = np.asarray(fine)
    return fine + (fine - np.asarray(coarse)) / (2.0**order - 1.0)


#: The manoeuvres of the study: the bang-bang torque on joint 1 with steps, and with its
#: switches spread over 0.1 s (which filters out the modes above about 60 rad/s).
MANOEUVRES = (Manoeuvre(), Manoeuvre(ramp=0.1))


def _check_manoeuvres(manoeuvres):
    manoeuvres = MANOEUVRES if manoeuvres is None else tuple(manoeuvres)
    if not manoeuvres or not all(isinstance(m, Manoeuvre) for m in manoeuvres):
        raise ParameterError(f"manoeuvres = {manoeuvres!r}: expected some Manoeuvre objects")
    labels = [m.label for m in manoeuvres]
    if len(set(labels)) != len(labels):
        raise ParameterError(f"manoeuvres: labels {labels}: expected different ramps")
    return manoeuvres


@dataclass(frozen=True, eq=False)
class Reference:
    """The finite-element reference of one robot (`finite_element_reference`).

    Attributes
    ----------
    elements : int
        E, the finest mesh (elements per flexible link).
    model : RestLinearisation
        The E-element model.
    locked, free : (count,) ndarray
        The first frequencies [rad/s], `richardson` of E/2 and E elements.
    locked_error, free_error : (count,) ndarray
        Their estimated relative error: the change of the extrapolation from
        (E/4, E/2) to (E/2, E), an upper bound while the h^4 regime holds.
    locked_all, free_all : ndarray
        Every frequency of the E-element model [rad/s] (not extrapolated).
    responses : dict
        {manoeuvre label: Response} of the E-element model.
    response_change, response_change_coarse : dict
        {manoeuvre label: `response_errors` of E/2 elements against E}, and of
        E/4 against E/2: the reference's own convergence of the response.
    """

    elements: int
    model: RestLinearisation
    locked: np.ndarray
    free: np.ndarray
    locked_error: np.ndarray
    free_error: np.ndarray
    locked_all: np.ndarray
    free_all: np.ndarray
    responses: dict
    response_change: dict
    response_change_coarse: dict


#: Seconds of the reference of a robot whose finest mesh has n coordinates: ``a n^3 + b n``
#: (the SVDs of the three meshes, the assembly and the responses), measured on the
#: project's 2-core machine (one-flexible-arm at 320 and 640 elements: 2.5 and 7.1 s).
_REFERENCE_COST = (3.4e-9, 2e-3)

#: Dense n x n arrays the reference holds at once (M, K, the strain factor, the SVD's).
_REFERENCE_ARRAYS = 8


def _per_element(link):
    """Elastic coordinates per element of a flexible link: w and w' of each bending plane (a
    planar link's one), and the twist of a spatial link's torsion."""
    if isinstance(link, LinkBody):
        return 2
    planes = (link.bending_y is not None) + (link.bending_z is not None)
    return 2 * planes + (link.torsion is not None)


def _mesh_size(description, elements):
    """n of the E-element model of `description` (planar or spatial): its rigid coordinates
    and `_per_element` coordinates per element of each flexible link."""
    per = sum(_per_element(lk) for lk in description.links if lk.flexible)
    return description.n_rigid + elements * per


def reference_estimate(description, elements):
    """(bytes, seconds) `finite_element_reference` needs with `elements` elements."""
    n = float(_mesh_size(description, elements))
    a, b = _REFERENCE_COST
    return _REFERENCE_ARRAYS * 8 * n * n, a * n**3 + b * n


def check_reference(description, elements=None, count=FREQUENCIES, limits=None, name="elements"):
    """E, the reference's elements per flexible link, checked before any work.

    E is a multiple of 4 (the meshes E/4, E/2 and E); the coarsest mesh has at least
    `count` elastic coordinates (the frequencies compared, 2 E/4 per flexible link); and
    its estimate (`reference_estimate`) is within `limits`
    (``spacerobot.simulation.limits.check_budget``). `name` names E in the messages.

    Raises
    ------
    ParameterError
    """
    from spacerobot.simulation.limits import check_budget

    E = REFERENCE_ELEMENTS if elements is None else check_count(elements, name)
    if E % 4 or E < 4:
        raise ParameterError(f"{name} = {E!r}: expected a multiple of 4 (E/4, E/2 and E)")
    flexible = sum(lk.flexible for lk in description.links)
    if not flexible:
        raise ParameterError(
            f"robot {description.name!r}: no flexible link: expected a robot with a flexible "
            "link for the finite-element reference"
        )
    per = _mesh_size(description, 1) - description.n_rigid  # coordinates per element
    if per * (E // 4) < count:
        least = 4 * math.ceil(count / per)
        raise ParameterError(
            f"{name} = {E!r}: the coarsest mesh, E/4 = {E // 4} elements on each of the "
            f"{flexible} flexible links of {description.name or 'the robot'!r}, has "
            f"{per * (E // 4)} elastic coordinates, fewer than the {count} "
            f"frequencies compared: expected at least {least} elements"
        )
    memory, seconds = reference_estimate(description, E)
    n = _mesh_size(description, E)
    what = f"{name} = {E}: the reference of {description.name or 'the robot'!r} (n = {n})"
    check_budget(memory, seconds, limits, f"{what}: its matrices", what)
    return E


def finite_element_reference(
    description, elements=None, count=FREQUENCIES, manoeuvres=None, angles=None, limits=None
):
    """The reference of the study: cubic Hermite elements at E/4, E/2 and E per flexible link.

    Parameters
    ----------
    description : Description
    elements : int, optional
        E, a multiple of 4 (``REFERENCE_ELEMENTS`` by default).
    count : int
        Frequencies kept, locked and free.
    manoeuvres : sequence of Manoeuvre, optional
        `MANOEUVRES` by default.
    angles : (L + 1,) array_like, optional
    limits : RunLimits, optional
        Its estimate is checked against them first (`check_reference`).

    Returns
    -------
    Reference
    """
    count = check_count(count, "count")
    E = check_reference(description, elements, count, limits)
    manoeuvres = _check_manoeuvres(manoeuvres)
    meshes = (E // 4, E // 2, E)
    models = {e: reference_model(description, e, angles) for e in meshes}
    locked_all = {e: linear_modes(models[e], True).omega for e in meshes}
    locked = {e: w[:count] for e, w in locked_all.items()}
    free_modes = {e: linear_modes(models[e], False) for e in meshes}
    free = {e: free_modes[e].omega[:count] for e in meshes}

    def extrapolated(f):
        coarse, fine = richardson(f[meshes[0]], f[meshes[1]]), richardson(f[meshes[1]], f[E])
        return fine, np.abs(fine - coarse) / fine

    (lk, lk_err), (fr, fr_err) = extrapolated(locked), extrapolated(free)
    responses, change, change_coarse = {}, {}, {}
    for man in manoeuvres:
        r = {e: linear_response(models[e], man, free_modes[e]) for e in meshes}
        responses[man.label] = r[E]
        change[man.label] = response_errors(r[E // 2], r[E])
        change_coarse[man.label] = response_errors(r[E // 4], r[E // 2])
    return Reference(
        elements=E,
        model=models[E],
        locked=lk,
        free=fr,
        locked_error=lk_err,
        free_error=fr_err,
        locked_all=locked_all[E],
        free_all=free_modes[E].omega,
        responses=responses,
        response_change=change,
        response_change_coarse=change_coarse,
    )


def response_errors(response, reference):
    """How far a response is from the reference's.

    Returns
    -------
    dict
        ``{"tips": {i: max_t |u_i - u_i,ref| / max_t |u_i,ref|}, "output": max_t |p - p_ref| /
        max_t |p_ref|}``, p the output point's displacement (2-norm).
    """
    tips = {
        i: float(np.abs(response.tips[i] - u).max() / np.abs(u).max())
        for i, u in reference.tips.items()
    }
    d = np.linalg.norm(response.output - reference.output, axis=0).max()
    return {"tips": tips, "output": float(d / np.linalg.norm(reference.output, axis=0).max())}


def single_flexible_tip_mass(description):
    """(i, M_t) if link i is the only flexible link, else None.

    With every rigid coordinate locked, the bodies after link i (and the
    payload) translate with its tip without turning: a tip mass M_t without
    rotary inertia, link i clamped at its joint.
    """
    flexible = [i for i, lk in enumerate(description.links, start=1) if lk.flexible]
    if len(flexible) != 1:
        return None
    i = flexible[0]
    mass = sum(lk.mass for lk in description.links[i:])
    if description.payload is not None:
        mass += description.payload.mass
    return i, mass


# ----------------------------------------------------------------------- study


def _first(values, count):
    out = np.full(count, np.nan)
    k = min(count, len(values))
    out[:k] = values[:k]
    return out


def _floats(a):
    return [float(v) if np.isfinite(v) else None for v in np.asarray(a, float).ravel()]


def _short(a):
    """Floats rounded to `HISTORY_DIGITS` significant digits (the figure's histories)."""
    return [float(f"{v:.{HISTORY_DIGITS}g}") for v in np.asarray(a, float).ravel()]


def _keys(d):
    return {str(k): v for k, v in d.items()}


def _json_errors(errors):
    return {"tips": _keys(errors["tips"]), "output": errors["output"]}


def modal_case(
    description, family, n_modes, reference, manoeuvres=None, angles=None, count=FREQUENCIES
):
    """One model of the study: N functions of `family` on every flexible link.

    Returns
    -------
    dict
        ``family, N, chain`` (its key), ``n``; ``cond_E`` (the largest over the links of
        ``cond(rho int Phi Phi^T)``), ``cond_Me``, ``cond_M`` at rest; the first
        `count` frequencies locked and free (``Robot.natural_frequencies``) and
        their relative errors against `reference` (None where the model has
        fewer); ``locked_top_error``, ``free_top_error``: the relative error of the
        model's highest frequency against the reference's of the same rank (the
        least converged one); ``response``: {manoeuvre label: `response_errors`}. The entries
        ``_locked_all``, ``_free_all`` (every frequency) and ``_responses`` are
        for the caller, not the JSON.
    """
    from spacerobot.model.robot import Robot  # Numba: loaded by a study, not by --help

    manoeuvres = _check_manoeuvres(manoeuvres)
    robot = Robot(description=description.with_modes(n_modes).with_shapes(family))
    rest = robot_rest_model(robot, angles)
    nr = robot.n_rigid
    q = np.zeros(robot.n)
    q[2:nr] = _check_angles(angles, robot.chain.n_links + 1)
    locked = robot.natural_frequencies(q, locked=True)
    free = robot.natural_frequencies(q, locked=False)
    modes = linear_modes(rest, locked=False)
    responses = {m.label: linear_response(rest, m, modes) for m in manoeuvres}
    rel = lambda w, ref: (_first(w, count) - ref) / ref  # noqa: E731
    return {
        "family": family,
        "N": n_modes,
        "chain": robot.chain.key,
        "n": robot.n,
        "cond_E": float(max(np.linalg.cond(a.mass_matrix) for a in robot.model.integrals.values())),
        "cond_Me": float(np.linalg.cond(rest.M[nr:, nr:])),
        "cond_M": float(np.linalg.cond(rest.M)),
        "locked": _floats(_first(locked, count)),
        "free": _floats(_first(free, count)),
        "locked_error": _floats(rel(locked, reference.locked)),
        "free_error": _floats(rel(free, reference.free)),
        "locked_top_error": float(locked[-1] / reference.locked_all[len(locked) - 1] - 1.0),
        "free_top_error": float(free[-1] / reference.free_all[len(free) - 1] - 1.0),
        "response": {
            k: _json_errors(response_errors(r, reference.responses[k]))
            for k, r in responses.items()
        },
        "_locked_all": locked,
        "_free_all": free,
        "_responses": responses,
    }


def span_check(quasi, orthonormal):
    """Quasi-comparison against orthonormal at the same N: the same span, so the same physics.

    In exact arithmetic every frequency and the response agree; a difference
    is rounding, amplified by the conditioning of the quasi-comparison set.

    Returns
    -------
    dict
        ``N``; for ``locked`` and ``free``: the largest relative difference over
        *every* frequency (``locked_mode``, ``free_mode``: where, 1 = lowest),
        and the largest over the first `FREQUENCIES` (``locked_low``, ``free_low``);
        ``response``: {manoeuvre label: `response_errors` of one against the other};
        ``locked_top_error``, ``free_top_error``: the quasi-comparison model's
        truncation error on its highest frequency (`modal_case`), to set the
        rounding beside.
    """
    out = {"N": quasi["N"]}
    for key in ("locked_top_error", "free_top_error"):
        out[key] = quasi[key]
    for key in ("locked", "free"):
        a, b = quasi[f"_{key}_all"], orthonormal[f"_{key}_all"]
        d = np.abs(a - b) / b
        out[key] = float(d.max())
        out[f"{key}_mode"] = int(d.argmax()) + 1
        out[f"{key}_low"] = float(d[:FREQUENCIES].max())
    out["response"] = {
        k: _json_errors(response_errors(r, orthonormal["_responses"][k]))
        for k, r in quasi["_responses"].items()
    }
    return out


#: Models whose tip histories are kept for the figure (N <= this), and their sampling [s]
#: and significant digits in the JSON results.
HISTORY_MODES, HISTORY_STEP, HISTORY_DIGITS = 1, 0.02, 6


def study_robot(
    robot,
    modes,
    families,
    elements=None,
    manoeuvres=None,
    angles=None,
    count=FREQUENCIES,
    limits=None,
):
    """The convergence of one robot (see `convergence_study`); a JSON-ready dict."""
    d = robot if isinstance(robot, Description) else load_planar(robot)
    manoeuvres = _check_manoeuvres(manoeuvres)
    t0 = time.perf_counter()
    ref = finite_element_reference(d, elements, count, manoeuvres, angles, limits)
    out = {
        "robot": d.name or str(robot),
        "chain": d.chain.key,
        "reference": {
            "basis": f"cubic Hermite beam elements, {ref.elements} per flexible link",
            "elements": ref.elements,
            "n": ref.model.n,
            "locked": _floats(ref.locked),
            "free": _floats(ref.free),
            "locked_error_estimate": _floats(ref.locked_error),
            "free_error_estimate": _floats(ref.free_error),
            "response": {
                k: {
                    "tip_max": _keys({i: float(np.abs(u).max()) for i, u in r.tips.items()}),
                    "output_max": float(np.linalg.norm(r.output, axis=0).max()),
                    "change": _json_errors(ref.response_change[k]),
                    "change_coarse": _json_errors(ref.response_change_coarse[k]),
                }
                for k, r in ref.responses.items()
            },
        },
    }
    single = single_flexible_tip_mass(d)
    if single is not None:
        i, tip_mass = single
        exact = clamped_tip_mass_frequencies(d.links[i - 1], tip_mass, count)
        out["exact_tip_mass"] = {
            "link": i,
            "tip_mass": tip_mass,
            "locked": _floats(exact),
            "reference_error": _floats((ref.locked - exact) / exact),
        }
    cases = {
        (f, N): modal_case(d, f, N, ref, manoeuvres, angles, count) for f in families for N in modes
    }
    out["span"] = [
        span_check(cases["quasi-comparison", N], cases["orthonormal", N])
        for N in modes
        if ("quasi-comparison", N) in cases and ("orthonormal", N) in cases
    ]
    out["history"] = {}
    for man in manoeuvres:
        every = max(1, int(round(HISTORY_STEP / man.step)))
        k = man.label
        r = ref.responses[k]
        out["history"][k] = {
            "t": _short(r.t[::every]),
            "torque": _short(man.torque_at(r.t[::every])),
            "reference": _keys({i: _short(u[::every]) for i, u in r.tips.items()}),
            "models": {
                f"{f} N={N}": _keys(
                    {i: _short(u[::every]) for i, u in c["_responses"][k].tips.items()}
                )
                for (f, N), c in cases.items()
                if N <= HISTORY_MODES
            },
        }
    out["models"] = [{k: v for k, v in c.items() if not k.startswith("_")} for c in cases.values()]
    out["seconds"] = time.perf_counter() - t0
    return out


def check_study(robots, modes, families, elements=None, limits=None, names=None):
    """The study's inputs checked before any work: (descriptions, modes, families, E).

    Every robot is read and its reference checked (`check_reference`) before the first
    is computed. `names` maps ``"robots"``, ``"modes"``, ``"families"`` and ``"elements"``
    to how the messages name them (the command's options); `limits` bound the references'
    estimates.

    Raises
    ------
    ParameterError, ScenarioError
    """
    names = {"robots": "robots", "modes": "modes", "families": "shapes",
             "elements": "elements", **(names or {})}  # fmt: skip
    modes = check_modes(modes, names["modes"])
    families = check_families(families, names["families"])
    robots = tuple(robots)
    if not robots:
        raise ParameterError(f"{names['robots']} = (): expected at least one robot description")
    descriptions = tuple(load_study_description(r, names["robots"]) for r in robots)
    E = [check_reference(d, elements, FREQUENCIES, limits, names["elements"]) for d in descriptions]
    return descriptions, modes, families, E[0]


def check_modes(modes, name="modes"):
    """The N values of a study, a tuple of ints in 1..8; ParameterError naming `name`."""
    modes = tuple(modes)
    if not modes:
        raise ParameterError(f"{name} = (): expected some N in 1..{MAX_MODES}")
    for N in modes:
        if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or not 1 <= N <= MAX_MODES:
            raise ParameterError(f"{name}: N = {N!r}: expected an int in 1..{MAX_MODES}")
    return modes


def check_families(families, name="shapes"):
    """The shape families of a study, a tuple of `FAMILIES`; ParameterError naming `name`."""
    families = tuple(check_family(f, name) for f in families)
    if not families:
        raise ParameterError(f"{name} = (): expected some of {', '.join(FAMILIES)}")
    return families


def load_study_description(robot, name, spatial=False):
    """`robot` as a planar Description (or, with `spatial`, a SpatialDescription): a
    shipped name, a file or a description, errors opening with `name`."""
    from spacerobot.model.spatial.description import SpatialDescription

    kind = SpatialDescription if spatial else Description
    if isinstance(robot, (Description, SpatialDescription)):
        d = robot
    else:
        try:
            d = load_description(robot)
        except (ParameterError, ScenarioError) as exc:
            raise type(exc)(f"{name}: {exc}") from None
    if not isinstance(d, kind):
        if spatial:
            raise ParameterError(
                f"{name}: {robot}: a planar description: expected a spatial robot (the "
                "spatial study's references are spatial beams)"
            )
        raise ParameterError(
            f"{name}: {robot}: a spatial description: expected a planar robot (the study's "
            "finite-element references are planar beams)"
        )
    return d


def convergence_study(
    robots=("dissertation", "one-flexible-arm"),
    modes=tuple(range(1, MAX_MODES + 1)),
    families=FAMILIES,
    elements=None,
    manoeuvres=None,
    angles=None,
    limits=None,
):
    """The modal convergence study (module notes).

    Parameters
    ----------
    robots : sequence of str or Description
        Shipped names (`spacerobot.model.description.SHIPPED`), files or descriptions.
    modes : sequence of int
        N values, each in 1..8.
    families : sequence of str
        Shape-function families (`FAMILIES`); the quasi-comparison and
        orthonormal models are compared with each other when both are run.
    elements : int, optional
        E elements per flexible link of the reference, a multiple of 4
        (``REFERENCE_ELEMENTS`` by default).
    manoeuvres : sequence of Manoeuvre, optional
        `MANOEUVRES` by default.
    angles : (L + 1,) array_like, optional
        Rest angles ``th0..thL`` (zeros by default), for robots of L links.
    limits : RunLimits, optional
        The references' estimates are checked against them (`check_reference`).

    Returns
    -------
    dict
        ``{"settings": ..., "robots": [one dict per robot]}``, JSON-ready.
    """
    robots, modes, families, _ = check_study(robots, modes, families, elements, limits)
    manoeuvres = _check_manoeuvres(manoeuvres)
    results = [
        study_robot(r, modes, families, elements, manoeuvres, angles, limits=limits) for r in robots
    ]
    return {
        "settings": {
            "modes": list(modes),
            "families": list(families),
            "elements": results[0]["reference"]["elements"],
            "frequencies": FREQUENCIES,
            "angles": "all zero" if angles is None else _floats(angles),
            "manoeuvres": [
                {
                    "label": m.label,
                    "joint": m.joint,
                    "torque": m.torque,
                    "pulse": m.pulse,
                    "duration": m.duration,
                    "step": m.step,
                    "ramp": m.ramp,
                }
                for m in manoeuvres
            ],
            "versions": versions(),
        },
        "robots": results,
    }


# ---------------------------------------------------------------------- outputs


def short_e(v):
    return "-" if v is None else f"{v:.1e}"


def _links(robot):
    first = next(iter(robot["reference"]["response"].values()))
    return sorted(first["tip_max"], key=int)


def markdown_table(head, rows, out):
    print("| " + " | ".join(head) + " |", file=out)
    print("|---" * len(head) + "|", file=out)
    for row in rows:
        print("| " + " | ".join(row) + " |", file=out)


def format_table(results):
    """The study's tables in Markdown (printed by `main`; docs/convergence.md shows them)."""
    out = io.StringIO()
    k = results["settings"]["frequencies"]
    labels = [m["label"] for m in results["settings"]["manoeuvres"]]
    for r in results["robots"]:
        ref = r["reference"]
        links = _links(r)
        print(f"\n### {r['robot']} (shipped as {r['chain']})\n", file=out)
        print(f"Reference: {ref['basis']}, n = {ref['n']}.\n", file=out)
        rows = []
        for key in ("locked", "free"):
            rows.append([f"{key} [rad/s]"] + [f"{v:.10g}" for v in ref[key]])
            rows.append(
                [f"{key}: estimated relative error"]
                + [short_e(v) for v in ref[f"{key}_error_estimate"]]
            )
        if "exact_tip_mass" in r:
            ex = r["exact_tip_mass"]
            rows.append(
                [f"locked: exact clamped beam, tip mass {ex['tip_mass']:g} kg [rad/s]"]
                + [f"{v:.10g}" for v in ex["locked"]]
            )
            rows.append(
                ["locked: reference - exact, relative"]
                + [short_e(v) for v in ex["reference_error"]]
            )
        markdown_table([""] + [f"omega_{j + 1}" for j in range(k)], rows, out)
        print("", file=out)
        rows = []
        for label in labels:
            x = ref["response"][label]
            rows.append(
                [label]
                + [f"{x['tip_max'][i]:.4g}" for i in links]
                + [f"{x['output_max']:.4g}"]
                + [
                    f"{short_e(x['change_coarse']['tips'][i])}, {short_e(x['change']['tips'][i])}"
                    for i in links
                ]
                + [f"{short_e(x['change_coarse']['output'])}, {short_e(x['change']['output'])}"]
            )
        markdown_table(
            ["reference response"]
            + [f"max abs u_{i} [m]" for i in links]
            + ["max abs p [m]"]
            + [f"change of u_{i}: E/4 to E/2, E/2 to E" for i in links]
            + ["change of p: E/4 to E/2, E/2 to E"],
            rows,
            out,
        )
        print("\nFrequencies: relative error against the reference.\n", file=out)
        rows = [
            [m["family"], str(m["N"])]
            + [short_e(v) for v in m["locked_error"]]
            + [short_e(v) for v in m["free_error"]]
            for m in r["models"]
        ]
        markdown_table(
            ["family", "N"]
            + [f"locked {j + 1}" for j in range(k)]
            + [f"free {j + 1}" for j in range(k)],
            rows,
            out,
        )
        print("\nResponse: max error / max abs reference; condition numbers at rest.\n", file=out)
        rows = []
        for m in r["models"]:
            row = [m["family"], str(m["N"])]
            for label in labels:
                x = m["response"][label]
                row += [short_e(x["tips"][i]) for i in links] + [short_e(x["output"])]
            rows.append(row + [short_e(m["cond_E"]), short_e(m["cond_Me"]), short_e(m["cond_M"])])
        head = ["family", "N"]
        for label in labels:
            head += [f"u_{i}, {label}" for i in links] + [f"p, {label}"]
        markdown_table(head + ["cond E", "cond M_e", "cond M"], rows, out)
        if r["span"]:
            print(
                "\nQuasi-comparison against orthonormal (the same span): largest relative "
                "difference.\n",
                file=out,
            )
            rows = []
            for s in r["span"]:
                row = [
                    str(s["N"]),
                    f"{short_e(s['locked'])} ({s['locked_mode']})",
                    short_e(s["locked_low"]),
                    f"{short_e(s['free'])} ({s['free_mode']})",
                    short_e(s["free_low"]),
                ]
                for label in labels:
                    row.append(short_e(max(s["response"][label]["tips"].values())))
                rows.append(row + [short_e(s["locked_top_error"]), short_e(s["free_top_error"])])
            markdown_table(
                [
                    "N",
                    "locked, all (mode)",
                    f"locked, first {k}",
                    "free, all (mode)",
                    f"free, first {k}",
                ]
                + [f"tips, {label}" for label in labels]
                + ["top locked: truncation error", "top free: truncation error"],
                rows,
                out,
            )
        print(f"\n({r['seconds']:.1f} s)", file=out)
    return out.getvalue()


#: Files the study writes into its output folder, with the figures of
#: `spacerobot.plots.convergence.FIGURES`.
TABLE, RESULTS = "convergence_table.csv", "convergence_results.json"


def table_rows(results):
    """The CSV table: a header, then one row per robot, family and N (full precision)."""
    k = results["settings"]["frequencies"]
    labels = [m["label"] for m in results["settings"]["manoeuvres"]]
    links = sorted({i for r in results["robots"] for i in _links(r)}, key=int)
    head = (
        ["robot", "chain", "family", "N", "n"]
        + [f"locked_error_{j + 1}" for j in range(k)]
        + [f"free_error_{j + 1}" for j in range(k)]
    )
    for label in labels:
        tag = label.replace(" ", "_")
        head += [f"tip_error_link{i}_{tag}" for i in links] + [f"output_error_{tag}"]
    rows = [head + ["cond_E", "cond_Me", "cond_M"]]
    for r in results["robots"]:
        for m in r["models"]:
            row = [r["robot"], m["chain"], m["family"], m["N"], m["n"]]
            row += m["locked_error"] + m["free_error"]
            for label in labels:
                x = m["response"][label]
                row += [x["tips"].get(i) for i in links] + [x["output"]]
            rows.append(row + [m["cond_E"], m["cond_Me"], m["cond_M"]])
    return rows


def write_outputs(results, folder):
    """Write the CSV table, the JSON results and the figures into `folder` (atomically).

    Returns
    -------
    list of pathlib.Path
    """
    from spacerobot.plots.convergence import write_convergence_figures

    folder = Path(folder)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(
        [["" if v is None else v for v in row] for row in table_rows(results)]
    )
    paths = [write_text(folder / TABLE, buf.getvalue())]
    paths.append(write_text(folder / RESULTS, json.dumps(results, indent=1) + "\n"))
    paths += write_convergence_figures(results, folder)
    return paths


#: The old names, for a release (one suffix per role: Workspace for buffers, Constants
#: for what no algorithm writes).
__getattr__ = renamed(__name__, {"RestModel": "RestLinearisation"})
