"""Numba's compilations as they happen: what compiles, for how long, and a heartbeat.

Numba broadcasts a ``numba:compile`` event around every compilation that its
on-disk cache could not answer (``numba.core.event``); a function that loads
from the cache broadcasts nothing. :class:`CompileLog` listens to them: it
records each compilation with its inclusive time (its callees compiled for it
included) and its exclusive time, and, given a ``report`` callback, says when
a compilation starts and ends and, while one runs, that it still runs, so that
a cold start is never silent for long. The compile profile of ``make bench``
and ``python -m benchmarks.compile_profile`` is this log; the commands render
its reports (nothing here prints).

Numba is imported when a log is entered, not when this module is.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

__all__ = ["Compilation", "CompileLog", "profile_table"]


@dataclass(frozen=True)
class Compilation:
    """One compilation of one function for one signature.

    Attributes
    ----------
    name : str
        ``module.qualname`` of the compiled Python function.
    signature : str
        The argument types, as Numba prints them.
    inclusive : float
        Seconds from its start to its end, the callees it compiled included.
    exclusive : float
        `inclusive` less the inclusive times of the compilations it started.
    depth : int
        0 for a compilation started from Python, 1 for a callee of one, ...
    """

    name: str
    signature: str
    inclusive: float
    exclusive: float
    depth: int


def _lifted(dispatcher):
    """Whether `dispatcher` is a block Numba lifted out of a compiled function (a ``with
    numba.objmode`` block): it compiles at its function's first call in every process,
    never from the cache, in milliseconds, so it is recorded but not reported."""
    from numba.core.dispatcher import LiftedCode

    return isinstance(dispatcher, LiftedCode)


def _name(dispatcher):
    f = getattr(dispatcher, "py_func", None)
    if f is None:
        return repr(dispatcher)
    return f"{f.__module__}.{f.__qualname__}"


class CompileLog:
    """Record Numba's compilations while entered; optionally report them as they happen.

    Parameters
    ----------
    report : callable, optional
        Called with one line of text: when a compilation started from Python
        begins and ends, and every `heartbeat` seconds while one runs with
        nothing else said.
    heartbeat : float
        Seconds of silence after which `report` is told what still compiles.

    Attributes
    ----------
    compilations : list of Compilation
        In the order they ended.
    """

    #: How many logs with a report are open in this process (an inner log need not say
    #: what an outer one says already).
    reporting = 0

    def __init__(self, report=None, heartbeat=10.0):
        self.report = report
        self.heartbeat = float(heartbeat)
        self.compilations = []
        self._stack = []  # [name, start, children's inclusive time]
        self._lock = threading.Lock()
        self._last_said = time.perf_counter()
        self._stop = threading.Event()
        self._thread = None
        self._listener = None

    # -- numba.core.event.Listener protocol (through _Listener) --

    def _on_start(self, event):
        now = time.perf_counter()
        dispatcher = event.data["dispatcher"]
        name, quiet = _name(dispatcher), _lifted(dispatcher)
        with self._lock:
            self._stack.append([name, now, 0.0, str(event.data.get("args", "")), quiet])
            top = len(self._stack) == 1
        if top and not quiet:
            self._say(f"compiling {name} ...")

    def _on_end(self, event):
        now = time.perf_counter()
        with self._lock:
            if not self._stack:
                return
            name, start, children, sig, quiet = self._stack.pop()
            inclusive = now - start
            if self._stack:
                self._stack[-1][2] += inclusive
            depth = len(self._stack)
            self.compilations.append(Compilation(name, sig, inclusive, inclusive - children, depth))
        if depth == 0 and not quiet:
            self._say(f"compiled {name} in {inclusive:.1f} s")

    def _say(self, line):
        self._last_said = time.perf_counter()
        if self.report is not None:
            self.report(line)

    def _beat(self):
        while not self._stop.wait(min(1.0, self.heartbeat)):
            now = time.perf_counter()
            with self._lock:
                if not self._stack or now - self._last_said < self.heartbeat:
                    continue
                name, start = self._stack[-1][0], self._stack[0][1]
            self._say(f"still compiling {name} ({now - start:.0f} s so far)")

    # -- context --

    def __enter__(self):
        from numba.core import event

        log = self

        class _Listener(event.Listener):
            def on_start(self, ev):
                log._on_start(ev)

            def on_end(self, ev):
                log._on_end(ev)

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        if self.report is not None:
            CompileLog.reporting += 1
        if self.report is not None and self.heartbeat > 0:
            self._stop.clear()
            self._thread = threading.Thread(target=self._beat, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc):
        from numba.core import event

        event.unregister("numba:compile", self._listener)
        if self.report is not None:
            CompileLog.reporting -= 1
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
        return False

    # -- summaries --

    @property
    def total(self):
        """Seconds spent compiling (the compilations started from Python)."""
        return sum(c.inclusive for c in self.compilations if c.depth == 0)

    def by_function(self):
        """{name: (count, exclusive seconds, inclusive seconds of its top-level compilations)}."""
        out = {}
        for c in self.compilations:
            n, ex, inc = out.get(c.name, (0, 0.0, 0.0))
            out[c.name] = (n + 1, ex + c.exclusive, inc + (c.inclusive if c.depth == 0 else 0.0))
        return out


def profile_table(log, top=None):
    """Rows (name, count, exclusive s, share of the total) by exclusive time, largest first."""
    rows = sorted(log.by_function().items(), key=lambda kv: -kv[1][1])
    total = sum(ex for _, (_, ex, _) in rows) or 1.0
    rows = [(name, n, ex, ex / total) for name, (n, ex, _) in rows]
    return rows[:top] if top else rows
