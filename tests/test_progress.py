"""Progress reports: a redrawn bar on a terminal, a few plain lines anywhere else.

And output into a pipe whose reader has gone: quiet, the work goes on.
"""

import io
import os
import subprocess
import sys

import pytest

from spacerobot.cli import progress as P
from spacerobot.cli.common import run_reporting_errors


class _Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_not_a_terminal_writes_a_line_every_few_seconds_and_no_carriage_returns(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(P.time, "perf_counter", clock)
    out = io.StringIO()
    bar = P.Progress("unknown-case2", stream=out, every=10.0)
    for k in range(5001):  # a 5001-sample run over 50 s: one call per sample
        clock.now = k * 0.01
        bar(k + 1, 5001)
    bar.close()
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 4 <= len(lines) <= 6, lines  # every 10 s of 50, and the last one
    assert lines[-1].startswith("  unknown-case2: 5001/5001 samples (100 %)")


def test_a_short_task_off_a_terminal_writes_nothing(monkeypatch):
    clock = _Clock()
    monkeypatch.setattr(P.time, "perf_counter", clock)
    out = io.StringIO()
    bar = P.Progress("quick", stream=out)
    for k in range(100):
        clock.now = k * 0.01
        bar(k + 1, 100)
    bar.close()
    assert out.getvalue() == ""


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_terminal_gets_tqdm():
    out = _Terminal()
    bar = P.Progress("run", stream=out)
    bar(10, 100)
    assert bar.bar is not None and type(bar.bar).__module__.startswith("tqdm")
    bar(100, 100)
    bar.close()
    assert bar.bar is None


# --- a reader that goes away: the output stops, the work does not -------------------


class _ClosedPipe(io.StringIO):
    """A stream whose reader has gone: every write raises BrokenPipeError."""

    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def fileno(self):
        raise io.UnsupportedOperation("no file descriptor")


def test_a_closed_pipe_stops_the_output_and_not_the_work(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    result = tmp_path / "result.txt"

    def body():
        for k in range(3):
            print(f"line {k}", flush=True)
        result.write_text("done")
        return 0

    assert run_reporting_errors(body) == 0
    assert result.read_text() == "done"
    assert isinstance(sys.stdout, _ClosedPipe)  # restored after the call


@pytest.mark.parametrize(
    "argv",
    [
        ["spacerobot.sweep", "saturation", "--dry-run"],
        ["spacerobot.sim", "--list"],
        ["spacerobot", "--modes", "1"],
    ],
)
def test_a_command_into_a_closed_pipe_exits_quietly(argv):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the command writes its first line
    try:
        p = subprocess.run(
            [sys.executable, "-m", *argv], stdout=write, stderr=subprocess.PIPE, timeout=120
        )
    finally:
        os.close(write)
    assert p.returncode == 0, p.stderr.decode()
    said = ("  compiling ", "  compiled ", "  still compiling ")  # a first use says so
    lines = [x for x in p.stderr.decode().splitlines() if not x.startswith(said)]
    assert lines == []  # no traceback, no "Exception ignored"
