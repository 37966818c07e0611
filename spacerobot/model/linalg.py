"""Small dense linear algebra compiled with Numba, allocation-free.

At the sizes of this robot (n = 8..22) a call into LAPACK from Python costs
more than the arithmetic; these routines work in place on buffers the
caller owns and are called from inside compiled loops. Beside them, from Python,
:func:`natural_frequencies` of the linearised robot (SciPy's ``eigh``), shared by the
planar and the spatial facades.
"""

from __future__ import annotations

import math

import numpy as np

from spacerobot.cache import njit

__all__ = [
    "COUNTS",
    "YES",
    "NO",
    "zeros",
    "int_zeros",
    "cholesky",
    "cholesky_leading",
    "cholesky_solve",
    "cholesky_solve_leading",
    "lu_factor",
    "lu_solve",
    "lu_solve_many",
    "norm1",
    "copy_into",
    "symmetrize",
    "add_into",
    "natural_frequencies",
]


# Constants as runtime values, for compiled code to pass to compiled code: a literal argument
# (1, True) makes Numba compile one more specialisation of the callee for that value, and a
# variable first set from a literal and later from a runtime value one more again (typed with
# the literal before the two are unified). Every cold start compiled ``riccati.newton_dare``
# three times (the literals 1, 2 and 8), ``riccati.newton_step`` twice and ``pose``'s central
# difference twice (6 and 7); the loop's controller once more for True and False.
#: Small integers: ``COUNTS[k]`` is k.
COUNTS = np.arange(16, dtype=np.int64)
#: True and False: ``YES[0]``, ``NO[0]``.
YES, NO = np.ones(1, np.bool_), np.zeros(1, np.bool_)


def zeros(*shape):
    """A float64 buffer of zeros of `shape`: the workspaces are allocated field by field,
    by name (``zeros(3)``, ``zeros(n, n)``)."""
    return np.zeros(shape)


def int_zeros(*shape):
    """An int64 buffer of zeros (codes, counters, pivots and indices compiled code writes)."""
    return np.zeros(shape, np.int64)


@njit(cache=True)
def cholesky_leading(A, L, n):
    """Lower Cholesky factor of A's leading n x n block (symmetric positive definite) into
    L's, L's upper triangle left as it is.

    Returns False, leaving L partly written, if that block is not positive definite.
    """
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@njit(cache=True)
def cholesky(A, L):
    """Lower Cholesky factor L of a symmetric positive definite A (L L^T = A).

    Returns False, leaving L partly written, if A is not positive definite.
    """
    n = A.shape[0]
    if not cholesky_leading(A, L, n):
        return False
    for j in range(n):
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True)
def cholesky_solve_leading(L, b, x, n):
    """Solve L L^T x = b on the leading n entries, L the factor of `cholesky_leading`
    (x may alias b)."""
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@njit(cache=True)
def cholesky_solve(L, b, x):
    """Solve L L^T x = b given the Cholesky factor L (x may alias b)."""
    cholesky_solve_leading(L, b, x, L.shape[0])


@njit(cache=True)
def lu_factor(A, LU, piv):
    """LU factorisation with partial pivoting of A into LU (and piv).

    Returns False if A is singular to working precision.
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            LU[i, j] = A[i, j]
    for k in range(n):
        p = k
        big = abs(LU[k, k])
        for i in range(k + 1, n):
            if abs(LU[i, k]) > big:
                big = abs(LU[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                t = LU[k, j]
                LU[k, j] = LU[p, j]
                LU[p, j] = t
        inv = 1.0 / LU[k, k]
        for i in range(k + 1, n):
            LU[i, k] *= inv
            f = LU[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    LU[i, j] -= f * LU[k, j]
    return True


@njit(cache=True)
def lu_solve(LU, piv, b, x):
    """Solve A x = b from ``lu_factor`` output (x may alias b)."""
    n = LU.shape[0]
    for i in range(n):
        x[i] = b[i]
    for k in range(n):
        p = piv[k]
        if p != k:
            t = x[k]
            x[k] = x[p]
            x[p] = t
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= LU[i, k] * x[k]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= LU[i, k] * x[k]
        x[i] = s / LU[i, i]


@njit(cache=True)
def lu_solve_many(LU, piv, B, X):
    """Solve A X = B for a matrix B of right-hand sides from ``lu_factor`` output.

    Row-oriented, so it works along the contiguous rows of C-ordered B and X
    (X may alias B). LU is (n, n), B and X are (n, m).
    """
    n = LU.shape[0]
    m = B.shape[1]
    for i in range(n):
        for j in range(m):
            X[i, j] = B[i, j]
    for k in range(n):
        p = piv[k]
        if p != k:
            for j in range(m):
                t = X[k, j]
                X[k, j] = X[p, j]
                X[p, j] = t
    for i in range(n):
        for k in range(i):
            f = LU[i, k]
            if f != 0.0:
                for j in range(m):
                    X[i, j] -= f * X[k, j]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            f = LU[i, k]
            if f != 0.0:
                for j in range(m):
                    X[i, j] -= f * X[k, j]
        d = LU[i, i]
        for j in range(m):
            X[i, j] /= d


@njit(cache=True)
def norm1(A):
    """1-norm of A: the largest absolute column sum (NaN if A holds a NaN)."""
    n, m = A.shape
    big = 0.0
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += abs(A[i, j])
        if math.isnan(s):
            return s  # a plain max would skip it and call a diverged iterate converged
        if s > big:
            big = s
    return big


@njit(cache=True)
def copy_into(src, dst):
    """dst[...] = src for 2-D arrays of one shape."""
    n, m = src.shape
    for i in range(n):
        for j in range(m):
            dst[i, j] = src[i, j]


@njit(cache=True)
def symmetrize(X):
    """Replace X by (X + X') / 2 in place."""
    n = X.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            s = 0.5 * (X[i, j] + X[j, i])
            X[i, j] = s
            X[j, i] = s


@njit(cache=True)
def add_into(X, D):
    """X += D; returns ||D||_1 / ||X + D||_1 (the relative change, inf if X + D = 0)."""
    n, m = X.shape
    for i in range(n):
        for j in range(m):
            X[i, j] += D[i, j]
    size = norm1(X)
    return norm1(D) / size if size > 0.0 else np.inf


# ---------------------------------------------------------------------------
# matrix exponential and discretisation (Eq. 4.45)
# ---------------------------------------------------------------------------


def natural_frequencies(M, K, n_rigid, locked=True):
    """Ascending natural frequencies [rad/s] of ``K x = w^2 M x``: of the elastic block with
    the first `n_rigid` coordinates locked, or of the whole without its `n_rigid` zeros."""
    import scipy.linalg  # from Python only: the compiled routines above need no SciPy

    nr = n_rigid
    if locked:
        w2 = scipy.linalg.eigh(K[nr:, nr:], M[nr:, nr:], eigvals_only=True)
    else:
        w2 = scipy.linalg.eigh(K, M, eigvals_only=True)[nr:]
    return np.sqrt(np.abs(w2))
