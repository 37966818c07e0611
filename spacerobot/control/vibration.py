"""Vibration control of Sec. 4.2 (compiled, allocation-free).

The elastic generalized force is ``Q_e = Q_er + Q_ec`` (Eq. 4.35):

- disturbance rejection ``Q_er = d_e = M_er qdd* + C_er qd_r`` (Eq. C.14),
  with ``qdd*`` the measured rigid acceleration in the naive version
  (Eq. 4.43) and the commanded u_r of the tracking law in the modified one
  (Eq. 4.50);
- LQR feedback ``Q_ec = -Kd x``, x = [q_e; qd_e], designed every sample on
  the system ``M* qdd_e + C* qd_e + K* q_e = Q_ec`` discretised with a
  zero-order hold over T (Eqs. 4.38, 4.44, 4.45) from the discrete algebraic
  Riccati equation (4.47), gain (4.48). Naive: ``M* = M_e``, ``C* = C_e``,
  ``K* = K_e`` (Eq. 4.37). Modified: ``M* = M_e - M_re^T M_r^-1 M_re``
  (Eq. 4.54a, 4.55) and, with the full modification, ``C* = C_e - M_re^T
  M_r^-1 C_re``, ``K* = K_e - M_re^T M_r^-1 K_re`` (Eqs. 4.54b, c).
"""

from __future__ import annotations

from spacerobot.cache import njit
from spacerobot.codes import VibrationLaw
from spacerobot.model.linalg import cholesky, cholesky_solve

__all__ = [
    "NONE",
    "NAIVE",
    "MODIFIED",
    "LAWS",
    "system_matrices",
    "disturbance_rejection",
    "feedback",
]

NONE, NAIVE, MODIFIED = map(int, VibrationLaw)  # plain integers for compiled code
LAWS = {"none": NONE, "naive": NAIVE, "modified": MODIFIED}


@njit(cache=True)
def _solve_columns(L, Bmat, out, col):
    """out = (L L^T)^-1 Bmat, column by column."""
    n, m = Bmat.shape
    for j in range(m):
        for i in range(n):
            col[i] = Bmat[i, j]
        cholesky_solve(L, col[:n], col[:n])
        for i in range(n):
            out[i, j] = col[i]


@njit(cache=True)
def _subtract_coupling(Mtarget, M_re, Y):
    """Mtarget -= M_re^T Y (Y = M_r^-1 times a rigid-elastic block)."""
    m = Mtarget.shape[0]
    for i in range(m):
        for j in range(m):
            s = 0.0
            for k in range(M_re.shape[0]):
                s += M_re[k, i] * Y[k, j]
            Mtarget[i, j] -= s


@njit(cache=True)
def system_matrices(
    law, full, M_r, M_re, C_re, K_re, M_e, C_e, K_e, L_r, Y, Ms, Cs, Ks, L_s, col, A, B
):
    """A, B of Eq. (4.39) for the naive (4.37) or modified (4.53)/(4.55) system.

    Returns False if a mass matrix is not positive definite.
    """
    Ms[:, :] = M_e
    Cs[:, :] = C_e
    Ks[:, :] = K_e
    if law == MODIFIED:
        if not cholesky(M_r, L_r):
            return False
        _solve_columns(L_r, M_re, Y, col)
        _subtract_coupling(Ms, M_re, Y)  # Eq. (4.54a)
        if full:
            _solve_columns(L_r, C_re, Y, col)
            _subtract_coupling(Cs, M_re, Y)  # Eq. (4.54b)
            _solve_columns(L_r, K_re, Y, col)
            _subtract_coupling(Ks, M_re, Y)  # Eq. (4.54c)
    m = Ms.shape[0]
    for i in range(m):  # symmetrise M*
        for j in range(i):
            a = 0.5 * (Ms[i, j] + Ms[j, i])
            Ms[i, j] = a
            Ms[j, i] = a
    if not cholesky(Ms, L_s):
        return False
    A[:, :] = 0.0
    B[:, :] = 0.0
    for i in range(m):
        A[i, m + i] = 1.0
    # lower blocks: -M*^-1 K*, -M*^-1 C*, M*^-1
    _solve_columns(L_s, Ks, A[m:, :m], col)
    _solve_columns(L_s, Cs, A[m:, m:], col)
    for i in range(m):
        for j in range(2 * m):
            A[m + i, j] = -A[m + i, j]
    for j in range(m):
        for i in range(m):
            col[i] = 1.0 if i == j else 0.0
        cholesky_solve(L_s, col[:m], col[:m])
        for i in range(m):
            B[m + i, j] = col[i]
    return True


@njit(cache=True)
def disturbance_rejection(M_er, C_er, qdd_star, qd_r, Q_er):
    """Q_er = M_er qdd* + C_er qd_r (Eqs. 4.43, 4.50, C.14)."""
    m = Q_er.shape[0]
    for i in range(m):
        s = 0.0
        for j in range(M_er.shape[1]):
            s += M_er[i, j] * qdd_star[j] + C_er[i, j] * qd_r[j]
        Q_er[i] = s


@njit(cache=True)
def feedback(Kd, x, Q_ec):
    """Q_ec = -Kd x (Eq. 4.48)."""
    m, nx = Kd.shape
    for i in range(m):
        s = 0.0
        for j in range(nx):
            s += Kd[i, j] * x[j]
        Q_ec[i] = -s
