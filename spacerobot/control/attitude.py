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
written in the end-effector's axes, ``dQ = Q_e^-1 Q_t = [eta, eps]`` (the body-frame
error), with the sign of the quaternion chosen so that eta >= 0 (the shorter way round),
and the error vector is its rotation vector (the logarithm of SO(3)):

    e_att = theta n,  theta = 2 atan2(|eps|, eta) in [0, pi],  n = eps / |eps|.

Why this error: in the plane (n along z) it is the angle difference th_t - th_e of Eq.
(4.15) exactly, so the spatial scheme reduces to Chapter 4's, not to a law on
2 sin(theta / 2); and its rate is the relative angular velocity through a matrix of the
error alone, so the law's decoupling (Eq. 4.17) carries over with J replaced by an error
Jacobian. The inertial-frame error ``Q_t Q_e^-1`` has a rate that mixes both frames'
angular velocities; Euler angles are singular inside the workspace; ``2 eps`` (the
quaternion's vector part) is the rotation vector only to first order.

Kinematics
----------
With omega_t, omega_e the angular velocities (inertial axes) and R_e the end-effector's
rotation, the error's angular velocity, in the end-effector's axes, is
``w = R_e^T (omega_t - omega_e)`` (from ``d/dt (R_e^T R_t) = [w x] R_e^T R_t``), and

    de_att/dt = E w,   E = J_l^-1(e_att) = I - 1/2 [e x] + g(theta) [e x]^2,
    g(theta) = 1 / theta^2 - (1 + cos theta) / (2 theta sin theta),

the inverse of SO(3)'s left Jacobian. ``det E = theta^2 / (2 (1 - cos theta))``: finite and
nonzero on [0, pi]; E grows without bound only at theta = 2 pi, which the sign choice
never reaches. The one singularity is at theta = pi, where the sign choice flips e_att (the
error is discontinuous there); a law keeps theta < pi. In the plane [e x] w = 0, so E w = w.
The second derivative, with alpha the angular accelerations,

    d2e_att/dt2 = dE/dt w + E R_e^T (alpha_t - alpha_e - omega_e x (omega_t - omega_e)),
    dE/dt = -1/2 [ed x] + g'(theta) (dtheta/dt) [e x]^2 + g(theta) ([ed x][e x] + [e x][ed x]).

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
    "rate_matrix_derivative",
    "tumbling",
    "pose_error",
    "rotation_matrix",
    "quaternion_of",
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
    """dQ = Q_e^-1 Q_t with dQ[0] >= 0, and e its rotation vector (module docstring)."""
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
    s = math.sqrt(dQ[1] * dQ[1] + dQ[2] * dQ[2] + dQ[3] * dQ[3])
    # theta / |eps| = 2 atan2(s, eta) / s, and 2 / eta (1 + s^2 / (3 eta^2)) as s -> 0
    scale = 2.0 * math.atan2(s, dQ[0]) / s if s > 1e-8 else 2.0 / dQ[0]
    for i in range(3):
        e[i] = scale * dQ[1 + i]


#: Below this angle g and g' of the rate matrix are summed as series (their closed forms
#: lose digits to cancellation: g's by 1e-16 / theta^2, g''s by 1e-16 / theta^4).
SERIES_ANGLE = 0.05


@njit(cache=True)
def _g(theta):
    """g(theta) = 1 / theta^2 - (1 + cos theta) / (2 theta sin theta) and g'(theta)."""
    if theta < SERIES_ANGLE:
        t2 = theta * theta
        g = 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 / 1209600.0))
        dg = theta * (1.0 / 360.0 + t2 * (1.0 / 7560.0 + t2 / 201600.0))
        return g, dg
    half = 0.5 * theta
    cot = math.cos(half) / math.sin(half)  # (1 + cos theta) / sin theta
    csc2 = 1.0 / (math.sin(half) * math.sin(half))
    g = 1.0 / (theta * theta) - cot / (2.0 * theta)
    dg = -2.0 / theta**3 + (theta * csc2 + 2.0 * cot) / (4.0 * theta * theta)
    return g, dg


@njit(cache=True)
def _skew(v, S):
    S[0, 0], S[0, 1], S[0, 2] = 0.0, -v[2], v[1]
    S[1, 0], S[1, 1], S[1, 2] = v[2], 0.0, -v[0]
    S[2, 0], S[2, 1], S[2, 2] = -v[1], v[0], 0.0


@njit(cache=True)
def rate_matrix(e, E):
    """E = I - 1/2 [e x] + g(theta) [e x]^2 of the rotation vector e: de_att/dt = E w
    (module docstring)."""
    theta = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    g, _ = _g(theta)
    S = np.empty((3, 3))
    _skew(e, S)
    S2 = S @ S
    for i in range(3):
        for j in range(3):
            E[i, j] = (1.0 if i == j else 0.0) - 0.5 * S[i, j] + g * S2[i, j]


@njit(cache=True)
def rate_matrix_derivative(e, ed, dE):
    """dE/dt of `rate_matrix` along de/dt = ed (module docstring)."""
    theta = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    g, dg = _g(theta)
    thd = (e[0] * ed[0] + e[1] * ed[1] + e[2] * ed[2]) / theta if theta > 0.0 else 0.0
    S, Sd = np.empty((3, 3)), np.empty((3, 3))
    _skew(e, S)
    _skew(ed, Sd)
    S2, mix = S @ S, Sd @ S + S @ Sd
    for i in range(3):
        for j in range(3):
            dE[i, j] = -0.5 * Sd[i, j] + dg * thd * S2[i, j] + g * mix[i, j]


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
    quaternion_of(R_e, Q_e)
    attitude_error(Q_t, Q_e, dQ, e[3:])
    E = np.empty((3, 3))
    rate_matrix(e[3:], E)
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
    dE = np.empty((3, 3))
    rate_matrix_derivative(e[3:], E @ w, dE)
    cross = np.empty(3)
    cross[0] = w_e[1] * dw[2] - w_e[2] * dw[1]
    cross[1] = w_e[2] * dw[0] - w_e[0] * dw[2]
    cross[2] = w_e[0] * dw[1] - w_e[1] * dw[0]
    rest = ER @ (a_t - Jdot_v[3:] - cross) + dE @ w
    for i in range(3):
        b[i] = pdd_t[i] - Jdot_v[i]
        b[3 + i] = rest[i]


@njit(cache=True)
def quaternion_of(R, Q):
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
