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
energy and the generated ``mass_matrix``, ``velocity_term`` and ``coriolis_matrix`` add
them by the functions here, as loops over P and Q.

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
    "add_mass_matrix",
    "add_velocity_term",
    "add_coriolis_matrix",
    "inertia_matrix",
    "inertia_derivatives",
]


@njit(cache=True)
def _unpack(p, n, p_at, q_at):
    """P[k, i, j] and Q[i, j, k, l] of one link from the constant vector (module docstring)."""
    P = np.empty((n, n, n))
    at = p_at
    for k in range(n):
        for i in range(n):
            for j in range(i, n):
                P[k, i, j] = P[k, j, i] = p[at]
                at += 1
    Q = np.empty((n, n, n, n))
    at = q_at
    for a in range(n * (n + 1) // 2):
        i, j = _pair(a, n)
        for b in range(a, n * (n + 1) // 2):
            k, l = _pair(b, n)
            v = p[at]
            at += 1
            for i1, j1 in ((i, j), (j, i)):
                for k1, l1 in ((k, l), (l, k)):
                    Q[i1, j1, k1, l1] = v
                    Q[k1, l1, i1, j1] = v
    return P, Q


@njit(cache=True)
def _pair(a, n):
    """The a-th index pair (i, j), i <= j, in order."""
    i = 0
    while a >= n - i:
        a -= n - i
        i += 1
    return i, i + a


@njit(cache=True)
def inertia_matrix(xi, P, Q):
    """M_x(xi) of one link over ``[th, xi]`` (module docstring)."""
    n = xi.shape[0]
    Mx = np.zeros((n + 1, n + 1))
    S4 = 0.0
    for i in range(n):
        for j in range(n):
            for k in range(n):
                for l in range(n):
                    q = Q[i, j, k, l]
                    S4 += q * xi[i] * xi[j] * xi[k] * xi[l]
                    Mx[1 + j, 1 + l] += q * xi[i] * xi[k]
    Mx[0, 0] = S4 / 4.0
    for j in range(n):
        b = 0.0
        for i in range(n):
            for k in range(n):
                b += P[j, i, k] * (-0.5 * xi[i] * xi[k]) + P[i, j, k] * xi[i] * xi[k]
        Mx[0, 1 + j] = Mx[1 + j, 0] = b
    return Mx


@njit(cache=True)
def inertia_derivatives(xi, P, Q):
    """dM_x/dxi of one link over ``[th, xi]`` (module docstring; M_x: `inertia_matrix`).

    Returns
    -------
    dMx : (n + 1, n + 1, n) ndarray
        ``dMx[a, b, m] = d Mx[a, b] / d xi_m``.
    """
    n = xi.shape[0]
    # v_ij = sum_kl Q_ijkl xi_k xi_l, B[m,j,l] = sum_k Q_mjkl xi_k, Cq[m,j,l] = sum_i Q_ijml xi_i
    v = np.zeros((n, n))
    B = np.zeros((n, n, n))
    Cq = np.zeros((n, n, n))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                for l in range(n):
                    q = Q[i, j, k, l]
                    v[i, j] += q * xi[k] * xi[l]
                    B[i, j, l] += q * xi[k]
                    Cq[k, j, l] += q * xi[i]
    dMx = np.zeros((n + 1, n + 1, n))
    for m in range(n):
        g = 0.0
        for j in range(n):
            g += xi[j] * (v[m, j] + v[j, m])
        # d(w^T Q w)/d xi_m with w = xi (x) xi and Q symmetric between its pairs
        dMx[0, 0, m] = 2.0 * g / 4.0
    for j in range(n):
        for l in range(n):
            for m in range(n):
                dMx[1 + j, 1 + l, m] = B[m, j, l] + Cq[m, j, l]
    # d b_j / d xi_m with b_j = -1/2 xi^T P_j xi + sum_k xi_k (P_k xi)_j
    Pxi = np.zeros((n, n))  # Pxi[k, j] = (P_k xi)_j
    for k in range(n):
        for j in range(n):
            for i in range(n):
                Pxi[k, j] += P[k, j, i] * xi[i]
    for j in range(n):
        for m in range(n):
            d = -Pxi[j, m] + Pxi[m, j]
            for k in range(n):
                d += xi[k] * P[k, j, m]
            dMx[0, 1 + j, m] = dMx[1 + j, 0, m] = d
    return dMx


@njit(cache=True)
def _local(q, th, at, n):
    """The indices of one link's local coordinates ``[th, xi]`` in q."""
    index = np.empty(n + 1, dtype=np.int64)
    index[0] = th
    for k in range(n):
        index[1 + k] = at + k
    return index


@njit(cache=True)
def _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at):
    """dM_x/dxi of one link, the indices of its ``[th, xi]`` in q and their rates."""
    P, Q = _unpack(p, n, p_at, q_at)
    dMx = inertia_derivatives(q[at : at + n], P, Q)
    index = _local(q, th, at, n)
    rd = np.empty(n + 1)
    for a in range(n + 1):
        rd[a] = qd[index[a]]
    return dMx, index, rd


@njit(cache=True)
def add_mass_matrix(q, p, M, th, at, n, p_at, q_at):
    """``M += M_x`` of the link whose angle is ``q[th]`` and coordinates ``q[at:at + n]``."""
    P, Q = _unpack(p, n, p_at, q_at)
    Mx = inertia_matrix(q[at : at + n], P, Q)
    index = _local(q, th, at, n)
    for a in range(n + 1):
        for b in range(n + 1):
            M[index[a], index[b]] += Mx[a, b]


@njit(cache=True)
def add_velocity_term(q, qd, p, h, th, at, n, p_at, q_at):
    """``h += Mdot_x r_d - 1/2 r_d^T (dM_x/dr) r_d`` of one link (module docstring)."""
    dMx, index, rd = _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at)
    for a in range(n + 1):
        s = 0.0
        for b in range(n + 1):
            for m in range(n):
                s += dMx[a, b, m] * rd[1 + m] * rd[b]
        if a > 0:
            for b in range(n + 1):
                for c in range(n + 1):
                    s -= 0.5 * dMx[b, c, a - 1] * rd[b] * rd[c]
        h[index[a]] += s


@njit(cache=True)
def add_coriolis_matrix(q, qd, p, C, th, at, n, p_at, q_at):
    """``C += `` the Christoffel form of one link's terms (module docstring)."""
    dMx, index, rd = _derivatives_and_rates(q, qd, p, th, at, n, p_at, q_at)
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
            C[index[a], index[b]] += s
