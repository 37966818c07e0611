"""Quasi-comparison shape functions of the arms, Eq. (2.11), and their modal integrals.

The lateral deflection of arm i is ``w_i(x, t) = Phi_i(x)^T xi_i(t)`` with
``Phi_i = [phi_1, ..., phi_N]`` and, for ``z = lambda_k x / L``,

    phi_k(x) = cosh z - cos z - sigma_k (sinh z - sin z)            (2.11)

For k odd, phi_k is a clamped-free beam eigenfunction (``cos l cosh l = -1``);
for k even, a clamped-clamped one (``cos l cosh l = 1``). The functions are
left unnormalised, as the dissertation writes them: ``int_0^L phi_k^2 dx = L``
and a clamped-free phi_k has tip value +-2. See docs/model.md §2.

Numerical notes
---------------
Written literally, (2.11) subtracts two numbers of size ``cosh(lambda)``
(about 7e5 for lambda = 14.1) to get a result of size 2, and loses about
five digits (an error of 3e-11 at k = 8). Here the hyperbolic part is
rewritten as

    cosh z - sigma sinh z = ((1 - sigma) e^z + (1 + sigma) e^-z) / 2

with ``1 - sigma`` (about ``+-2 e^-lambda``) computed from a closed form that has
no cancellation (`_one_minus_sigma`). Every term is then of the size of the
result, and the functions and their first four derivatives are accurate to a
few units in the last place of their scale ``2 (lambda / L)^d``.

The modal integrals are computed by Gauss-Legendre quadrature with
`QUADRATURE_NODES` = 64 nodes. An n-node rule integrates polynomials of
degree 2n - 1 exactly; the integrands here are products of two shape
functions (or of their second derivatives), entire functions whose
exponentials grow at most like ``e^(2 lambda_N x / L)`` (lambda_8 = 14.137).
Measured against a 200-node rule, the integrals for N = 8 have converged to
the rounding level of the sums (about 2e-14 relative, in the max norm of
each array) from about 20 nodes on; for N = 12, from about 24. 64 nodes
leave a wide margin at a negligible cost (the integrals are computed once
per model). For N = 8, 64 and 96 nodes agree to 5e-15, and the diagonals
of the mass and stiffness matrices match their closed forms to 4e-15
(tests/test_modes.py asserts 1e-13 and 1e-12).
"""

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial.legendre import leggauss

from spacerobot.errors import ParameterError, check_array, check_positive, check_vector

__all__ = [
    "QUADRATURE_NODES",
    "gauss_legendre",
    "frequency_parameter",
    "sigma",
    "shape",
    "shape_functions",
    "FAMILIES",
    "check_family",
    "default_actuators",
    "ModalIntegrals",
    "modal_integrals",
    "arm_integrals",
]

#: Number of Gauss-Legendre nodes used for the modal integrals.
QUADRATURE_NODES = 64


# ----------------------------------------------------- frequency parameters


def _check_mode_index(k):
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ParameterError(f"k = {k!r}: expected a mode index, an int >= 1")
    return int(k)


@functools.cache
def _frequency_parameter(k):
    # The j-th root of cos l cosh l = -s, written as cos l + s / cosh l = 0 so
    # that the function and its slope (about -sin l = +-1) are of order one.
    if k % 2 == 1:
        s = 1.0  # clamped-free, j = (k + 1) / 2
        centre = k * math.pi / 2  # (2j - 1) pi / 2
    else:
        s = -1.0  # clamped-clamped, j = k / 2
        centre = (k + 1) * math.pi / 2  # (2j + 1) pi / 2

    def f(lam):
        return math.cos(lam) + s / math.cosh(lam)

    def slope(lam):
        return -math.sin(lam) - s * math.tanh(lam) / math.cosh(lam)

    # The root lies within pi/2 of the centre, where cos changes sign once.
    # rtol = 4 eps is the smallest brentq accepts; xtol is negligible beside it.
    eps = np.finfo(float).eps
    from scipy.optimize import brentq  # only the clamped-free family needs it

    lam = brentq(f, centre - math.pi / 2, centre + math.pi / 2, xtol=1e-300, rtol=4 * eps)
    # brentq stops within 2 eps lam; two Newton steps take the last ulp or two
    # (f is computed to about 1e-16 absolute and its slope is +-1).
    for _ in range(2):
        lam -= f(lam) / slope(lam)
    return lam


def frequency_parameter(k):
    """Nondimensional frequency parameter lambda_k of Eq. (2.11).

    Parameters
    ----------
    k : int
        Mode index, k >= 1.

    Returns
    -------
    float
        For k odd, the ((k+1)/2)-th positive root of ``cos l cosh l = -1``
        (clamped-free: 1.8751040687, 4.6940911330, 7.8547574382, ...);
        for k even, the (k/2)-th positive root of ``cos l cosh l = 1``
        (clamped-clamped: 4.7300407449, 7.8532046241, 10.9956078380, ...).
        Solved to double precision and cached.
    """
    return _frequency_parameter(_check_mode_index(k))


@functools.cache
def _sigma(k):
    lam = _frequency_parameter(k)
    if k % 2 == 1:
        return (math.sinh(lam) - math.sin(lam)) / (math.cosh(lam) + math.cos(lam))
    return (math.cosh(lam) - math.cos(lam)) / (math.sinh(lam) - math.sin(lam))


def sigma(k):
    """Nondimensional parameter sigma_k of Eq. (2.11).

    Parameters
    ----------
    k : int
        Mode index, k >= 1.

    Returns
    -------
    float
        ``(sinh l - sin l) / (cosh l + cos l)`` for k odd (clamped-free),
        ``(cosh l - cos l) / (sinh l - sin l)`` for k even (clamped-clamped),
        with ``l = lambda_k``. Close to 1; see `_one_minus_sigma`.
    """
    return _sigma(_check_mode_index(k))


@functools.cache
def _one_minus_sigma(k):
    """``1 - sigma_k`` without cancellation (it is about ``2 e^-lambda``).

    k odd:  1 - sigma = (cosh l + cos l - sinh l + sin l) / (cosh l + cos l)
                      = (e^-l + cos l + sin l) / (cosh l + cos l)
    k even: 1 - sigma = (sinh l - sin l - cosh l + cos l) / (sinh l - sin l)
                      = (cos l - sin l - e^-l) / (sinh l - sin l)

    At a root, cos l is tiny and sin l = +-1, so the numerators do not cancel.
    """
    lam = _frequency_parameter(k)
    if k % 2 == 1:
        return (math.exp(-lam) + math.cos(lam) + math.sin(lam)) / (math.cosh(lam) + math.cos(lam))
    return (math.cos(lam) - math.sin(lam) - math.exp(-lam)) / (math.sinh(lam) - math.sin(lam))


# ----------------------------------------------------------- shape functions


def _check_derivative(derivative):
    if isinstance(derivative, bool) or derivative not in (0, 1, 2, 3, 4):
        raise ParameterError(f"derivative = {derivative!r}: expected an int in 0..4")
    return int(derivative)


def shape(k, x, L, derivative=0):
    """Shape function phi_k of Eq. (2.11), or one of its derivatives.

    Parameters
    ----------
    k : int
        Mode index, k >= 1 (odd: clamped-free, even: clamped-clamped).
    x : array_like
        Abscissae along the arm [m], any shape; usually in [0, L].
    L : float
        Arm length [m].
    derivative : int, optional
        Order d in 0..4 of the derivative with respect to x.

    Returns
    -------
    numpy.ndarray or numpy.float64
        The d-th derivative of phi_k at `x` (same shape as `x`), in m^-d. Each
        derivative multiplies by ``lambda_k / L``; the scale of the result
        is ``2 (lambda_k / L)^d``.

    Notes
    -----
    With ``z = lambda x / L``, ``a = 1 - sigma`` and ``b = 1 + sigma``,

        phi^(d) = (lambda/L)^d [ (a e^z + (-1)^d b e^-z) / 2 + t_d(z) ]

    where ``t_0 = -cos z + sigma sin z``, ``t_1 = sin z + sigma cos z``,
    ``t_2 = -t_0``, ``t_3 = -t_1``, ``t_4 = t_0``. This is (2.11) without its
    cancellation (module notes).
    """
    k = _check_mode_index(k)
    d = _check_derivative(derivative)
    L = check_positive(L, "L")
    x = check_array(x, "x")

    lam = _frequency_parameter(k)
    s = _sigma(k)
    a = _one_minus_sigma(k)
    b = 1.0 + s

    z = (lam / L) * x
    grow = 0.5 * a * np.exp(z)
    decay = 0.5 * b * np.exp(-z)
    hyperbolic = grow + decay if d % 2 == 0 else grow - decay

    cos_z, sin_z = np.cos(z), np.sin(z)
    if d % 2 == 0:
        trig = -cos_z + s * sin_z  # t_0 = t_4
    else:
        trig = sin_z + s * cos_z  # t_1
    if d % 4 in (2, 3):
        trig = -trig  # t_2 = -t_0, t_3 = -t_1

    # a float64 power: (lam / L)^d beyond the floats is inf (refused by the model that reads
    # it, naming the link), where a Python float raises OverflowError
    result = np.float64(lam / L) ** d * (hyperbolic + trig)
    return result[()]  # a numpy scalar for scalar x, like a ufunc


def shape_functions(n_modes, x, L, derivative=0, family="quasi-comparison"):
    """The vector Phi = [phi_1, ..., phi_N] of Eq. (2.10) at several abscissae.

    Parameters
    ----------
    n_modes : int
        Number N of functions, N >= 1.
    x : array_like, shape (n,)
        Abscissae [m]; a scalar is taken as one abscissa.
    L : float
        Arm length [m].
    derivative : int, optional
        Order of the derivative with respect to x, 0..4.
    family : str, optional
        One of `FAMILIES`:

        ``"quasi-comparison"``
            The dissertation's functions of Eq. (2.11), clamped-free for k
            odd, clamped-clamped for k even.
        ``"clamped-free"``
            The first N clamped-free beam eigenfunctions (admissible
            functions: the k-th is quasi-comparison function 2k - 1).
        ``"orthonormal"``
            The quasi-comparison set orthonormalised by Gram-Schmidt in
            ``int_0^L f g dx`` (and scaled so that ``int phi_k^2 = L``, as
            Eq. 2.11's): the same span for every N, a mass matrix ``rho L I``.

    Returns
    -------
    numpy.ndarray, shape (n_modes, n)
        Row k-1 holds ``phi_k^(d)`` at `x`.
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise ParameterError(f"n_modes = {n_modes!r}: expected an int >= 1")
    family = check_family(family)
    x = check_vector(np.atleast_1d(x), None, "x")
    n = int(n_modes)
    out = np.empty((n, x.shape[0]))
    index = (lambda k: 2 * k - 1) if family == "clamped-free" else (lambda k: k)
    for k in range(1, n + 1):
        out[k - 1] = shape(index(k), x, L, derivative)
    if family == "orthonormal":
        out = _orthonormalisation(n, float(L)) @ out
    return out


#: The shape-function families a flexible link can use (see `shape_functions`).
FAMILIES = ("quasi-comparison", "clamped-free", "orthonormal")


def check_family(family, name="shapes"):
    """Return `family` if it is one of `FAMILIES`, else raise ParameterError naming it
    (as `name`)."""
    if not isinstance(family, str) or family not in FAMILIES:
        raise ParameterError(
            f"{name} = {family!r}: expected one of {', '.join(repr(f) for f in FAMILIES)}"
        )
    return family


@functools.cache
def _orthonormalisation(n_modes, L):
    """T with ``T Phi`` orthogonal in ``int_0^L`` and ``int (T Phi)_k^2 = L`` (read-only).

    Gram-Schmidt as a QR factorisation of the quadrature-weighted samples,
    ``W^1/2 Phi^T = Q R``, so that ``Phi W Phi^T = R^T R`` and ``T = sqrt(L) R^-T``;
    forming the Gram matrix and its Cholesky factor instead would square its
    condition number. R is lower triangular in T, so ``(T Phi)_k`` spans what
    ``phi_1..phi_k`` span: the set for N is the first N functions of the set
    for N + 1. Signs are chosen so that the diagonal of T is positive.
    """
    t, w = gauss_legendre(QUADRATURE_NODES)
    x = 0.5 * L * (t + 1.0)
    w = 0.5 * L * w
    phi = np.empty((n_modes, x.shape[0]))
    for k in range(1, n_modes + 1):
        phi[k - 1] = shape(k, x, L)
    _, R = np.linalg.qr(np.sqrt(w)[:, None] * phi.T)
    R *= np.sign(np.diag(R))[:, None]  # positive diagonal: T keeps each phi_k's sign
    T = math.sqrt(L) * np.linalg.inv(R).T
    T.flags.writeable = False
    return T


# ----------------------------------------------------------- modal integrals


@functools.cache
def gauss_legendre(nodes):
    """Gauss-Legendre nodes and weights on [-1, 1] (read-only arrays)."""
    t, w = leggauss(nodes)
    t.flags.writeable = False
    w.flags.writeable = False
    return t, w


def default_actuators(n_modes, length):
    """The default actuator abscissae ``j L / N``, j = 1..N (Eq. 2.16, docs/model.md §4),
    the last exactly at the tip whatever the rounding of ``N L / N``."""
    x = length * np.arange(1, n_modes + 1, dtype=np.float64) / n_modes
    x[-1] = length
    return x


@dataclass(frozen=True, eq=False)
class ModalIntegrals:
    """Modal integrals of one uniform arm (Eqs. 2.12-2.17, Appendix A).

    For an arm of mass m, length L and bending stiffness EI, with
    ``rho = m / L`` and ``Phi = [phi_1, ..., phi_N]`` of Eq. (2.11). These
    are the constants that the mass matrix (A.1-A.4), the stiffness matrix
    (2.15) and the input matrix G (A.5, A.6) are built from. All arrays are
    read-only.

    Attributes
    ----------
    mass : numpy.ndarray, shape (N,)
        ``rho int_0^L Phi dx`` [kg].
    first_moment : numpy.ndarray, shape (N,)
        ``rho int_0^L x Phi dx`` [kg m].
    mass_matrix : numpy.ndarray, shape (N, N)
        ``rho int_0^L Phi Phi^T dx`` [kg]; symmetric positive definite, with
        diagonal ``m`` (``int phi_k^2 = L``).
    stiffness : numpy.ndarray, shape (N, N)
        ``K_i = EI int_0^L Phi'' Phi''^T dx``, Eq. (2.15) [N m^-1].
    tip : numpy.ndarray, shape (N,)
        ``Phi(L)``, so that the tip deflection is ``tip @ xi`` (u12, u23).
    tip_slope : numpy.ndarray, shape (N,)
        ``Phi'(L)`` [m^-1], the slope at the tip (rows of G for M2, M3).
    actuator_slopes : numpy.ndarray, shape (N, m)
        ``G_i = [Phi'(x_1) ... Phi'(x_m)]`` of Eq. (A.6) [m^-1]: column j
        is the slope at actuator j.
    slopes, shortening_mass, shortening_moment, shortening_deflection, shortening_square
        The integrals of the stiffening (docs/model.md §11), None unless asked for:

    slopes : numpy.ndarray, shape (N, N)
        ``H = int_0^L Phi' Phi'^T dx`` [m^-1]: the tip's foreshortening is
        ``-1/2 xi^T H xi`` (docs/model.md §11).
    shortening_mass : numpy.ndarray, shape (N, N)
        ``D = rho int_0^L H(x) dx = rho int_0^L (L - x) Phi' Phi'^T dx`` [kg], with
        ``H(x) = int_0^x Phi' Phi'^T ds``: ``int rho u_f dx = -1/2 xi^T D xi``.
    shortening_moment : numpy.ndarray, shape (N, N)
        ``D_x = rho int_0^L x H(x) dx = rho int_0^L (L^2 - x^2) / 2 Phi' Phi'^T dx``
        [kg m]: ``int rho x u_f dx = -1/2 xi^T D_x xi``.
    shortening_deflection : numpy.ndarray, shape (N, N, N)
        ``P[k, i, j] = rho int_0^L phi_k(x) H_ij(x) dx`` [kg m^-1].
    shortening_square : numpy.ndarray, shape (N, N, N, N)
        ``Q[i, j, k, l] = rho int_0^L H_ij(x) H_kl(x) dx`` [kg m^-2].
    """

    mass: np.ndarray
    first_moment: np.ndarray
    mass_matrix: np.ndarray
    stiffness: np.ndarray
    tip: np.ndarray
    tip_slope: np.ndarray
    actuator_slopes: np.ndarray
    slopes: np.ndarray | None = None
    shortening_mass: np.ndarray | None = None
    shortening_moment: np.ndarray | None = None
    shortening_deflection: np.ndarray | None = None
    shortening_square: np.ndarray | None = None

    def __post_init__(self):
        for value in vars(self).values():
            if value is not None:
                value.flags.writeable = False

    @property
    def n_modes(self):
        """Number N of shape functions."""
        return self.mass.shape[0]


def modal_integrals(
    mass,
    length,
    EI,
    n_modes,
    actuators,
    nodes=QUADRATURE_NODES,
    family="quasi-comparison",
    stiffening=False,
):
    """Compute the modal integrals of one uniform arm by Gauss-Legendre quadrature.

    Parameters
    ----------
    mass : float
        Arm mass m [kg]; ``rho = m / length``.
    length : float
        Arm length L [m].
    EI : float
        Bending stiffness [N m^2].
    n_modes : int
        Number N of shape functions, Eq. (2.11).
    actuators : array_like, shape (m,)
        Actuator abscissae, each in ``(0, L]`` (Eq. 2.16, docs/model.md §4).
    nodes : int, optional
        Number of Gauss-Legendre nodes; the default 64 reaches double
        precision for N <= 8 (module notes).
    family : str, optional
        The shape functions, one of `FAMILIES` (`shape_functions`).
    stiffening : bool, optional
        Also the integrals of the foreshortening (docs/model.md §11).

    Returns
    -------
    ModalIntegrals
    """
    mass = check_positive(mass, "mass")
    length = check_positive(length, "length")
    EI = check_positive(EI, "EI")
    actuators = check_vector(actuators, None, "actuators")
    outside = (actuators <= 0.0) | (actuators > length)
    if outside.any():
        j = int(np.argmax(outside))
        raise ParameterError(
            f"actuators[{j}] = {actuators[j]!r}: expected an abscissa in (0, L] = (0, {length!r}]"
        )
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or nodes < 2:
        raise ParameterError(f"nodes = {nodes!r}: expected an int >= 2")

    t, w = gauss_legendre(int(nodes))
    x = 0.5 * length * (t + 1.0)  # nodes mapped from [-1, 1] to [0, L]
    w = 0.5 * length * w
    rho = mass / length

    family = check_family(family)

    def values(at, d=0):
        return shape_functions(n_modes, at, length, d, family)

    phi = values(x)
    phi2 = values(x, 2)
    mass_matrix = rho * (phi * w) @ phi.T
    stiffness = EI * (phi2 * w) @ phi2.T
    linear = ModalIntegrals(
        mass=rho * (phi @ w),
        first_moment=rho * (phi @ (w * x)),
        mass_matrix=0.5 * (mass_matrix + mass_matrix.T),
        stiffness=0.5 * (stiffness + stiffness.T),
        tip=values(length)[:, 0],
        tip_slope=values(length, 1)[:, 0],
        actuator_slopes=values(actuators, 1),
    )
    if not stiffening:
        return linear
    phi1 = values(x, 1)

    def slope_integral(weight):  # int weight(x) Phi' Phi'^T dx, symmetrised
        A = (phi1 * (w * weight)) @ phi1.T
        return 0.5 * (A + A.T)

    # H(x) = int_0^x Phi' Phi'^T ds at each node, by the same rule mapped onto [0, x]
    s_nodes = 0.5 * x[:, None] * (t[None, :] + 1.0)  # (nodes, nodes)
    s_weights = 0.5 * x[:, None] * gauss_legendre(int(nodes))[1][None, :]
    dphi = values(s_nodes.ravel(), 1).reshape(n_modes, len(x), len(x))
    H = np.einsum("igs,jgs,gs->gij", dphi, dphi, s_weights)
    H = 0.5 * (H + H.transpose(0, 2, 1))
    P = rho * np.einsum("kg,gij,g->kij", phi, H, w)
    Q = rho * np.einsum("gij,gkl,g->ijkl", H, H, w)
    Q = 0.5 * (Q + Q.transpose(2, 3, 0, 1))

    return dataclasses.replace(
        linear,
        slopes=slope_integral(np.ones_like(x)),
        shortening_mass=rho * slope_integral(length - x),
        shortening_moment=rho * slope_integral(0.5 * (length * length - x * x)),
        shortening_deflection=P,
        shortening_square=Q,
    )


def arm_integrals(params, arm):
    """Modal integrals of arm 1 or 2 of a `~spacerobot.model.parameters.Parameters`.

    Parameters
    ----------
    params : Parameters
        Robot parameters: ``m_i``, ``L_i``, ``EI_i``, ``n_modes`` and the
        actuator abscissae of the arm.
    arm : {1, 2}
        The arm.

    Returns
    -------
    ModalIntegrals
    """
    actuators = params.actuator_positions(arm)  # validates arm
    if arm == 1:
        return modal_integrals(params.m1, params.L1, params.EI1, params.n_modes, actuators)
    return modal_integrals(params.m2, params.L2, params.EI2, params.n_modes, actuators)
