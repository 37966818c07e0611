"""The shell commands of README.md and docs/*.md, read from the files, and how each is run.

The rule that finds a command in the text:

- every line of a fenced block marked ``sh`` (lines ending in ``\\`` joined to the next,
  a trailing ``# comment`` kept apart as the command's note, comment-only lines left out);
- every inline code span in the prose that starts with one of :data:`PROGRAMS`
  (``python -m ...``, ``make ...``, ``pip ...``, ``time ...``) and holds no placeholder:
  no all-capital word such as FILE, DIR, NAME, SCENARIO, T or H, and no ``[...]`` or
  ``...`` (those spans describe a command's syntax, not a command to run).

The exit status a command must give is 0 unless its note says ``exit status N``; a note
``prints TEXT`` (TEXT up to the end of the note) asks for TEXT in its output.

Each command runs as a subprocess with ``bash -c`` in a fresh temporary folder (so every
relative ``--out`` and every default output folder lands there), with the repository on
PYTHONPATH and ``python`` the interpreter running the tests. Files a command names but the
project does not ship are written there first (:data:`FILES`). The command is run as
written but for the changes :func:`planned` makes: the general rules of its docstring
(short simulated times, ``--no-plots`` where the text shows no figure, ``--dry-run`` for
reproductions and sweeps of many runs) and the rows of :data:`TABLE`, which name every kind
of command that is skipped, only parsed or run otherwise, and why.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Inline code spans starting with these are commands (fenced ``sh`` blocks: every line).
PROGRAMS = ("python ", "python3 ", "make ", "pip ", "time ", "dask ")
#: A short simulated time for Chapter 4 runs [s].
DURATION = "0.05"

#: Files the text's commands name that the project does not ship: written into the folder
#: the command runs in. my.toml is the reference scenario the text points to; my-spec.toml
#: the spec docs/sweeps.md shows, with its runs shortened (one draw, 0.05 s each).
FILES = {
    "my.toml": lambda: (ROOT / "spacerobot/scenarios/unknown-case1.toml").read_text(),
    "my-spec.toml": lambda: _sweep_spec(),
}

SKIPPED, HELP, MAKE_N, REPOSITORY = "skipped", "--help only", "make -n", "from the repository"
#: The commands not run exactly as written, by a pattern of the command as written: (pattern,
#: how it is run, why). The first row that matches decides; the general rules of
#: :func:`planned` shorten the others.
TABLE = (
    (r"^python3 -m venv ", SKIPPED, "set-up: a virtualenv and an install"),
    (r"^make install$", SKIPPED, "installs the package"),
    (r"^pip install ", SKIPPED, "installs packages"),
    (r"--scheduler tcp://", SKIPPED, "needs a Dask cluster at that address"),
    (r"^dask ", SKIPPED, "a Dask scheduler or worker: a server that runs until stopped"),
    (r"^python -m derive\.spatial\.full", SKIPPED, "the whole-chain derivation: minutes"),
    (r"^python -m pytest ", SKIPPED, "tests the suite runs itself"),
    (r"^python -m derive --robot$", SKIPPED, "names the option (robots.md's block runs it)"),
    (r"robustness_table\(", SKIPPED, "Monte Carlo tables of planned maneuvers: minutes"),
    (
        r"^make ",
        MAKE_N,
        "make -n: the target exists and expands; running it takes minutes, "
        "installs, or rewrites generated/, docs/figures or the caches",
    ),
    (r"^python -m spacerobot convergence", HELP, "the modal convergence study: many minutes"),
    (
        r"^python -m spacerobot stiffening$",
        HELP,
        "compiles the stiffened robot's kernels at N = 3 and 5 and runs its study: minutes",
    ),
    (r"^python -m spacerobot spinup .*--convergence", HELP, "the reference's study: minutes"),
    (r"^python -m benchmarks\.", HELP, "a benchmark: minutes of timing"),
    (r"^python tests/", REPOSITORY, "a script of the test folder, run where the text runs it"),
)


def _row(text):
    """The row of :data:`TABLE` for a command as written, or None."""
    return next((row for row in TABLE if re.search(row[0], text)), None)


@dataclass(frozen=True)
class Command:
    """A command of the text: where it is, as written, its note and the status it promises."""

    file: str
    line: int
    text: str
    note: str = ""

    @property
    def status(self):
        m = re.search(r"exit status (\d+)", self.note)
        return int(m.group(1)) if m else 0

    @property
    def prints(self):
        m = re.search(r"prints (.+)$", self.note)
        return m.group(1).strip() if m else None

    @property
    def id(self):
        return f"{self.file}:{self.line}:{self.text}"


def _sweep_spec():
    text = (ROOT / "docs/sweeps.md").read_text()
    spec = re.search(r"^```toml\n(.*?)^```", text, re.S | re.M).group(1)
    spec = re.sub(r"^draws = \d+", "draws = 1", spec, flags=re.M)
    return spec.replace("[set]", '[set]\n"simulation.duration" = 0.05', 1)


_PLACEHOLDER = re.compile(r"\b[A-Z][A-Z_]*\b(?!=)|\[|\.\.\.")


def _strip_comment(line):
    """(command, note) of a line: the note is a trailing '# ...' outside quotes."""
    quote = None
    for i, c in enumerate(line):
        if c in "'\"" and quote in (None, c):
            quote = None if quote == c else c
        elif c == "#" and quote is None and (i == 0 or line[i - 1].isspace()):
            return line[:i].strip(), line[i + 1 :].strip()
    return line.strip(), ""


def extract(paths=None):
    """Every command of the files (see the module's docstring), in order, each once."""
    out, seen = [], set()
    for path in paths or DOCS:
        text = path.read_text()
        name = path.relative_to(ROOT).as_posix()
        fences = list(re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M))
        for m in fences:
            if m.group(1) != "sh":
                continue
            first = text[: m.start()].count("\n") + 2
            lines = m.group(2).split("\n")
            k = 0
            while k < len(lines):
                start, line = k, lines[k]
                while line.rstrip().endswith("\\") and k + 1 < len(lines):
                    k += 1
                    line = line.rstrip()[:-1].rstrip() + " " + lines[k].strip()
                k += 1
                cmd, note = _strip_comment(line)
                if cmd:
                    out.append(Command(name, first + start, cmd, note))
        prose = text
        for m in reversed(fences):  # blank the fenced blocks, keeping the line numbers
            prose = prose[: m.start()] + "\n" * m.group(0).count("\n") + prose[m.end() :]
        for m in re.finditer(r"`([^`]+)`", prose):
            span = " ".join(m.group(1).split())
            if span.startswith(PROGRAMS) and not _PLACEHOLDER.search(span.split(" ", 1)[1]):
                out.append(Command(name, prose[: m.start()].count("\n") + 1, span))
    unique = []
    for c in out:
        if c.text not in seen:
            seen.add(c.text)
            unique.append(c)
    return unique


def _set_option(args, flag, value):
    """args with `flag value` (replacing a value given) or with `flag` alone (value None)."""
    if flag in args:
        if value is not None:
            args[args.index(flag) + 1] = value
        return args
    return args + ([flag] if value is None else [flag, value])


def _without(args, flag):
    return [a for a in args if a != flag]


def planned(command):
    """(argv or shell text, how) for a command: None if it is skipped (``how`` the reason).

    After the row of :data:`TABLE` that matches, if one does, the general rules: ``time``
    is dropped; a Chapter 4 ``spacerobot.sim`` run gets ``--duration 0.05`` (a shorter one
    given is kept) and ``--no-plots`` unless it asks for ``--animate`` (its figures are what
    it shows); a known-target run (Chapter 3, which has no duration) ``--no-plots``;
    ``--list``, ``--dry-run`` and ``--diagnose`` run as written; a ``case1`` / ``case2``
    reproduction gets ``--dry-run`` (eight whole runs, 16 s to 44 s on a warm cache: a
    shortened one would not dock, so the exit status the text promises needs the whole
    runs); a sweep of a shipped spec gets ``--dry-run`` (36 runs and more, minutes) without
    ``--resume`` (the two together are bad input), and runs serially (``--workers 0``) on
    the shortened my-spec.toml; the spatial example gets ``--duration 0.05 --no-animation``
    (its figures, not the GIF, which takes minutes).
    """
    text = command.text
    row = _row(text)
    if row and row[1] == SKIPPED:
        return None, f"skipped: {row[2]}"
    text = re.sub(r"^time ", "", text)
    pipe = ""
    if " | " in text:
        text, pipe = text.split(" | ", 1)
        pipe = " | " + pipe
    args = shlex.split(text)
    how = "as written"
    if row and row[1] == HELP:
        cut = 4 if args[2] == "spacerobot" else 3  # python -m spacerobot SUBCOMMAND
        return args[:cut] + ["--help"], f"--help only: {row[2]}"
    if row and row[1] == MAKE_N:
        return ["make", "-n", *args[1:]], row[2]
    if row and row[1] == REPOSITORY:
        how = row[2]
    if args[:3] == ["python", "-m", "spacerobot.sim"]:
        flags = {"--list", "--dry-run", "--diagnose"}
        scenario = next((a for a in args[3:] if not a.startswith("-")), None)
        if scenario in ("case1", "case2"):
            args, how = _set_option(args, "--dry-run", None), "--dry-run (the reproduction)"
        elif not flags & set(args) and not (scenario or "").startswith("known-"):
            given = args[args.index("--duration") + 1] if "--duration" in args else None
            if given is None or float(given) > float(DURATION):
                args = _set_option(args, "--duration", DURATION)
                how = f"--duration {DURATION}"
            else:
                how = "its own --duration"
            if "--animate" not in args:
                args, how = _set_option(args, "--no-plots", None), how + " --no-plots"
        elif (scenario or "").startswith("known-"):
            args, how = _set_option(args, "--no-plots", None), "--no-plots"
    elif args[:3] == ["python", "-m", "spacerobot.sweep"]:
        serial = "--workers" in args and args[args.index("--workers") + 1] == "0"
        if not ({"--list", "--dry-run"} & set(args)) and not serial:
            args = _set_option(_without(args, "--resume"), "--dry-run", None)
            how = "--dry-run" + (" without --resume" if "--resume" in command.text else "")
        elif serial:
            how = "as written, on the shortened my-spec.toml"
    elif args[:4] == ["python", "-m", "spacerobot", "spatial"]:
        args = _set_option(_set_option(args, "--duration", DURATION), "--no-animation", None)
        how = f"--duration {DURATION} --no-animation"
    if pipe:
        return shlex.join(args) + pipe, how
    return args, how


def run(command, timeout=600):
    """Run a command as :func:`planned` says; (returncode, stdout, stderr, seconds, how)."""
    argv, how = planned(command)
    if argv is None:
        return None, "", "", 0.0, how
    from_repo = (_row(command.text) or (None, None))[1] == REPOSITORY
    with tempfile.TemporaryDirectory(prefix="doc-command-") as tmp:
        cwd = ROOT if from_repo else Path(tmp)
        for name, content in FILES.items():
            if name in command.text:
                (Path(tmp) / name).write_text(content())
        bindir = Path(tmp) / ".bin"
        bindir.mkdir()
        python = bindir / "python"  # `python` is this interpreter, its environment included
        python.write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
        python.chmod(0o755)
        env = dict(os.environ)
        env["PATH"] = f"{bindir}{os.pathsep}{env.get('PATH', '')}"
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep
        )
        env["MPLBACKEND"] = "Agg"
        if isinstance(argv, list) and argv[0] == "make":
            argv = [*argv, f"PYTHON={sys.executable}", "-C", str(ROOT)]
        shell = argv if isinstance(argv, str) else shlex.join(argv)
        t0 = time.perf_counter()
        p = subprocess.run(
            ["bash", "-c", "set -o pipefail; " + shell if "|" in shell else shell],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        return p.returncode, p.stdout, p.stderr, time.perf_counter() - t0, how
