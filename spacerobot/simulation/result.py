"""What every run returns, planar or spatial, and how a simulator is run to its end.

:class:`Result` is the base of both kinds' results (``SimulationResult`` of a planar
scenario, ``SpatialResult`` of a spatial robot), as scipy's ``OdeResult`` is of every
``solve_ivp`` method: the sample times ``t``, the coordinates ``q``, the speeds ``v``, the
inputs ``inputs`` and the tip deflections ``tips`` per sample, the names of each
(``names``), ``status``, ``message``, ``success`` and ``wall_time``. Code written against it
reads a run of either kind.

A simulator of either kind (``Simulator``, ``SpatialSimulator``) answers ``advance(samples)``,
``interrupt()``, ``result()``, ``k``, ``n_samples`` and ``status``; :func:`run_to_end` drives
one in chunks, so that Ctrl-C stops it between two chunks and the samples done are kept.
"""

from __future__ import annotations

import math
import warnings

from spacerobot.codes import Status

__all__ = ["Result", "run_to_end"]


class Result:
    """The part every run's result shares (planar and spatial).

    Subclasses hold ``t`` (K + 1,), ``q`` (K + 1, nq), ``status``, ``message`` and
    ``wall_time`` [s], and provide ``v`` (K + 1, nv), ``inputs`` (the inputs u of each
    sample, one column per ``names["inputs"]``), ``tips`` (K + 1, f) and ``names`` (a dict
    of the names of the ``coordinates``, ``speeds``, ``inputs`` and ``tips``).
    """

    @property
    def success(self):
        """True when the run reached its end."""
        return self.status == Status.FINISHED

    @property
    def realtime_factor(self):
        """Simulated time over wall time (inf for a run that took no time)."""
        simulated = float(self.t[-1] - self.t[0])
        return simulated / self.wall_time if self.wall_time > 0 else math.inf

    def tip(self, name):
        """The deflection history (K + 1,) of the tip `name` (``names["tips"]``)."""
        names = self.names["tips"]
        if name not in names:
            raise KeyError(f"tip {name!r}: expected one of {names}")
        return self.tips[:, names.index(name)]


def renamed(old, new, value, stacklevel=3):
    """`value`, with a FutureWarning that attribute `old` of a result is now `new`."""
    warnings.warn(
        f"result.{old} is deprecated: use result.{new}", FutureWarning, stacklevel=stacklevel
    )
    return value


def run_to_end(simulator, chunk, progress=None):
    """Advance `simulator` by `chunk` samples at a time until it stops; its result.

    `progress(done_samples, total_samples)` is called after each chunk. Ctrl-C between or
    within chunks marks the run interrupted: the result holds every sample done.
    """
    total = simulator.n_samples + 1
    try:
        while simulator.advance(chunk) == Status.RUNNING:
            if progress is not None:
                progress(simulator.k, total)
    except KeyboardInterrupt:
        simulator.interrupt()
    if progress is not None:
        progress(simulator.k, total)
    return simulator.result()
