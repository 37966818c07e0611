"""Emit SymPy matrices as Numba kernels: readable ``.py`` modules.

Each kernel writes its outputs into arrays the caller passes (as PyDy's
generated code does) and is sectioned into inputs, intermediate terms (with
their operation count) and outputs. A kernel whose expressions exceed
``MAX_OPS`` operations is split into parts compiled separately, because
Numba's compile time grows faster than linearly with a function's length.

An array access costs Numba more to compile than an arithmetic statement, and the
cost grows faster than linearly with their number (1024 stores of literal indices
into a matrix: 64 s, 256: 3.9 s), so the outputs are written with few of them: a
symmetric matrix's entry is held in a local and stored into both triangles (reading
it back from the matrix doubled the accesses), and an output with many zero entries
is filled with zeros once, its other entries written after (``ZERO_FILL``). The values
are those of writing every entry. (A loop copying the upper triangle compiles faster
still, but costs a tenth more at run time at N = 5.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

#: Largest operation count of one compiled function (see module docstring).
MAX_OPS = 3000

#: An output whose zero entries are at least this share of the entries it writes is
#: filled with zeros first (see module docstring).
ZERO_FILL = 0.25


@dataclass
class Output:
    """One output array of a kernel.

    ``symmetric`` matrices are computed from their upper triangle.
    """

    name: str
    value: sp.Matrix
    symmetric: bool = False
    doc: str = ""

    @property
    def shape(self):
        return self.value.shape if self.value.cols != 1 else (self.value.rows,)


@dataclass
class Kernel:
    """A generated function ``name(*args, *outputs)``.

    Parameters
    ----------
    name : str
    doc : str
        First docstring line, citing the equation.
    args : list of (name, list of Symbol)
        Input arrays and the symbol each entry stands for.
    outputs : list of Output
    epilogue : (tuple of str, tuple of str)
        ``(import names, statements)``: statements run after the outputs are written
        (calls of the hand-written ``spacerobot.model.shortening`` functions that add to
        them, the names imported from it; ``np.`` imports numpy).
    """

    name: str
    doc: str
    args: list
    outputs: list
    epilogue: tuple = ((), ())
    ops: int = field(default=0, init=False)


class _Printer(PythonCodePrinter):
    """Scalar Python for Numba: ``math`` functions, floats for rationals."""

    def _print_Rational(self, expr):
        return f"{float(expr.p) / float(expr.q)!r}"

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.args
        if exp.is_Integer and 2 <= int(exp) <= 4:
            b = self.parenthesize(base, 100)
            return "*".join([b] * int(exp))
        if exp == -1:
            return f"1.0/{self.parenthesize(base, 100)}"
        return super()._print_Pow(expr, rational=rational)


_printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})


def _code(expr):
    return _printer.doprint(expr)


def _entries(out: Output):
    """(index text, expression) for each entry that must be written."""
    M = out.value
    items = []
    for i in range(M.rows):
        for j in range(M.cols):
            if out.symmetric and j < i:
                continue
            idx = f"{i}" if M.cols == 1 else f"{i}, {j}"
            items.append((idx, (i, j), M[i, j]))
    return items


def _unpack(args, used):
    lines = []
    for argname, syms in args:
        for k, sym in enumerate(syms):
            if sym in used:
                lines.append(f"    {sym.name} = {argname}[{k}]")
    return lines


def _zero_filled(items):
    """Names of the outputs filled with zeros before their entries are written."""
    written, zeros = {}, {}
    for out, _, _, e in items:
        written[out.name] = written.get(out.name, 0) + 1
        zeros[out.name] = zeros.get(out.name, 0) + (e == 0)
    return {name for name, n in written.items() if zeros[name] >= max(ZERO_FILL * n, 1)}


def _fill_lines(outputs, filled):
    """The zero fills of the outputs in `filled`."""
    return [
        f"    {o.name}[{', '.join(':' * len(o.shape))}] = 0.0" for o in outputs if o.name in filled
    ]


def _body(kernel, items, filled=frozenset()):
    """Lines of one function body computing ``items`` (CSE over them all); the entries of
    the outputs in `filled` that are zero are not written (they were filled)."""
    exprs = [e for _, _, _, e in items]
    nonzero = [k for k, e in enumerate(exprs) if e != 0]
    replacements, reduced = sp.cse(
        [exprs[k] for k in nonzero], symbols=sp.numbered_symbols("t_"), order="canonical"
    )
    ops = sum(sp.count_ops(e) for _, e in replacements) + sum(sp.count_ops(e) for e in reduced)
    used = set()
    for _, e in replacements:
        used |= e.free_symbols
    for e in reduced:
        used |= e.free_symbols
    lines = ["    # inputs"] + _unpack(kernel.args, used)
    lines.append(f"    # intermediate terms ({len(replacements)} terms, {ops} operations)")
    lines += [f"    {sym} = {_code(e)}" for sym, e in replacements]
    lines.append("    # outputs")
    value = dict(zip(nonzero, reduced))
    names = {s.name for s in used} | {str(s) for s, _ in replacements}
    for k, (out, idx, (i, j), _) in enumerate(items):
        both = [idx] + ([f"{j}, {i}"] if out.symmetric and i != j else [])
        if k not in value:
            if out.name not in filled:
                lines += [f"    {out.name}[{at}] = 0.0" for at in both]
        else:
            text = _code(value[k])
            if len(both) == 2 and not value[k].is_Atom:  # one value, both triangles
                local = f"{out.name}_{i}_{j}"
                if local in names:
                    raise ValueError(f"the local {local!r} of {kernel.name} is a symbol's name")
                lines.append(f"    {local} = {text}")
                text = local
            lines += [f"    {out.name}[{at}] = {text}" for at in both]
    return lines, ops


def _chunks(items, max_ops):
    """Split items into groups of at most max_ops raw operations (never empty)."""
    groups, group, size = [], [], 0
    for item in items:
        n = sp.count_ops(item[3])
        if group and size + n > max_ops:
            groups.append(group)
            group, size = [], 0
        group.append(item)
        size += n
    groups.append(group)
    return groups


def _signature(kernel):
    return ", ".join([a for a, _ in kernel.args] + [o.name for o in kernel.outputs])


def _docstring(kernel, indent="    "):
    lines = [f'{indent}"""{kernel.doc}', "", f"{indent}Parameters", f"{indent}----------"]
    for a, syms in kernel.args:
        names = ", ".join(s.name for s in syms)
        lines.append(f"{indent}{a} : float64 array ({len(syms)},)")
        lines.append(f"{indent}    [{names}]" if len(names) < 400 else f"{indent}    see CONSTANTS")
    for o in kernel.outputs:
        shape = ", ".join(str(d) for d in o.shape)
        lines.append(
            f"{indent}{o.name} : float64 array ({shape},), written"
            f"{' (' + o.doc + ')' if o.doc else ''}"
        )
    lines.append(f'{indent}"""')
    return lines


def emit_kernel(kernel: Kernel, max_ops: int = MAX_OPS):
    """Source text of one kernel, split into parts when it exceeds ``max_ops``."""
    items = [(out, idx, ij, e) for out in kernel.outputs for idx, ij, e in _entries(out)]
    sig = _signature(kernel)
    filled = _zero_filled(items)
    fill = _fill_lines(kernel.outputs, filled)
    body, ops = _body(kernel, items, filled)
    kernel.ops = ops
    epilogue = [f"    {line}" for line in kernel.epilogue[1]]
    if ops <= max_ops:
        if fill:  # before the outputs' entries
            at = body.index("    # outputs") + 1
            body = body[:at] + fill + body[at:]
        return (
            "\n".join(
                ["@njit(cache=True)", f"def {kernel.name}({sig}):"]
                + _docstring(kernel)
                + body
                + epilogue
            )
            + "\n"
        )
    raw = sum(sp.count_ops(e) for *_, e in items)
    n_parts = -(-ops // max_ops)
    parts, calls, total = [], [], 0
    for k, group in enumerate(_chunks(items, -(-raw // n_parts))):
        body, ops = _body(kernel, group, filled)
        total += ops
        part = f"_{kernel.name}_part{k + 1}"
        parts.append(
            "\n".join(
                [
                    "@njit(cache=True)",
                    f"def {part}({sig}):",
                    f'    """Part {k + 1} of {kernel.name}."""',
                ]
                + body
            )
            + "\n"
        )
        calls.append(f"    {part}({sig})")
    kernel.ops = total
    main = (
        "\n".join(
            ["@njit(cache=True)", f"def {kernel.name}({sig}):"]
            + _docstring(kernel)
            + fill
            + calls
            + epilogue
        )
        + "\n"
    )
    return "\n\n".join(parts + [main])


def emit_module(title, banner, kernels, max_ops: int = MAX_OPS):
    """Source of a module of kernels with its banner."""
    chunks = [emit_kernel(k, max_ops) for k in kernels]
    imports = sorted({name for k in kernels for name in k.epilogue[0]})
    head = [
        f'"""{title}',
        "",
        banner,
        '"""',
        "import math  # noqa: F401",
        "",
        "from numba import njit",
        "",
    ]
    if any("np." in line for k in kernels for line in k.epilogue[1]):
        head.insert(head.index("from numba import njit"), "import numpy as np")
    if imports:
        head += [f"from spacerobot.model.shortening import {', '.join(imports)}", ""]
    head += [
        f"__all__ = {[k.name for k in kernels]!r}",
        "",
        "",
    ]
    return "\n".join(head) + "\n\n".join(chunks)
