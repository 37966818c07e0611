"""What the commands share: a one-line argument parser, one-line errors, TOML values.

Every ``python -m spacerobot ...`` command keeps one promise, made here:

- bad input is refused before any work, in one line ``error: ...`` on stderr naming the
  option, file or key, the value and what was expected, with exit status 2 (`Parser` for
  the options, the checks of the package for the rest, :func:`run_reporting_errors`);
- ``--out`` is checked before any work (:func:`output_folder`);
- a long job is estimated first and refused beyond the limits that ``--max-memory`` and
  ``--max-hours`` raise (:func:`add_limits`, ``spacerobot.simulation.limits.check_budget``);
- a run that fails is one line, exit status 1; an unexpected error is one line too, naming
  the file that holds its traceback (``--debug`` prints it); Ctrl-C is one line, status 130.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import tomllib
import traceback
from datetime import UTC, datetime
from pathlib import Path

from spacerobot.errors import ParameterError, ScenarioError, SolverError

__all__ = [
    "Parser",
    "run_reporting_errors",
    "parse_value",
    "PipeSafe",
    "positive_number",
    "nonnegative_number",
    "count",
    "output_folder",
    "add_limits",
    "limits_of",
    "announce_derivations",
    "EXIT_INTERRUPTED",
]

#: The exit status after Ctrl-C (128 + SIGINT, as the shells give).
EXIT_INTERRUPTED = 130


def parse_value(text):
    """A --set value in TOML syntax, or the bare word as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word: a string


def count(text):
    """An argparse type: an integer (its range is checked where it is used)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected an integer") from None


def positive_number(what):
    """An argparse type: a finite number > 0, with `what` naming the unit in errors."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (value > 0.0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number of {what}")
        return value

    return parse


def nonnegative_number(what):
    """An argparse type: a finite number >= 0, with `what` naming the unit in errors."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (value >= 0.0 and math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number >= 0 of {what}")
        return value

    return parse


def output_folder(text):
    """An argparse type: the folder a command writes into (``--out``), checked up front.

    Refused before any work: an empty name, an existing file, a path under a file and a
    folder this user cannot write. Nothing is created here (the command creates the
    folder when it writes its first output).
    """
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected the name of a folder")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(
            f"{text}: is a file: expected a folder for the outputs (an existing one or a new one)"
        )
    ancestor = path.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(
            f"{text}: {ancestor} is a file: expected a folder for the outputs"
        )
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(
            f"{text}: {ancestor} cannot be written: expected a folder this user can write"
        )
    return path


def add_limits(parser, what="a run's logs"):
    """Add ``--max-memory GB`` and ``--max-hours H``: the limits of a long job's estimate
    (``spacerobot.simulation.limits``); `what` says what the memory is for."""
    parser.add_argument(
        "--max-memory",
        type=positive_number("GiB"),
        metavar="GB",
        help=f"memory {what} may take, in GiB (default half the machine's)",
    )
    parser.add_argument(
        "--max-hours",
        type=positive_number("hours"),
        metavar="H",
        help="estimated run time a job may take [h] (default 24)",
    )


def limits_of(args):
    """The :class:`~spacerobot.simulation.limits.RunLimits` of ``--max-memory`` and
    ``--max-hours`` (`add_limits`)."""
    from spacerobot.simulation.limits import RunLimits

    return RunLimits(
        memory_bytes=None if args.max_memory is None else args.max_memory * 2**30,
        run_time_s=None if args.max_hours is None else args.max_hours * 3600.0,
    )


def announce_derivations(label, descriptions):
    """Say on stderr, before the work, which chains the first use of `descriptions` derives
    and about how long it takes (``spacerobot.model.build``; the build log follows)."""
    from spacerobot.model import build
    from spacerobot.simulation.limits import duration_text

    chains = {d.chain.key: d.chain for d in descriptions}
    todo = {k: build.derivation_seconds(c) for k, c in chains.items() if build.needs_derivation(c)}
    if todo:
        print(
            f"{label}: first use: derives the kernels of the chain{'s' * (len(todo) > 1)} "
            f"{', '.join(todo)} (about {duration_text(sum(todo.values()))} on a 2-core machine, "
            f"a line every {build.HEARTBEAT:.0f} s)",
            file=sys.stderr,
            flush=True,
        )


class PipeSafe:
    """A text stream that goes quiet, instead of raising, once its reader has gone.

    ``python -m spacerobot.sim case1 | head -3`` closes the pipe after three
    lines; the run itself still writes its results, and what it would have
    printed goes to the null device. Everything but ``write`` and ``flush`` is
    the wrapped stream's.
    """

    def __init__(self, stream):
        self._stream = stream
        self.closed_reader = False

    def _quiet(self):
        self.closed_reader = True
        try:  # also for the interpreter's own flush at exit
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            pass

    def write(self, text):
        if self.closed_reader:
            return len(text)
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._quiet()
            return len(text)

    def flush(self):
        if self.closed_reader:
            return
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._quiet()

    def __getattr__(self, name):
        return getattr(self._stream, name)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``error: ...``, with exit status 2.

    `expected` completes the message for unrecognised arguments.
    """

    def __init__(self, *args, expected="one SCENARIO and the options of --help", **kwargs):
        super().__init__(*args, **kwargs)
        self.expected = expected

    def error(self, message):
        if message.startswith("unrecognized arguments"):
            message += f": expected {self.expected}"
        self.exit(2, f"error: {' '.join(message.split())}\n")


class _BuildLog:
    """Show a chain's build on stderr while a command runs (the package logs it as
    ``spacerobot.model.build``; nothing below the commands prints)."""

    def __init__(self):
        self.logger = logging.getLogger("spacerobot.model.build")
        self.handler = logging.StreamHandler(sys.stderr)
        self.handler.setFormatter(logging.Formatter("%(message)s"))
        self.level = self.logger.level
        self.logger.addHandler(self.handler)
        self.logger.setLevel(logging.INFO)

    def close(self):
        self.logger.removeHandler(self.handler)
        self.logger.setLevel(self.level)


def _one_line(text):
    return " ".join(str(text).split())


def _keep_traceback(exc):
    """Write the traceback of `exc` under the cache (``errors/``); its path, or None."""
    from spacerobot.cache import cache_root

    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    path = cache_root() / "errors" / f"{stamp}-{os.getpid()}.txt"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(
            f"{' '.join(sys.argv)}\n\n" + "".join(traceback.format_exception(exc)), "utf-8"
        )
    except OSError:
        return None
    return path


def run_reporting_errors(body, debug=False, compiles=False):
    """``body()``, with bad input reported as one line ``error: ...`` and exit status 2.

    With `compiles`, Numba's compilations are said as they happen, with a line every 10 s
    while one runs (``spacerobot.cli.progress.Compiling``): the first use of a command
    that compiles is not silent.

    A numerical failure that escapes a run's own status (SolverError) is one
    line too, with status 1 (a run failed). Any other exception is a fault of
    the program, not of the input: one line naming it and the file under the
    cache that holds its traceback, status 1. Ctrl-C is one line, status 130.
    `debug` prints the traceback first. Standard output and error are made
    :class:`PipeSafe` for the call: a reader that closes the pipe early stops the
    output, not the work.
    """
    stdout, stderr = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = (
        s if isinstance(s, PipeSafe) else PipeSafe(s) for s in (stdout, stderr)
    )
    builds = _BuildLog()
    try:
        if not compiles:
            return body()
        from spacerobot.cli.progress import Compiling

        with Compiling():
            return body()
    except (ScenarioError, ParameterError, OSError, SolverError) as exc:
        if debug:
            traceback.print_exc()
        print(f"error: {_one_line(exc)}", file=sys.stderr)
        return 1 if isinstance(exc, SolverError) else 2
    except KeyboardInterrupt:
        if debug:
            traceback.print_exc()
        print("error: interrupted (Ctrl-C): the outputs written so far are complete files",
              file=sys.stderr)  # fmt: skip
        return EXIT_INTERRUPTED
    except Exception as exc:  # a fault of the program: one line, the details kept
        if debug:
            traceback.print_exc()
        path = _keep_traceback(exc)
        where = f"its traceback is in {path}" if path else "--debug prints its traceback"
        print(
            f"error: unexpected {type(exc).__name__}: {_one_line(exc)} (a fault of the "
            f"program, not of the input; {where})",
            file=sys.stderr,
        )
        return 1
    finally:
        builds.close()
        sys.stdout, sys.stderr = stdout, stderr


def compile_ahead(parts):
    """Compile the warm-up's `parts` (``simulation.warmup.Part``) not in the cache yet,
    saying so first on stderr with an estimate and then every 10 s (several parts compile
    in worker processes, one here: the command's own report of Numba's compilations then
    says what compiles); nothing when they are cached."""
    from spacerobot.simulation import warmup

    def say(line):
        print(f"  {line}", file=sys.stderr, flush=True)

    warmup.ensure(parts, report=say)
