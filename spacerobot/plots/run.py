"""The figures of a run, drawn in place or in worker processes.

A command that simulates several runs (``python -m spacerobot.sim case1`` runs the
known-target run and eight variants) spent most of its time drawing: `FigureWriter` draws
each run's figures in worker processes while the next run simulates, and
`FigureWriter.wait` returns once every file is written. Its workers start, and load
matplotlib and the fonts, when it is made, while the first run computes.
"""

from __future__ import annotations

import os
from pathlib import Path

from spacerobot.workers import spawn_pool

__all__ = ["write_run_figures", "write_force_comparison", "FigureWriter"]


def write_run_figures(arrays, description, out_dir, case=1, animate=False):
    """Write the figures of one run into `out_dir`.

    Parameters
    ----------
    arrays : mapping
        The run's results (``Result.arrays()``).
    description : spacerobot.model.description.Description
        Its robot: with the dissertation's structure, Figs. 4.2-4.7 (and ``animation.gif``
        with `animate`); any other chain, the chain's figures.
    out_dir : str or os.PathLike
    case : {1, 2}, optional
        Which of Fig. 4.2a and 4.2b the time-lapse is.
    animate : bool, optional

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    from spacerobot import plots as P

    if description.fits_parameters():
        params = description.to_parameters()
        paths = P.write_chapter4_figures(arrays, params, out_dir, case)
        if animate:
            paths.append(P.animate(arrays, params, Path(out_dir) / "animation.gif"))
        return paths
    from spacerobot.plots.chain import write_chain_figures

    return write_chain_figures(arrays, description, out_dir)


def write_force_comparison(continuous, discrete, path):
    """Write Fig. 4.1, the original law's forces with and without the discretisation
    (`spacerobot.plots.force_comparison` of the two runs' ``Result.arrays()``), to `path`;
    the list of the file written, as the other writers return."""
    from spacerobot import plots as P

    return [P.write_figure(P.force_comparison(continuous, discrete), path)]


def _ready():
    """A worker's first task: matplotlib, the figure modules and the fonts loaded (a small
    figure with text and mathtext drawn), so that the first run's figures do not wait."""
    import io

    from spacerobot.plots.common import new_figure

    fig, axes = new_figure((2.0, 1.5), title="ready")
    axes[0, 0].plot([0.0, 1.0], [0.0, 1.0], label=r"$\theta$")
    axes[0, 0].legend()
    fig.savefig(io.BytesIO(), format="png")
    return os.getpid()


class FigureWriter:
    """Draws runs' figures in up to `workers` processes (spawned: no state of the caller's
    is shared); ``with FigureWriter() as w: w.submit(...); ...; w.wait()``.

    Parameters
    ----------
    workers : int, optional
        Processes, at most the machine's cores (default 2).
    """

    def __init__(self, workers=2):
        workers = max(1, min(int(workers), os.cpu_count() or 1))
        self._pool = spawn_pool(workers)
        # every worker started now (a task each), each loading what drawing needs
        self._ready = [self._pool.submit(_ready) for _ in range(workers)]
        self._pending = []

    def submit(self, arrays, description, out_dir, case=1, animate=False):
        """Queue one run's figures (the arguments of `write_run_figures`)."""
        self.submit_call(write_run_figures, dict(arrays), description, out_dir, case, animate)

    def submit_call(self, function, *args):
        """Queue ``function(*args)``, a module-level function that writes figures and returns
        the list of their paths."""
        self._pending.append(self._pool.submit(function, *args))

    def wait(self):
        """Block until every queued figure is written; the list of files, or the first
        drawing's error raised."""
        paths = []
        for future in self._pending:
            paths += future.result()
        self._pending = []
        return paths

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._pool.shutdown(wait=exc[0] is None, cancel_futures=exc[0] is not None)
        return False
