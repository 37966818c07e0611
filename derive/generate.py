"""Build every kernel for N modes and write the ``generated/`` package.

``generate(out_dir, modes, stiffened)`` is what ``make derive`` and the freshness test
both call. Layout::

    generated/__init__.py        registry: SHIPPED_MODES, STIFFENED_MODES, load(n_modes), DIGESTS
    generated/n{N}/__init__.py   constants order, sizes
    generated/n{N}/dynamics.py   M, h = C qd, C, K, G
    generated/n{N}/kinematics.py output, Jacobians, Chapter 3 output
    generated/n{N}/perturbation.py   M0, C0, M1, C1, K1, d
    generated/n{N}/partition.py      M_r, C_r, M_e, C_e, K_e, M_re, M_er, C_re, K_re, C_er, d_e
    generated/s{N}/...           the same four modules with the stiffening on (docs/model.md
                                 §11), for N in STIFFENED_MODES

A chain built on first use (``spacerobot.model.build``) derives its `first_modules` at once
and the others when one of their kernels is first used (``extend_chain``): a stiffened
chain's perturbation split and partitions (a stiffened chain is mostly a simulated plant,
which reads its dynamics alone).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

import sympy as sp

from spacerobot.model.chain import KERNEL_MODULES, Chain, first_modules
from spacerobot.model.derivation import derivation_hash
from spacerobot.model.shortening import link_layout

from . import kinematics as kin
from .emit import Kernel, Output, emit_module
from .lagrange import Lagrange
from .splits import Splits
from .symbols import Symbols

COMMAND = "make derive  (python -m derive --out generated)"
ROBOT_COMMAND = "python -m derive --robot FILE --out DIR"
DEFAULT_MODES = (1, 2, 3, 4, 5, 6, 7, 8)
#: N of the stiffened dissertation robot whose kernels ship too (generated/s{N}): the
#: stiffening study's two robots (``python -m spacerobot stiffening``), N = 5 the default
#: plant of every Chapter 4 scenario with ``plant.stiffening = true``.
DEFAULT_STIFFENED = (3, 5)
MODULES = KERNEL_MODULES


class SymbolicModel:
    """The symbolic model of one chain and every kernel of it.

    Parameters
    ----------
    chain : Chain or int
        The structure (`spacerobot.model.chain`); an int N is the dissertation's robot
        with N modes per arm.
    """

    def __init__(self, chain):
        self.s = s = Symbols(chain)
        self.chain = s.chain
        # the stiffening's cubic and quartic inertia terms: loops, not symbols (_shortening)
        self.lagrange = Lagrange(s, quartic=False)
        self.splits = Splits(self.lagrange)
        self.p = s.constants()

    # argument lists
    def _args(self, *names):
        s = self.s
        nr = s.n_rigid
        plan = kin.planning_coordinates(s)
        table = {
            "q": list(s.q),
            "qd": list(s.qd),
            "p": self.p,
            "qr": list(s.q[:nr]),
            "qdr": list(s.qd[:nr]),
            "qddr": list(s.qdd[:nr]),
            "u": list(s.u),
            "ud": list(s.ud),
            "qp": [s.q[k] for k in plan],
            "vp": [s.qd[k] for k in plan],
        }
        return [(k, table[k]) for k in names]

    def _shortening(self, function, args):
        """The epilogue adding the stiffening's cubic and quartic inertia terms of every
        flexible link by `function` of ``spacerobot.model.shortening`` (none without it)."""
        s = self.s
        if not s.chain.stiffening:
            return ((), ())
        names = [x.name for x in self.p]
        calls = []
        for i, (th, at, n, p_at, q_at) in zip(s.arms, link_layout(s.chain, names)):
            # the layout spacerobot.model.shortening reads: P_k upper triangles, then Q's
            P = s.arms[i].shortening_deflection
            assert self.p[p_at : p_at + n * n * (n + 1) // 2] == [
                Pk[k, j] for Pk in P for k in range(n) for j in range(k, n)
            ]
            assert self.p[q_at] == s.arms[i].shortening_square[0, 0]
            assert at == s.slices[i].start
            calls.append(f"{function}({args}, {th}, {at}, {n}, {p_at}, {q_at})")
        return ((function,), ("# terms added by loops over their integrals", *calls))

    def _velocity_term(self):
        """h = C qd: written out, or with the stiffening as the product of the Coriolis
        matrix and qd (its h costs as much as C to derive, compile and evaluate, so one
        of the two is derived)."""
        doc = "Velocity term h(q, qd) = C(q, qd) qd of Eq. (2.19)."
        args = self._args("q", "qd", "p")
        if not self.s.chain.stiffening:
            return Kernel("velocity_term", doc, args, [Output("h", self.lagrange.velocity_term)])
        n = self.s.n
        product = (
            "# h = C qd",
            f"C = np.empty(({n}, {n}))",
            "coriolis_matrix(q, qd, p, C)",
            "add_product(C, qd, h)",
        )
        return Kernel(
            "velocity_term",
            doc[:-1] + ", by the Coriolis matrix.",
            args,
            [Output("h", sp.zeros(n, 1))],
            (("add_product",), product),
        )

    def dynamics(self):
        lag = self.lagrange
        return [
            Kernel(
                "mass_matrix",
                "Mass matrix M(q) of Eq. (2.12) (Appendix A, Eq. A.1).",
                self._args("q", "p"),
                [Output("M", lag.mass_matrix, symmetric=True)],
                self._shortening("add_mass_matrix", "q, p, M"),
            ),
            self._velocity_term(),
            Kernel(
                "coriolis_matrix",
                "C(q, qd) of Eq. (2.19) in Christoffel form (Mdot - 2C skew).",
                self._args("q", "qd", "p"),
                [Output("C", lag.coriolis_matrix)],
                self._shortening("add_coriolis_matrix", "q, qd, p, C"),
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
        nr = s.n_rigid
        y_full = sp.Matrix([k.tip[0], k.tip[1], s.rigid[-1]])
        joints = sp.Matrix([[p[0], p[1]] for p in k.roots + [k.tip]])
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
                self._joints_doc(),
                self._args("q", "p"),
                [Output("P", joints)],
            ),
            Kernel(
                "tracking_kinematics",
                "Output (4.12), J_r, J_u (4.14) and Jdot qd (4.16) in "
                f"[{'; '.join(['q_r'] + [u.name for u in s.u])}].",
                self._args("qr", "qdr", "u", "ud", "p"),
                [
                    Output("y", y),
                    Output("J_r", J[:, :nr]),
                    Output("J_u", J[:, nr:]),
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

    def _joints_doc(self):
        joints = ", ".join(str(i) for i in range(1, self.chain.n_links + 1))
        return f"Joint {joints} and the output point in inertial axes (Sec. 2.1)."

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

    #: Each module's title.
    TITLES = {
        "dynamics": "Equations of motion, Eq. (2.19): M, C qd, C, K, G.",
        "kinematics": "Outputs and Jacobians, Eqs. (3.40)-(3.42), (4.12)-(4.16).",
        "perturbation": "Perturbation split, Eqs. (2.22)-(2.23), Appendix B.",
        "partition": "Direct partitioning, Eqs. (2.26)-(2.27), Appendix C.",
    }

    def modules(self, names=MODULES):
        """{module name: (title, kernels)} of the modules `names` (by default all)."""
        return {name: (self.TITLES[name], getattr(self, name)()) for name in names}


def source_hash():
    """A hash of the derivation's sources (derive/*.py and the chain it reads) and the SymPy
    version (``spacerobot.model.derivation.derivation_hash``).

    Every banner records it, so that a fast test can tell that generated/ was
    produced by the derivation as it is now, for every shipped N, without
    deriving again.
    """
    return derivation_hash()


def package_name(n_modes, stiffening=False):
    """The subpackage of generated/ for the dissertation's robot with N modes per arm:
    ``n{N}``, ``s{N}`` with the stiffening."""
    return f"{'s' if stiffening else 'n'}{n_modes}"


def banner(chain, shipped=None):
    """The banner of every generated file: command, SymPy version, source hash.

    `shipped` (by default: the dissertation's linear robot) names `make derive` as the
    command and N, else ``--robot`` and the chain's key."""
    chain = chain if isinstance(chain, Chain) else Chain.dissertation(chain)
    if shipped is None:
        shipped = not chain.stiffening and chain.dissertation_modes() is not None
    N = chain.dissertation_modes() if shipped else None
    if N is not None:
        stiff = ", stiffened" if chain.stiffening else ""
        what = f"`{COMMAND}` with SymPy {sp.__version__}, N = {N} modes per arm{stiff}"
    else:
        what = f"`{ROBOT_COMMAND}` with SymPy {sp.__version__}, chain {chain.key}"
    return (
        f"Generated by {what},\n"
        f"from derive/ sources {source_hash()}.\n"
        "Do not edit: change derive/ and run `make derive`, then commit."
    )


def _package_init(model: SymbolicModel, kernels_by_module, later=(), shipped=None):
    s, chain = model.s, model.chain
    N = None if chain.stiffening else chain.dissertation_modes()
    if N is not None:
        title = f"N = {N} modes per arm"
    elif shipped:
        title = f"N = {chain.dissertation_modes()} modes per arm, stiffened (the chain {chain.key})"
    else:
        title = f"the chain {chain.key}"
    lines = [
        f'"""Kernels for {title}.',
        "",
        banner(chain, shipped),
        "",
        "q = [" + ", ".join(v.name for v in s.q) + "]",
        '"""',
    ]
    for mod, kernels in kernels_by_module.items():
        names = ", ".join(k.name for k in kernels)
        lines.append(f"from .{mod} import {names}  # noqa: F401")
    lines += [
        "",
        f"N_MODES = {N}",
        f"N_COORDINATES = {s.n}",
        f"COORDINATES = {tuple(v.name for v in s.q)!r}",
        "#: The structure (spacerobot.model.chain.Chain.key): R rigid, F<N> flexible with N modes.",
        f"CHAIN = {chain.key!r}",
        "#: Order of the constant vector p every kernel takes.",
        f"CONSTANTS = {tuple(v.name for v in model.p)!r}",
        "#: Operation count of each kernel after common subexpression elimination.",
        "OPERATIONS = {",
    ]
    for kernels in kernels_by_module.values():
        lines += [f"    {k.name!r}: {k.ops}," for k in kernels]
    lines += ["}", ""]
    if later:
        lines += [
            "#: The kernels of the modules derived when first used (spacerobot.model.build).",
            "LATER_KERNELS = {",
            *(f"    {name!r}: {mod!r}," for mod, names in later.items() for name in names),
            "}",
            "",
        ]
    return "\n".join(lines)


def file_digests(out_dir, modes, stiffened=()):
    """{``"n{N}/{module}.py"``: the SHA-256 of its text, 16 hex digits} of every kernel file of
    the packages ``out_dir/n{N}`` for N in `modes` (and ``out_dir/s{N}`` for N in
    `stiffened`).

    The registry records them (``DIGESTS``), so that a fast test tells a kernel file edited
    by hand from the one the derivation wrote, at every shipped N, without deriving again.
    The text is read with universal newlines: a checkout's line endings do not count.
    """
    out = Path(out_dir)
    packages = [package_name(n) for n in sorted(modes)]
    packages += [package_name(n, True) for n in sorted(stiffened)]
    return {
        f"{pkg}/{f.name}": hashlib.sha256(f.read_text().encode()).hexdigest()[:16]
        for pkg in packages
        for f in sorted((out / pkg).glob("*.py"))
    }


def _registry(modes, digests, stiffened=()):
    return "\n".join(
        [
            '"""Generated Numba kernels, one subpackage per number of modes (n{N}; s{N} with',
            "the stiffening, docs/model.md §11).",
            "",
            f"Generated by `{COMMAND}` with SymPy {sp.__version__},",
            f"from derive/ sources {source_hash()}.",
            "Do not edit: change derive/ and run `make derive`, then commit.",
            '"""',
            "import importlib",
            "",
            f"SHIPPED_MODES = {tuple(sorted(modes))!r}",
            "#: N of the stiffened robot's kernels (docs/model.md §11), in s{N}/.",
            f"STIFFENED_MODES = {tuple(sorted(stiffened))!r}",
            "",
            "",
            "def load(n_modes, stiffening=False):",
            '    """The kernel module for N = n_modes (one of SHIPPED_MODES; with `stiffening`,',
            '    one of STIFFENED_MODES)."""',
            "    shipped = STIFFENED_MODES if stiffening else SHIPPED_MODES",
            "    if n_modes not in shipped:",
            '        what = " with the stiffening" if stiffening else ""',
            '        raise ValueError(f"n_modes = {n_modes!r}{what}: expected one of the shipped "',
            '                         f"{shipped}")',
            '    prefix = "s" if stiffening else "n"',
            '    return importlib.import_module(f"{__name__}.{prefix}{n_modes}")',
            "",
            "",
            "#: The SHA-256 of each kernel file's text (16 hex digits), as the derivation wrote it",
            "#: (derive.generate.file_digests).",
            "DIGESTS = {",
            *(f"    {name!r}: {value!r}," for name, value in digests.items()),
            "}",
            "",
        ]
    )


def _log_module(log, pkg, mod, kernels):
    log(f"  {pkg.name}/{mod}.py: " + ", ".join(f"{k.name} {k.ops} ops" for k in kernels))


def generate_chain(pkg, chain, log=print, later=False, shipped=None):
    """Write the kernel package of one chain into the folder ``pkg``.

    The files are written into a temporary sibling folder that then replaces
    ``pkg``, so an interrupted derivation never leaves a half-written package.
    With ``later``, only the chain's `first_modules` are derived; the package's
    ``LATER_KERNELS`` names the kernels of the others, which `extend_chain` adds.
    `shipped`: the banners of generated/ (see `banner`).
    """
    model = SymbolicModel(chain)
    pkg = Path(pkg)
    pkg.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{pkg.name}-", dir=pkg.parent))
    try:
        by_module = {}
        names = first_modules(model.chain) if later else MODULES
        for mod, (title, kernels) in model.modules(names).items():
            text = emit_module(title, banner(model.chain, shipped), kernels)
            (tmp / f"{mod}.py").write_text(text)
            by_module[mod] = kernels
            _log_module(log, pkg, mod, kernels)
        deferred = {m: _KERNEL_NAMES[m] for m in MODULES if m not in names}
        (tmp / "__init__.py").write_text(_package_init(model, by_module, deferred, shipped))
        if pkg.exists():
            shutil.rmtree(pkg)
        os.replace(tmp, pkg)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return model


#: The kernels of the modules a first use may leave for later, as `SymbolicModel` names
#: them (checked by tests).
_KERNEL_NAMES = {
    "perturbation": ("perturbation_mass", "perturbation_damping", "perturbation_stiffness",
                     "disturbance"),
    "partition": ("partition_rigid", "partition_coupling", "partition_elastic",
                  "elastic_disturbance"),
}  # fmt: skip


def extend_chain(pkg, chain, modules, log=print):
    """Derive the later `modules` of a package `generate_chain` wrote with ``later`` and
    write them into ``pkg``, each a temporary file renamed into place (never half-written).
    Derived together, they share most of the work (the Lagrange equations)."""
    bad = [m for m in modules if m not in _KERNEL_NAMES]
    if bad:
        raise ValueError(f"modules {bad}: expected some of {tuple(_KERNEL_NAMES)}")
    model = SymbolicModel(chain)
    pkg = Path(pkg)
    for module, (title, kernels) in model.modules(tuple(modules)).items():
        text = emit_module(title, banner(model.chain), kernels)
        fd, tmp = tempfile.mkstemp(prefix=f".{module}-", suffix=".py", dir=pkg)
        try:
            with os.fdopen(fd, "w") as f:
                f.write(text)
            os.replace(tmp, pkg / f"{module}.py")
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        _log_module(log, pkg, module, kernels)
    return model


def _is_kernel_package(folder):
    init = Path(folder) / "__init__.py"
    return init.is_file() and "Generated by" in init.read_text()[:400]


def generate_modes(out_dir, n_modes, log=print, stiffening=False):
    """Write ``out_dir/n{N}/`` for the dissertation's robot with N modes per arm
    (``out_dir/s{N}/`` with `stiffening`)."""
    chain = Chain.dissertation(n_modes)
    if stiffening:
        chain = Chain(chain.links, stiffening=True)
    generate_chain(Path(out_dir) / package_name(n_modes, stiffening), chain, log, shipped=True)


def _present(out, prefix):
    return {int(p.name[1:]) for p in out.glob(f"{prefix}[0-9]*") if p.is_dir()}


def generate(out_dir, modes=DEFAULT_MODES, log=print, stiffened=()):
    """Regenerate the ``generated/`` package in ``out_dir`` for the given N (linear) and
    `stiffened` N; the registry lists every package the folder holds."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for n in modes:
        generate_modes(out, n, log)
    for n in stiffened:
        generate_modes(out, n, log, stiffening=True)
    shipped = sorted(_present(out, "n") | set(modes))
    stiff = sorted(_present(out, "s") | set(stiffened))
    registry = _registry(shipped, file_digests(out, shipped, stiff), stiff)
    (out / "__init__.py").write_text(registry)


def main(argv=None):
    import argparse
    import time

    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--modes",
        type=int,
        nargs="+",
        default=None,
        help="numbers of modes per arm of the dissertation's robot to generate (1..8; default "
        "all, or none when --stiffened is given)",
    )
    ap.add_argument(
        "--stiffened",
        type=int,
        nargs="+",
        default=None,
        help="numbers of modes per arm of the stiffened robot to generate into s{N}/ "
        f"(1..8; default {' '.join(map(str, DEFAULT_STIFFENED))}, or none when --modes is given)",
    )
    ap.add_argument(
        "--robot",
        metavar="FILE",
        help="a robot description (TOML, see spacerobot.model.description) or the name of a "
        "shipped one: write its kernel package into --out",
    )
    ap.add_argument("--out", default=None, help="output folder (default generated/)")
    args = ap.parse_args(argv)
    t = time.perf_counter()
    if args.robot is not None:
        if args.modes is not None or args.stiffened is not None:
            ap.error("--modes or --stiffened with --robot: the description gives each link's modes")
        if args.out is None:
            ap.error("--robot needs --out DIR, the folder of the kernel package")
        from spacerobot.errors import ParameterError, ScenarioError
        from spacerobot.model.description import load_planar

        try:
            chain = load_planar(args.robot).chain
        except (ParameterError, ScenarioError, OSError) as exc:
            print(f"python -m derive: {exc}", file=sys.stderr)
            return 2
        out = Path(args.out)
        if out.exists() and any(out.iterdir()) and not _is_kernel_package(out):
            print(
                f"python -m derive: --out {out}: the folder exists and is not a kernel package "
                "(it is replaced as a whole): expected a new or empty folder, or one written "
                "by python -m derive",
                file=sys.stderr,
            )
            return 2
        generate_chain(out, chain)
        print(f"derived the chain {chain.key} into {args.out}/ in {time.perf_counter() - t:.1f} s")
        return 0
    neither = args.modes is None and args.stiffened is None
    modes = list(DEFAULT_MODES) if neither else list(args.modes or ())
    stiffened = list(DEFAULT_STIFFENED) if neither else list(args.stiffened or ())
    for option, values in (("--modes", modes), ("--stiffened", stiffened)):
        bad = [n for n in values if not 1 <= n <= 8]
        if bad:
            ap.error(f"{option} {bad}: expected integers in 1..8")
    out = args.out or "generated"
    generate(out, modes, stiffened=stiffened)
    print(
        f"derived N = {modes}, stiffened N = {stiffened} into {out}/ "
        f"in {time.perf_counter() - t:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
