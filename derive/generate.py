"""Build every kernel for N modes and write the ``generated/`` package.

``generate(out_dir, modes)`` is what ``make derive`` and the freshness test
both call. Layout::

    generated/__init__.py        registry: SHIPPED_MODES, load(n_modes)
    generated/n{N}/__init__.py   constants order, sizes
    generated/n{N}/dynamics.py   M, h = C qd, C, K, G
    generated/n{N}/kinematics.py output, Jacobians, Chapter 3 output
    generated/n{N}/perturbation.py   M0, C0, M1, C1, K1, d
    generated/n{N}/partition.py      M_r, C_r, M_e, C_e, K_e, M_re, M_er, C_re, K_re, C_er, d_e
"""

from __future__ import annotations

import hashlib
import shutil
import sys
from pathlib import Path

import sympy as sp

from . import kinematics as kin
from .emit import Kernel, Output, emit_module
from .lagrange import Lagrange
from .splits import Splits
from .symbols import Symbols

COMMAND = "make derive  (python -m derive --out generated)"
DEFAULT_MODES = (1, 2, 3, 4, 5, 6, 7, 8)


class Model:
    """The symbolic model of N modes and every kernel of it.

    Parameters
    ----------
    n_modes : int
    """

    def __init__(self, n_modes):
        self.s = s = Symbols(n_modes)
        self.lagrange = Lagrange(s)
        self.splits = Splits(self.lagrange)
        self.p = s.constants()

    # argument lists
    def _args(self, *names):
        s = self.s
        table = {
            "q": list(s.q),
            "qd": list(s.qd),
            "p": self.p,
            "qr": list(s.q[:6]),
            "qdr": list(s.qd[:6]),
            "qddr": list(s.qdd[:6]),
            "u": list(s.u),
            "ud": list(s.ud),
            "qp": [s.q[k] for k in (0, 1, 3, 4, 5)],
            "vp": [s.qd[k] for k in (0, 1, 3, 4, 5)],
        }
        return [(k, table[k]) for k in names]

    def dynamics(self):
        lag = self.lagrange
        return [
            Kernel(
                "mass_matrix",
                "Mass matrix M(q) of Eq. (2.12) (Appendix A, Eq. A.1).",
                self._args("q", "p"),
                [Output("M", lag.mass_matrix, symmetric=True)],
            ),
            Kernel(
                "velocity_term",
                "Velocity term h(q, qd) = C(q, qd) qd of Eq. (2.19).",
                self._args("q", "qd", "p"),
                [Output("h", lag.velocity_term)],
            ),
            Kernel(
                "coriolis_matrix",
                "C(q, qd) of Eq. (2.19) in Christoffel form (Mdot - 2C skew).",
                self._args("q", "qd", "p"),
                [Output("C", lag.coriolis_matrix)],
            ),
            Kernel(
                "stiffness_matrix",
                "K = block-diag(0, K1, K2) of Eqs. (2.14), (2.15).",
                self._args("p"),
                [Output("K", lag.stiffness_matrix, symmetric=True)],
            ),
            Kernel(
                "input_matrix",
                "G of Eq. (2.17), Q = G F, from the virtual work (2.16).",
                self._args("p"),
                [Output("G", lag.input_matrix)],
            ),
        ]

    def kinematics(self):
        s, k = self.s, self.lagrange.kinematics
        th3 = s.rigid[5]
        y_full = sp.Matrix([k.tip[0], k.tip[1], th3])
        joints = sp.Matrix(
            [
                [k.root1[0], k.root1[1]],
                [k.root2[0], k.root2[1]],
                [k.root3[0], k.root3[1]],
                [k.tip[0], k.tip[1]],
            ]
        )
        y, coords, rates = kin.tracking_output(s)
        J, Jdv = kin.jacobian_and_bias(y, coords, rates)
        yp, cp, rp = kin.planning_output(s)
        Jp, Jpdv = kin.jacobian_and_bias(yp, cp, rp)
        return [
            Kernel(
                "end_effector",
                "Output [x_e, y_e, th3] of Eq. (4.12) as a function of q.",
                self._args("q", "p"),
                [Output("y", y_full)],
            ),
            Kernel(
                "jacobian",
                "d[x_e, y_e, th3]/dq, (3, n).",
                self._args("q", "p"),
                [Output("J", y_full.jacobian(s.q))],
            ),
            Kernel(
                "joint_positions",
                "Joint 1, 2, 3 and the output point in inertial axes (Sec. 2.1).",
                self._args("q", "p"),
                [Output("P", joints)],
            ),
            Kernel(
                "tracking_kinematics",
                "Output (4.12), J_r, J_u (4.14) and Jdot qd (4.16) in [q_r; u12; u23].",
                self._args("qr", "qdr", "u", "ud", "p"),
                [
                    Output("y", y),
                    Output("J_r", J[:, :6]),
                    Output("J_u", J[:, 6:]),
                    Output("Jdot_qd", Jdv),
                ],
            ),
            Kernel(
                "planning_kinematics",
                "Chapter 3 output [x_e, y_e, cos th3] (3.40), its Jacobian (3.42) and Jdot v "
                "(th0 = 0).",
                self._args("qp", "vp", "p"),
                [Output("y", yp), Output("J", Jp), Output("Jdot_v", Jpdv)],
            ),
        ]

    def perturbation(self):
        sp_ = self.splits
        return [
            Kernel(
                "perturbation_mass",
                "M0 (Eq. B.1) and M1 = M(q0) (Eq. B.3).",
                self._args("qr", "p"),
                [Output("M0", sp_.M0, symmetric=True), Output("M1", sp_.M1, symmetric=True)],
            ),
            Kernel(
                "perturbation_damping",
                "C0 (Eq. B.2) and C1 = df/dqd (Eq. B.4) at the zero-order motion.",
                self._args("qr", "qdr", "p"),
                [Output("C0", sp_.C0), Output("C1", sp_.C1)],
            ),
            Kernel(
                "perturbation_stiffness",
                "K1 = df/dq at the zero-order motion (Eq. B.5).",
                self._args("qr", "qdr", "qddr", "p"),
                [Output("K1", sp_.K1)],
            ),
            Kernel(
                "disturbance",
                "Persistent disturbance d of Eq. (2.23) (Eq. B.6).",
                self._args("qr", "qdr", "qddr", "p"),
                [Output("d", sp_.d)],
            ),
        ]

    def partition(self):
        sp_ = self.splits
        return [
            Kernel(
                "partition_rigid",
                "M_r, C_r of Eq. (2.26) (Eqs. C.1, C.2).",
                self._args("qr", "qdr", "p"),
                [Output("M_r", sp_.M_r, symmetric=True), Output("C_r", sp_.C_r)],
            ),
            Kernel(
                "partition_coupling",
                "M_re, M_er, C_re, K_re (d_r of Eq. C.3) and C_er (Eq. C.15).",
                self._args("qr", "qdr", "qddr", "p"),
                [
                    Output("M_re", sp_.M_re),
                    Output("M_er", sp_.M_er),
                    Output("C_re", sp_.C_re),
                    Output("K_re", sp_.K_re),
                    Output("C_er", sp_.C_er),
                ],
            ),
            Kernel(
                "partition_elastic",
                "M_e, C_e, K_e of Eq. (2.27) (Eqs. C.8-C.13).",
                self._args("qr", "qdr", "qddr", "p"),
                [
                    Output("M_e", sp_.M_e, symmetric=True),
                    Output("C_e", sp_.C_e),
                    Output("K_e", sp_.K_e),
                ],
            ),
            Kernel(
                "elastic_disturbance",
                "d_e = M_er qdd_r + C_er qd_r of Eq. (2.27) (Eq. C.14).",
                self._args("qr", "qdr", "qddr", "p"),
                [Output("d_e", sp_.d_e)],
            ),
        ]

    def modules(self):
        """{module name: (title, kernels)}."""
        return {
            "dynamics": ("Equations of motion, Eq. (2.19): M, C qd, C, K, G.", self.dynamics()),
            "kinematics": (
                "Outputs and Jacobians, Eqs. (3.40)-(3.42), (4.12)-(4.16).",
                self.kinematics(),
            ),
            "perturbation": (
                "Perturbation split, Eqs. (2.22)-(2.23), Appendix B.",
                self.perturbation(),
            ),
            "partition": ("Direct partitioning, Eqs. (2.26)-(2.27), Appendix C.", self.partition()),
        }


def source_hash():
    """A hash of the derivation's sources (derive/*.py) and the SymPy version.

    Every banner records it, so that a fast test can tell that generated/ was
    produced by the derivation as it is now, for every shipped N, without
    deriving again.
    """
    digest = hashlib.sha256(sp.__version__.encode())
    for f in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


def banner(n_modes):
    return (
        f"Generated by `{COMMAND}` with SymPy {sp.__version__}, N = {n_modes} modes per arm,\n"
        f"from derive/ sources {source_hash()}.\n"
        "Do not edit: change derive/ and run `make derive`, then commit."
    )


def _package_init(model: Model, kernels_by_module):
    s = model.s
    lines = [
        f'"""Kernels for N = {s.n_modes} modes per arm.',
        "",
        banner(s.n_modes),
        "",
        "q = [" + ", ".join(v.name for v in s.q) + "]",
        '"""',
    ]
    for mod, kernels in kernels_by_module.items():
        names = ", ".join(k.name for k in kernels)
        lines.append(f"from .{mod} import {names}  # noqa: F401")
    lines += [
        "",
        f"N_MODES = {s.n_modes}",
        f"N_COORDINATES = {s.n}",
        f"COORDINATES = {tuple(v.name for v in s.q)!r}",
        "#: Order of the constant vector p every kernel takes.",
        f"CONSTANTS = {tuple(v.name for v in model.p)!r}",
        "#: Operation count of each kernel after common subexpression elimination.",
        "OPERATIONS = {",
    ]
    for kernels in kernels_by_module.values():
        lines += [f"    {k.name!r}: {k.ops}," for k in kernels]
    lines += ["}", ""]
    return "\n".join(lines)


def _registry(modes):
    return "\n".join(
        [
            '"""Generated Numba kernels, one subpackage per number of modes.',
            "",
            f"Generated by `{COMMAND}` with SymPy {sp.__version__},",
            f"from derive/ sources {source_hash()}.",
            "Do not edit: change derive/ and run `make derive`, then commit.",
            '"""',
            "import importlib",
            "",
            f"SHIPPED_MODES = {tuple(sorted(modes))!r}",
            "",
            "",
            "def load(n_modes):",
            '    """The kernel module for N = n_modes (one of SHIPPED_MODES)."""',
            "    if n_modes not in SHIPPED_MODES:",
            '        raise ValueError(f"n_modes = {n_modes!r}: expected one of the shipped "',
            '                         f"{SHIPPED_MODES}")',
            '    return importlib.import_module(f"{__name__}.n{n_modes}")',
            "",
        ]
    )


def generate_modes(out_dir, n_modes, log=print):
    """Write ``out_dir/n{N}/`` for one N."""
    model = Model(n_modes)
    pkg = Path(out_dir) / f"n{n_modes}"
    if pkg.exists():
        shutil.rmtree(pkg)
    pkg.mkdir(parents=True)
    by_module = {}
    for mod, (title, kernels) in model.modules().items():
        text = emit_module(title, banner(n_modes), kernels)
        (pkg / f"{mod}.py").write_text(text)
        by_module[mod] = kernels
        log(f"  n{n_modes}/{mod}.py: " + ", ".join(f"{k.name} {k.ops} ops" for k in kernels))
    (pkg / "__init__.py").write_text(_package_init(model, by_module))


def generate(out_dir, modes=DEFAULT_MODES, log=print):
    """Regenerate the ``generated/`` package in ``out_dir`` for the given N."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for n in modes:
        generate_modes(out, n, log)
    shipped = sorted({int(p.name[1:]) for p in out.glob("n[0-9]*") if p.is_dir()} | set(modes))
    (out / "__init__.py").write_text(_registry(shipped))


def main(argv=None):
    import argparse
    import time

    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--modes",
        type=int,
        nargs="+",
        default=list(DEFAULT_MODES),
        help="numbers of modes per arm to generate (1..8)",
    )
    ap.add_argument("--out", default="generated", help="output folder (default generated/)")
    args = ap.parse_args(argv)
    bad = [n for n in args.modes if not 1 <= n <= 8]
    if bad:
        ap.error(f"--modes {bad}: expected integers in 1..8")
    t = time.perf_counter()
    generate(args.out, args.modes)
    print(f"derived N = {args.modes} into {args.out}/ in {time.perf_counter() - t:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
