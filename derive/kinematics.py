"""Kinematics of the planar flexible space robot (Sec. 2.1, Eqs. 2.1-2.11, 4.12).

All angles are absolute. ``rotation(th)`` is ``C^T`` of Eq. (2.5): it maps a
body-fixed vector to inertial axes. A point at abscissa x of arm i sits at
``root_i + C_i^T [x, w_i(x)]`` with ``w_i = Phi_i^T xi_i`` (docs/model.md §1).
"""

from __future__ import annotations

import sympy as sp

from .symbols import Symbols


def rotation(th):
    """``C^T(th)``: body axes to inertial axes (Eq. 2.5 transposed)."""
    c, s = sp.cos(th), sp.sin(th)
    return sp.Matrix([[c, -s], [s, c]])


#: d/dth rotation(th) = SKEW * rotation(th).
SKEW = sp.Matrix([[0, -1], [1, 0]])


class Kinematics:
    """Positions of the bodies' reference points and of the output point.

    Parameters
    ----------
    s : Symbols
    """

    def __init__(self, s: Symbols):
        self.s = s
        x0, y0, th0, th1, th2, th3 = s.rigid
        self.u12 = (s.arm1.tip.T * sp.Matrix(s.xi1))[0]  # Eq. (2.9)
        self.u23 = (s.arm2.tip.T * sp.Matrix(s.xi2))[0]
        self.base = sp.Matrix([x0, y0])  # R
        self.root1 = self.base + rotation(th0) * sp.Matrix([0, s.L0])  # joint 1
        self.root2 = self.root1 + rotation(th1) * sp.Matrix([s.L1, self.u12])  # joint 2
        self.root3 = self.root2 + rotation(th2) * sp.Matrix([s.L2, self.u23])  # joint 3
        self.tip = self.root3 + rotation(th3) * sp.Matrix([s.L3, 0])  # output point

    def velocity(self, position):
        """Time derivative of a position that depends on q only."""
        return position.jacobian(self.s.q) * self.s.qd


def tracking_output(s: Symbols):
    """Output of Eq. (4.12) in the tracking coordinates ``[q_r; u12; u23]``.

    Returns
    -------
    y : Matrix (3, 1)
        ``[x_e, y_e, th_e]`` with the tip deflections as the symbols ``s.u``.
    coords, rates : Matrix (8, 1)
        ``[q_r; u12; u23]`` and their rates.
    """
    x0, y0, th0, th1, th2, th3 = s.rigid
    u12, u23 = s.u
    y = sp.Matrix(
        [
            x0
            - s.L0 * sp.sin(th0)
            + s.L1 * sp.cos(th1)
            + s.L2 * sp.cos(th2)
            + s.L3 * sp.cos(th3)
            - u12 * sp.sin(th1)
            - u23 * sp.sin(th2),
            y0
            + s.L0 * sp.cos(th0)
            + s.L1 * sp.sin(th1)
            + s.L2 * sp.sin(th2)
            + s.L3 * sp.sin(th3)
            + u12 * sp.cos(th1)
            + u23 * sp.cos(th2),
            th3,
        ]
    )
    coords = sp.Matrix(list(s.rigid) + list(s.u))
    rates = sp.Matrix(list(s.qd[:6]) + list(s.ud))
    return y, coords, rates


def planning_output(s: Symbols):
    """Chapter 3 output ``[x_e, y_e, cos th3]`` (Eq. 3.40) with th0 = 0.

    The base offset L0 is kept (docs/model.md §1): the initial
    configurations of Sec. 3.4 only reach the stated tip with it.

    Returns
    -------
    y : Matrix (3, 1)
    coords, rates : Matrix (5, 1)
        Planning coordinates ``[x0, y0, th1, th2, th3]`` and their rates.
    """
    x0, y0, _, th1, th2, th3 = s.rigid
    y = sp.Matrix(
        [
            x0 + s.L1 * sp.cos(th1) + s.L2 * sp.cos(th2) + s.L3 * sp.cos(th3),
            y0 + s.L0 + s.L1 * sp.sin(th1) + s.L2 * sp.sin(th2) + s.L3 * sp.sin(th3),
            sp.cos(th3),
        ]
    )
    idx = [0, 1, 3, 4, 5]
    coords = sp.Matrix([s.rigid[k] for k in idx])
    rates = sp.Matrix([s.qd[k] for k in idx])
    return y, coords, rates


def jacobian_and_bias(y, coords, rates):
    """Jacobian ``J = dy/dcoords`` and the bias ``Jdot * rates`` (Eq. 3.3, 4.16)."""
    J = y.jacobian(coords)
    Jv = J * rates
    return J, Jv.jacobian(coords) * rates
