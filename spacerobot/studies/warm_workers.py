"""The Dask worker plugin of the sweeps: compiled code ready on each worker before its first run.

Imported only where a sweep runs on a Dask cluster (it needs ``distributed``).
"""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["WarmupPlugin"]


class WarmupPlugin(WorkerPlugin):
    """A Dask worker plugin: each worker compiles, or loads, a sweep's compiled parts once,
    when it starts, before its first run (``spacerobot.simulation.warmup``).

    Registered with ``client.register_plugin``: a worker that joins later runs it
    too. On a machine whose cache holds the parts (a LocalCluster after the sweep's
    own warmup, or a cluster whose workers share a cache folder,
    ``XDG_CACHE_HOME`` or ``NUMBA_CACHE_DIR`` on a shared file system) the worker
    loads them in a second or two; otherwise it compiles them, once per machine
    folder.
    """

    name = "spacerobot-warmup"

    def __init__(self, parts):
        self.parts = list(parts)

    def setup(self, worker=None):
        from spacerobot.simulation import warmup

        for part in self.parts:
            try:
                warmup.compile_part(part)  # loads from the cache when it is there
            except Exception:  # noqa: BLE001 - the run compiles it and reports the error
                pass
