"""Kinetic and strain energies and the virtual work (Eqs. 2.12-2.17, Appendix A).

The kinetic energy is written body by body with the modal integrals as
symbols (``int rho Phi``, ``int rho x Phi``, ``int rho Phi Phi^T``), so no
shape function is integrated here.

For a body whose reference point moves with velocity ``pd`` and that turns
at ``thd``, with mass m, first moment ``S`` (body axes) and moment of inertia
I about the reference point,

    T = 1/2 m pd.pd + thd pd.(SKEW C^T S) + 1/2 I thd^2 .

A flexible link (an arm) adds its lateral deflection ``w = Phi^T xi`` to the body-fixed
position ``[x, w]`` of its points; integrating ``rho V.V`` over the arm gives
the terms in ``xi`` below.

With the stiffening (docs/model.md §11) the points of a flexible link are at
``[x + u_f(x), w]`` with the foreshortening ``u_f(x) = -1/2 xi^T H(x) xi``, and the
energy of that motion is kept whole, to fourth order in the elastic coordinates.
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


def arm_energy(pd, thd, th, m, S, I, arm, xi, xid, quartic=True):
    """Kinetic energy of a flexible arm of Eqs. (2.3)-(2.4) with modal integrals.

    ``V = pd + thd SKEW C^T r + C^T rd`` integrated over the arm, with the body-axes
    position ``r = [x + u_f, w]``. Without the stiffening's integrals ``u_f = 0``;
    with them ``u_f = -1/2 xi^T H(x) xi`` and every term is kept (docs/model.md §11):

    - ``int rho r = [S + a_f, a]`` with ``a_f = -1/2 xi^T D xi``;
    - ``int rho |r|^2 = I - xi^T D_x xi + 1/4 z^T Q z + xi^T E xi``, ``z = xi (x) xi``;
    - ``int rho (SKEW r).rd = Px^T xid + int rho (u_f wd - w u_f_dot)``, where
      ``int rho u_f wd = -1/2 P_kij xi_i xi_j xid_k`` and
      ``int rho w u_f_dot = -P_kij xi_k xi_i xid_j``;
    - ``int rho |rd|^2 = xid^T E xid + y^T Q y``, ``y = xi (x) xid``.

    ``quartic = False`` leaves out the terms of third and fourth order in the elastic
    coordinates (those with P and Q): the generated kernels add them by loops over P and
    Q (``spacerobot.model.shortening``), where SymPy would write out their N^4 products.
    """
    xi, xid = sp.Matrix(xi), sp.Matrix(xid)
    a = (arm.mass.T * xi)[0]  # int rho w dx
    ad = (arm.mass.T * xid)[0]  # int rho wd dx
    af = afd = 0  # int rho u_f dx and its rate
    r2 = (xi.T * arm.mass_matrix * xi)[0]  # int rho |r|^2 - I
    twist = (arm.first_moment.T * xid)[0]  # int rho (SKEW r).rd
    rd2 = (xid.T * arm.mass_matrix * xid)[0]  # int rho |rd|^2
    if arm.slopes is not None:
        n = len(xi)
        D, Q, P = arm.shortening_mass, arm.shortening_square, arm.shortening_deflection
        af = -(xi.T * D * xi)[0] / 2
        afd = -(xi.T * D * xid)[0]
        z = sp.Matrix([xi[i] * xi[j] for i in range(n) for j in range(n)])
        y = sp.Matrix([xi[i] * xid[j] for i in range(n) for j in range(n)])
        r2 += -(xi.T * arm.shortening_moment * xi)[0]
        if quartic:
            r2 += (z.T * Q * z)[0] / 4
            uf_wd = -sum((xi.T * P[k] * xi)[0] * xid[k] for k in range(n)) / 2
            w_ufd = -sum(xi[k] * (xi.T * P[k] * xid)[0] for k in range(n))
            twist += uf_wd - w_ufd
            rd2 += (y.T * Q * y)[0]
    first = sp.Matrix([S + af, a])  # int rho r dx
    return (
        m * rotated_dot(pd, pd) / 2
        + rotated_dot(pd, [(th, thd * SKEW * first + sp.Matrix([afd, ad]))])
        + thd**2 * (I + r2) / 2
        + thd * twist
        + rd2 / 2
    )


def reference_velocities(s: Symbols, kin: Kinematics):
    """Velocities of R and of every link's root as lists of rotated vectors.

    Each term ``(th_i, w)`` is body i's contribution in its own axes:
    ``d/dt C_i^T r = C_i^T (thd_i SKEW r + rd)``. Returns the base's, then
    joint 1's, ..., joint L's.
    """
    x0d, y0d, th0d = s.qd[:3]
    th0 = s.rigid[2]
    base = [(0, sp.Matrix([x0d, y0d]))]
    out = [base, base + [(th0, th0d * SKEW * sp.Matrix([0, s.L0]))]]
    for i in range(1, s.chain.n_links):
        th, thd, L = s.link_angle(i), s.qd[2 + i], s.body[f"L{i}"]
        if i in s.arms:
            rates = s.qd[s.slices[i], :]
            ud = (s.arms[i].tip.T * rates)[0]
            fs = s.shortening(i)  # 0 without the stiffening
            fsd = (sp.Matrix([fs]).jacobian(s.xi[i]) * rates)[0] if fs != 0 else 0
            term = thd * SKEW * sp.Matrix([L + fs, kin.deflection[i]]) + sp.Matrix([fsd, ud])
        else:
            term = thd * SKEW * sp.Matrix([L, 0])
        out.append(out[-1] + [(th, term)])
    return out


def kinetic_energy(s: Symbols, kin: Kinematics | None = None, quartic=True):
    """Total kinetic energy T(q, qd) of Eq. (2.12); ``quartic`` as in `arm_energy`."""
    kin = kin or Kinematics(s)
    v = reference_velocities(s, kin)
    S0 = sp.Matrix([s.S0x, s.S0y])
    T = rigid_body_energy(v[0], s.qd[2], s.rigid[2], s.m0, S0, s.I0)
    for i in range(1, s.chain.n_links + 1):
        th, thd = s.link_angle(i), s.qd[2 + i]
        m, S, I = (s.body[f"{k}{i}"] for k in "mSI")
        if i in s.arms:
            xi, xid = s.xi[i], s.qd[s.slices[i], :]
            T += arm_energy(v[i], thd, th, m, S, I, s.arms[i], xi, xid, quartic)
        else:
            T += rigid_body_energy(v[i], thd, th, m, sp.Matrix([S, 0]), I)
    return T


def stiffness_matrix(s: Symbols):
    """K = block-diag(0, K1, K2) of Eqs. (2.13)-(2.15): one block per flexible link."""
    K = sp.zeros(s.n, s.n)
    for i, arm in s.arms.items():
        K[s.slices[i], s.slices[i]] = arm.stiffness
    return K


def strain_energy(s: Symbols):
    """V = 1/2 q^T K q (Eq. 2.13)."""
    return (s.q.T * stiffness_matrix(s) * s.q)[0] / 2


def force_symbols(s: Symbols):
    """The real control forces F of Eq. (2.16): Fx, Fy, M0, one motor torque per
    joint, and m = N_i actuators per flexible link i."""
    names = ["Fx", "Fy", "M0"] + [f"M{i}" for i in range(1, s.chain.n_links + 1)]
    for i in s.chain.flexible:
        names += [f"tau{i}_{j + 1}" for j in range(len(s.xi[i]))]
    return sp.Matrix([sp.Symbol(k, real=True) for k in names])


def virtual_work(s: Symbols, F, dq):
    """The virtual work dW of Eq. (2.16) for forces F and a virtual displacement dq.

    Motor i + 1 turns link i + 1 against the tip of link i, whose rotation is
    ``th_i + Phi_i'(L_i)^T xi_i`` when link i is flexible; the actuators of a
    flexible link work through the slopes at their abscissae (Eq. A.6).
    """
    nr = s.n_rigid
    dth = dq[2:nr]
    dW = F[0] * dq[0] + F[1] * dq[1] + F[2] * dth[0]
    for i in range(1, s.chain.n_links + 1):
        rel = dth[i] - dth[i - 1]
        if i - 1 in s.arms:
            rel -= (s.arms[i - 1].tip_slope.T * sp.Matrix(dq[s.slices[i - 1]]))[0]
        dW += F[2 + i] * rel
    for i, arm in s.arms.items():
        tau = sp.Matrix(F[s.slices[i]])
        dW += (tau.T * arm.actuator_slopes.T * sp.Matrix(dq[s.slices[i]]))[0]
    return dW


def input_matrix(s: Symbols):
    """G of Eq. (2.17), Q = G F, read off the virtual work: G_ij = d^2 dW / dq_i dF_j."""
    F = force_symbols(s)
    dq = sp.Matrix([sp.Symbol(f"d_{k.name}") for k in s.q])
    dW = virtual_work(s, F, dq)
    return sp.Matrix(s.n, s.n, lambda i, j: sp.diff(dW, dq[i], F[j]))
