"""Progress reports that suit their sink: a redrawn bar on a terminal, plain lines elsewhere.

On a terminal the bar is tqdm's, shown once a task has run for a second. When the
stream is not a terminal (CI, a pipe, a log file) a bar's carriage-return frames
would fill the log; there a line is written at most every ``every`` seconds, and
only for tasks that run that long, with a last line when such a task ends.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress", "Compiling"]


class Progress:
    """A progress report, called as ``progress(done, total)`` and closed with ``close()``.

    Parameters
    ----------
    label : str
        What is running (a scenario, a sweep).
    unit : str
        What ``done`` counts.
    stream : file, default sys.stderr
    every : float
        Seconds between lines when the stream is not a terminal.
    """

    def __init__(self, label, unit="samples", stream=None, every=10.0):
        self.label, self.unit, self.every = label, unit, every
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self.last = self.start
        self.lines = 0
        self.done = self.total = 0
        self.bar = None
        isatty = getattr(self.stream, "isatty", None)
        self.terminal = bool(isatty and isatty())

    def __call__(self, done, total):
        self.done, self.total = done, total
        if self.terminal:
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(
                    total=total,
                    desc=f"  {self.label}",
                    unit=f" {self.unit}",
                    file=self.stream,
                    delay=1.0,
                    leave=False,
                    dynamic_ncols=True,
                    unit_scale=True,
                )
            self.bar.update(done - self.bar.n)
            return
        now = time.perf_counter()
        if now - self.last >= self.every:
            self.last = now
            self._line(done, total, now)

    def _line(self, done, total, now):
        share = 100.0 * done / total if total else 100.0
        self.stream.write(
            f"  {self.label}: {done}/{total} {self.unit} ({share:.0f} %), "
            f"{now - self.start:.0f} s\n"
        )
        self.stream.flush()
        self.lines += 1

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.lines:
            self._line(self.done, self.total, time.perf_counter())

    def write(self, line):
        """A line of text that does not break the bar."""
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            self.stream.write(line + "\n")
            self.stream.flush()


class Compiling:
    """What compiles, said as it happens: the warmup's parts and Numba's own compilations.

    ``with Compiling() as c:`` renders the reports of ``spacerobot.simulation.warmup.ensure``
    (``c.report``, ``c.progress``) and, while the block runs, of a
    ``spacerobot.compiling.CompileLog`` (a compilation the warmup did not cover), one
    line each, so that no cold compile is silent for more than its heartbeat (10 s).
    """

    def __init__(self, stream=None, heartbeat=10.0):
        self.bar = Progress("compiling", unit="parts", stream=stream, every=heartbeat)
        self.heartbeat = heartbeat
        self.log = None

    def report(self, line):
        self.bar.write(f"  {line}")

    def progress(self, done, total):
        self.bar(done, total)

    def __enter__(self):
        from spacerobot.compiling import CompileLog

        self.log = CompileLog(report=self.report, heartbeat=self.heartbeat).__enter__()
        return self

    def __exit__(self, *exc):
        self.log.__exit__(*exc)
        self.bar.close()
        return False
