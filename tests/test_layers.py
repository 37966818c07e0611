"""The package's layers: data flows one way, and no module reaches into another's private names.

From the bottom: errors and codes; model; planning and control (neither imports the other);
simulation; plots; studies; cli; the entry modules at the package's top. A module imports only
from its own package or a lower layer, and no module of spacerobot/ or derive/ imports one that
imports it, however indirectly, inside a function or not (test_no_import_circles). Read from
the AST of every module, so a new import that breaks the order or closes a circle fails here.
"""

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "spacerobot"
DERIVE = ROOT.parent / "derive"

#: Package -> layer (higher may import lower; equal layers only within one package).
LAYERS = {
    "spacerobot.errors": 0,
    "spacerobot.codes": 0,
    "spacerobot.version": 0,
    "spacerobot.generated": 0,
    "spacerobot.cache": 0,
    "spacerobot.compiling": 0,
    "spacerobot.lazy": 0,
    "spacerobot.robots": 0,
    "spacerobot.workers": 0,
    "spacerobot.model": 1,
    "spacerobot.planning": 2,
    "spacerobot.control": 2,
    "spacerobot.simulation": 3,
    "spacerobot.plots": 4,
    "spacerobot.studies": 5,
    "spacerobot.cli": 6,
}
TOP = 7  # spacerobot/__init__, __main__ and the entry modules (sim, sweep)


def _modules(root=ROOT):
    """(name, path) of every module of a package folder, its subpackages included."""
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _derive_modules():
    """(name, path) of every module of derive/, derive/spatial/ included."""
    return _modules(DERIVE)


def _unit(name):
    """The layer unit of a module name (its package in LAYERS, or the top)."""
    for unit in sorted(LAYERS, key=len, reverse=True):
        if name == unit or name.startswith(unit + "."):
            return unit
    return None


def _layer(name):
    unit = _unit(name)
    return LAYERS[unit] if unit else TOP


def _imports(module, path):
    """(line, imported module, names) of every spacerobot import in the module's AST."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _package_of(module, path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("spacerobot"):
                    yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, package)
            if base.startswith("spacerobot"):
                names = tuple(a.name for a in node.names)
                modules = [n for n in names if _is_module(f"{base}.{n}")]
                for n in modules:  # from package import module
                    yield node.lineno, f"{base}.{n}", ()
                if len(modules) < len(names):  # from module import names
                    yield node.lineno, base, tuple(n for n in names if n not in modules)


def _package_of(module, path):
    """The package a module's relative imports start from."""
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def _absolute(node, package):
    """The absolute name of the module an ``ast.ImportFrom`` in `package` imports from."""
    base = node.module or ""
    if node.level:
        base = ".".join(
            package.split(".")[: len(package.split(".")) - node.level + 1]
            + ([base] if base else [])
        )
    return base


def _is_module(name):
    if name == "spacerobot.generated":
        return True  # shipped from generated/ (pyproject)
    path = ROOT.parent / Path(*name.split("."))
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def test_every_module_has_a_layer():
    units = {_unit(m) for m, _ in _modules()}
    assert units - {None} <= set(LAYERS)
    tops = sorted(m for m, _ in _modules() if _unit(m) is None)
    assert set(tops) <= {
        "spacerobot",
        "spacerobot.__main__",
        "spacerobot.sim",
        "spacerobot.sweep",
        "spacerobot.scenarios",
        "spacerobot.sweeps",
    }, tops


def test_data_flows_one_way():
    """No import from a lower layer to a higher one, nor between the two packages of layer 2."""
    bad = []
    for module, path in _modules():
        here, unit = _layer(module), _unit(module)
        for line, target, _ in _imports(module, path):
            there, tunit = _layer(target), _unit(target)
            if there > here or (there == here and tunit != unit and unit is not None):
                bad.append(f"{module}:{line} imports {target} (layer {there} from layer {here})")
    assert not bad, "\n".join(bad)


def _any_imports(path):
    """(line, module) of every import in a file's AST, whatever the package."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and not node.level:
            yield node.lineno, node.module or ""


def test_the_runtime_does_not_import_the_derivation():
    """derive/ imports the runtime (the chain it reads), never the reverse: the one way in is
    the build of a new chain's kernels (spacerobot.model.build), which imports it when it
    derives. So running a shipped or built robot never needs SymPy."""
    bad = []
    for module, path in _modules():
        for line, target in _any_imports(path):
            if target.split(".")[0] in ("derive", "sympy") and module != "spacerobot.model.build":
                bad.append(f"{module}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def test_derive_imports_only_the_model():
    """derive/ sits above the model and below everything else: it reads the chain and the
    description (spacerobot.model, layers 0-1) and nothing that compiles or runs."""
    bad = []
    for module, path in _derive_modules():
        for line, target in _any_imports(path):
            if target.startswith("spacerobot") and _layer(target) > LAYERS["spacerobot.model"]:
                bad.append(f"{module}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def _lazy_exports(package, path):
    """Name -> the module that defines it, of the names a package exports on first use
    (``spacerobot.lazy.exports`` in its ``__init__``); {} for a package without them.

    The table is the one the package uses: imported (such a package imports cheaply, that
    is what the table is for) and read from its ``__getattr__``.
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    calls = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and ast.unparse(n.func) in ("lazy.exports", "exports")
    ]
    if not calls:
        return {}
    getter = vars(importlib.import_module(package))["__getattr__"]
    return dict(inspect.getclosurevars(getter).nonlocals["table"])


def _import_edges(module, path, lazy):
    """(line, module) of every import in a file, resolved to the modules it runs (the rule in
    test_no_import_circles): module-level and function-level, ``TYPE_CHECKING`` blocks
    included (every ``ast.Import`` and ``ast.ImportFrom`` of the tree)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _package_of(module, path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, package)
            for alias in node.names:
                if _is_module(f"{base}.{alias.name}"):  # from package import module
                    yield node.lineno, f"{base}.{alias.name}"
                    continue
                yield node.lineno, base  # from module import name; from package import name
                if alias.name in lazy.get(base, {}):  # ... that the package exports lazily
                    yield node.lineno, lazy[base][alias.name]


def _import_graph():
    """The imports of every module of spacerobot/ and derive/ (recursively), between them:
    (module -> set of modules it imports, (module, imported) -> first line)."""
    files = dict([*_modules(), *_derive_modules()])
    lazy = {m: _lazy_exports(m, p) for m, p in files.items() if p.name == "__init__.py"}
    for table in lazy.values():
        assert set(table.values()) <= set(files), table  # a lazy name's module exists
    graph, lines = {m: set() for m in files}, {}
    for module, path in files.items():
        for line, target in _import_edges(module, path, lazy):
            if target in files and target != module:
                graph[module].add(target)
                lines.setdefault((module, target), line)
    return graph, lines


def import_circles(graph):
    """The import circles of `graph` (module -> the modules it imports): one per strongly
    connected component of more than one module (Tarjan's algorithm, iterative), each the
    shortest circle from the component's first module back to it, as a list of modules
    ``[a, b, ..., a]``; with the component's modules when the circle leaves some out."""
    index, low, stack, on_stack, components = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        work.append((v, iter(sorted(graph.get(v, ())))))

    for root in sorted(graph):
        if root in index:
            continue
        work = []
        visit(root)
        while work:
            v, targets = work[-1]
            w = next(targets, None)
            if w is not None:
                if w not in index:
                    visit(w)
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = set()
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.add(w)
                    if w == v:
                        break
                if len(component) > 1:
                    components.append(component)
    return sorted((_circle(graph, c), sorted(c)) for c in components)


def _circle(graph, component):
    """The shortest circle from the first module of a component back to it (breadth first)."""
    start = min(component)
    came_from, queue = {start: None}, [start]
    for v in queue:
        for w in sorted(set(graph[v]) & component):
            if w == start:
                path = [v]
                while path[-1] != start:
                    path.append(came_from[path[-1]])
                return [*reversed(path), start]
            if w not in came_from:
                came_from[w] = v
                queue.append(w)
    raise AssertionError(f"{sorted(component)} is no strongly connected component")


def _describe(circle, component, lines):
    steps = [f"{a}:{lines[a, b]}" for a, b in zip(circle, circle[1:])] if lines else circle
    text = " -> ".join([*steps, circle[-1]] if lines else steps)
    if len(component) > len(circle) - 1:
        text += f" (one circle of the component {', '.join(component)})"
    return text


def test_no_import_circles():
    """No module of spacerobot/ or derive/ imports, however indirectly, a module that
    imports it: no strongly connected component of more than one module in the import graph.

    Every import counts, at module level and inside functions (a function-level import
    that closes a circle is a circle too; the derivation's one entry from the runtime,
    ``model.build`` importing ``derive.generate`` when it builds a chain, stays lazy
    but goes one way), ``TYPE_CHECKING`` blocks included. An import is an edge to the
    module it runs:

    - ``import a.b`` and ``from a.b import name`` where a.b is a module: to a.b;
    - ``from package import module``: to the submodule (not to the package, whose
      ``__init__`` runs before any of its modules whoever imports them);
    - ``from package import name``: to the package, whose ``__init__`` defines the name,
      and, when the ``__init__`` exports it on first use (``spacerobot.lazy``), also to
      the module its table names (``from spacerobot.simulation import simulate`` imports
      ``spacerobot.simulation.simulator``). The table's modules are not imports of the
      package itself: ``import spacerobot`` does not import ``spacerobot.model.robot``.

    Relative imports are resolved from the importing module's package. Imports of
    modules outside spacerobot/ and derive/ are not edges, nor are names looked up by
    string (``importlib.import_module``, the warm-up parts' ``"module:function"``).
    The message names each circle, module by module, with the line of each import.
    """
    graph, lines = _import_graph()
    circles = import_circles(graph)
    assert not circles, "import circles:\n" + "\n".join(
        _describe(circle, component, lines) for circle, component in circles
    )


def test_the_circle_finder_names_each_circle_in_order():
    graph = {
        "a": {"b"},
        "b": {"c", "d"},
        "c": {"a"},
        "d": set(),
        "e": {"f", "a"},
        "f": {"e"},
        "g": {"g", "h"},  # an import of itself is no circle of modules
        "h": {"i"},
        "i": {"h", "j"},
        "j": {"h"},
    }
    assert import_circles(graph) == [
        (["a", "b", "c", "a"], ["a", "b", "c"]),
        (["e", "f", "e"], ["e", "f"]),
        (["h", "i", "h"], ["h", "i", "j"]),
    ]
    assert import_circles({"a": {"b"}, "b": set()}) == []
    circle, component = import_circles(graph)[2]
    assert _describe(circle, component, {}) == "h -> i -> h (one circle of the component h, i, j)"


def test_a_planted_circle_in_the_package_is_found():
    """An import from the bottom layer to the top closes a circle the test names."""
    graph, lines = _import_graph()
    graph["spacerobot.errors"].add("spacerobot.cli.sim")
    lines["spacerobot.errors", "spacerobot.cli.sim"] = 1
    ends = {"spacerobot.errors", "spacerobot.cli.sim"}
    planted = [(c, m) for c, m in import_circles(graph) if ends <= set(m)]
    assert len(planted) == 1, planted
    circle, component = planted[0]
    assert circle[0] == circle[-1] and set(circle) <= set(component)
    assert "spacerobot.cli.sim:" in _describe(circle, component, lines)


def test_the_import_graph_resolves_names_through_the_lazy_tables():
    """``from spacerobot.simulation import simulate`` imports the simulator; the package
    ``spacerobot`` does not import the modules of its lazy names."""
    graph, _ = _import_graph()
    known = graph["spacerobot.studies.known_target"]
    assert {"spacerobot.simulation", "spacerobot.simulation.simulator"} <= known
    # from spacerobot.simulation import warmup, in a function: a module of the package
    assert "spacerobot.simulation.warmup" in graph["spacerobot.studies.known_scenario"]
    assert "spacerobot.model.robot" not in graph["spacerobot"]
    assert "derive.generate" in graph["spacerobot.model.build"]  # the lazy entry counts
    assert "derive.emit" in graph["derive.spatial"]  # from ..emit import


def _benchmark_modules():
    for path in sorted((ROOT.parent / "benchmarks").glob("*.py")):
        yield f"benchmarks.{path.stem}", path


def test_nothing_imports_the_benchmarks():
    """benchmarks/ sits above everything: it measures the package, which never imports it."""
    bad = []
    for module, path in [*_modules(), *_derive_modules()]:
        for line, target in _any_imports(path):
            if target.split(".")[0] == "benchmarks":
                bad.append(f"{module}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def test_no_private_name_crosses_a_module():
    """``from m import _x`` and ``m._x`` only within m itself, in the package and in the
    benchmarks (which measure the package through its public names, as a user would)."""
    bad = []
    for module, path in [*_modules(), *_benchmark_modules()]:
        tree = ast.parse(path.read_text())
        bound = {}
        for line, target, names in _imports(module, path):
            for n in names:
                if n.startswith("_") and not n.startswith("__"):
                    bad.append(f"{module}:{line} imports {target}.{n}")
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("spacerobot"):
                for a in node.names:
                    bound[a.asname or a.name] = f"{node.module}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("spacerobot"):
                        bound[a.asname or a.name.split(".")[0]] = a.name
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in bound
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                bad.append(f"{module}:{node.lineno} uses {bound[node.value.id]}.{node.attr}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize(
    "name",
    ["spacerobot.scenario", "spacerobot.controller", "spacerobot.riccati", "spacerobot.metrics"],
)
def test_the_removed_module_names_are_gone(name):
    # 0.x: the old top-level names re-exported their packages' modules for three days, and
    # were removed rather than kept; the modules live in simulation/ and control/
    import importlib

    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(name)


def test_every_module_imports():
    """Every module of the package and of benchmarks/ imports: a name moved or renamed
    elsewhere is found here, not by the first user of the module."""
    import importlib

    pytest.importorskip("sympy")  # benchmarks.naive lambdifies the derivation
    names = [m for m, _ in _modules() if not m.endswith("__main__")]  # that one runs
    names += [f"benchmarks.{p.stem}" for p in sorted((ROOT.parent / "benchmarks").glob("*.py"))]
    failed = []
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError as exc:
            failed.append(f"{name}: {exc}")
    assert len(names) > 50 and not failed, "\n".join(failed)


#: The one module above layer 0 that generated kernels may import: the stiffened robot's
#: (generated/s{N}) add the foreshortening's inertia terms by its loops (docs/model.md §11),
#: as every stiffened chain's kernels do. It imports nothing above layer 0 itself.
KERNEL_HELPER = "spacerobot.model.shortening"


def test_generated_kernels_import_nothing_of_the_package():
    """generated/ is layer 0: the kernels import nothing of the package but the stiffened
    kernels' loops (:data:`KERNEL_HELPER`), which import layer 0 alone."""
    generated = ROOT.parent / "generated"
    bad = []
    for path in sorted(generated.rglob("*.py")):
        rel = path.relative_to(generated).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        module = ".".join(["spacerobot.generated", *parts])
        for line, target, _ in _imports(module, path):
            stiffened = re.fullmatch(r"s\d+", parts[0]) is not None
            if _layer(target) > 0 and not (stiffened and target == KERNEL_HELPER):
                bad.append(f"{module}:{line} imports {target}")
    helper = ROOT / "model" / "shortening.py"
    for line, target, _ in _imports(KERNEL_HELPER, helper):
        if _layer(target) > 0:
            bad.append(f"{KERNEL_HELPER}:{line} imports {target}")
    assert not bad, "\n".join(bad)


def _console_output(tree):
    """Lines of calls that write to the console: print() without a file, or to sys.stdout or
    sys.stderr; sys.stdout/sys.stderr.write(); and imports of argparse."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id == "print":
                target = next((k.value for k in node.keywords if k.arg == "file"), None)
                if target is None or ast.unparse(target) in ("sys.stdout", "sys.stderr"):
                    out.append((node.lineno, "print"))
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if ast.unparse(node.func) in ("sys.stdout.write", "sys.stderr.write"):
                out.append((node.lineno, ast.unparse(node.func)))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
            if "argparse" in names:
                out.append((node.lineno, "import argparse"))
    return out


def test_nothing_below_the_commands_prints_or_parses_arguments():
    """docs/architecture.md: only cli/ (and the entry modules) print or parse arguments; the
    layers below report through return values, callbacks and the logger of a build."""
    bad = []
    for module, path in _modules():
        if _layer(module) >= LAYERS["spacerobot.cli"]:
            continue
        for line, what in _console_output(ast.parse(path.read_text(encoding="utf-8"))):
            bad.append(f"{module}:{line} {what}")
    assert not bad, "\n".join(bad)


def test_the_console_check_sees_a_print():
    found = _console_output(ast.parse("import argparse\nprint(1)\nprint(2, file=out)\n"))
    assert found == [(1, "import argparse"), (2, "print")]
