"""Worker processes that end with the process that started them.

The warm-up's compiling processes (``spacerobot.simulation.warmup``) and the figure
writer's (``spacerobot.plots.run``) are spawned ``ProcessPoolExecutor`` workers. A
Ctrl-C reaches them with their parent (one process group), but a SIGTERM or SIGKILL
sent to the command alone did not: its workers lived on, idle, holding their memory
(two of a killed ``python -m spacerobot.sim`` were still there 37 minutes later). Each
worker of :func:`spawn_pool` watches its parent and exits within a second of it.
"""

from __future__ import annotations

__all__ = ["spawn_pool"]

#: Seconds between a worker's looks at its parent.
WATCH_PERIOD = 1.0


def spawn_pool(workers):
    """A ``concurrent.futures.ProcessPoolExecutor`` of `workers` spawned processes, each of
    which exits when the process that made the pool is gone."""
    import concurrent.futures
    import multiprocessing
    import os

    return concurrent.futures.ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_exit_with,
        initargs=(os.getpid(),),
    )


def _exit_with(parent):
    """In a worker: a daemon thread that ends the process once `parent` is no longer its
    parent (it died and the worker was handed to another)."""
    import os
    import threading
    import time

    def watch():
        while os.getppid() == parent:
            time.sleep(WATCH_PERIOD)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
