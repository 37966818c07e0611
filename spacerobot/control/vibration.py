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

from typing import NamedTuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.codes import VibrationLaw
from spacerobot.lazy import renamed
from spacerobot.model.linalg import cholesky, cholesky_solve, copy_into, zeros

__all__ = [
    "NONE",
    "NAIVE",
    "MODIFIED",
    "LAWS",
    "VibrationWorkspace",
    "system_matrices",
    "disturbance_rejection",
    "feedback",
]

# plain integers for compiled code, by name
NONE = int(VibrationLaw.NONE)
NAIVE = int(VibrationLaw.NAIVE)
MODIFIED = int(VibrationLaw.MODIFIED)
LAWS = {"none": NONE, "naive": NAIVE, "modified": MODIFIED}


class VibrationWorkspace(NamedTuple):
    """The vibration control's data (Sec. 4.2): partitioned matrices and the LQR system, by name.

    Allocated once from the sizes of a robot (:meth:`allocate`); the closed loop holds
    one as ``LoopWorkspace.vibration``.
    """

    Q_er: np.ndarray  # (m,) disturbance rejection (m = n - n_r, 2N for the robot)
    Q_ec: np.ndarray  # (m,) LQR feedback
    xe: np.ndarray  # (2m,) elastic state
    col: np.ndarray  # scratch (max(m, n_r),)
    M_re: np.ndarray  # (n_r, m)
    M_er: np.ndarray  # (m, n_r)
    C_re: np.ndarray
    K_re: np.ndarray
    C_er: np.ndarray
    M_e: np.ndarray  # (m, m)
    C_e: np.ndarray
    K_e: np.ndarray
    L_r: np.ndarray  # (n_r, n_r)
    Y: np.ndarray  # (n_r, m)
    Ms: np.ndarray  # (m, m) M*, C*, K* of Eqs. (4.53)-(4.55)
    Cs: np.ndarray
    Ks: np.ndarray
    L_s: np.ndarray
    A: np.ndarray  # (2m, 2m) Eq. (4.39)
    B: np.ndarray  # (2m, m)

    @classmethod
    def allocate(cls, nr, m):
        return cls(
            Q_er=zeros(m),
            Q_ec=zeros(m),
            xe=zeros(2 * m),
            col=zeros(max(m, nr)),
            M_re=zeros(nr, m),
            M_er=zeros(m, nr),
            C_re=zeros(nr, m),
            K_re=zeros(nr, m),
            C_er=zeros(m, nr),
            M_e=zeros(m, m),
            C_e=zeros(m, m),
            K_e=zeros(m, m),
            L_r=zeros(nr, nr),
            Y=zeros(nr, m),
            Ms=zeros(m, m),
            Cs=zeros(m, m),
            Ks=zeros(m, m),
            L_s=zeros(m, m),
            A=zeros(2 * m, 2 * m),
            B=zeros(2 * m, m),
        )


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


# inline="always": one call site in each library that uses it (the planar and the spatial
# gain updates), so it is inlined at Numba's level rather than compiled as a library of its
# own, which every caller's library would link and optimise again (docs/performance.md)
@njit(cache=True, inline="always")
def system_matrices(law, full, M_r, vb):
    """A, B of Eq. (4.39) for the naive (4.37) or modified (4.53)/(4.55) system.

    Parameters
    ----------
    law : int
        NAIVE or MODIFIED.
    full : bool
        The full modification (M*, C*, K*: Eqs. 4.54a-c) or M* alone (Eq. 4.55).
    M_r : (n_r, n_r)
        The rigid block of M (Eq. 4.17).
    vb : VibrationWorkspace
        Reads the partitioned ``M_re``, ``C_re``, ``K_re``, ``M_e``, ``C_e``, ``K_e``
        (Eqs. C.1-C.14); writes ``A``, ``B`` and ``Ms``, ``Cs``, ``Ks`` (M*, C*, K*),
        with ``L_r``, ``Y``, ``L_s``, ``col`` as scratch.

    Returns
    -------
    bool
        False if a mass matrix is not positive definite.
    """
    M_re, C_re, K_re, M_e, C_e, K_e = vb.M_re, vb.C_re, vb.K_re, vb.M_e, vb.C_e, vb.K_e
    L_r, Y, Ms, Cs, Ks, L_s, col, A, B = (
        vb.L_r,
        vb.Y,
        vb.Ms,
        vb.Cs,
        vb.Ks,
        vb.L_s,
        vb.col,
        vb.A,
        vb.B,
    )
    # element by element: an array's slice assignment compiles Numba's shape-mismatch error
    # (its message formatting: 5 s of a cold start)
    copy_into(M_e, Ms)
    copy_into(C_e, Cs)
    copy_into(K_e, Ks)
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


#: The old names, for a release (one suffix per role: Workspace for buffers, Constants
#: for what no algorithm writes).
__getattr__ = renamed(__name__, {"VibrationBuffers": "VibrationWorkspace"})
