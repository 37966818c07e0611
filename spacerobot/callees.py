"""Compiled functions that only compiled code calls: no wrapper for calls from Python.

Numba compiles every function it compiles with a wrapper that converts Python's
objects into the function's arguments, also when only other compiled functions
call it. The wrapper unboxes every array of every argument, and its compile time
grows with their number: for the spatial controller's arguments (its constants,
its workspace, the robot's arrays and buffers: 252 arrays and numbers) it is
about 6 s per function (``python -m benchmarks.wrappers``; docs/performance.md,
"Compiled-only functions"). :func:`compiled_only` compiles a function without it;
calling one from Python raises TypeError instead of entering code that has no
wrapper.

Numba is imported with this module: only modules of compiled code import it.
"""

from __future__ import annotations

from numba import config
from numba.core.registry import CPUDispatcher

from spacerobot.cache import configure_numba

__all__ = ["CompiledOnly", "compiled_only", "WITHOUT_PYTHON_WRAPPER", "WITHOUT_WRAPPERS"]

#: Numba's options of a function compiled code calls through a pointer only (a first-class
#: function: ``cache.Entry(..., pointer_only=True)``): without the wrapper for calls from
#: Python; the C wrapper stays, as a pointer is called through it.
WITHOUT_PYTHON_WRAPPER = {"no_cpython_wrapper": True}

#: Numba's options of a compiled-only function: without the C wrapper too (it takes the
#: arguments' arrays and numbers one by one: about 1.7 s more for the spatial controller's).
#: Numba's cache keys a compilation by its signature alone, so a function that is also
#: reached through a pointer takes ``pointer=True`` (:data:`WITHOUT_PYTHON_WRAPPER`), the
#: options of its pointer's dispatcher.
WITHOUT_WRAPPERS = {**WITHOUT_PYTHON_WRAPPER, "no_cfunc_wrapper": True}


class CompiledOnly(CPUDispatcher):
    """A Numba dispatcher compiled without its Python wrapper (:func:`compiled_only`)."""

    def __call__(self, *args, **kwargs):
        f = self.py_func
        raise TypeError(
            f"{f.__module__}.{f.__qualname__} is called from compiled code only (it is "
            "compiled without a wrapper for calls from Python); call it from a compiled "
            "function, or its Python source, .py_func"
        )


def compiled_only(func=None, *, pointer=False):
    """Decorator: ``njit(cache=True)`` for a function only compiled code calls, compiled
    without the wrappers for calls from Python and from C (module docstring); with
    ``pointer=True``, for one that is also reached through a pointer, the C wrapper kept.
    Under ``NUMBA_DISABLE_JIT=1`` the function itself, as ``numba.njit`` gives.

    Used as ``@compiled_only`` or ``@compiled_only(pointer=True)``.
    """
    if func is None:
        return lambda f: compiled_only(f, pointer=pointer)
    configure_numba()
    if config.DISABLE_JIT:
        return func
    options = WITHOUT_PYTHON_WRAPPER if pointer else WITHOUT_WRAPPERS
    dispatcher = CompiledOnly(py_func=func, targetoptions={"nopython": True, **options})
    dispatcher.enable_caching()
    return dispatcher
