"""The user's cache: Numba's compiled code and the kernels built for robot descriptions.

Both live under ``$XDG_CACHE_HOME/spacerobot`` (``~/.cache/spacerobot`` by default):
``numba-<hash>/`` (keyed by the package's sources) and ``chains/`` (see
``spacerobot.model.build``). ``make clean`` removes them.

Numba's cache folder is set where compiled code is first defined, not when the
package is imported: every compiled function of the package is decorated with
:func:`njit` below, which points Numba at the folder the first time it is
used (Numba reads the folder when a function is decorated), and the kernels'
loader (``spacerobot.model.kernels``) does the same before it imports them.
``import spacerobot`` alone changes nothing in the process.
"""

import functools
import hashlib
import os
from pathlib import Path

#: Source-keyed cache folders kept besides the one in use (older ones are removed).
KEEP_CACHES = 3


def cache_root():
    """The project's cache folder: $XDG_CACHE_HOME/spacerobot (~/.cache/spacerobot)."""
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spacerobot"


def digest_files(files, seed=b"", length=16):
    """A hash of (label, path) pairs, each file's label and bytes in turn after `seed`
    (`length` hex digits): the one rule of the package's source hashes (this module's
    cache key, ``spacerobot.model.derivation.derivation_hash``)."""
    digest = hashlib.sha256(seed)
    for label, path in files:
        digest.update(label.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:length]


_DIGEST = []


def source_digest():
    """A hash of the source of the package and its kernels (16 hex digits), once a process."""
    if not _DIGEST:
        import importlib.util

        roots = [Path(__file__).parent]
        spec = importlib.util.find_spec("spacerobot.generated")
        if spec is not None and spec.submodule_search_locations:
            roots += [Path(p) for p in spec.submodule_search_locations]
        files = [
            (f.relative_to(root).as_posix(), f)
            for root in dict.fromkeys(roots)
            for f in sorted(root.rglob("*.py"))
        ]
        _DIGEST.append(digest_files(files))
    return _DIGEST[0]


def numba_cache_dir():
    """A Numba cache folder keyed by the source of the package and its kernels.

    Numba's on-disk cache checks only the file of the function it compiled:
    a cached caller keeps running a callee's old code after the callee's file
    changes. Keying the whole cache by a hash of every source file makes any
    change start from a fresh cache. ``NUMBA_CACHE_DIR`` set by the user wins
    (None is returned then).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    return cache_root() / f"numba-{source_digest()}"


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


_CONFIGURED = []


def configure_numba():
    """Point Numba's on-disk cache at the source-keyed folder (unless NUMBA_CACHE_DIR is set).

    The folder is chosen once a process; returns it (None when NUMBA_CACHE_DIR is set or
    the home is not writable: Numba's own choice then). Each call points Numba at it
    again: Numba reads every ``NUMBA_*`` variable again whenever one of them has changed
    (at its next compilation), and so puts its cache folder back to its default, which a
    function decorated after that would use, compiling what the folder holds again.
    """
    if _CONFIGURED:
        folder = _CONFIGURED[0]
        if folder is not None and not os.environ.get("NUMBA_CACHE_DIR"):
            import numba

            numba.config.reload_config()  # take in a changed variable now, not later
            numba.config.CACHE_DIR = str(folder)
        return folder
    _CONFIGURED.append(None)
    folder = numba_cache_dir()
    if folder is None:
        return None
    try:
        new = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        if new:
            prune_caches(folder)
    except OSError:
        return None  # unwritable home: Numba's default (__pycache__) then
    import numba

    numba.config.CACHE_DIR = str(folder)
    _CONFIGURED[0] = folder
    return folder


def njit(*args, **options):
    """``numba.njit``, with Numba's cache pointed at the package's folder first.

    Used as ``@njit``, ``@njit(cache=True)`` or ``@njit(signature, cache=True)``.
    """
    configure_numba()
    import numba

    return numba.njit(*args, **options)


class Entry:
    """A Python entry point into compiled code, compiled with an explicit signature on first use.

    An explicit signature (first-class function types for the kernels) makes one
    cached compilation serve every N, but ``numba.njit(signature)`` compiles, or
    loads from the cache, when the module is imported, whether or not the
    process calls the function. An Entry does so on its first call. Compiled
    code does not call an Entry; it calls the plain compiled function the entry
    wraps.

    Parameters
    ----------
    py_func : function
    signature : numba signature, or a callable returning one
        A callable is called at the first use (for types that take work to build).
    """

    #: Numba's options besides the signature and the cache.
    options = {}

    def __init__(self, py_func, signature):
        self.py_func = py_func
        self._signature = signature
        self._dispatcher = None
        self.__doc__ = py_func.__doc__
        self.__name__ = py_func.__name__
        self.__qualname__ = py_func.__qualname__
        self.__module__ = py_func.__module__

    @property
    def dispatcher(self):
        """The compiled function (compiled or loaded from the cache now if it was not)."""
        if self._dispatcher is None:
            sig = self._signature() if callable(self._signature) else self._signature
            self._dispatcher = njit(sig, cache=True, **self.options)(self.py_func)
        return self._dispatcher

    def __call__(self, *args):
        d = self._dispatcher  # compiled already: no property lookup on the per-call path
        return (d if d is not None else self.dispatcher)(*args)


def entry(signature):
    """Decorator: an :class:`Entry` of the function with `signature`."""
    return lambda f: Entry(f, signature)


#: Numba's options of a function compiled code calls through a pointer only (a first-class
#: function: :class:`PointerEntry`): without the wrapper for calls from Python
#: (:func:`compiled_only`); the C wrapper stays, as a pointer is called through it.
WITHOUT_PYTHON_WRAPPER = {"no_cpython_wrapper": True}

#: Numba's options of a compiled-only function: without the C wrapper too (it takes the
#: arguments' arrays and numbers one by one: about 1.7 s more for the spatial controller's).
#: Numba's cache keys a compilation by its signature alone, so a function that is also
#: reached through a pointer takes ``pointer=True`` (:data:`WITHOUT_PYTHON_WRAPPER`), the
#: options of its pointer's dispatcher.
WITHOUT_WRAPPERS = {**WITHOUT_PYTHON_WRAPPER, "no_cfunc_wrapper": True}


class PointerEntry(Entry):
    """An :class:`Entry` that compiled code calls through a pointer only (its
    :attr:`dispatcher` passed as a first-class function), Python never: compiled without
    the wrapper for calls from Python, as :func:`compiled_only` compiles (its docstring).
    Calling it raises TypeError."""

    options = WITHOUT_PYTHON_WRAPPER

    def __call__(self, *args):
        raise TypeError(
            f"{self.__module__}.{self.__qualname__} is called through a pointer only: pass "
            "its .dispatcher to compiled code"
        )


def compiled_only(func=None, *, pointer=False):
    """Decorator: ``njit(cache=True)`` for a function only compiled code calls, compiled
    without Numba's wrappers for calls from Python and from C.

    Numba compiles every function with a wrapper that converts Python's objects into its
    arguments, also when only other compiled functions call it. The wrapper unboxes every
    array of every argument, and its compile time grows with their number: for the spatial
    controller's arguments (its constants, its workspace, the robot's arrays and buffers:
    252 arrays and numbers) it is about 6 s a function (``python -m benchmarks.wrappers``;
    docs/performance.md, "Compiled-only functions"). Calling a compiled-only function from
    Python raises TypeError instead of entering code that has no wrapper. With
    ``pointer=True``, for a function also reached through a pointer, the C wrapper is kept.
    Under ``NUMBA_DISABLE_JIT=1`` the function itself, as ``numba.njit`` gives.

    Used as ``@compiled_only`` or ``@compiled_only(pointer=True)``.
    """
    if func is None:
        return lambda f: compiled_only(f, pointer=pointer)
    configure_numba()
    from numba import config

    if config.DISABLE_JIT:
        return func
    options = WITHOUT_PYTHON_WRAPPER if pointer else WITHOUT_WRAPPERS
    dispatcher = _compiled_only_type()(py_func=func, targetoptions={"nopython": True, **options})
    dispatcher.enable_caching()
    return dispatcher


@functools.cache
def _compiled_only_type():
    """``CompiledOnly``, the dispatcher type of :func:`compiled_only` (made at its first use,
    as Numba is imported then, not with this module)."""
    from numba.core.registry import CPUDispatcher

    class CompiledOnly(CPUDispatcher):
        """A Numba dispatcher compiled without its wrapper for calls from Python."""

        def __call__(self, *args, **kwargs):
            f = self.py_func
            raise TypeError(
                f"{f.__module__}.{f.__qualname__} is called from compiled code only (it is "
                "compiled without a wrapper for calls from Python); call it from a compiled "
                "function, or its Python source, .py_func"
            )

    CompiledOnly.__module__, CompiledOnly.__qualname__ = __name__, "CompiledOnly"
    return CompiledOnly


def __getattr__(name):
    """``CompiledOnly`` (pickle finds a dispatcher's type by its name here)."""
    if name == "CompiledOnly":
        return _compiled_only_type()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
