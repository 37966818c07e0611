"""Lagrange's equations (Eqs. 2.18, 2.19): M(q) qdd + C(q, qd) qd + K q = G F.

C is built from the Christoffel symbols of M,

    C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k ,

so that Mdot - 2 C is skew-symmetric; the velocity term is ``h = C qd``.

Expressions are not expanded: common subexpression elimination in the
emitter finds the shared terms of the unexpanded products.
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

from . import energies
from .kinematics import Kinematics
from .symbols import Symbols


class Lagrange:
    """The equations of motion of the robot with N modes per arm.

    Parameters
    ----------
    s : Symbols
    quartic : bool
        Keep the stiffening's terms of third and fourth order in the energy (the default);
        False leaves them to ``spacerobot.model.shortening`` (`energies.arm_energy`).

    Notes
    -----
    Everything is formed on first access and kept: ``mass_matrix``,
    ``velocity_term``, ``coriolis_matrix``, ``stiffness_matrix``,
    ``input_matrix``.
    """

    def __init__(self, s: Symbols, quartic=True):
        self.s = s
        self.quartic = quartic
        self.kinematics = Kinematics(s)

    @cached_property
    def kinetic_energy(self):
        return energies.kinetic_energy(self.s, self.kinematics, self.quartic)

    @cached_property
    def mass_matrix(self):
        """M(q), the Hessian of T in qd (Eq. 2.12)."""
        s = self.s
        M = sp.zeros(s.n, s.n)
        for i in range(s.n):
            for j in range(i, s.n):
                M[i, j] = M[j, i] = sp.diff(self.momentum[i], s.qd[j])
        return M

    @cached_property
    def momentum(self):
        """The generalized momenta dT/dqd."""
        return sp.Matrix([sp.diff(self.kinetic_energy, v) for v in self.s.qd])

    @cached_property
    def velocity_term(self):
        """h(q, qd) = C(q, qd) qd, the velocity term of Eq. (2.19)."""
        return self.coriolis_matrix * self.s.qd

    @cached_property
    def mass_matrix_derivatives(self):
        """dM/dq_k for every k (zero for x0, y0)."""
        return [self.mass_matrix.diff(qk) for qk in self.s.q]

    @cached_property
    def coriolis_matrix(self):
        """C(q, qd) in Christoffel form."""
        s, dM = self.s, self.mass_matrix_derivatives
        n = s.n
        C = sp.zeros(n, n)
        for i in range(n):
            for j in range(n):
                C[i, j] = (
                    sum((dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * s.qd[k] for k in range(n)) / 2
                )
        return C

    @cached_property
    def stiffness_matrix(self):
        return energies.stiffness_matrix(self.s)

    @cached_property
    def input_matrix(self):
        return energies.input_matrix(self.s)

    def residual(self, qdd=None):
        """f(q, qd, qdd) = M qdd + C qd + K q (docs/model.md §5)."""
        s = self.s
        qdd = s.qdd if qdd is None else qdd
        return self.mass_matrix * qdd + self.velocity_term + self.stiffness_matrix * s.q
