"""The foreshortening's cubic and quartic inertia terms, summed over their integrals at run time.

With the stiffening (docs/model.md §11) a flexible link's points are at ``[x + u_f, w]``
with ``u_f(x) = -1/2 xi^T H(x) xi``. Its kinetic energy then holds, besides terms of
second order in the elastic coordinates that the derivation keeps symbolic, three terms
of third and fourth order (``derive/energies.py``, ``arm_energy``)::

    T_Q = thd^2 / 8 sum Q_ijkl xi_i xi_j xi_k xi_l          (from int rho |r|^2)
        + 1/2 sum Q_ijkl xi_i xid_j xi_k xid_l             (from int rho |rd|^2)
    T_P = thd sum_j b_j(xi) xid_j,  b_j = -1/2 xi^T P_j xi + sum_k xi_k (P_k xi)_j

with ``P_k[i, j] = int rho H_ij phi_k dx`` and ``Q_ijkl = int rho H_ij H_kl dx`` (numbers
from the modal quadrature, in the constant vector p) and ``thd`` the link's absolute
angle rate. Written out by SymPy these terms hold most of a stiffened chain's operations
(N^4 products of the four-index Q), so the derivation leaves them out of the symbolic
energy and the generated ``mass_matrix`` and ``coriolis_matrix`` add them by the
functions here, as loops over P and Q; a stiffened chain's ``velocity_term`` is ``C qd``
(`add_product`), its h written out being as costly as C. (`add_velocity_term` gives the
loops' part of h alone.)

The three terms are ``1/2 r_d^T M_x(xi) r_d`` over the link's local coordinates
``r = [th_i, xi_i]``, with ``M_x`` depending on xi only::

    M_x = [[S4 / 4, b^T], [b, A]],  S4 = sum Q_ijkl xi_i xi_j xi_k xi_l,
                                    A_jl = sum_ik Q_ijkl xi_i xi_k,

so Lagrange's equations give ``M += M_x``, ``h += Mdot_x r_d - 1/2 r_d^T (dM_x/dr) r_d``
and the Christoffel form ``C_ab += 1/2 sum_c (dM_ab/dr_c + dM_ac/dr_b - dM_bc/dr_a) r_d_c``
(derivatives along xi only). The layout of P and Q in p is that of
``derive.symbols.ArmSymbols.symbols``: each ``P_k`` by its upper triangle, then Q by
the upper triangle over the index pairs ``i <= j``.
"""

from __future__ import annotations

import numpy as np

from spacerobot.cache import njit

__all__ = [
    "link_layout",
    "add_product",
    "add_mass_matrix",
    "add_velocity_term",
    "add_coriolis_matrix",
    "inertia_matrix",
    "inertia_derivatives",
]


@njit(cache=True)
def add_product(C, qd, h):
    """``h += C qd``: a stiffened chain's velocity term from its Coriolis matrix, Eq. (2.19)
    (``derive.generate``: its h written out costs as much as C)."""
    n = qd.shape[0]
    for a in range(n):
        s = 0.0
        for b in range(n):
            s += C[a, b] * qd[b]
        h[a] += s


def link_layout(chain, constants):
    """The arguments ``(th, at, n, p_at, q_at)`` of the ``add_*`` functions for each flexible
    link of a stiffened `chain` (the generated kernels' epilogues pass the same).

    Parameters
    ----------
    chain : Chain
    constants : sequence of str
        The names of the constant vector's entries (a chain module's ``constants``).
    """
    names = {name: k for k, name in enumerate(constants)}
    layout, at = [], chain.n_rigid
    for i, link in enumerate(chain.links, start=1):
        if link.flexible and chain.stiffening:
            n = link.n_modes
            layout.append((2 + i, at, n, names[f"Pf{i}_1_1_1"], names[f"Qf{i}_1_1_1_1"]))
        at += link.n_modes
    return layout


@njit(cache=True)
def _contractions(xi, p, n, p_at, q_at):
    """The contractions every term is made of, by one walk over P's and Q's stored entries.

    Returns
    -------
    B : (n, n, n) ndarray
        ``B[m, j, l] = sum_k Q_mjkl xi_k``, symmetric in (m, j).
    Pxi : (n, n) ndarray
        ``Pxi[k, j] = (P_k xi)_j``.
    xiP : (n, n) ndarray
        ``xiP[j, m] = sum_k xi_k P_k[j, m]``, symmetric.
    """
    Pxi = np.zeros((n, n))
    xiP = np.zeros((n, n))
    at = p_at
    for k in range(n):
        for i in range(n):
            for j in range(i, n):
                v = p[at]
                at += 1
                Pxi[k, i] += v * xi[j]
                xiP[i, j] += v * xi[k]
                if i != j:
                    Pxi[k, j] += v * xi[i]
                    xiP[j, i] += v * xi[k]
    # Q by the upper triangle over the pairs a = (i, j) <= b = (k, l): the value stands for
    # Q_ijkl, Q_ijlk and, when a != b, Q_klij, Q_klji (and their first pairs swapped)
    B = np.zeros((n, n, n))
    at = q_at
    for i in range(n):
        for j in range(i, n):
            for k in range(i, n):
                for l in range(j if k == i else k, n):
                    v = p[at]
                    at += 1
                    B[i, j, l] += v * xi[k]
                    if k != l:
                        B[i, j, k] += v * xi[l]
                    if k != i or l != j:
                        B[k, l, j] += v * xi[i]
                        if i != j:
                            B[k, l, i] += v * xi[j]
    for m in range(n):
        for j in range(m + 1, n):
            for l in range(n):
                B[j, m, l] = B[m, j, l]
    return B, Pxi, xiP


@njit(cache=True)
def inertia_matrix(xi, p, p_at, q_at):
    """M_x(xi) of one link over ``[th, xi]`` (module docstring), P and Q read from p."""
    n = xi.shape[0]
    B, Pxi, xiP = _contractions(xi, p, n, p_at, q_at)
    Mx = np.zeros((n + 1, n + 1))
    S4 = 0.0
    for j in range(n):
        for l in range(n):
            A = 0.0  # A_jl = sum_ik Q_ijkl xi_i xi_k
            for i in range(n):
                A += xi[i] * B[i, j, l]
            Mx[1 + j, 1 + l] = A
            S4 += A * xi[j] * xi[l]
    Mx[0, 0] = S4 / 4.0
    for j in range(n):
        b = 0.0
        for i in range(n):
            b += -0.5 * xi[i] * Pxi[j, i] + xi[i] * Pxi[i, j]
        Mx[0, 1 + j] = Mx[1 + j, 0] = b
    return Mx


@njit(cache=True)
def inertia_derivatives(xi, p, p_at, q_at):
    """dM_x/dxi of one link over ``[th, xi]`` (module docstring; M_x: `inertia_matrix`).

    Returns
    -------
    dMx : (n + 1, n + 1, n) ndarray
        ``dMx[a, b, m] = d Mx[a, b] / d xi_m``.
    """
    n = xi.shape[0]
    B, Pxi, xiP = _contractions(xi, p, n, p_at, q_at)
    dMx = np.empty((n + 1, n + 1, n))
    for m in range(n):
        # d(S4 / 4)/d xi_m = sum_jkl Q_mjkl xi_j xi_k xi_l
        g = 0.0
        for j in range(n):
            for l in range(n):
                g += B[m, j, l] * xi[j] * xi[l]
        dMx[0, 0, m] = g
    for j in range(n):
        for l in range(n):
            for m in range(n):
                # d A_jl / d xi_m = sum_k Q_mjkl xi_k + sum_i Q_ijml xi_i, Q_ijml = Q_mlij
                dMx[1 + j, 1 + l, m] = B[m, j, l] + B[m, l, j]
    # d b_j / d xi_m with b_j = -1/2 xi^T P_j xi + sum_k xi_k (P_k xi)_j
    for j in range(n):
        for m in range(n):
            d = -Pxi[j, m] + Pxi[m, j] + xiP[j, m]
            dMx[0, 1 + j, m] = dMx[1 + j, 0, m] = d
    return dMx


@njit(cache=True)
def _coordinate(a, th, at):
    """The index in q of a link's local coordinate ``a`` of ``[th, xi]``."""
    return th if a == 0 else at + a - 1


@njit(cache=True)
def _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at):
    """dM_x/dxi of one link and the rates of its ``[th, xi]``."""
    dMx = inertia_derivatives(q[at : at + n], p, p_at, q_at)
    rd = np.empty(n + 1)
    for a in range(n + 1):
        rd[a] = qd[_coordinate(a, th, at)]
    return dMx, rd


@njit(cache=True)
def add_mass_matrix(q, p, M, th, at, n, p_at, q_at):
    """``M += M_x`` of the link whose angle is ``q[th]`` and coordinates ``q[at:at + n]``."""
    Mx = inertia_matrix(q[at : at + n], p, p_at, q_at)
    for a in range(n + 1):
        for b in range(n + 1):
            M[_coordinate(a, th, at), _coordinate(b, th, at)] += Mx[a, b]


@njit(cache=True)
def add_velocity_term(q, qd, p, h, th, at, n, p_at, q_at):
    """``h += Mdot_x r_d - 1/2 r_d^T (dM_x/dr) r_d`` of one link (module docstring)."""
    dMx, rd = _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at)
    for a in range(n + 1):
        s = 0.0
        for b in range(n + 1):
            for m in range(n):
                s += dMx[a, b, m] * rd[1 + m] * rd[b]
        if a > 0:
            for b in range(n + 1):
                for c in range(n + 1):
                    s -= 0.5 * dMx[b, c, a - 1] * rd[b] * rd[c]
        h[_coordinate(a, th, at)] += s


@njit(cache=True)
def add_coriolis_matrix(q, qd, p, C, th, at, n, p_at, q_at):
    """``C += `` the Christoffel form of one link's terms (module docstring)."""
    dMx, rd = _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at)
    for a in range(n + 1):
        for b in range(n + 1):
            s = 0.0
            for c in range(n + 1):
                g = 0.0
                if c > 0:
                    g += dMx[a, b, c - 1]
                if b > 0:
                    g += dMx[a, c, b - 1]
                if a > 0:
                    g -= dMx[b, c, a - 1]
                s += 0.5 * g * rd[c]
            C[_coordinate(a, th, at), _coordinate(b, th, at)] += s
