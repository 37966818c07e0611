"""spacerobot: a planar space robot with a rigid base, two flexible arms and a
rigid end-effector, tracking and docking with a moving target.

The equations of motion are derived symbolically (``derive/``) and shipped
as compiled kernels (``spacerobot.generated``); this package is the runtime
over them. Start with :class:`Robot`::

    import spacerobot
    robot = spacerobot.Robot()          # dissertation defaults, N = 5
    M = robot.mass_matrix(q)
"""

import hashlib
import os
from pathlib import Path

#: Source-keyed cache folders kept besides the one in use (older ones are removed).
KEEP_CACHES = 3


def _cache_root():
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacerobot"


def _numba_cache_dir():
    """A Numba cache folder keyed by the source of the package and its kernels.

    Numba's on-disk cache checks only the file of the function it compiled:
    a cached caller keeps running a callee's old code after the callee's file
    changes. Keying the whole cache by a hash of every source file makes any
    change start from a fresh cache. ``NUMBA_CACHE_DIR`` set by the user wins.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    import importlib.util

    roots = [Path(__file__).parent]
    spec = importlib.util.find_spec("spacerobot.generated")
    if spec is not None and spec.submodule_search_locations:
        roots += [Path(p) for p in spec.submodule_search_locations]
    digest = hashlib.sha256()
    for root in dict.fromkeys(roots):
        for f in sorted(root.rglob("*.py")):
            digest.update(f.relative_to(root).as_posix().encode())
            digest.update(f.read_bytes())
    return _cache_root() / f"numba-{digest.hexdigest()[:16]}"


def _prune_caches(current, keep=KEEP_CACHES):
    """Remove the source-keyed cache folders of older sources, but the `keep` newest."""
    import shutil

    others = sorted(
        (p for p in current.parent.glob("numba-*") if p != current and p.is_dir()),
        key=lambda p: p.stat().st_mtime,
        reverse=True,
    )
    for old in others[keep:]:
        shutil.rmtree(old, ignore_errors=True)


def _configure_numba():
    folder = _numba_cache_dir()
    if folder is None:
        return
    try:
        new = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        if new:
            _prune_caches(folder)
    except OSError:
        return  # unwritable home: Numba's default (__pycache__) then
    import numba

    numba.config.CACHE_DIR = str(folder)


_configure_numba()

from spacerobot.model.parameters import Parameters  # noqa: E402
from spacerobot.model.robot import Model, Robot, Workspace  # noqa: E402
from spacerobot.version import __version__  # noqa: E402

__all__ = ["Robot", "Model", "Workspace", "Parameters", "__version__"]
