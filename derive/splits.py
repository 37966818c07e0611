"""The two splits of Eq. (2.19) (docs/model.md §5, Appendices B and C).

Write ``f(q, qd, qdd) = M(q) qdd + C(q, qd) qd + K q``.

Perturbation (Sec. 2.2): the zero-order motion is rigid (``q_e = 0``); the
first-order system (Eq. 2.23) is the exact linearisation of f about it:
``M1 = M(q0)``, ``C1 = df/dqd``, ``K1 = df/dq`` (carrying qdd0), and
``d = f(q0, qd0, qdd0) - Q0``, zero in the rigid rows (Eq. B.6).

Direct partitioning (Sec. 2.3): keep ``q_r`` exact and expand f to first
order in the elastic motion. The rigid rows give Eq. (2.26) with
``M_r = M0``, ``C_r = C0`` and ``d_r = M_re qdd_e + C_re qd_e + K_re q_e``
(Eq. C.3); the elastic rows give Eq. (2.27) with ``M_e``, ``C_e``,
``K_e = K + K_u + K_c`` (Eq. C.10) and ``d_e = M_er qdd_r + C_er qd_r``
(Eq. C.14).

Both splits are evaluated on rigid arguments only: every function here
returns expressions in ``q_r``, ``qd_r``, ``qdd_r`` (the elastic symbols set
to zero).
"""

from __future__ import annotations

from functools import cached_property

import sympy as sp

from .lagrange import Lagrange


class Splits:
    """Perturbation and direct-partitioning matrices of one model.

    Parameters
    ----------
    lagrange : Lagrange
    """

    def __init__(self, lagrange: Lagrange):
        self.lag = lagrange
        self.s = lagrange.s
        self.zero = self.s.elastic_zero()
        self.r = slice(0, self.s.n_rigid)  # rigid rows/columns
        self.e = slice(self.s.n_rigid, self.s.n)  # elastic ones

    def _at_rigid(self, expr):
        return expr.xreplace(self.zero)

    @cached_property
    def rigid_residual(self):
        """f with the rigid accelerations only: M(q)[:, r] qdd_r + h(q, qd)."""
        s, lag = self.s, self.lag
        return lag.mass_matrix[:, self.r] * s.qdd[self.r, :] + lag.velocity_term

    # --- perturbation (Eqs. 2.22, 2.23, Appendix B) ---
    @cached_property
    def M1(self):
        """M1 = M(q0) (Eq. B.3)."""
        return self._at_rigid(self.lag.mass_matrix)

    @cached_property
    def M0(self):
        """M0, the rigid block of M at q_e = 0 (Eq. B.1)."""
        return self.M1[self.r, self.r]

    @cached_property
    def C0(self):
        """C0, the rigid block of the Christoffel C at zero elastic motion (Eq. B.2)."""
        return self._at_rigid(self.lag.coriolis_matrix[self.r, self.r])

    @cached_property
    def C1(self):
        """C1 = df/dqd at the zero-order motion (Eq. B.4)."""
        s = self.s
        # q_e = 0 before the derivative in qd (they commute): the terms of higher order in
        # q_e never reach the derivative
        h = self.lag.velocity_term.xreplace({x: 0 for x in s.q[self.e, :]})
        return self._at_rigid(h.jacobian(s.qd))

    @cached_property
    def K1(self):
        """K1 = df/dq at the zero-order motion, carrying qdd0 (Eq. B.5)."""
        s = self.s
        rates_zero = {v: 0 for v in s.qd[self.e, :]}
        f = self.rigid_residual.xreplace(rates_zero)
        return self._first_order_jacobian(f) + self.lag.stiffness_matrix

    def _first_order_jacobian(self, f):
        """df/dq at q_e = 0, from f's part of order 0 and 1 in q_e: the rigid columns by
        setting q_e = 0 first, the elastic ones from ``d/de f(q_r, e q_e)`` at e = 0 (a
        single derivative of f instead of one per coordinate)."""
        s = self.s
        qe = s.q[self.e, :]
        rigid = self._at_rigid(f).jacobian(s.q[self.r, :])
        eps = sp.Symbol("_eps")
        linear = f.xreplace({x: eps * x for x in qe}).diff(eps).xreplace({eps: 0})
        return self._at_rigid(rigid.row_join(linear.jacobian(qe)))

    @cached_property
    def d(self):
        """d = f(q0, qd0, qdd0) - Q0: zero rigid rows, d_e below (Eq. B.6)."""
        return sp.Matrix([0] * self.s.n_rigid + list(self.d_e))

    # --- direct partitioning (Eqs. 2.26, 2.27, Appendix C) ---
    @property
    def M_r(self):
        """M_r = M0 (Eq. C.1)."""
        return self.M0

    @property
    def C_r(self):
        """C_r = C0 (Eq. C.2)."""
        return self.C0

    @property
    def M_e(self):
        """M_e, the elastic block of M at q_e = 0 (Eq. C.8)."""
        return self.M1[self.e, self.e]

    @property
    def M_re(self):
        """M_re, rigid rows and elastic columns of M at q_e = 0 (Eq. C.4)."""
        return self.M1[self.r, self.e]

    @property
    def M_er(self):
        """M_er = M_re^T."""
        return self.M1[self.e, self.r]

    @property
    def C_e(self):
        """C_e = d h_e / d qd_e at zero elastic motion (Eq. C.9)."""
        return self.C1[self.e, self.e]

    @property
    def C_re(self):
        """C_re = d h_r / d qd_e at zero elastic motion (Eq. C.5)."""
        return self.C1[self.r, self.e]

    @property
    def K_e(self):
        """K_e = K + K_u + K_c, the elastic block of K1 (Eq. C.10)."""
        return self.K1[self.e, self.e]

    @property
    def K_re(self):
        """K_re, the q_e coefficient of d_r (Eq. C.3: K_u + K_c of the rigid rows)."""
        return self.K1[self.r, self.e]

    @cached_property
    def C_er(self):
        """C_er: elastic rows, rigid columns of the Christoffel C at zero elastic motion (C.15)."""
        return self._at_rigid(self.lag.coriolis_matrix[self.e, self.r])

    @cached_property
    def d_e(self):
        """d_e = M_er qdd_r + C_er qd_r (Eq. C.14)."""
        s = self.s
        return self.M_er * s.qdd[self.r, :] + self.C_er * s.qd[self.r, :]
