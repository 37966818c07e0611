"""The attitude error of a spatial output from unit quaternions, and its kinematics.

The planar output of Eq. (4.12) ends in an angle, whose error is a difference. A spatial
output's attitude is a rotation; Chapter 4's laws need an error vector e with its first
and second derivatives, the second affine in the robot's accelerations (Eqs. 4.15-4.17).
This module gives them for the spatial pose ``y = (p, Q)``: p the output point, Q the unit
quaternion ``[w, x, y, z]`` of the output frame (its axes to inertial axes), both from the
model (``Robot.output_frame``, ``frame_jacobian``, ``frame_jacobian_bias``).

The error (docs/spatial_control.md §1)
-----------------------------------------
The attitude error is the rotation that takes the end-effector's axes to the target's,
written in the end-effector's axes, ``dQ = Q_e^-1 Q_t`` (the body-frame error), with the
sign of the quaternion chosen so that its scalar part eta >= 0 (the shorter way round), and
the error vector is twice its vector part eps:

    e_att = 2 eps,  |e_att| = 2 sin(theta / 2),

theta the angle between the frames: for small angles e_att is the rotation vector, and
it grows monotonically with theta up to 2 at theta = pi. Why this error: its rate is the
relative angular velocity through a matrix that depends on dQ alone (below), so that the
law's decoupling (Eq. 4.17) carries over with J replaced by an error Jacobian; the
inertial-frame error ``Q_t Q_e^-1`` has a rate that mixes both frames' angular velocities.

Kinematics
----------
With omega_t, omega_e the angular velocities (inertial axes) and R_e the end-effector's
rotation, the error's angular velocity, in the end-effector's axes, is
``w = R_e^T (omega_t - omega_e)`` (from ``d/dt (R_e^T R_t) = [w x] R_e^T R_t``), and

    d eps / dt = 1/2 E w,  d eta / dt = -1/2 eps . w,  E = eta I - [eps x],

so ``de_att/dt = E w``. E's determinant is eta (eta^2 + |eps|^2) = eta: the rate is singular
only at theta = pi, where also the sign choice flips e_att; a law keeps |theta| < pi.
The second derivative, with alpha the angular accelerations,

    d2e_att/dt2 = dE/dt w + E R_e^T (alpha_t - alpha_e - omega_e x (omega_t - omega_e)),
    dE/dt = (d eta/dt) I - [(d eps/dt) x].

:func:`pose_error` gathers position and attitude into the 6-vector e = [p_t - p_e; e_att]
with ``de/dt = c - J_e v`` and ``d2e/dt2 = b - J_e vdot``, the form Eqs. (4.15)-(4.17) use.

The tumbling target's attitude (:func:`tumbling`) turns at a constant rate about an axis
fixed in inertial space: ``Q_t(t) = exp(rate t axis / 2) Q_t0``, ``omega_t = rate axis``,
``alpha_t = 0``.
"""

from __future__ import annotations

import math

import numpy as np

from spacerobot.cache import njit

# R(Q), the rotation of a unit quaternion: the recursion's own (one formula in the package)
from spacerobot.model.spatial.dynamics import quaternion_matrix as rotation_matrix

__all__ = [
    "quaternion_product",
    "attitude_error",
    "rate_matrix",
    "tumbling",
    "pose_error",
    "rotation_matrix",
]


@njit(cache=True)
def quaternion_product(a, b, out):
    """out = a b (Hamilton product of quaternions [w, x, y, z]); out may not be a or b."""
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]


@njit(cache=True)
def attitude_error(Q_t, Q_e, dQ, e):
    """dQ = Q_e^-1 Q_t with dQ[0] >= 0, and e = 2 dQ[1:] (module docstring)."""
    # Q_e^-1 = [w, -x, -y, -z] for a unit quaternion
    a0, a1, a2, a3 = Q_e[0], -Q_e[1], -Q_e[2], -Q_e[3]
    b0, b1, b2, b3 = Q_t[0], Q_t[1], Q_t[2], Q_t[3]
    dQ[0] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    dQ[1] = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
    dQ[2] = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
    dQ[3] = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    if dQ[0] < 0.0:
        for i in range(4):
            dQ[i] = -dQ[i]
    for i in range(3):
        e[i] = 2.0 * dQ[1 + i]


@njit(cache=True)
def rate_matrix(dQ, E):
    """E = eta I - [eps x] of dQ = [eta, eps]: de_att/dt = E w (module docstring)."""
    eta, x, y, z = dQ[0], dQ[1], dQ[2], dQ[3]
    E[0, 0], E[0, 1], E[0, 2] = eta, z, -y
    E[1, 0], E[1, 1], E[1, 2] = -z, eta, x
    E[2, 0], E[2, 1], E[2, 2] = y, -x, eta


@njit(cache=True)
def tumbling(Q0, axis, rate, t, Q):
    """Q = exp(rate t axis / 2) Q0: Q0 turned about the unit inertial `axis` by rate t."""
    h = 0.5 * rate * t
    s = math.sin(h)
    turn = np.array([math.cos(h), s * axis[0], s * axis[1], s * axis[2]])
    quaternion_product(turn, Q0, Q)


@njit(cache=True)
def pose_error(p_t, pd_t, pdd_t, Q_t, w_t, a_t, p_e, R_e, J, Jdot_v, v, e, c, b, J_e, dQ):
    """The spatial output's error and its derivatives in the form of Eqs. (4.15)-(4.17).

    Parameters
    ----------
    p_t, pd_t, pdd_t : (3,)
        The target's position, velocity and acceleration (inertial axes).
    Q_t, w_t, a_t : (4,), (3,), (3,)
        Its attitude, angular velocity and angular acceleration (inertial axes).
    p_e, R_e : (3,), (3, 3)
        The output point and the output frame's rotation.
    J, Jdot_v : (6, nv), (6,)
        ``frame_jacobian`` and ``frame_jacobian_bias`` at the state (inertial axes).
    v : (nv,)
        The speeds.

    Writes
    ------
    e : (6,)
        ``[p_t - p_e; e_att]``.
    c, J_e : (6,), (6, nv)
        ``de/dt = c - J_e v``: ``c = [pd_t; E R_e^T w_t]``, ``J_e = [J_v; E R_e^T J_w]``.
    b : (6,)
        ``d2e/dt2 = b - J_e vdot``.
    dQ : (4,)
        The attitude error quaternion.
    """
    nv = v.shape[0]
    Q_e = np.empty(4)
    _quaternion_of(R_e, Q_e)
    attitude_error(Q_t, Q_e, dQ, e[3:])
    E = np.empty((3, 3))
    rate_matrix(dQ, E)
    ER = E @ R_e.T  # (3, 3)
    w_e = np.zeros(3)
    for i in range(3):
        e[i] = p_t[i] - p_e[i]
        s = 0.0
        for k in range(nv):
            s += J[3 + i, k] * v[k]
        w_e[i] = s
    dw = w_t - w_e
    w = R_e.T @ dw  # the error's angular velocity, end-effector axes
    for i in range(3):
        c[i] = pd_t[i]
        for k in range(nv):
            J_e[i, k] = J[i, k]
    cw = ER @ w_t
    for i in range(3):
        c[3 + i] = cw[i]
        for k in range(nv):
            s = 0.0
            for j in range(3):
                s += ER[i, j] * J[3 + j, k]
            J_e[3 + i, k] = s
    # b: the second derivatives less J_e vdot
    eps = dQ[1:]
    deta = -0.5 * (eps[0] * w[0] + eps[1] * w[1] + eps[2] * w[2])
    deps = 0.5 * (E @ w)
    dE = np.empty((3, 3))
    rate_matrix(np.array([deta, deps[0], deps[1], deps[2]]), dE)
    cross = np.empty(3)
    cross[0] = w_e[1] * dw[2] - w_e[2] * dw[1]
    cross[1] = w_e[2] * dw[0] - w_e[0] * dw[2]
    cross[2] = w_e[0] * dw[1] - w_e[1] * dw[0]
    rest = ER @ (a_t - Jdot_v[3:] - cross) + dE @ w
    for i in range(3):
        b[i] = pdd_t[i] - Jdot_v[i]
        b[3 + i] = rest[i]


@njit(cache=True)
def _quaternion_of(R, Q):
    """The unit quaternion [w, x, y, z] of rotation R, w >= 0 (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > max(R[0, 0], R[1, 1], R[2, 2]):
        s = 2.0 * math.sqrt(1.0 + tr)
        Q[0] = 0.25 * s
        Q[1] = (R[2, 1] - R[1, 2]) / s
        Q[2] = (R[0, 2] - R[2, 0]) / s
        Q[3] = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] >= R[1, 1] and R[0, 0] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        Q[0] = (R[2, 1] - R[1, 2]) / s
        Q[1] = 0.25 * s
        Q[2] = (R[0, 1] + R[1, 0]) / s
        Q[3] = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] >= R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        Q[0] = (R[0, 2] - R[2, 0]) / s
        Q[1] = (R[0, 1] + R[1, 0]) / s
        Q[2] = 0.25 * s
        Q[3] = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        Q[0] = (R[1, 0] - R[0, 1]) / s
        Q[1] = (R[0, 2] + R[2, 0]) / s
        Q[2] = (R[1, 2] + R[2, 1]) / s
        Q[3] = 0.25 * s
    if Q[0] < 0.0:
        for i in range(4):
            Q[i] = -Q[i]
