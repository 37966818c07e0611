"""The symbols of the derivation: coordinates, constants and modal integrals.

Coordinates follow docs/model.md §1::

    q = [x0, y0, th0, th1, th2, th3, xi1 (N), xi2 (N)],   n = 6 + 2 N

The constants are kept as symbols, the modal integrals too (Appendix A writes
them as Phi, Lambda, E, ...): the derivation never integrates a shape
function. Their numeric values come from ``spacerobot.model.modes`` at run time, in
the order of :func:`constant_symbols`, which the generated code records.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

RIGID_NAMES = ("x0", "y0", "th0", "th1", "th2", "th3")

#: Body constants (docs/model.md §6): masses, lengths, first and second
#: moments. S1, I1, S2, I2 are the arms' moments about their roots.
BODY_CONSTANTS = (
    "m0",
    "m1",
    "m2",
    "m3",
    "L0",
    "L1",
    "L2",
    "L3",
    "S0x",
    "S0y",
    "I0",
    "S1",
    "I1",
    "S2",
    "I2",
    "S3",
    "I3",
)


@dataclass(frozen=True)
class ArmSymbols:
    """Modal-integral symbols of one flexible arm (Appendix A, Eq. 2.15).

    Attributes
    ----------
    mass : Matrix (N, 1)
        ``int rho Phi dx``.
    first_moment : Matrix (N, 1)
        ``int rho x Phi dx``.
    mass_matrix : Matrix (N, N)
        ``int rho Phi Phi^T dx`` (symmetric: one symbol per pair).
    stiffness : Matrix (N, N)
        ``EI int Phi'' Phi''^T dx`` (symmetric).
    tip, tip_slope : Matrix (N, 1)
        ``Phi(L)`` and ``Phi'(L)``.
    actuator_slopes : Matrix (N, N)
        Column j is ``Phi'(x_j)``, the actuator matrix G_i of Eq. (A.6).
    """

    mass: sp.Matrix
    first_moment: sp.Matrix
    mass_matrix: sp.Matrix
    stiffness: sp.Matrix
    tip: sp.Matrix
    tip_slope: sp.Matrix
    actuator_slopes: sp.Matrix

    def symbols(self):
        """Every distinct symbol, in the fixed order of the constant vector."""
        out = list(self.mass) + list(self.first_moment)
        n = self.mass.rows
        out += [self.mass_matrix[k, j] for k in range(n) for j in range(k, n)]
        out += [self.stiffness[k, j] for k in range(n) for j in range(k, n)]
        out += list(self.tip) + list(self.tip_slope) + list(self.actuator_slopes)
        return out


def _vector(name, n):
    return sp.Matrix([sp.Symbol(f"{name}_{k + 1}", real=True) for k in range(n)])


def _symmetric(name, n):
    s = {}
    for k in range(n):
        for j in range(k, n):
            s[k, j] = s[j, k] = sp.Symbol(f"{name}_{k + 1}_{j + 1}", real=True)
    return sp.Matrix(n, n, lambda k, j: s[k, j])


def _arm(i, n):
    return ArmSymbols(
        mass=_vector(f"Pm{i}", n),
        first_moment=_vector(f"Px{i}", n),
        mass_matrix=_symmetric(f"E{i}", n),
        stiffness=_symmetric(f"K{i}", n),
        tip=_vector(f"Pt{i}", n),
        tip_slope=_vector(f"Ps{i}", n),
        actuator_slopes=sp.Matrix(
            n, n, lambda k, j: sp.Symbol(f"Ga{i}_{k + 1}_{j + 1}", real=True)
        ),
    )


class Symbols:
    """All symbols of the model with N modes per arm.

    Parameters
    ----------
    n_modes : int
        N, the number of shape functions per arm (1..8).
    """

    def __init__(self, n_modes: int):
        if not isinstance(n_modes, int) or not 1 <= n_modes <= 8:
            raise ValueError(f"n_modes = {n_modes!r}: expected an integer in 1..8")
        self.n_modes = N = n_modes
        self.n = 6 + 2 * N
        self.rigid = [sp.Symbol(s, real=True) for s in RIGID_NAMES]
        self.xi1 = [sp.Symbol(f"xi1_{k + 1}", real=True) for k in range(N)]
        self.xi2 = [sp.Symbol(f"xi2_{k + 1}", real=True) for k in range(N)]
        self.q = sp.Matrix(self.rigid + self.xi1 + self.xi2)
        self.qd = sp.Matrix([sp.Symbol(f"{s.name}_d", real=True) for s in self.q])
        self.qdd = sp.Matrix([sp.Symbol(f"{s.name}_dd", real=True) for s in self.q])
        self.body = {name: sp.Symbol(name, real=True) for name in BODY_CONSTANTS}
        self.arm1 = _arm(1, N)
        self.arm2 = _arm(2, N)
        # Tip deflections u12, u23 and their rates as independent symbols for
        # the tracking output of Eq. (4.12), where they are measured.
        self.u = sp.Matrix(sp.symbols("u12 u23", real=True))
        self.ud = sp.Matrix(sp.symbols("u12_d u23_d", real=True))

    def __getattr__(self, name):
        try:
            return self.__dict__["body"][name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def q_r(self):
        return self.q[:6, :]

    @property
    def q_e(self):
        return self.q[6:, :]

    def constants(self):
        """The constant vector ``p`` in its fixed order (body, arm 1, arm 2)."""
        return [self.body[k] for k in BODY_CONSTANTS] + self.arm1.symbols() + self.arm2.symbols()

    def elastic_zero(self, rates=True):
        """Substitution setting the elastic coordinates (and rates) to zero."""
        sub = {s: 0 for s in self.q[6:]}
        if rates:
            sub.update({s: 0 for s in self.qd[6:]})
            sub.update({s: 0 for s in self.qdd[6:]})
        return sub
