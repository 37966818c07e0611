"""The user's cache: Numba's compiled code and the kernels built for robot descriptions.

Both live under ``$XDG_CACHE_HOME/spacerobot`` (``~/.cache/spacerobot`` by default):
``numba-<hash>/`` (keyed by the package's sources) and ``chains/`` (see
``spacerobot.model.build``). ``make clean`` removes them.
"""

import hashlib
import os
from pathlib import Path

#: Source-keyed cache folders kept besides the one in use (older ones are removed).
KEEP_CACHES = 3


def cache_root():
    """The project's cache folder: $XDG_CACHE_HOME/spacerobot (~/.cache/spacerobot)."""
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacerobot"


def numba_cache_dir():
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
    return cache_root() / f"numba-{digest.hexdigest()[:16]}"


def prune_caches(current, keep=KEEP_CACHES):
    """Remove the source-keyed cache folders of older sources, but the `keep` newest."""
    import shutil

    others = sorted(
        (p for p in current.parent.glob("numba-*") if p != current and p.is_dir()),
        key=lambda p: p.stat().st_mtime,
        reverse=True,
    )
    for old in others[keep:]:
        shutil.rmtree(old, ignore_errors=True)


def configure_numba():
    """Point Numba's on-disk cache at the source-keyed folder (unless NUMBA_CACHE_DIR is set)."""
    folder = numba_cache_dir()
    if folder is None:
        return
    try:
        new = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        if new:
            prune_caches(folder)
    except OSError:
        return  # unwritable home: Numba's default (__pycache__) then
    import numba

    numba.config.CACHE_DIR = str(folder)
