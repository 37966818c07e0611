"""What the commands share: a one-line argument parser, one-line errors, TOML values."""

from __future__ import annotations

import argparse
import sys
import tomllib
import traceback

from spacerobot.errors import ParameterError, ScenarioError, SolverError

__all__ = ["Parser", "run_reporting_errors", "parse_value"]


def parse_value(text):
    """A --set value in TOML syntax, or the bare word as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word: a string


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


def run_reporting_errors(body, debug=False):
    """``body()``, with bad input reported as one line ``error: ...`` and exit status 2.

    A numerical failure that escapes a run's own status (SolverError) is one
    line too, with status 1 (a run failed). `debug` prints the traceback first.
    """
    try:
        return body()
    except (ScenarioError, ParameterError, OSError, SolverError) as exc:
        if debug:
            traceback.print_exc()
        print(f"error: {' '.join(str(exc).splitlines())}", file=sys.stderr)
        return 1 if isinstance(exc, SolverError) else 2
