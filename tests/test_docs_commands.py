"""Every shell command of README.md and docs/*.md runs as written and exits as the text says.

The commands are read from the files (``doc_commands.extract``: every line of a fenced ``sh``
block, and every inline code span of the prose that starts with ``python``, ``make``,
``pip``, ``time`` or ``dask`` and holds no placeholder such as FILE, DIR or ``[...]``), so a
command added to the text is run here without a change to this file. Each runs as a
subprocess in a temporary folder (every relative ``--out`` lands there) and must exit with
the status its comment names (``# ... exit status 1``), 0 otherwise, with no traceback,
and print what its comment says it prints (``# ... prints spectral radius 1.016``).

Run as written but for (``doc_commands.planned``, ``doc_commands.TABLE`` give the details):

| commands | run as | why |
|---|---|---|
| Chapter 4 runs of ``spacerobot.sim`` | ``--duration 0.05 --no-plots`` | 5 s simulated each |
| the same with ``--animate`` | ``--duration 0.05`` | its figures are what it shows |
| known-target runs (Chapter 3) | ``--no-plots`` | figures not shown |
| ``spacerobot.sim case1`` / ``case2`` | ``--dry-run`` | 8 whole runs (16-44 s) |
| ``spacerobot.sweep NAME`` (shipped) | ``--dry-run`` | 36 runs and more |
| ``spacerobot.sweep ... --resume`` | ``--dry-run``, no ``--resume`` | contradictory |
| ``spacerobot spatial ...`` | ``--duration 0.05 --no-animation`` | the GIF: minutes |
| ``make T`` | ``make -n T`` | installs, or minutes |
| convergence, spin-up study, benchmarks | ``--help`` | minutes each |
| set-up (venv, pip, ``make install``) | skipped | installs packages |
| ``dask scheduler``, ``dask worker``, ``--scheduler tcp://...`` | skipped | servers, a cluster |
| ``python -m pytest ...`` | skipped | the suite runs them |
| robustness tables, ``derive.spatial.full`` | skipped | minutes |
| ``python tests/darex_cases.py`` | from the repository | a path in it |

``my.toml`` and ``my-spec.toml``, which the text names as the reader's own files, are written
into the folder first: the reference scenario, and the spec docs/sweeps.md shows shortened
to one draw of 0.05 s per grid point. The commands are split between this file and
test_docs_commands_runs.py (the simulations) so that the two run on two workers at once:
on a warm cache, about 100 s of processor time for both, 116 s of wall time with
``-n 2 --dist loadfile`` on the project's 2-core machine while it ran other work.
"""

import pytest
from doc_commands import Command, extract, planned, run

COMMANDS = extract()


def is_run(command):
    """The simulations and other runs of more than a few seconds: the other file's share."""
    argv, _ = planned(command)
    text = argv if isinstance(argv, str) else " ".join(argv or [])
    heavy = ("spacerobot.sim", "spacerobot spatial", "spacerobot warmup", "derive --robot")
    light = ("--list", "--dry-run", "--help")
    return any(h in text for h in heavy) and not any(x in text for x in light)


def check(command: Command):
    code, out, err, seconds, how = run(command)
    if code is None:
        pytest.skip(how)
    assert code == command.status and "Traceback" not in err, (
        f"{command.file}:{command.line}: {command.text}\n  run {how}: exit status {code}, "
        f"expected {command.status}\n--- stdout\n{out[-2000:]}\n--- stderr\n{err[-2000:]}"
    )
    if command.prints:
        assert command.prints in out, f"{command.text}: {command.prints!r} not in\n{out}"


@pytest.mark.parametrize("command", [c for c in COMMANDS if not is_run(c)], ids=lambda c: c.id)
def test_command_runs_as_the_text_says(command):
    check(command)


def test_the_rule_finds_the_commands():
    """The extraction finds the commands of each kind of place: a fenced block, a continued
    line with its note, an inline span; and leaves out syntax with placeholders."""
    texts = {c.text for c in COMMANDS}
    assert "python -m spacerobot.sim --list" in texts  # README's block
    assert "python -m spacerobot --robot three-link" in texts  # README's prose
    assert "make sweeps" in texts
    assert any(c.text.endswith("--diagnose 0.3") and c.file == "docs/chapter4.md" for c in COMMANDS)
    assert not any("SCENARIO" in t or "FILE" in t or "T[,T" in t for t in texts)
    assert all(planned(c)[1] for c in COMMANDS)
