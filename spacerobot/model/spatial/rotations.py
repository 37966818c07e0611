"""Frame rotations from roll, pitch and yaw (URDF's convention) and back."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rpy_matrix", "matrix_rpy"]


def rpy_matrix(rpy):
    """``Rz(yaw) Ry(pitch) Rx(roll)`` for ``rpy = (roll, pitch, yaw)`` (URDF's convention)."""
    r, p, y = rpy
    cr, sr, cp, sp_, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                               math.cos(y), math.sin(y))  # fmt: skip
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp_], [0, 1, 0], [-sp_, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def matrix_rpy(R):
    """``(roll, pitch, yaw)`` of a rotation matrix, the inverse of `rpy_matrix`.

    Pitch and yaw come from the first column; roll from what remains of `R` once they are
    undone, so the angles give back `R` to rounding even near pitch = +-pi/2, where roll
    and yaw alone are ill-conditioned.
    """
    R = np.asarray(R, dtype=float)
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    yaw = math.atan2(R[1, 0], R[0, 0])
    Rx = rpy_matrix((0.0, pitch, yaw)).T @ R
    return math.atan2(Rx[2, 1], Rx[1, 1]), pitch, yaw
