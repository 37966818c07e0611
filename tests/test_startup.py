"""Starting up: what ``import spacerobot`` and the commands' quick answers load.

Each check runs in a fresh interpreter and reads ``sys.modules`` at its end: the
package imports neither SymPy (it derives new chains only) nor Numba (it compiles
only what a run needs), and ``--help``, ``--list``, ``--dry-run`` and bad input
are answered without compiling anything.
"""

import json
import os
import subprocess
import sys

import pytest

HEAVY = ("sympy", "numba", "llvmlite", "scipy", "matplotlib", "derive")


def _loaded_after(code, env=None):
    """The heavy modules loaded by `code` in a fresh interpreter (and its standard output)."""
    probe = (
        f"{code}\nimport json, sys\n"
        f"print(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **(env or {})},
    )
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1])), out.stdout


def test_import_spacerobot_loads_neither_sympy_nor_numba():
    loaded, _ = _loaded_after("import spacerobot; spacerobot.__version__")
    assert loaded == set()


def test_import_spacerobot_sets_nothing_process_wide():
    """Numba's cache folder is set where code compiles, not at import."""
    loaded, out = _loaded_after(
        "import spacerobot, numba; print(numba.config.CACHE_DIR or 'default')",
        env={"NUMBA_CACHE_DIR": ""},
    )
    assert out.splitlines()[0] == "default"


@pytest.mark.parametrize(
    "argv, status",
    [
        (["--help"], 0),
        (["--list"], 0),
        (["unknown-case1", "--set", "tracking.beta=-1"], 2),
        (["no-such-scenario"], 2),
        (["unknown-case1", "--duration", "abc"], 2),
    ],
)
def test_quick_answers_compile_nothing(argv, status):
    """--help, --list and bad input load none of Numba, SymPy, SciPy and matplotlib."""
    code = (
        "import sys\nfrom spacerobot.cli.sim import main\n"
        f"try:\n    code = main({argv!r})\nexcept SystemExit as e:\n    code = e.code\n"
        "print('status', code)"
    )
    loaded, out = _loaded_after(code)
    assert f"status {status}" in out
    assert loaded == set(), loaded


@pytest.mark.parametrize(
    "argv, status",
    [
        (["--help"], 0),
        (["spatial", "--help"], 0),
        (["spatial", "no-such-example", "--out", "x"], 2),
        (["sweep", "--help"], 0),
        (["warmup", "--help"], 0),
        (["stiffening", "--help"], 0),
        (["spinup", "--help"], 0),
        (["convergence", "--help"], 0),
        (["convergence", "--robots", "no-such-robot", "--out", "x"], 2),
    ],
)
def test_the_other_commands_quick_answers_load_nothing_heavy(argv, status):
    """``python -m spacerobot ... --help`` (and a spatial example or a robot refused by name)
    load none of Numba, SymPy, SciPy and matplotlib."""
    code = (
        "import runpy, sys\n"
        f"sys.argv = ['spacerobot', *{argv!r}]\n"
        "try:\n    runpy.run_module('spacerobot', run_name='__main__')\n"
        "except SystemExit as e:\n    print('status', e.code)"
    )
    loaded, out = _loaded_after(code)
    assert f"status {status}" in out
    assert loaded == set(), loaded


def test_dry_run_checks_and_lists_without_compiling():
    """--dry-run checks every run of case1 and says what would compile; nothing compiles."""
    code = (
        "from spacerobot.compiling import CompileLog\nfrom spacerobot.cli.sim import main\n"
        "with CompileLog() as log:\n    code = main(['case1', '--dry-run'])\n"
        "print('status', code, 'compilations', len(log.compilations))"
    )
    loaded, out = _loaded_after(code)
    assert "status 0 compilations 0" in out
    assert "sympy" not in loaded
    assert "full-modification: unknown-case1-full-modification" in out


def test_a_robot_of_a_built_chain_never_imports_sympy():
    """The dissertation's robot, and a description whose kernels are built, load without
    the derivation."""
    import spacerobot

    spacerobot.Robot(description="three-link", n_modes=3)  # built into the cache if new
    loaded, _ = _loaded_after(
        "import spacerobot\nspacerobot.Robot()\n"
        "spacerobot.Robot(description='three-link', n_modes=3).mass_matrix([0.0] * 9)"
    )
    assert not loaded & {"sympy", "derive"}, loaded
