"""The whole chain's equations of a spatial robot by brute force: an independent check of the
recursive assembly (docs/spatial.md §4; the check is §5's sixth).

``spacerobot.model.spatial.dynamics`` assembles M and h recursively from body-level kernels
(Kane's method, in the quasi-velocities ``nu``). :func:`full_chain` derives the same
equations the long way, for a small chain: it writes every body's rotation and origin as
SymPy expressions of generalized coordinates

    p = [r (3, inertial), psi, theta, phi, th_1..th_L, eta]

(the base's attitude as Z-Y-X Euler angles, ``R_0 = Rz(psi) Ry(theta) Rx(phi)``), takes
each body's velocity in its axes by differentiating them,

    v_b = R_b^T d(p_b)/dt ,        skew(w_b) = R_b^T dR_b/dt ,

sums the bodies' kinetic energies ``T_b`` (`derive.spatial.rigid_energy`, `mode_energy`
and `pair_energy`, with the numeric integrals of `spacerobot.model.spatial.model.SpatialModel`,
so that only the kinematics and the assembly are under test) and applies Lagrange's
equations,

    M_p = d^2 T / dpdot^2 ,        h_p = (d/dp (dT/dpdot)) pdot - dT/dp .

With ``nu = B(p) pdot`` the recursion's ``M nudot + h`` and these are related by
``M_p = B^T M B`` and ``h_p = B^T (M Bdot pdot + h)`` (tests/test_spatial_symbolic.py).

Nothing here shares code with the recursion but the body energies: the joint and tip
frames, the Jacobians, the angular-rate map of the tip (`derive.spatial.tip_rate_matrix`)
and the bias accelerations are all replaced by differentiation. The cost grows quickly
with the chain (`FullChain.derivation_time`, `FullChain.ops_M`, `FullChain.ops_h`): keep it
to a few links and modes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import elementary_rotation, mode_energy, pair_energy, rigid_energy, tip_rotation

__all__ = ["FullChain", "Tape", "full_chain", "euler_matrix", "euler_quaternion"]


def _number(x):
    """A SymPy number of a float: exact 0 and 1 stay exact, so that zero terms vanish."""
    x = float(x)
    if x == 0.0:
        return sp.S.Zero
    if x == 1.0:
        return sp.S.One
    return sp.Float(x)


def _numbers(a):
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1:
        return sp.Matrix([_number(x) for x in a])
    return sp.Matrix(a.shape[0], a.shape[1], lambda i, j: _number(a[i, j]))


def _rodrigues(axis, th):
    """Rotation by th about the numeric unit axis: ``I + sin th A + (1 - cos th) A^2``."""
    a = _numbers(axis)
    A = sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return sp.eye(3) + sp.sin(th) * A + (1 - sp.cos(th)) * (A * A)


def _rpy(rpy):
    """The joint frame's fixed rotation ``Rz(yaw) Ry(pitch) Rx(roll)``, numeric entries."""
    r, p, y = (sp.Float(float(x)) for x in rpy)
    R = elementary_rotation(2, y) * elementary_rotation(1, p) * elementary_rotation(0, r)
    return R.applyfunc(lambda x: _number(sp.N(x, 17)))


def euler_matrix(psi, theta, phi):
    """``Rz(psi) Ry(theta) Rx(phi)`` (numeric): the base's axes in inertial axes."""
    c1, s1, c2, s2, c3, s3 = (math.cos(psi), math.sin(psi), math.cos(theta), math.sin(theta),
                              math.cos(phi), math.sin(phi))  # fmt: skip
    Rz = np.array([[c1, -s1, 0.0], [s1, c1, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[c2, 0.0, s2], [0.0, 1.0, 0.0], [-s2, 0.0, c2]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, c3, -s3], [0.0, s3, c3]])
    return Rz @ Ry @ Rx


def euler_quaternion(psi, theta, phi):
    """The unit quaternion [w, x, y, z] of `euler_matrix` (``qz(psi) qy(theta) qx(phi)``)."""
    c1, s1 = math.cos(psi / 2), math.sin(psi / 2)
    c2, s2 = math.cos(theta / 2), math.sin(theta / 2)
    c3, s3 = math.cos(phi / 2), math.sin(phi / 2)
    return np.array([
        c1 * c2 * c3 + s1 * s2 * s3,
        c1 * c2 * s3 - s1 * s2 * c3,
        c1 * s2 * c3 + s1 * c2 * s3,
        s1 * c2 * c3 - c1 * s2 * s3,
    ])  # fmt: skip


class Tape:
    """Named subexpressions and a memoized chain rule: SymPy's derivatives without the swell.

    Differentiating the chain's closed-form kinematics with `sympy.diff` is hopeless: the
    products of rotations are deep trees, the numeric factors distribute over them and every
    derivative copies them (a base, a flexible link with one mode and a rigid link did not
    finish in ten minutes). Here every intermediate quantity (an entry of a product of
    rotations, a velocity, a partial derivative) is a new symbol standing for a short
    expression of earlier symbols and of p and pdot, and

        d(expr)/dx = sum_s d(expr)/ds d(s)/dx

    over expr's symbols, each ``d(s)/dx`` derived once (itself a new symbol). The derivatives
    are SymPy's, of short expressions; the result is exact. Identical expressions get the same
    symbol (a common subexpression elimination on the way).
    """

    def __init__(self, prefix="w"):
        self.prefix = prefix
        self.definitions = {}  # symbol -> expression, in the order made
        self.depends = {}  # symbol -> the variables (p, pdot) it depends on
        self._named = {}  # expression -> symbol
        self._derivatives = {}  # (symbol, key) -> its derivative
        self._ops = {}  # symbol -> sympy.count_ops of its expression

    def _depends(self, symbols):
        out = set()
        for x in symbols:
            out |= self.depends.get(x, {x})
        return out

    def __call__(self, expr):
        """A symbol standing for expr (expr itself if it is a symbol, a number or c * symbol)."""
        expr = sp.sympify(expr)
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0].is_Number
                            and expr.args[1].is_Symbol):  # fmt: skip
            return expr
        if expr in self._named:
            return self._named[expr]
        s = sp.Symbol(f"_{self.prefix}{len(self.definitions)}")
        self.definitions[s] = expr
        self.depends[s] = frozenset(self._depends(expr.free_symbols))
        self._named[expr] = s
        return s

    def matrix(self, M):
        """Each entry of M named (`__call__`)."""
        return sp.Matrix(M.rows, M.cols, lambda i, j: self(M[i, j]))

    def diff(self, expr, x):
        """d(expr)/dx through the named symbols (class docstring)."""
        return self._directional(expr, {x: sp.S.One}, x)

    def rate(self, expr, direction):
        """The derivative of expr along ``direction`` ({variable: rate}): ``sum_x d(expr)/dx
        rate_x`` (with {p_k: pdot_k}, d(expr)/dp pdot at fixed pdot), each named symbol's
        derived once for all the variables."""
        return self._directional(expr, direction, ("rate", tuple(direction.items())))

    def _directional(self, expr, seeds, key):
        expr = sp.sympify(expr)
        if isinstance(expr, sp.MatrixBase):
            return expr.applyfunc(lambda e: self._directional(e, seeds, key))
        free = expr.free_symbols
        out = sp.S.Zero
        for s in free:
            if s in seeds:
                out += expr.diff(s) * seeds[s]
            elif s in self.definitions and not self.depends[s].isdisjoint(seeds):
                out += expr.diff(s) * self._derivative(s, seeds, key)
        return out

    def _derivative(self, s, seeds, key):
        memo = (s, key)
        if memo not in self._derivatives:
            self._derivatives[memo] = self(self._directional(self.definitions[s], seeds, key))
        return self._derivatives[memo]

    def used(self, exprs):
        """The definitions that exprs need, in order: [(symbol, expression)]."""
        need, stack = set(), [s for e in exprs for s in sp.sympify(e).free_symbols]
        while stack:
            s = stack.pop()
            if s in self.definitions and s not in need:
                need.add(s)
                stack.extend(self.definitions[s].free_symbols)
        return [(s, e) for s, e in self.definitions.items() if s in need]

    def operations(self, exprs):
        """`sympy.count_ops` of exprs and of the definitions they need (each counted once)."""
        total = 0
        for s, e in self.used(exprs):
            if s not in self._ops:
                self._ops[s] = int(sp.count_ops(e))
            total += self._ops[s]
        return total + int(sum(sp.count_ops(e) for e in exprs))

    def cse(self, expr):
        """A ``cse`` for `sympy.lambdify`: the definitions expr needs, then `sympy.cse`'s
        replacements of expr itself (its reduced form last)."""
        replacements, reduced = sp.cse(expr, list=False,
                                       symbols=sp.numbered_symbols(f"_{self.prefix}c"))  # fmt: skip
        exprs = [e for _, e in replacements] + list(sp.Matrix(reduced))
        return self.used(exprs) + list(replacements), reduced


@dataclass
class FullChain:
    """The whole chain's equations in the coordinates p (module docstring).

    Attributes
    ----------
    description : SpatialDescription
    coordinates, rates : tuple of Symbol
        p and pdot: ``x0 y0 z0 psi theta phi th1..thL`` and the elastic coordinates (named
        as `SpatialDescription.coordinate_names`), and the same with ``d`` appended.
    mass : callable
        ``mass(p, pdot=None)``: M_p (n, n), n = ``len(p)``.
    bias : callable
        ``bias(p, pdot)``: h_p (n,).
    rate_map : callable
        ``rate_map(p)``: B (nv, n) with ``nu = B pdot`` (nv = n: omega in base axes from the
        Euler rates, the other rows the identity).
    rate_map_bias : callable
        ``rate_map_bias(p, pdot)``: ``Bdot pdot`` (nv,).
    energy : callable
        ``energy(p, pdot)``: T.
    derivation_time : float
        Wall time [s] of the symbolic derivation (kinematics, T and Lagrange's equations).
    compile_time : float
        Wall time [s] of common subexpression elimination and `sympy.lambdify`.
    ops_M, ops_h : int
        ``sympy.count_ops`` of M_p's upper triangle and of h_p after `sympy.cse`.
    """

    description: object
    coordinates: tuple
    rates: tuple
    mass: object = field(repr=False)
    bias: object = field(repr=False)
    rate_map: object = field(repr=False)
    rate_map_bias: object = field(repr=False)
    energy: object = field(repr=False)
    derivation_time: float = 0.0
    compile_time: float = 0.0
    ops_M: int = 0
    ops_h: int = 0

    @property
    def n(self):
        return len(self.coordinates)

    def configuration(self, p):
        """q of p: the base's quaternion of its Euler angles, the rest copied, (n + 1,)."""
        p = np.asarray(p, dtype=np.float64)
        return np.concatenate([p[:3], euler_quaternion(*p[3:6]), p[6:]])

    def speeds(self, p, pdot):
        """nu = B(p) pdot, (n,)."""
        return self.rate_map(p) @ np.asarray(pdot, dtype=np.float64)


def _vee(W):
    """w of skew(w) = W: the mean of the two entries of each component."""
    return sp.Matrix([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


def _time_derivative(tape, X, p, pd):
    """dX/dt = sum_j dX/dp_j pdot_j of a matrix X(p), through the tape's symbols."""
    out = sp.zeros(*X.shape)
    for x, xd in zip(p, pd):
        out += tape.diff(X, x) * xd
    return out


def full_chain(description):
    """Derive the whole chain's M_p(p) and h_p(p, pdot) with SymPy (docs/spatial.md §4).

    Each body's rotation and origin follow the chain (docs/spatial.md §2): the child of
    body p has ``R_c = R_p E(gamma) R_j Rot(axis, th)`` and its origin at ``p_p + R_p s``,
    where for a rigid parent ``s`` is the joint's position and ``E = I``, and for a flexible
    parent ``s = [L, 0, 0] + sum_k tip_deflection_k eta_k`` and ``E = tip_rotation(gamma)``
    (`derive.spatial.tip_rotation`) with ``gamma = sum_k tip_rotation_k eta_k``; ``R_j`` is
    the joint frame's ``rpy`` and ``Rot`` is Rodrigues' formula with the numeric axis. The
    positions, rpy and axes are the description's; the tip values and the bodies' integrals
    are `SpatialModel`'s arrays. Velocities, energies and Lagrange's equations as the module
    docstring says, every derivative taken through a `Tape` (nothing simplified, nothing
    expanded); `sympy.lambdify` compiles the results, `Tape.cse` its ``cse``.

    Parameters
    ----------
    description : SpatialDescription
        A small chain: the cost grows quickly with the links and modes.

    Returns
    -------
    FullChain
        The lambdified M_p, h_p, B and Bdot pdot, and the derivation's wall time and
        operation counts.

    Notes
    -----
    The check of the recursion against it (docs/spatial.md §4): at any state,
    ``M_p = B^T M B`` and ``h_p = B^T (M Bdot pdot + h)`` with M and h the recursion's.
    """
    from spacerobot.model.spatial.model import SpatialModel

    t0 = time.perf_counter()
    d = description
    A = SpatialModel(d).arrays
    L = d.n_links
    names = d.coordinate_names()
    r = sp.symbols("x0 y0 z0")
    euler = sp.symbols("psi theta phi")
    th = sp.symbols(" ".join(names[7 : 7 + L]), seq=True)
    eta = sp.symbols(" ".join(names[7 + L :]), seq=True) if d.n_elastic else ()
    p = (*r, *euler, *th, *eta)
    pd = tuple(sp.Symbol(f"{x.name}d") for x in p)
    etad = pd[6 + L :]
    tape = Tape()

    # kinematics: each body's rotation (body axes to inertial) and origin (inertial)
    psi, theta, phi = euler
    R0 = elementary_rotation(2, psi) * elementary_rotation(1, theta) * elementary_rotation(0, phi)
    R = [tape.matrix(R0)]
    pos = [sp.Matrix(r)]
    for i, lk in enumerate(d.links, start=1):
        parent = d.links[i - 2] if i > 1 else None
        if parent is not None and parent.flexible:
            k0, n = int(A.start[i - 1]), int(A.count[i - 1])
            s = sp.Matrix([_number(parent.length), 0, 0])
            gamma = sp.zeros(3, 1)
            for k in range(n):
                s += _numbers(A.tip_deflection[k0 + k]) * eta[k0 + k]
                gamma += _numbers(A.tip_rotation[k0 + k]) * eta[k0 + k]
            E = tape.matrix(tip_rotation(tape.matrix(gamma)))
        else:
            if lk.joint.position is not None:
                s = _numbers(lk.joint.position)
            elif parent is not None:
                s = sp.Matrix([_number(parent.length), 0, 0])
            else:
                s = sp.zeros(3, 1)
            E = sp.eye(3)
        Rj = tape.matrix(_rpy(lk.joint.rpy) * tape.matrix(_rodrigues(lk.joint.axis, th[i - 1])))
        R.append(tape.matrix(tape.matrix(R[i - 1] * E) * Rj))
        pos.append(tape.matrix(pos[i - 1] + R[i - 1] * tape.matrix(s)))

    # each body's velocities in its axes and its kinetic energy
    T = sp.S.Zero
    for b in range(L + 1):
        v = tape.matrix(R[b].T * tape.matrix(_time_derivative(tape, pos[b], p, pd)))
        Rd = tape.matrix(_time_derivative(tape, R[b], p, pd))
        w = tape.matrix(_vee(R[b].T * Rd))
        rig = [_number(x) for x in A.rigid[b]]
        m, S = rig[0], sp.Matrix(rig[1:4])
        Jxx, Jyy, Jzz, Jxy, Jxz, Jyz = rig[4:]
        J = sp.Matrix([[Jxx, Jxy, Jxz], [Jxy, Jyy, Jyz], [Jxz, Jyz, Jzz]])
        Tb = rigid_energy(v, w, m, S, J)
        k0, n = int(A.start[b]), int(A.count[b])
        for k in range(n):
            mk, sk, jk = (_number(x) for x in A.mode[k0 + k, :3])
            e = _numbers(A.mode[k0 + k, 3:])
            Tb += mode_energy(v, w, eta[k0 + k], etad[k0 + k], mk, sk, jk, e)
        for k in range(n):
            for l in range(n):  # noqa: E741
                mu, jj = _number(A.mu[k0 + k, k0 + l]), _number(A.jj[k0 + k, k0 + l])
                if mu == 0 and jj == 0:
                    continue
                Tb += pair_energy(w, eta[k0 + k], eta[k0 + l], etad[k0 + k], etad[k0 + l], mu,
                                  jj, _numbers(A.mode[k0 + k, 3:]),
                                  _numbers(A.mode[k0 + l, 3:]))  # fmt: skip
        T += tape(Tb)
    T = tape(T)

    # Lagrange's equations: M_p = d^2 T / dpdot^2, h_p = (d/dp dT/dpdot) pdot - dT/dp
    nq = len(p)
    dT = [tape(tape.diff(T, x)) for x in pd]
    upper = sp.Matrix([tape.diff(dT[i], pd[j]) for i in range(nq) for j in range(i, nq)])
    along = dict(zip(p, pd))
    hp = sp.Matrix([tape.rate(dT[i], along) - tape.diff(T, p[i]) for i in range(nq)])

    # nu = B(p) pdot: omega (base axes) = vee(R0^T dR0/dt); and Bdot pdot
    w0 = _vee(R0.T * sum((R0.diff(x) * xd for x, xd in zip(euler, pd[3:6])), sp.zeros(3, 3)))
    B = sp.eye(nq)
    B[3:6, :] = w0.jacobian(pd)
    Bd = sum((B.diff(x) * xd for x, xd in zip(euler, pd[3:6])), sp.zeros(nq, nq)) * sp.Matrix(pd)
    t1 = time.perf_counter()

    args = [p, pd]
    upper_cse, upper_cse_reduced = sp.cse(upper, list=False)
    h_cse, h_cse_reduced = sp.cse(hp, list=False)
    ops_M = tape.operations([*(e for _, e in upper_cse), *upper_cse_reduced])
    ops_h = tape.operations([*(e for _, e in h_cse), *h_cse_reduced])
    every = sp.Matrix.vstack(upper, hp, sp.Matrix([T]))
    every_f = sp.lambdify(args, every, modules="numpy", cse=tape.cse)
    B_f = sp.lambdify([p], B, modules="numpy", cse=True)
    Bd_f = sp.lambdify(args, Bd, modules="numpy", cse=True)
    iu = np.triu_indices(nq)
    nu_ = len(iu[0])
    zero = np.zeros(nq)

    def vector(x):
        return np.asarray(x, dtype=np.float64).ravel()

    def mass(p, pdot=None):
        """M_p(p), (n, n) (it does not depend on pdot)."""
        M = np.zeros((nq, nq))
        M[iu] = vector(every_f(vector(p), zero if pdot is None else vector(pdot)))[:nu_]
        return M + np.triu(M, 1).T

    def bias(p, pdot):
        """h_p(p, pdot), (n,)."""
        return vector(every_f(vector(p), vector(pdot)))[nu_ : nu_ + nq]

    def rate_map(p):
        """B(p), (n, n): nu = B pdot."""
        return np.asarray(B_f(vector(p)), dtype=np.float64)

    def rate_map_bias(p, pdot):
        """Bdot(p, pdot) pdot, (n,)."""
        return vector(Bd_f(vector(p), vector(pdot)))

    def energy(p, pdot):
        """T(p, pdot)."""
        return float(vector(every_f(vector(p), vector(pdot)))[-1])

    t2 = time.perf_counter()
    return FullChain(
        description=d,
        coordinates=p,
        rates=pd,
        mass=mass,
        bias=bias,
        rate_map=rate_map,
        rate_map_bias=rate_map_bias,
        energy=energy,
        derivation_time=t1 - t0,
        compile_time=t2 - t1,
        ops_M=ops_M,
        ops_h=ops_h,
    )


# ------------------------------------------------------------------ its cost


def _growth_chain(rng, flexible, shoulder=False):
    """A base, [a rigid shoulder,] flexible links of (n_y, n_z, n_t) modes, a rigid hand, with
    random joint axes and frames (the chains of docs/spatial.md §4's table)."""
    from spacerobot.model.spatial.description import (
        Bending,
        Joint,
        SpatialBase,
        SpatialDescription,
        SpatialLink,
        Torsion,
    )

    def joint(after_flexible):
        axis = rng.normal(size=3)
        position = None if after_flexible else tuple(rng.normal(size=3))
        return Joint(tuple(axis / np.linalg.norm(axis)), position, tuple(rng.uniform(-3, 3, 3)))

    links = []
    if shoulder:
        links.append(SpatialLink(False, 3.0, 1.0, joint(False), centre=(0.4, 0.1, -0.1),
                                 inertia=(0.3, 0.4, 0.5), name="shoulder"))  # fmt: skip
    for k, (ny, nz, nt) in enumerate(flexible):
        links.append(SpatialLink(
            True, 20.0 - 5 * k, 5.0 - k, joint(k > 0),
            bending_y=Bending(EI=3e3, modes=ny) if ny else None,
            bending_z=Bending(EI=5e3, modes=nz) if nz else None,
            torsion=Torsion(GJ=2e3, inertia=0.3, modes=nt) if nt else None, name=f"boom {k + 1}",
        ))  # fmt: skip
    links.append(SpatialLink(False, 4.0, 1.0, joint(True), centre=(0.5, 0.0, 0.1),
                             inertia=(0.4, 0.5, 0.6), name="hand"))  # fmt: skip
    base = SpatialBase(mass=40.0, centre=(0.1, -0.1, 0.05), inertia=(20.0, 25.0, 30.0))
    return SpatialDescription(base=base, links=tuple(links), name="growth")


GROWTH = {
    "S-F1.1.1-R": ([(1, 1, 1)], False),
    "S-R-F1.1.1-R": ([(1, 1, 1)], True),
    "S-F2.2.1-R": ([(2, 2, 1)], False),
    "S-F3.3.1-R": ([(3, 3, 1)], False),
    "S-F1.1.1-F1.1.1-R": ([(1, 1, 1), (1, 1, 1)], False),
}


def main(argv=None):
    """``python -m derive.spatial.full [KEY ...] [--robot NAME]``: derive whole chains, print
    the time, the size and the agreement with the recursion (docs/spatial.md §4)."""
    import argparse

    from spacerobot.model.robot import Robot
    from spacerobot.model.spatial.description import load_spatial

    ap = argparse.ArgumentParser(prog="python -m derive.spatial.full", description=main.__doc__)
    ap.add_argument("keys", nargs="*", default=list(GROWTH), help=f"of {', '.join(GROWTH)}")
    ap.add_argument("--robot", action="append", default=[], help="a shipped spatial robot too")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(7)
    todo = [(k, _growth_chain(rng, *GROWTH[k])) for k in args.keys]
    todo += [(name, load_spatial(name)) for name in args.robot]
    for label, d in todo:
        fc = full_chain(d)
        robot = Robot(description=d)
        eM = eh = 0.0
        for _ in range(3):
            p = np.concatenate([rng.normal(size=3), rng.uniform(-1.2, 1.2, 3),
                                rng.uniform(-np.pi, np.pi, d.n_links),
                                rng.normal(size=d.n_elastic) * 0.05])  # fmt: skip
            pd = rng.normal(size=fc.n)
            q, B = fc.configuration(p), fc.rate_map(p)
            nu = B @ pd
            M, h = robot.mass_matrix(q), robot.velocity_term(q, nu)
            Mp, hp = fc.mass(p), fc.bias(p, pd)
            eM = max(eM, np.abs(B.T @ M @ B - Mp).max() / np.abs(Mp).max())
            eh = max(eh, np.abs(B.T @ (M @ fc.rate_map_bias(p, pd) + h) - hp).max()
                     / np.abs(hp).max())  # fmt: skip
        print(f"{label:22s} {d.key:26s} n = {fc.n:2d}  derivation {fc.derivation_time:7.1f} s  "
              f"cse + lambdify {fc.compile_time:6.1f} s  ops M {fc.ops_M:7d}  ops h "
              f"{fc.ops_h:7d}  vs the recursion: M {eM:.1e}, h {eh:.1e}", flush=True)  # fmt: skip
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
