"""Kinetic and strain energies and the virtual work (Eqs. 2.12-2.17, Appendix A).

The kinetic energy is written body by body with the modal integrals as
symbols (``int rho Phi``, ``int rho x Phi``, ``int rho Phi Phi^T``), so no
shape function is integrated here.

For a body whose reference point moves with velocity ``pd`` and that turns
at ``thd``, with mass m, first moment ``S`` (body axes) and moment of inertia
I about the reference point,

    T = 1/2 m pd.pd + thd pd.(SKEW C^T S) + 1/2 I thd^2 .

An arm adds its lateral deflection ``w = Phi^T xi`` to the body-fixed
position ``[x, w]`` of its points; integrating ``rho V.V`` over the arm gives
the terms in ``xi`` below.
"""

from __future__ import annotations

import sympy as sp

from .kinematics import SKEW, Kinematics, rotation
from .symbols import Symbols


def _dot(a, b):
    return (a.T * b)[0]


def rotated_dot(a, b):
    """Inner product of two sums of rotated vectors.

    ``a`` and ``b`` are lists of ``(angle, w)`` standing for ``sum C^T(angle) w``.
    Since ``C(th_a) C^T(th_b) = C^T(th_b - th_a)``, only relative angles
    appear, as in Appendix A (``c21 = cos(th2 - th1)``).
    """
    total = 0
    for tha, wa in a:
        for thb, wb in b:
            R = sp.eye(2) if tha == thb else rotation(thb - tha)
            total += _dot(wa, R * wb)
    return total


def rigid_body_energy(pd, thd, th, m, S, I):
    """Kinetic energy of a rigid body about a reference point (Eq. 2.12).

    ``pd`` is the reference point's velocity as a list of rotated vectors.
    """
    return m * rotated_dot(pd, pd) / 2 + thd * rotated_dot(pd, [(th, SKEW * S)]) + I * thd**2 / 2


def arm_energy(pd, thd, th, m, S, I, arm, xi, xid):
    """Kinetic energy of a flexible arm of Eqs. (2.3)-(2.4) with modal integrals.

    ``V = pd + thd SKEW C^T [x, w] + C^T [0, wd]`` integrated over the arm.
    """
    xi, xid = sp.Matrix(xi), sp.Matrix(xid)
    a = (arm.mass.T * xi)[0]  # int rho w dx
    ad = (arm.mass.T * xid)[0]  # int rho wd dx
    first = sp.Matrix([S, a])  # int rho [x, w] dx
    return (
        m * rotated_dot(pd, pd) / 2
        + rotated_dot(pd, [(th, thd * SKEW * first + sp.Matrix([0, ad]))])
        + thd**2 * (I + (xi.T * arm.mass_matrix * xi)[0]) / 2
        + thd * (arm.first_moment.T * xid)[0]
        + (xid.T * arm.mass_matrix * xid)[0] / 2
    )


def reference_velocities(s: Symbols, kin: Kinematics):
    """Velocities of R, joint 1, joint 2 and joint 3 as lists of rotated vectors.

    Each term ``(th_i, w)`` is body i's contribution in its own axes:
    ``d/dt C_i^T r = C_i^T (thd_i SKEW r + rd)``.
    """
    x0d, y0d, th0d, th1d, th2d, _ = s.qd[:6]
    th0, th1, th2 = s.rigid[2:5]
    N = s.n_modes
    u12d = (s.arm1.tip.T * s.qd[6 : 6 + N, :])[0]
    u23d = (s.arm2.tip.T * s.qd[6 + N :, :])[0]
    base = [(0, sp.Matrix([x0d, y0d]))]
    root1 = base + [(th0, th0d * SKEW * sp.Matrix([0, s.L0]))]
    root2 = root1 + [(th1, th1d * SKEW * sp.Matrix([s.L1, kin.u12]) + sp.Matrix([0, u12d]))]
    root3 = root2 + [(th2, th2d * SKEW * sp.Matrix([s.L2, kin.u23]) + sp.Matrix([0, u23d]))]
    return base, root1, root2, root3


def kinetic_energy(s: Symbols, kin: Kinematics | None = None):
    """Total kinetic energy T(q, qd) of Eq. (2.12)."""
    kin = kin or Kinematics(s)
    th = s.rigid[2:]
    thd = s.qd[2:6]
    v0, v1, v2, v3 = reference_velocities(s, kin)
    N = s.n_modes
    S0 = sp.Matrix([s.S0x, s.S0y])
    return (
        rigid_body_energy(v0, thd[0], th[0], s.m0, S0, s.I0)
        + arm_energy(v1, thd[1], th[1], s.m1, s.S1, s.I1, s.arm1, s.xi1, s.qd[6 : 6 + N])
        + arm_energy(v2, thd[2], th[2], s.m2, s.S2, s.I2, s.arm2, s.xi2, s.qd[6 + N :])
        + rigid_body_energy(v3, thd[3], th[3], s.m3, sp.Matrix([s.S3, 0]), s.I3)
    )


def stiffness_matrix(s: Symbols):
    """K = block-diag(0, K1, K2) of Eqs. (2.13)-(2.15)."""
    K = sp.zeros(s.n, s.n)
    N = s.n_modes
    K[6 : 6 + N, 6 : 6 + N] = s.arm1.stiffness
    K[6 + N :, 6 + N :] = s.arm2.stiffness
    return K


def strain_energy(s: Symbols):
    """V = 1/2 q^T K q (Eq. 2.13)."""
    return (s.q.T * stiffness_matrix(s) * s.q)[0] / 2


def force_symbols(s: Symbols):
    """The real control forces F of Eq. (2.16), m = N actuators per arm."""
    names = ["Fx", "Fy", "M0", "M1", "M2", "M3"]
    names += [f"tau1_{j + 1}" for j in range(s.n_modes)]
    names += [f"tau2_{j + 1}" for j in range(s.n_modes)]
    return sp.Matrix([sp.Symbol(k, real=True) for k in names])


def virtual_work(s: Symbols, F, dq):
    """The virtual work dW of Eq. (2.16) for forces F and a virtual displacement dq."""
    N = s.n_modes
    dth0, dth1, dth2, dth3 = dq[2:6]
    dxi1 = sp.Matrix(dq[6 : 6 + N])
    dxi2 = sp.Matrix(dq[6 + N :])
    tau1 = sp.Matrix(F[6 : 6 + N])
    tau2 = sp.Matrix(F[6 + N :])
    return (
        F[0] * dq[0]
        + F[1] * dq[1]
        + F[2] * dth0
        + F[3] * (dth1 - dth0)
        + F[4] * (dth2 - dth1 - (s.arm1.tip_slope.T * dxi1)[0])
        + F[5] * (dth3 - dth2 - (s.arm2.tip_slope.T * dxi2)[0])
        + (tau1.T * s.arm1.actuator_slopes.T * dxi1)[0]
        + (tau2.T * s.arm2.actuator_slopes.T * dxi2)[0]
    )


def input_matrix(s: Symbols):
    """G of Eq. (2.17), Q = G F, read off the virtual work: G_ij = d^2 dW / dq_i dF_j."""
    F = force_symbols(s)
    dq = sp.Matrix([sp.Symbol(f"d_{k.name}") for k in s.q])
    dW = virtual_work(s, F, dq)
    return sp.Matrix(s.n, s.n, lambda i, j: sp.diff(dW, dq[i], F[j]))
