"""The zero-order hold of the vibration controller (Eq. 4.45), compiled and allocation-free.

At every sample T the elastic system ``xd = A x + B u`` (Eq. 4.39) is held
over the period, ``x_k+1 = Ad x_k + Bd u_k`` with ``Ad = e^{A T}`` and
``Bd = int_0^T e^{A s} ds B``, both read from one exponential of the
augmented matrix ``[[A T, B T], [0, 0]]`` (no inverse of A, which is
singular whenever a rigid-like elastic mode has no stiffness):

``expm``
    e^A by scaling and squaring with the [13/13] Pade approximant (Higham 2005).
``balance``
    The diagonal similarity (Parlett and Reinsch 1969, LAPACK's ``dgebal``
    without permutations) that ``discretize`` applies first.
``discretize``
    Ad, Bd of Eq. (4.45).

The functions work on buffers the caller owns (:class:`ExpmWorkspace`,
:class:`DiscretizeWorkspace`), so they can run inside the 1 ms loop.

References
----------
B. N. Parlett and C. Reinsch, "Balancing a matrix for calculation of
eigenvalues and eigenvectors", Numer. Math. 13, 293-304, 1969.

N. J. Higham, "The scaling and squaring method for the matrix exponential
revisited", SIAM J. Matrix Anal. Appl. 26(4), 1179-1193, 2005.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.model.linalg import copy_into, lu_factor, lu_solve_many, norm1

__all__ = [
    "ExpmWorkspace",
    "DiscretizeWorkspace",
    "expm",
    "balance",
    "discretize",
    "THETA_13",
    "PADE_13",
]

#: Largest 1-norm for which the [13/13] Pade approximant of e^A is accurate to
#: unit roundoff in double precision (Higham 2005, Table 2.3).
THETA_13 = 5.371920351148152

#: Coefficients b_0..b_13 of the [13/13] Pade approximant (Higham 2005, Eq. 2.7 / Table 10.4 of
#: Higham's "Functions of Matrices"): p_13(x) = sum b_j x^j, q_13(x) = p_13(-x).
PADE_13 = (
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
)


class ExpmWorkspace(NamedTuple):
    """Buffers of :func:`expm` for (n, n) matrices.

    A named tuple so that compiled code can take it as one argument. Build it
    with ``ExpmWorkspace.allocate(n)``.

    Attributes
    ----------
    As : (n, n)
        A scaled by 2^-s.
    A2, A4, A6 : (n, n)
        Powers of As.
    U, V : (n, n)
        Odd and even parts of the Pade numerator, p_13 = V + U, q_13 = V - U.
    P, W : (n, n)
        Scratch (partial sums, squarings).
    LU : (n, n)
        LU factors of q_13.
    piv : (n,) int64
        Pivots of LU.
    """

    As: np.ndarray
    A2: np.ndarray
    A4: np.ndarray
    A6: np.ndarray
    U: np.ndarray
    V: np.ndarray
    P: np.ndarray
    W: np.ndarray
    LU: np.ndarray
    piv: np.ndarray

    @classmethod
    def allocate(cls, n):
        """Zeroed buffers for (n, n) exponentials."""
        mats = [np.zeros((n, n)) for _ in cls._fields[:-1]]
        return cls(*mats, np.zeros(n, dtype=np.int64))


class DiscretizeWorkspace(NamedTuple):
    """Buffers of :func:`discretize` for nx states and nu inputs.

    Attributes
    ----------
    Z : (nx + nu, nx + nu)
        The augmented matrix [[A T, B T], [0, 0]].
    E : (nx + nu, nx + nu)
        Its exponential [[Ad, Bd], [0, I]].
    d : (nx + nu,)
        The balancing scale factors (powers of 2) of Z.
    expm : ExpmWorkspace
        Buffers of the exponential, for size nx + nu.
    """

    Z: np.ndarray
    E: np.ndarray
    d: np.ndarray
    expm: ExpmWorkspace

    @classmethod
    def allocate(cls, nx, nu):
        """Zeroed buffers for nx states and nu inputs."""
        m = nx + nu
        return cls(np.zeros((m, m)), np.zeros((m, m)), np.ones(m), ExpmWorkspace.allocate(m))


# inline="always": one call site in each library that uses it (the planar and the spatial
# gain updates), so it is inlined at Numba's level rather than compiled as a library of its
# own, which every caller's library would link and optimise again (docs/performance.md)
@njit(cache=True, inline="always")
def expm(A, out, work):
    """Matrix exponential e^A by scaling and squaring with the [13/13] Pade approximant.

    Higham (2005), Algorithm 2.3 with m = 13 always: s = max(0, ceil(log2(
    ||A||_1 / theta_13))), r_13(A / 2^s) = q_13^-1 p_13 from six matrix products
    and one LU solve, then s squarings. The lower Pade degrees of the algorithm
    (cheaper for small ||A||) are left out: one path, the same accuracy. Used
    for e^{A T} of Eq. (4.45a) through :func:`discretize`.

    Parameters
    ----------
    A : (n, n) float64, C-contiguous
        Not modified; must not alias `out`.
    out : (n, n) float64, C-contiguous
        Output e^A.
    work : ExpmWorkspace
        Buffers for size n.

    Returns
    -------
    int
        The number s of squarings, or -1 if q_13 was singular (it cannot be for
        finite A: ||A / 2^s||_1 <= theta_13 bounds its condition number) and
        `out` is then undefined.
    """
    n = A.shape[0]
    b = PADE_13
    As, A2, A4, A6, U, V, P, W = (
        work.As,
        work.A2,
        work.A4,
        work.A6,
        work.U,
        work.V,
        work.P,
        work.W,
    )

    # scaling: ||A / 2^s||_1 <= theta_13
    norm = norm1(A)
    s = 0
    if norm > THETA_13:
        s = int(math.ceil(math.log2(norm / THETA_13)))
    scale = 0.5**s
    for i in range(n):
        for j in range(n):
            As[i, j] = scale * A[i, j]

    # even powers of the scaled matrix
    np.dot(As, As, A2)
    np.dot(A2, A2, A4)
    np.dot(A2, A4, A6)

    # U = As [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
    for i in range(n):
        for j in range(n):
            W[i, j] = b[13] * A6[i, j] + b[11] * A4[i, j] + b[9] * A2[i, j]
    np.dot(A6, W, P)
    for i in range(n):
        for j in range(n):
            P[i, j] += b[7] * A6[i, j] + b[5] * A4[i, j] + b[3] * A2[i, j]
        P[i, i] += b[1]
    np.dot(As, P, U)

    # V = A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
    for i in range(n):
        for j in range(n):
            W[i, j] = b[12] * A6[i, j] + b[10] * A4[i, j] + b[8] * A2[i, j]
    np.dot(A6, W, V)
    for i in range(n):
        for j in range(n):
            V[i, j] += b[6] * A6[i, j] + b[4] * A4[i, j] + b[2] * A2[i, j]
        V[i, i] += b[0]

    # r_13 = (V - U)^-1 (V + U)
    for i in range(n):
        for j in range(n):
            W[i, j] = V[i, j] - U[i, j]
            P[i, j] = V[i, j] + U[i, j]
    if not lu_factor(W, work.LU, work.piv):
        return -1
    lu_solve_many(work.LU, work.piv, P, out)

    # squaring: e^A = r_13^(2^s); ping-pong between out and P
    src, dst = out, P
    for _ in range(s):
        np.dot(src, src, dst)
        src, dst = dst, src
    if s % 2 == 1:
        copy_into(src, out)
    return s


# inline="always": one call site in each library that uses it (the planar and the spatial
# gain updates), so it is inlined at Numba's level rather than compiled as a library of its
# own, which every caller's library would link and optimise again (docs/performance.md)
@njit(cache=True, inline="always")
def balance(A, d, max_sweeps=32):
    """Balance A in place by a diagonal similarity, A <- D^-1 A D, D = diag(d).

    Parlett and Reinsch (1969), in radix 2 (so that the scaling is exact in
    floating point), as LAPACK's ``dgebal`` with ``job = 'S'``: sweep over the
    rows and columns, scaling row i by 1/f and column i by f, a power of 2,
    until no scaling reduces the sum of the off-diagonal 1-norms of a row and
    its column by 5 %. A row or column that is zero off the diagonal keeps
    d_i = 1. The eigenvalues do not change and, for e^A = D e^{D^-1 A D} D^-1,
    neither does the exponential: only the norm that decides the scaling and
    squaring does.

    Parameters
    ----------
    A : (n, n) float64
        Balanced in place.
    d : (n,) float64
        Output, the scale factors.
    max_sweeps : int
        Cap on sweeps (the iteration converges in a few).

    Returns
    -------
    int
        Sweeps performed.
    """
    n = A.shape[0]
    for i in range(n):
        d[i] = 1.0
    for sweep in range(1, max_sweeps + 1):
        done = True
        for i in range(n):
            c, r = 0.0, 0.0
            for j in range(n):
                if j != i:
                    c += abs(A[j, i])
                    r += abs(A[i, j])
            if c == 0.0 or r == 0.0:
                continue
            total = c + r
            f = 1.0
            g = 0.5 * r
            while c < g:
                f *= 2.0
                c *= 4.0
            g = 2.0 * r
            while c > g:
                f *= 0.5
                c *= 0.25
            if (c + r) / f < 0.95 * total:
                done = False
                d[i] *= f
                for j in range(n):
                    A[i, j] /= f
                    A[j, i] *= f
        if done:
            return sweep
    return max_sweeps


# inline="always": one call site in each library that uses it (the planar and the spatial
# gain updates), so it is inlined at Numba's level rather than compiled as a library of its
# own, which every caller's library would link and optimise again (docs/performance.md)
@njit(cache=True, inline="always")
def discretize(A, B, T, Ad, Bd, work):
    """Zero-order-hold discretisation Ad = e^{A T}, Bd = int_0^T e^{A s} ds B of Eq. (4.45).

    From one exponential of the augmented matrix (Van Loan)::

        expm([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]]

    which equals Eq. (4.45b), Bd = (e^{A T} - I) A^-1 B, where A is invertible
    but needs no A^-1. The augmented matrix is balanced first
    (:func:`balance`): the elastic system's A is badly scaled (at N = 5 on
    ``unknown-case2``, ||A T||_1 is about 1.4e3 while rho(A T) is about 0.27),
    and balancing brings the norm near 2, so that the exponential needs no
    squarings instead of nine, which is faster and loses fewer digits.

    Parameters
    ----------
    A : (nx, nx) float64
        Continuous state matrix [1/s].
    B : (nx, nu) float64
        Continuous input matrix.
    T : float
        Sampling period [s].
    Ad : (nx, nx) float64
        Output e^{A T}.
    Bd : (nx, nu) float64
        Output, the zero-order-hold input matrix.
    work : DiscretizeWorkspace
        Buffers for nx, nu.

    Returns
    -------
    int
        Squarings used by :func:`expm` (-1 on failure, see there).
    """
    nx, nu = B.shape
    Z = work.Z
    for i in range(nx + nu):
        for j in range(nx + nu):
            Z[i, j] = 0.0
    for i in range(nx):
        for j in range(nx):
            Z[i, j] = A[i, j] * T
        for j in range(nu):
            Z[i, nx + j] = B[i, j] * T
    d = work.d
    balance(Z, d)
    s = expm(Z, work.E, work.expm)
    # e^Z = D e^{D^-1 Z D} D^-1
    E = work.E
    for i in range(nx):
        for j in range(nx):
            Ad[i, j] = E[i, j] * d[i] / d[j]
        for j in range(nu):
            Bd[i, j] = E[i, nx + j] * d[i] / d[nx + j]
    return s
