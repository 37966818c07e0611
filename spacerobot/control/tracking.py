"""Liapunov-like tracking laws of Sec. 4.1 (compiled, allocation-free).

Both laws drive ``e = y_t - y_e`` and ``ed`` to an eps-neighbourhood of zero
through ``z = ed + beta e`` and return the commanded rigid acceleration u_r;
the rigid generalized force is then ``Q_r = M_r u_r + C_r qd_r`` (Eqs. 4.4,
4.17).

- :func:`original_law`: one Liapunov function ``V = 1/2 z^T z`` (Eq. 4.2),
  ``u_r = w + (h1 + h2 - z^T J w) J^T z / (z^T J J^T z)`` (Eq. 4.9) with
  ``h1 = z^T (y_t'' - Jdot qd + beta ed)``, ``h2 = alpha V`` (Eq. 4.10), here
  with w = 0 and J = J_r (the law is written for the rigid robot, Eq. 4.1).
- :func:`modified_law`: one Liapunov function per output ``V_i = 1/2 z_i^2``
  (Eq. 4.22) and ``[J_r u_r]_i = s_i`` (Eqs. 4.29-4.31) with
  ``s_i = y_t,i'' - [Jdot qd]_i + beta ed_i - [J_u qdd_u]_i + 1/2 alpha_i z_i
  + sgn(z_i) delta_i`` (Eq. 4.30); three components of u_r are prescribed and
  Eq. (4.32) is solved for the other three (for any chain: n_r - 3 prescribed, 3
  solved; J_u has one column per flexible link).

The laws take the number of outputs ny from their arrays: 3 for a planar robot, 6 for a
spatial one, whose output is a pose (``spacerobot.control.pose``: there ``ydd_t - Jdot qd``
is the error's ``b`` of ``attitude.pose_error`` and ``Jdot_qd`` is zero).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.lazy import renamed
from spacerobot.model.linalg import int_zeros, lu_factor, lu_solve, zeros

__all__ = [
    "TrackingWorkspace",
    "tracking_errors",
    "original_law",
    "signs",
    "modified_law",
    "prescribed_acceleration",
]


class TrackingWorkspace(NamedTuple):
    """The tracking law's data (Sec. 4.1): what it reads and writes at a sample, by name.

    Allocated once from the sizes of a robot (:meth:`allocate`, as Pinocchio's
    ``createData``); the closed loop holds one as ``LoopWorkspace.tracking``.
    """

    y_t: np.ndarray  # target output and derivatives (ny,): ny = 3 planar, 6 spatial
    yd_t: np.ndarray
    ydd_t: np.ndarray
    y_e: np.ndarray  # end-effector output (ny,)
    Jdot_qd: np.ndarray  # (ny,)
    e: np.ndarray
    ed: np.ndarray
    z: np.ndarray
    V: np.ndarray  # (ny,) V_i, or V in V[0] for the original law
    u_r: np.ndarray  # (n_r,) commanded rigid acceleration
    u_pre: np.ndarray  # (n_r - ny,) prescribed components
    s3: np.ndarray
    b3: np.ndarray
    piv3: np.ndarray  # int64 (ny,)
    J_r: np.ndarray  # (ny, n_r)
    J_u: np.ndarray  # (ny, f)
    A3: np.ndarray
    LU3: np.ndarray
    M_r: np.ndarray  # (n_r, n_r)
    C_r: np.ndarray
    Q_r: np.ndarray  # (n_r,) rigid generalized force
    law_params: np.ndarray  # a law of one's own: its parameters

    @classmethod
    def allocate(cls, nr, f, n_params=1, ny=3):
        outputs = ("y_t", "yd_t", "ydd_t", "y_e", "Jdot_qd", "e", "ed", "z", "V", "s3", "b3")
        return cls(
            **{name: zeros(ny) for name in outputs},
            u_r=zeros(nr),
            u_pre=zeros(nr - ny),
            piv3=int_zeros(ny),
            J_r=zeros(ny, nr),
            J_u=zeros(ny, f),
            A3=zeros(ny, ny),
            LU3=zeros(ny, ny),
            M_r=zeros(nr, nr),
            C_r=zeros(nr, nr),
            Q_r=zeros(nr),
            law_params=zeros(max(n_params, 1)),
        )


@njit(cache=True)
def tracking_errors(y_t, yd_t, y_e, J_r, J_u, qd_r, ud, beta, e, ed, z):
    """e = y_t - y_e, ed = yd_t - (J_r qd_r + J_u ud) (Eq. 4.15), z = ed + beta e (Eq. 4.2b)."""
    for i in range(e.shape[0]):
        yd = 0.0
        for j in range(J_r.shape[1]):
            yd += J_r[i, j] * qd_r[j]
        for j in range(J_u.shape[1]):
            yd += J_u[i, j] * ud[j]
        e[i] = y_t[i] - y_e[i]
        ed[i] = yd_t[i] - yd
        z[i] = ed[i] + beta * e[i]


@njit(cache=True)
def original_law(z, ed, ydd_t, Jdot_qd, J_r, beta, alpha, u_r):
    """u_r of Eqs. (4.9), (4.10) with w = 0; returns V = 1/2 z^T z.

    u_r points along J^T z with magnitude |h1 + h2| / |J^T z|: bounded (J has
    full row rank), but its direction follows z, which turns abruptly as z
    passes near zero between samples.
    """
    ny = z.shape[0]
    V = 0.0
    for i in range(ny):
        V += z[i] * z[i]
    V *= 0.5
    h1 = 0.0
    for i in range(ny):
        h1 += z[i] * (ydd_t[i] - Jdot_qd[i] + beta * ed[i])
    h2 = alpha * V
    den = 0.0
    nr = J_r.shape[1]
    for j in range(nr):
        g = 0.0  # (J^T z)_j
        for i in range(ny):
            g += J_r[i, j] * z[i]
        u_r[j] = g
        den += g * g
    scale = (h1 + h2) / den if den > 0.0 else 0.0
    for j in range(nr):
        u_r[j] *= scale
    return V


@njit(cache=True)
def prescribed_acceleration(t, redundancy, t_f, change, out):
    """Prescribed components of u_r: zero (Eq. 4.58) or bang-bang (Eq. 4.59).

    Bang-bang: ``+4 D / t_f^2`` for 0 < t < t_f / 2, ``-4 D / t_f^2`` for
    t_f / 2 < t < t_f, 0 after; D is the total change of the coordinate.
    One entry per prescribed coordinate (n_r - 3 of them).
    """
    for k in range(out.shape[0]):
        if redundancy == 0 or t <= 0.0 or t >= t_f:
            out[k] = 0.0
        elif t < 0.5 * t_f:
            out[k] = 4.0 * change[k] / (t_f * t_f)
        else:
            out[k] = -4.0 * change[k] / (t_f * t_f)


@njit(cache=True)
def signs(z, sgn):
    """sgn = sgn(z) componentwise (0 at 0), the switching term of Eq. (4.30)."""
    for i in range(z.shape[0]):
        sgn[i] = 1.0 if z[i] > 0.0 else (-1.0 if z[i] < 0.0 else 0.0)


@njit(cache=True)
def modified_law(tr, sgn, udd, beta, alpha, delta, prescribed, free):
    """u_r of Eqs. (4.29)-(4.32) with n_r - ny prescribed components (three for the robot).

    Parameters
    ----------
    tr : TrackingWorkspace
        Reads the errors ``z``, ``ed``, the target's ``ydd_t``, the kinematics
        ``Jdot_qd``, ``J_r``, ``J_u`` and the prescribed values ``u_pre``
        (:func:`prescribed_acceleration`); writes ``u_r`` (n_r,) and ``V`` (ny,),
        V_i = 1/2 z_i^2 (Eq. 4.22), with ``s3``, ``A3``, ``LU3``, ``piv3``,
        ``b3`` as scratch.
    sgn : (ny,)
        The signs of z in the ``sgn(z_i) delta_i`` term (:func:`signs`); the
        simulator's loop diagnosis holds them fixed to linearise the loop.
    udd : (f,)
        The tip accelerations (measured, or zero: Eq. 4.27).
    beta : float
        The error weight of Eq. (4.20).
    alpha, delta : (ny,)
        The decay rates of Eq. (4.26) and the bounds of Eq. (4.24).
    prescribed, free : int64 (n_r - ny,), (ny,)
        Indices into q_r of the prescribed and the solved components.

    Returns
    -------
    bool
        False if the ny x ny system of Eq. (4.32) is singular.
    """
    z, ed, ydd_t, Jdot_qd = tr.z, tr.ed, tr.ydd_t, tr.Jdot_qd
    J_r, J_u, u_prescribed, u_r, V = tr.J_r, tr.J_u, tr.u_pre, tr.u_r, tr.V
    s, A3, LU3, piv3, b3 = tr.s3, tr.A3, tr.LU3, tr.piv3, tr.b3
    ny = z.shape[0]
    for i in range(ny):
        jq = 0.0
        for j in range(J_u.shape[1]):
            jq += J_u[i, j] * udd[j]
        s[i] = ydd_t[i] - Jdot_qd[i] + beta * ed[i] - jq + 0.5 * alpha[i] * z[i] + sgn[i] * delta[i]
        V[i] = 0.5 * z[i] * z[i]
    n_pre = prescribed.shape[0]
    for k in range(n_pre):
        u_r[prescribed[k]] = u_prescribed[k]
    # J_r[:, free] u_free = s - J_r[:, prescribed] u_prescribed      (Eq. 4.32)
    for i in range(ny):
        b = s[i]
        for k in range(n_pre):
            b -= J_r[i, prescribed[k]] * u_prescribed[k]
        for k in range(ny):
            A3[i, k] = J_r[i, free[k]]
        b3[i] = b
    if not lu_factor(A3, LU3, piv3):
        return False
    lu_solve(LU3, piv3, b3, b3)
    for k in range(ny):
        u_r[free[k]] = b3[k]
    return True


def index_arrays(prescribed_names, rigid_names):
    """int64 index arrays (prescribed, free) into q_r from coordinate names."""
    pre = np.array([rigid_names.index(n) for n in prescribed_names], dtype=np.int64)
    free = np.array([k for k in range(len(rigid_names)) if k not in pre], dtype=np.int64)
    return pre, free


#: The old names, for a release (one suffix per role: Workspace for buffers, Constants
#: for what no algorithm writes).
__getattr__ = renamed(__name__, {"TrackingBuffers": "TrackingWorkspace"})
