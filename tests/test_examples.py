"""The examples the project shows run: every ``>>>`` in a docstring, and the README's Python.

The docstring examples run as doctests (their printed values are checked); the README's
``python`` blocks run in order in one namespace, as a reader pastes them, and the results
they produce are checked where the README states what they are.
"""

import doctest
import importlib
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "spacerobot"


def _modules_with_examples():
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if "generated" in path.parts:
            continue
        if ">>>" in path.read_text(encoding="utf-8"):
            out.append(".".join(path.relative_to(ROOT).with_suffix("").parts))
    return out


MODULES = _modules_with_examples()


def test_the_examples_are_found():
    # the examples of the facade, the parameters and the description are among them
    assert {"spacerobot.model.robot", "spacerobot.model.parameters"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    failed, attempted = doctest.testmod(module, optionflags=flags, verbose=False, report=True)
    assert attempted > 0, f"{name}: no example ran"
    assert failed == 0, f"{name}: {failed} of {attempted} examples failed (printed above)"


def _readme_blocks():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_python_runs():
    blocks = _readme_blocks()
    assert len(blocks) >= 4, "the README's Python examples were not found"
    namespace = {}
    for k, block in enumerate(blocks):
        try:
            exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)
        except Exception as exc:  # a failing example names its block
            where = f"README.md python block {k + 1}"
            raise AssertionError(f"{where} failed: {exc!r}\n{block}") from exc
    # what the README says the blocks give
    assert namespace["result"].success, namespace["result"].message
    assert namespace["result"].q.shape[1] == 6 + 2 * 3  # N = 3: [x0 .. th3, xi1, xi2]
    assert namespace["robot"].chain.key == "R-F3-R"
    assert type(namespace["arm"]) is namespace["spacerobot"].Robot and namespace["arm"].spatial
    assert np.allclose(namespace["hz"], [0.4265, 0.4279], atol=5e-5)
