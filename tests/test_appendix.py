"""The derivation against the dissertation's Appendices A, B and C.

Every entry of Appendices A (Eqs. A.1-A.8), B (B.1-B.6) and C (C.1-C.15) that
the scan lets us read is transcribed below as a SymPy expression, under the
appendix's own names, and compared symbolically with ``derive.SymbolicModel(N)``
(N = 2, so that the transposes and orders of the modal vectors are checked).
The comparison (:func:`assert_same`) expands the trigonometric functions of
both sides (``cos(a - b)`` into products), expands, replaces ``sin(th)**2``
by ``1 - cos(th)**2`` and expands again; the difference must be exactly 0.

Notation (decided from the scan and checked against the physics)
-----------------------------------------------------------------
- ``s_i = sin th_i``, ``c_i = cos th_i``, ``s_ij = sin(th_i - th_j)``,
  ``c_ij = cos(th_i - th_j)`` (angles absolute, as ours). So ``s_10`` is
  ``sin(th1 - th0)``; our derivation writes ``sin(th0 - th1) = -s_10``.
- ``m_t = m0 + m1 + m2 + m3``;
  ``S_tx = S0x sin th0 + S0y cos th0 + (m1 + m2 + m3) L0 cos th0``,
  ``S_ty = -S0x cos th0 + S0y sin th0 + (m1 + m2 + m3) L0 sin th0`` (A.4);
  ``S_t1 = S1 + (m2 + m3) L1``, ``S_t2 = S2 + m3 L2``;
  ``I_t0 = I0 + (m1 + m2 + m3) L0**2``, ``I_t1 = I1 + (m2 + m3) L1**2``,
  ``I_t2 = I2 + m3 L2**2`` (the "I_0z + I_0y" is perhaps I_0x + I_0y, the polar
  moment as a sum of planar second moments: either way the base's moment of
  inertia about o0, as M33 = I_t0 of B.1 requires). S_i, I_i are the arms'
  first and second moments about their roots, S3, I3 the end-effector's about
  joint 3.
- ``Phi_12 = Phi_1(L1)``, ``Phi_23 = Phi_2(L2)`` (tip values; "Phi_23 =
  Phi_2(x2)|x2=L2" is legible in A.4); ``Phi'_12 = Phi_1'(L1)``,
  ``Phi'_23 = Phi_2'(L2)`` (tip slopes, A.5).
- Barred ``Phi_i = int rho_i Phi_i dx`` (``Phib1``, ``Phib2``);
  ``Phi_11-bar = Phib1 + (m2 + m3) Phi_12``, ``Phi_21-bar = Phib2 + m3 Phi_23``
  (A.4), written ``Phib11``, ``Phib21``.
- The quantity the scan writes with a hat or a Lambda in m47, m58 and d1, d2
  is the first moment ``int rho_i x Phi_i dx`` (``Phihat1``, ``Phihat2``):
  m47 is the coupling of th1 with xi1, ``int rho x Phi`` plus the tip masses'
  ``(m2 + m3) L1 Phi_12``.
- ``A_i = int rho_i Phi_i Phi_i^T dx`` (m77 = A1 + (m2 + m3) Phi_12 Phi_12^T
  is the modal mass of arm 1 carrying bodies 2 and 3 at its tip).
- ``G_i = [Phi_i'(x_i1) ... Phi_i'(x_im)]`` (A.6), our ``actuator_slopes``;
  ``K_i = EI_i int Phi_i'' Phi_i''^T`` (C.11), our ``stiffness``.
- The bar over I_1, I_2 in A.2: ``I_1 = I_t1 + xi1^T m77 xi1``,
  ``I_2 = I_t2 + xi2^T m88 xi2`` (last line of A.3).
- Block indices: 1..6 are x0, y0, th0, th1, th2, th3; 7 is xi1 (N rows or
  columns), 8 is xi2. An entry such as C47 is a 1 x N row, C78 an N x N block.

The appendix's C (A.7, A.8) is not in Christoffel form: each entry C_ij
(j a rigid coordinate) carries the rate of coordinate j only, with zero
diagonal, and every cross term in an elastic rate sits whole in the elastic
column (e.g. C47 = 2 xi1^T m77 th1'). So it is compared (a) row by row through
the velocity term ``C qd`` at full elastic motion, and (b) entry by entry only
where two factorizations must agree: at zero elastic motion its rigid columns
equal the Christoffel C (the velocity term then has no cross products of rigid
rates), and its elastic columns equal ``dh/dqd_e``, i.e. the columns of C1
(Eq. B.4 shows exactly these, "C17 C18 / C27 C28 / C37 C38").

Readings with a correction of the OCR (each checked against the physics)
-----------------------------------------------------------------------
- C16 ("Cre = - S3 ?3 th3"): the label and the trig factor are ambiguous; read
  as C16 = -S3 c3 th3' (the alternative C26 = -S3 s3 th3' is filled from the
  physics in row 2, so either way it is compared).
- C53: the scan shows "Phi_21-bar^T L0 s20" with xi2 lost; read
  ``Phib21^T xi2 L0 s20`` (as C43 for arm 1).
- C78: rate subscript lost ("s21 th"); read th2' (physics; C87 carries th1').
- C83: the scan writes "Phi_12"; read ``Phib21`` (row 8 is arm 2's, the twin
  of C73 = -Phib11 L0 c10 th0').
- C.13 K_c, row 2, first block: "- Phi ^T c0; th?" read
  ``-Phib21 Phi_12^T c21 th1'^2`` (the th1'^2 part of B.5's K87).
- B.5 K88: the scan shows only "- [A2 + m3 Phi_23 Phi_23^T] th2'^2"; K1 of
  Eq. (2.23) carries the stiffness (K_e = K + K_u + K_c, C.10), so the arm
  stiffness K2 is added (from the physics) to the visible part.

See ``UNREADABLE`` and ``DISAGREEMENTS`` below for what the scan does not
show and where the scan and the derivation differ.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import pytest

sp = pytest.importorskip("sympy")
derive = pytest.importorskip("derive")
from models import symbolic_model  # noqa: E402  (after the importorskips)

from derive.symbols import BODY_CONSTANTS  # noqa: E402

N = 2  # modes per arm

#: Entries the scan does not let us read, and why.
UNREADABLE = [
    (
        "A.1 lower-left blocks",
        "the rows [m17^T ... m67^T m77 m78], [m18^T ... m78^T m88] are "
        "garbled; where b1, b2 enter the transposed blocks cannot be read (M is symmetric)",
    ),
    (
        "A.2 row 3",
        "hidden; (3,1), (3,2), (3,4), (3,5), (3,6) follow from column 3 by symmetry; "
        "(3,3) = I_t0 is not shown in A.2 (it is in B.1)",
    ),
    (
        "A.4 m17, m27, m37",
        "garbled ('- §T L,@= = Sy bl = 5,67'); reconstructed from the "
        "physics by analogy with the legible m18, m28, m38 and tested as 'reconstructed'",
    ),
    (
        "A.7 rows 4-6 of the matrix display",
        "hidden; their zeros (columns 1, 2 and the "
        "diagonal) are taken from the A.8 list, which omits them, and the visible rows' pattern",
    ),
    (
        "A.8 C13, C15, C17, C18, C23, C24, C26",
        "missing: only 5 of the 12 entries of rows 1-2 "
        "survive (C14, C25, C16, C27, C28); rows 1-2 are completed from the physics and not "
        "counted as from the appendix",
    ),
    (
        "B.4 C1",
        "only the labels of the elastic columns of rows 1-3 survive "
        "(C17 C18 / C27 C28 / C37 C38, referring to A.8); the rest of C1 is missing",
    ),
    ("B.5 K1", "only K27, K28, K87 and (without the stiffness) K88 survive"),
    ("C.3 d_r", "'M_re qdd_e + C_re qd_e + ( $7, + Ke) q_e': the coefficient of q_e is garbled"),
    ("C.4-C.7, C.9, C.15", "missing entirely (M_re, C_re, the q_e coefficients of d_r, C_e, C_er)"),
    ("C.8 M_e second block row", "missing (M_e21 = M_e12^T, M_e22)"),
    (
        "C.13 K_c first block row",
        "missing (the leading '-' before the matrix is read as a fragment of it, not as a factor)",
    ),
]

#: Entries where the scan, at our best reading, and the derivation differ.
DISAGREEMENTS = [
    (
        "B.6 d2, th0'^2 term",
        "scan: '+ L0 c20 th0'^2 + L0 s20 th0''' (both '+'); "
        "ours: '+ L0 s20 th0'' - L0 c20 th0'^2'. "
        "Difference: 2 Phib21 L0 c20 th0'^2. Judged a scan/typesetting error: d1 (clear) has "
        "'L0 s10 th0'' - L0 c10 th0'^2', and the appendix's own m38 = Phib21^T L0 s20 (A.4) and "
        "C83 = -Phib21 L0 c20 th0' (A.8) give d2 = M_er qdd_r + C_er qd_r (C.14) with '-'. "
        "Tested as xfail(strict=True); the corrected reading passes.",
    ),
    (
        "B.1 M0(3,6)",
        "scan: '©=-S3.L0 s30'; ours: +S3 L0 s30. Difference: 2 S3 L0 s30. Judged an OCR artifact: "
        "the symmetric entry (6,3) of B.1 and A.2's (6,3) both read +S3 L0 s30, and the same row "
        "has other stray '=' glyphs. Tested as xfail(strict=True); the + reading passes.",
    ),
]


# ------------------------------------------------------------------ helpers


def _reduce_sin_powers(expr):
    """sin(t)**k -> sin(t)**(k % 2) (1 - cos(t)**2)**(k // 2)."""

    def is_sin_power(e):
        return e.is_Pow and isinstance(e.base, sp.sin) and e.exp.is_Integer and e.exp >= 2

    def reduce(e):
        t, k = e.base.args[0], int(e.exp)
        return sp.sin(t) ** (k % 2) * (1 - sp.cos(t) ** 2) ** (k // 2)

    return expr.replace(is_sin_power, reduce)


def canonical_difference(a, b):
    """a - b with trig expanded and sin**2 eliminated (0 iff a == b)."""
    d = sp.expand(sp.expand_trig(sp.expand(a - b)))
    return sp.expand(_reduce_sin_powers(d))


def assert_same(appendix, ours, name):
    """Assert two matrices (or scalars) are identical, entry by entry."""
    A, B = sp.Matrix(appendix), sp.Matrix(ours)
    assert A.shape == B.shape, f"{name}: shape {A.shape} (appendix) vs {B.shape} (ours)"
    bad = []
    for k in range(A.rows):
        for l in range(A.cols):
            d = canonical_difference(A[k, l], B[k, l])
            if d != 0:
                bad.append(f"[{k},{l}]: appendix - ours = {d}")
    assert not bad, f"{name}:\n" + "\n".join(bad)


def dot(u, v):
    return (u.T * v)[0]


def model():
    return symbolic_model(N)


def block(b, elastic_only=False):
    """Slice of block index b (1..6 rigid, 7 xi1, 8 xi2)."""
    if elastic_only:
        return {7: slice(0, N), 8: slice(N, 2 * N)}[b]
    if b <= 6:
        return slice(b - 1, b)
    return {7: slice(6, 6 + N), 8: slice(6 + N, 6 + 2 * N)}[b]


# ------------------------------------------------------ the appendix's names


@functools.cache
def notation():
    """The appendix's symbols as SymPy expressions in the derivation's symbols."""
    s = model().s
    a = SimpleNamespace()
    a.x0, a.y0, a.th0, a.th1, a.th2, a.th3 = s.q[:6]
    a.x0d, a.y0d, a.th0d, a.th1d, a.th2d, a.th3d = s.qd[:6]
    a.x0dd, a.y0dd, a.th0dd, a.th1dd, a.th2dd, a.th3dd = s.qdd[:6]
    a.xi1, a.xi2 = s.q[6 : 6 + N, :], s.q[6 + N :, :]
    a.xi1d, a.xi2d = s.qd[6 : 6 + N, :], s.qd[6 + N :, :]
    th = [a.th0, a.th1, a.th2, a.th3]
    for i in range(4):
        setattr(a, f"s{i}", sp.sin(th[i]))
        setattr(a, f"c{i}", sp.cos(th[i]))
        for j in range(4):
            if i != j:
                setattr(a, f"s{i}{j}", sp.sin(th[i] - th[j]))
                setattr(a, f"c{i}{j}", sp.cos(th[i] - th[j]))
    for k in BODY_CONSTANTS:
        setattr(a, k, getattr(s, k))
    # lumped quantities (A.4)
    a.mt = a.m0 + a.m1 + a.m2 + a.m3
    a.Stx = a.S0x * a.s0 + a.S0y * a.c0 + (a.m1 + a.m2 + a.m3) * a.L0 * a.c0
    a.Sty = -a.S0x * a.c0 + a.S0y * a.s0 + (a.m1 + a.m2 + a.m3) * a.L0 * a.s0
    a.St1 = a.S1 + (a.m2 + a.m3) * a.L1
    a.St2 = a.S2 + a.m3 * a.L2
    a.It0 = a.I0 + (a.m1 + a.m2 + a.m3) * a.L0**2
    a.It1 = a.I1 + (a.m2 + a.m3) * a.L1**2
    a.It2 = a.I2 + a.m3 * a.L2**2
    # modal quantities
    a.Phib1, a.Phib2 = s.arm1.mass, s.arm2.mass  # int rho Phi
    a.Phihat1, a.Phihat2 = s.arm1.first_moment, s.arm2.first_moment  # int rho x Phi
    a.A1, a.A2 = s.arm1.mass_matrix, s.arm2.mass_matrix  # int rho Phi Phi^T
    a.K1, a.K2 = s.arm1.stiffness, s.arm2.stiffness  # EI int Phi'' Phi''^T
    a.Phi12, a.Phi23 = s.arm1.tip, s.arm2.tip  # Phi_1(L1), Phi_2(L2)
    a.dPhi12, a.dPhi23 = s.arm1.tip_slope, s.arm2.tip_slope  # Phi_1'(L1), Phi_2'(L2)
    a.G1, a.G2 = s.arm1.actuator_slopes, s.arm2.actuator_slopes  # A.6
    a.Phib11 = a.Phib1 + (a.m2 + a.m3) * a.Phi12
    a.Phib21 = a.Phib2 + a.m3 * a.Phi23
    u12, u23 = dot(a.Phi12, a.xi1), dot(a.Phi23, a.xi2)  # Phi_12^T xi1, Phi_23^T xi2
    w1, w2 = dot(a.Phib11, a.xi1), dot(a.Phib21, a.xi2)  # Phib11^T xi1, Phib21^T xi2
    a.u12, a.u23, a.w1, a.w2 = u12, u23, w1, w2
    # A.4
    a.m17 = -a.Phib11.T * a.s1  # reconstructed (garbled)
    a.m27 = a.Phib11.T * a.c1  # reconstructed (garbled)
    a.m37 = a.Phib11.T * a.L0 * a.s10  # reconstructed (garbled)
    a.m47 = a.Phihat1.T + (a.m2 + a.m3) * a.L1 * a.Phi12.T  # A.4
    a.m57 = a.St2 * a.Phi12.T * a.c21  # A.4
    a.m67 = a.S3 * a.Phi12.T * a.c31  # A.4
    a.m18 = -a.Phib21.T * a.s2  # A.4
    a.m28 = a.Phib21.T * a.c2  # A.4
    a.m38 = a.Phib21.T * a.L0 * a.s20  # A.4
    a.m48 = a.Phib21.T * a.L1 * a.c21  # A.4
    a.m58 = a.Phihat2.T + a.m3 * a.L2 * a.Phi23.T  # A.4
    a.m68 = a.S3 * a.Phi23.T * a.c32  # A.4
    a.m77 = a.A1 + (a.m2 + a.m3) * a.Phi12 * a.Phi12.T  # A.4
    a.m78 = a.Phi12 * a.Phib21.T * a.c21  # A.4
    a.m88 = a.A2 + a.m3 * a.Phi23 * a.Phi23.T  # A.4
    # A.3
    a.a1 = -a.St1 * a.s1 - w1 * a.c1
    a.a2 = -a.St2 * a.s2 - w2 * a.c2
    a.a3 = a.St1 * a.c1 - w1 * a.s1
    a.a4 = a.St2 * a.c2 - w2 * a.s2
    a.a5 = a.St1 * a.L0 * a.s10 + w1 * a.L0 * a.c10
    a.a6 = a.St2 * a.L0 * a.s20 + w2 * a.L0 * a.c20
    a.a7 = a.St2 * a.L1 * a.c21 + a.St2 * u12 * a.s21 - w2 * a.L1 * a.s21 + w2 * u12 * a.c21
    a.a8 = a.S3 * a.L1 * a.c31 + a.S3 * u12 * a.s31
    a.a9 = a.S3 * a.L2 * a.c32 + a.S3 * u23 * a.s32
    a.b1 = u12 * a.Phib21.T * a.s21  # A.3, enters m48 + b1
    a.b2 = -a.Phi12.T * w2 * a.s21  # A.3, enters m57 + b2
    a.I1bar = a.It1 + (a.xi1.T * a.m77 * a.xi1)[0]  # A.3
    a.I2bar = a.It2 + (a.xi2.T * a.m88 * a.xi2)[0]  # A.3
    return a


# ----------------------------------------------------------------- targets


def _elastic_zero():
    return model().s.elastic_zero()


@functools.cache
def ours(target):
    """Our matrix named ``target`` and whether it is at zero elastic motion."""
    m = model()
    s, lag, spl = m.s, m.lagrange, m.splits
    rigid_rates_zero = {v: 0 for v in s.qd[:6]}
    rigid_accels_zero = {v: 0 for v in s.qdd[:6]}
    K_e_stiff = lag.stiffness_matrix[6:, 6:]
    table = {
        "M": (lambda: lag.mass_matrix, False),
        "G": (lambda: lag.input_matrix, False),
        "h": (lambda: lag.velocity_term, False),
        "M0": (lambda: spl.M0, True),
        "M1": (lambda: spl.M1, True),
        "M1_rigid_block": (lambda: spl.M1[:6, :6], True),
        "C0": (lambda: spl.C0, True),
        "C1": (lambda: spl.C1, True),
        "C_christoffel_0": (lambda: lag.coriolis_matrix.xreplace(_elastic_zero()), True),
        "K1": (lambda: spl.K1, True),
        "d": (lambda: spl.d, True),
        "M_r": (lambda: spl.M_r, True),
        "C_r": (lambda: spl.C_r, True),
        "M_e": (lambda: spl.M_e, True),
        "K": (lambda: K_e_stiff, True),
        "K_u": (lambda: spl.K_e.xreplace(rigid_rates_zero) - K_e_stiff, True),
        "K_c": (lambda: spl.K_e.xreplace(rigid_accels_zero) - K_e_stiff, True),
        "d_e": (lambda: spl.d_e, True),
    }
    fn, at_zero = table[target]
    return fn(), at_zero


ELASTIC_ONLY = {"M_e", "K", "K_u", "K_c", "d_e"}


def our_block(target, i, j=None):
    M, at_zero = ours(target)
    eo = target in ELASTIC_ONLY
    rows = block(i, eo)
    cols = slice(0, 1) if j is None else block(j, eo)
    return M[rows, cols], at_zero


def as_block(expr, i, j=None, elastic_only=False):
    """The appendix's expression as a Matrix of the block's shape (scalars, zeros)."""

    def size(b):
        r = block(b, elastic_only)
        return r.stop - r.start

    shape = (size(i), 1 if j is None else size(j))
    if isinstance(expr, sp.MatrixBase):
        return sp.Matrix(expr)
    if expr == 0:
        return sp.zeros(*shape)
    assert shape == (1, 1), shape
    return sp.Matrix([[expr]])


# ---------------------------------------------------------------- entries
#
# Each entry: name -> (equation, target, i, j, builder(a), source)
# source: "appendix" (read from the scan), "reconstructed" (garbled; filled by
# analogy with legible twins), "physics" (missing; filled from the physics),
# "zero by omission" (a zero of A.7's hidden rows 4-6, absent from the A.8 list).

ENTRIES = {}
XFAIL = {}


def entry(name, eq, target, i, j, fn, source="appendix"):
    assert name not in ENTRIES, name
    ENTRIES[name] = (eq, target, i, j, fn, source)


# --- A.2 / A.3: M_rr with the elastic terms (upper triangle; row 3 hidden) ---
_A2 = {
    (1, 1): lambda a: a.mt,
    (1, 2): lambda a: 0,
    (1, 3): lambda a: -a.Stx,
    (1, 4): lambda a: a.a1,
    (1, 5): lambda a: a.a2,
    (1, 6): lambda a: -a.S3 * a.s3,
    (2, 2): lambda a: a.mt,
    (2, 3): lambda a: -a.Sty,
    (2, 4): lambda a: a.a3,
    (2, 5): lambda a: a.a4,
    (2, 6): lambda a: a.S3 * a.c3,
    (3, 4): lambda a: a.a5,
    (3, 5): lambda a: a.a6,
    (3, 6): lambda a: a.S3 * a.L0 * a.s30,
    (4, 4): lambda a: a.I1bar,
    (4, 5): lambda a: a.a7,
    (4, 6): lambda a: a.a8,
    (5, 5): lambda a: a.I2bar,
    (5, 6): lambda a: a.a9,
    (6, 6): lambda a: a.I3,
}
for (i, j), fn in _A2.items():
    entry(f"A.2_M{i}{j}", "A.2, A.3", "M", i, j, fn)

# --- A.1 / A.4: the elastic columns of M with the elastic terms (b1, b2) ---
_A4 = {
    (1, 7): ("m17", "reconstructed"),
    (2, 7): ("m27", "reconstructed"),
    (3, 7): ("m37", "reconstructed"),
    (4, 7): ("m47", "appendix"),
    (5, 7): ("m57", "appendix"),
    (6, 7): ("m67", "appendix"),
    (1, 8): ("m18", "appendix"),
    (2, 8): ("m28", "appendix"),
    (3, 8): ("m38", "appendix"),
    (4, 8): ("m48", "appendix"),
    (5, 8): ("m58", "appendix"),
    (6, 8): ("m68", "appendix"),
    (7, 7): ("m77", "appendix"),
    (7, 8): ("m78", "appendix"),
    (8, 8): ("m88", "appendix"),
}
_A1_EXTRA = {(4, 8): "b1", (5, 7): "b2"}  # A.1: m48 + b1, m57 + b2
for (i, j), (nm, src) in _A4.items():
    extra = _A1_EXTRA.get((i, j))

    def fn(a, nm=nm, extra=extra):
        value = getattr(a, nm)
        return value + getattr(a, extra) if extra else value

    entry(f"A.1_M{i}{j}", "A.1, A.4", "M", i, j, fn, src)

# --- B.1: M0 (all 36 entries) ---
_B1 = [
    ["mt", "0", "-Stx", "-St1*s1", "-St2*s2", "-S3*s3"],
    ["0", "mt", "-Sty", "St1*c1", "St2*c2", "S3*c3"],
    ["-Stx", "-Sty", "It0", "St1*L0*s10", "St2*L0*s20", "S3*L0*s30"],
    ["-St1*s1", "St1*c1", "St1*L0*s10", "It1", "St2*L1*c21", "S3*L1*c31"],
    ["-St2*s2", "St2*c2", "St2*L0*s20", "St2*L1*c21", "It2", "S3*L2*c32"],
    ["-S3*s3", "S3*c3", "S3*L0*s30", "S3*L1*c31", "S3*L2*c32", "I3"],
]
# --- B.2: C0 (all 36 entries) ---
_B2 = [
    ["0", "0", "Sty*th0d", "-St1*c1*th1d", "-St2*c2*th2d", "-S3*c3*th3d"],
    ["0", "0", "-Stx*th0d", "-St1*s1*th1d", "-St2*s2*th2d", "-S3*s3*th3d"],
    ["0", "0", "0", "St1*L0*c10*th1d", "St2*L0*c20*th2d", "S3*L0*c30*th3d"],
    ["0", "0", "-St1*L0*c10*th0d", "0", "-St2*L1*s21*th2d", "-S3*L1*s31*th3d"],
    ["0", "0", "-St2*L0*c20*th0d", "St2*L1*s21*th1d", "0", "-S3*L2*s32*th3d"],
    ["0", "0", "-S3*L0*c30*th0d", "S3*L1*s31*th1d", "S3*L2*s32*th2d", "0"],
]


def _text(text):
    """A B.1/B.2 cell as an expression of the appendix's names."""
    return lambda a: sp.sympify(text, locals=vars(a))


def matrix_of(table, a):
    return sp.Matrix(6, 6, lambda i, j: _text(table[i][j])(a))


for i in range(6):
    for j in range(6):
        entry(f"B.1_M0_{i + 1}{j + 1}", "B.1", "M0", i + 1, j + 1, _text(_B1[i][j]))
        entry(f"B.2_C0_{i + 1}{j + 1}", "B.2", "C0", i + 1, j + 1, _text(_B2[i][j]))
entry("B.1_M0_36_as_scanned", "B.1", "M0", 3, 6, lambda a: -a.S3 * a.L0 * a.s30)
XFAIL["B.1_M0_36_as_scanned"] = (
    "scan shows '©=-S3.L0 s30' at (3,6); (6,3) of B.1 and A.2 show +S3 L0 s30 and M0 is "
    "symmetric: OCR artifact"
)

# --- B.3: M1 = M at zero elastic motion, blocks from A.4 ---
entry("B.3_M1_rigid_block", "B.3", "M1_rigid_block", None, None, lambda a: matrix_of(_B1, a))
for (i, j), (nm, src) in _A4.items():
    entry(f"B.3_M1_{i}{j}", "B.3, A.4", "M1", i, j, lambda a, nm=nm: getattr(a, nm), src)


# --- A.5 / A.6: G ---
def _G(i, j, a):
    table = {
        (1, 1): 1,
        (2, 2): 1,
        (3, 3): 1,
        (3, 4): -1,
        (4, 4): 1,
        (4, 5): -1,
        (5, 5): 1,
        (5, 6): -1,
        (6, 6): 1,
        (7, 5): -a.dPhi12,
        (7, 7): a.G1,
        (8, 6): -a.dPhi23,
        (8, 8): a.G2,
    }
    return table.get((i, j), 0)


for i in range(1, 9):
    for j in range(1, 9):
        entry(f"A.5_G{i}{j}", "A.5, A.6", "G", i, j, lambda a, i=i, j=j: _G(i, j, a))

# --- A.8: C, the readable entries (with the elastic terms) ---
C_APPENDIX = {
    (1, 4): lambda a: (-a.St1 * a.c1 + a.w1 * a.s1) * a.th1d,
    (2, 5): lambda a: (-a.St2 * a.s2 - a.w2 * a.c2) * a.th2d,
    (1, 6): lambda a: -a.S3 * a.c3 * a.th3d,
    (2, 7): lambda a: -2 * a.Phib11.T * a.s1 * a.th1d,
    (2, 8): lambda a: -2 * a.Phib21.T * a.s2 * a.th2d,
    (3, 4): lambda a: (a.St1 * a.L0 * a.c10 - a.w1 * a.L0 * a.s10) * a.th1d,
    (3, 5): lambda a: (a.St2 * a.L0 * a.c20 - a.w2 * a.L0 * a.s20) * a.th2d,
    (3, 6): lambda a: a.S3 * a.L0 * a.c30 * a.th3d,
    (3, 7): lambda a: 2 * a.Phib11.T * a.L0 * a.c10 * a.th1d,
    (3, 8): lambda a: 2 * a.Phib21.T * a.L0 * a.c20 * a.th2d,
    (4, 3): lambda a: (-a.St1 * a.L0 * a.c10 + a.w1 * a.L0 * a.s10) * a.th0d,
    (4, 5): lambda a: (
        (-a.St2 * a.L1 * a.s21 - a.w2 * a.L1 * a.c21 + a.St2 * a.u12 * a.c21 - a.w2 * a.u12 * a.s21)
        * a.th2d
    ),
    (4, 6): lambda a: (-a.S3 * a.L1 * a.s31 + a.S3 * a.u12 * a.c31) * a.th3d,
    (4, 7): lambda a: 2 * a.xi1.T * a.m77 * a.th1d,
    (4, 8): lambda a: 2 * (-a.L1 * a.s21 * a.Phib21.T + a.u12 * a.c21 * a.Phib21.T) * a.th2d,
    (5, 3): lambda a: (-a.St2 * a.L0 * a.c20 + a.w2 * a.L0 * a.s20) * a.th0d,
    (5, 4): lambda a: (
        (a.St2 * a.L1 * a.s21 + a.w2 * a.L1 * a.c21 - a.St2 * a.u12 * a.c21 + a.w2 * a.u12 * a.s21)
        * a.th1d
    ),
    (5, 6): lambda a: (-a.S3 * a.L2 * a.s32 + a.S3 * a.u23 * a.c32) * a.th3d,
    (5, 7): lambda a: 2 * (a.St2 * a.s21 * a.Phi12.T + a.w2 * a.c21 * a.Phi12.T) * a.th1d,
    (5, 8): lambda a: 2 * a.xi2.T * a.m88 * a.th2d,
    (6, 3): lambda a: -a.S3 * a.L0 * a.c30 * a.th0d,
    (6, 4): lambda a: (a.S3 * a.L1 * a.s31 - a.S3 * a.u12 * a.c31) * a.th1d,
    (6, 5): lambda a: (a.S3 * a.L2 * a.s32 - a.S3 * a.u23 * a.c32) * a.th2d,
    (6, 7): lambda a: 2 * a.S3 * a.s31 * a.Phi12.T * a.th1d,
    (6, 8): lambda a: 2 * a.S3 * a.s32 * a.Phi23.T * a.th2d,
    (7, 3): lambda a: -a.Phib11 * a.L0 * a.c10 * a.th0d,
    (7, 4): lambda a: -a.m77 * a.xi1 * a.th1d,
    (7, 5): lambda a: (-a.St2 * a.s21 * a.Phi12 - a.w2 * a.c21 * a.Phi12) * a.th2d,
    (7, 6): lambda a: -a.S3 * a.s31 * a.Phi12 * a.th3d,
    (7, 8): lambda a: -2 * a.Phi12 * a.Phib21.T * a.s21 * a.th2d,
    (8, 3): lambda a: -a.Phib21 * a.L0 * a.c20 * a.th0d,
    (8, 4): lambda a: (a.L1 * a.s21 * a.Phib21 - a.u12 * a.c21 * a.Phib21) * a.th1d,
    (8, 5): lambda a: -a.m88 * a.xi2 * a.th2d,
    (8, 6): lambda a: -a.S3 * a.s32 * a.Phi23 * a.th3d,
    (8, 7): lambda a: 2 * a.Phib21 * a.Phi12.T * a.s21 * a.th1d,
}
#: Zeros visible in the A.7 display (rows 1, 2, 3, 7, 8).
C_VISIBLE_ZEROS = [
    (1, 1),
    (1, 2),
    (2, 1),
    (2, 2),
    (3, 1),
    (3, 2),
    (3, 3),
    (7, 1),
    (7, 2),
    (7, 7),
    (8, 1),
    (8, 2),
    (8, 8),
]
#: Zeros of rows 4-6 (display hidden): omitted from the A.8 list.
C_ZEROS_BY_OMISSION = [(4, 1), (4, 2), (4, 4), (5, 1), (5, 2), (5, 5), (6, 1), (6, 2), (6, 6)]
#: Entries the scan lost, filled from the physics (rows 1 and 2 only).
C_PHYSICS = {
    (1, 3): lambda a: a.Sty * a.th0d,
    (1, 5): lambda a: (-a.St2 * a.c2 + a.w2 * a.s2) * a.th2d,
    (1, 7): lambda a: -2 * a.Phib11.T * a.c1 * a.th1d,
    (1, 8): lambda a: -2 * a.Phib21.T * a.c2 * a.th2d,
    (2, 3): lambda a: -a.Stx * a.th0d,
    (2, 4): lambda a: (-a.St1 * a.s1 - a.w1 * a.c1) * a.th1d,
    (2, 6): lambda a: -a.S3 * a.s3 * a.th3d,
}


def _C_target(j):
    # rigid column: the Christoffel C at zero elastic motion; elastic column: C1 = dh/dqd
    return "C_christoffel_0" if j <= 6 else "C1"


for (i, j), fn in C_APPENDIX.items():
    entry(f"A.8_C{i}{j}", "A.8", _C_target(j), i, j, fn)
for i, j in C_VISIBLE_ZEROS:
    entry(f"A.7_C{i}{j}_zero", "A.7", _C_target(j), i, j, lambda a: 0)
for i, j in C_ZEROS_BY_OMISSION:
    entry(
        f"A.7_C{i}{j}_zero_by_omission",
        "A.7, A.8",
        _C_target(j),
        i,
        j,
        lambda a: 0,
        "zero by omission",
    )
for (i, j), fn in C_PHYSICS.items():
    entry(f"A.8_C{i}{j}_physics", "A.8 (lost)", _C_target(j), i, j, fn, "physics")

# --- B.4: C1, elastic columns of rows 1-3 (= A.8's C17 ... C38 at zero elastic motion) ---
for i, j in [(1, 7), (1, 8), (2, 7), (2, 8), (3, 7), (3, 8)]:
    if (i, j) in C_APPENDIX:
        fn, src = C_APPENDIX[i, j], "appendix"
    else:
        fn, src = C_PHYSICS[i, j], "physics"
    entry(f"B.4_C1_{i}{j}", "B.4, A.8", "C1", i, j, fn, src)

# --- B.5: K1 ---
entry(
    "B.5_K1_27",
    "B.5",
    "K1",
    2,
    7,
    lambda a: -a.Phib11.T * a.s1 * a.th1dd - a.Phib11.T * a.c1 * a.th1d**2,
)
entry(
    "B.5_K1_28",
    "B.5",
    "K1",
    2,
    8,
    lambda a: -a.Phib21.T * a.s2 * a.th2dd - a.Phib21.T * a.c2 * a.th2d**2,
)
entry(
    "B.5_K1_87",
    "B.5",
    "K1",
    8,
    7,
    lambda a: a.Phib21 * a.Phi12.T * (a.s21 * a.th1dd - a.c21 * a.th1d**2),
)
entry("B.5_K1_88", "B.5 (+ stiffness K2)", "K1", 8, 8, lambda a: a.K2 - a.m88 * a.th2d**2)


# --- B.6: d ---
def _d1(a):
    return (
        (a.Phihat1 + (a.m2 + a.m3) * a.L1 * a.Phi12) * a.th1dd
        + a.Phib11
        * (-a.s1 * a.x0dd + a.c1 * a.y0dd + a.L0 * a.s10 * a.th0dd - a.L0 * a.c10 * a.th0d**2)
        + a.St2 * a.Phi12 * (a.c21 * a.th2dd - a.s21 * a.th2d**2)
        + a.S3 * a.Phi12 * (a.c31 * a.th3dd - a.s31 * a.th3d**2)
    )


def _d2(a, sign_c20=-1):
    return (
        (a.Phihat2 + a.m3 * a.L2 * a.Phi23) * a.th2dd
        + a.Phib21
        * (
            -a.s2 * a.x0dd
            + a.c2 * a.y0dd
            + a.L0 * a.s20 * a.th0dd
            + sign_c20 * a.L0 * a.c20 * a.th0d**2
            + a.L1 * a.c21 * a.th1dd
            + a.L1 * a.s21 * a.th1d**2
        )
        + a.S3 * a.Phi23 * (a.c32 * a.th3dd - a.s32 * a.th3d**2)
    )


for i in range(1, 7):
    entry(f"B.6_d{i}_zero", "B.6", "d", i, None, lambda a: 0)
entry("B.6_d1", "B.6", "d", 7, None, _d1)
entry("B.6_d2", "B.6 (sign of L0 c20 th0'^2 corrected)", "d", 8, None, _d2)
entry("B.6_d2_as_scanned", "B.6", "d", 8, None, lambda a: _d2(a, sign_c20=+1))
XFAIL["B.6_d2_as_scanned"] = (
    "scan shows '+ L0 c20 th0'^2' in d2; d1, m38 (A.4), C83 (A.8) and C.14 give "
    "'- L0 c20 th0'^2': scan/typesetting error"
)

# --- C.1, C.2 ---
entry("C.1_M_r", "C.1, B.1", "M_r", None, None, lambda a: matrix_of(_B1, a))
entry("C.2_C_r", "C.2, B.2", "C_r", None, None, lambda a: matrix_of(_B2, a))

# --- C.8: M_e (first block row) ---
entry("C.8_M_e11", "C.8", "M_e", 7, 7, lambda a: a.A1 + (a.m2 + a.m3) * a.Phi12 * a.Phi12.T)
entry("C.8_M_e12", "C.8", "M_e", 7, 8, lambda a: a.Phi12 * a.Phib21.T * a.c21)

# --- C.11: K = block-diag(K1, K2) ---
for i, j in [(7, 7), (7, 8), (8, 7), (8, 8)]:
    entry(
        f"C.11_K{i}{j}",
        "C.11",
        "K",
        i,
        j,
        lambda a, i=i, j=j: a.K1 if (i, j) == (7, 7) else a.K2 if (i, j) == (8, 8) else 0,
    )

# --- C.12: K_u (the rigid accelerations' part of K_e) ---
entry("C.12_K_u11", "C.12", "K_u", 7, 7, lambda a: 0)
entry("C.12_K_u12", "C.12", "K_u", 7, 8, lambda a: -a.Phi12 * a.Phib21.T * a.s21 * a.th2dd)
entry("C.12_K_u21", "C.12", "K_u", 8, 7, lambda a: a.Phib21 * a.Phi12.T * a.s21 * a.th1dd)
entry("C.12_K_u22", "C.12", "K_u", 8, 8, lambda a: 0)

# --- C.13: K_c (the rigid rates' part of K_e), second block row ---
entry("C.13_K_c21", "C.13", "K_c", 8, 7, lambda a: -a.Phib21 * a.Phi12.T * a.c21 * a.th1d**2)
entry("C.13_K_c22", "C.13", "K_c", 8, 8, lambda a: -a.m88 * a.th2d**2)


# --- C.14: d_e = M_er qdd_r + C_er qd_r with M_er from A.4, C_er from A.8 ---
def _d_e(k, a):
    cols = (
        ["m17", "m27", "m37", "m47", "m57", "m67"]
        if k == 7
        else ["m18", "m28", "m38", "m48", "m58", "m68"]
    )
    qdd = [a.x0dd, a.y0dd, a.th0dd, a.th1dd, a.th2dd, a.th3dd]
    qd = [a.x0d, a.y0d, a.th0d, a.th1d, a.th2d, a.th3d]
    out = sum((getattr(a, c).T * v for c, v in zip(cols, qdd)), sp.zeros(N, 1))
    for j in range(3, 7):
        out += C_APPENDIX[k, j](a) * qd[j - 1]
    return out


entry("C.14_d_e1", "C.14, A.4, A.8", "d_e", 7, None, lambda a: _d_e(7, a), "reconstructed")
entry("C.14_d_e2", "C.14, A.4, A.8", "d_e", 8, None, lambda a: _d_e(8, a))


# ------------------------------------------------------------------- tests


def _params(names):
    return [
        pytest.param(n, id=n, marks=pytest.mark.xfail(reason=XFAIL[n], strict=True))
        if n in XFAIL
        else pytest.param(n, id=n)
        for n in names
    ]


@pytest.mark.parametrize("name", _params(ENTRIES))
def test_entry(name):
    eq, target, i, j, fn, source = ENTRIES[name]
    a = notation()
    expr = fn(a)
    if i is None:
        theirs = sp.Matrix(expr)
        mine, at_zero = ours(target)
    else:
        theirs = as_block(expr, i, j, target in ELASTIC_ONLY)
        mine, at_zero = our_block(target, i, j)
    if at_zero:
        theirs = theirs.xreplace(_elastic_zero())
    assert_same(theirs, mine, f"{name} ({eq}, {source})")


#: Rows of A.7/A.8 compared through the velocity term, and how complete they are.
VELOCITY_ROWS = {
    1: "completed from the physics (C13, C15, C17, C18 lost)",
    2: "completed from the physics (C23, C24, C26 lost)",
    3: "from the appendix",
    4: "from the appendix (zeros of columns 1, 2, 4 by omission)",
    5: "from the appendix (zeros of columns 1, 2, 5 by omission)",
    6: "from the appendix (zeros of columns 1, 2, 6 by omission)",
    7: "from the appendix",
    8: "from the appendix",
}


@pytest.mark.parametrize(
    "row", [pytest.param(r, id=f"A.8_row{r}_velocity_term") for r in VELOCITY_ROWS]
)
def test_velocity_term_row(row):
    """(C_appendix qd)_row equals our C qd at full elastic motion."""
    a = notation()
    qd = model().s.qd
    total = sp.zeros(block(row).stop - block(row).start, 1)
    for j in range(1, 9):
        fn = C_APPENDIX.get((row, j)) or C_PHYSICS.get((row, j))
        if fn is not None:
            total += as_block(fn(a), row, j) * qd[block(j), :]
    mine, _ = our_block("h", row)
    assert_same(total, mine, f"row {row} of C qd ({VELOCITY_ROWS[row]})")


def test_appendix_c_is_not_christoffel():
    """The factorizations differ off zero elastic motion (e.g. C44), as stated above."""
    m = model()
    C44 = m.lagrange.coriolis_matrix[3, 3]
    assert canonical_difference(C44, 0) != 0  # Christoffel: xi1^T m77 xi1'
    assert (4, 4) in C_ZEROS_BY_OMISSION  # appendix: 0


def test_bookkeeping():
    """Every A.8 entry is either read, a visible zero, a zero by omission or filled."""
    cells = set(C_APPENDIX) | set(C_VISIBLE_ZEROS) | set(C_ZEROS_BY_OMISSION) | set(C_PHYSICS)
    everything = {(i, j) for i in range(1, 9) for j in range(1, 9)}
    missing = everything - cells
    assert missing == set(), sorted(missing)
    overlaps = (set(C_APPENDIX) & set(C_PHYSICS)) | (
        set(C_VISIBLE_ZEROS) & set(C_ZEROS_BY_OMISSION)
    )
    assert not overlaps
