"""Compiled functions that only compiled code calls: no wrapper for calls from Python.

Numba compiles every function it compiles with a wrapper that converts Python's
objects into the function's arguments, also when only other compiled functions
call it. The wrapper unboxes every array of every argument, and its compile time
grows with their number: for the spatial controller's arguments (its constants,
its workspace, the robot's arrays and buffers: 252 arrays and numbers) it is
about 6 s per function, against 0.4 s for the same function without it
(docs/performance.md, "Compiled-only functions"). :func:`compiled_only` compiles
a function without it; calling one from Python raises TypeError instead of
entering code that has no wrapper.

Numba is imported with this module: only modules of compiled code import it.
"""

from __future__ import annotations

from numba import config
from numba.core.registry import CPUDispatcher

from spacerobot.cache import configure_numba

__all__ = ["CompiledOnly", "compiled_only", "WITHOUT_PYTHON_WRAPPER"]

#: Numba's options of a compiled-only function. The C wrapper stays: a first-class function
#: (a pointer) is called through it, and it converts nothing. Every dispatcher of one Python
#: function must be compiled with the same options, because Numba's cache keys a
#: compilation by its signature alone (``cache.Entry(..., pointer_only=True)`` takes these).
WITHOUT_PYTHON_WRAPPER = {"no_cpython_wrapper": True}


class CompiledOnly(CPUDispatcher):
    """A Numba dispatcher compiled without its Python wrapper (:func:`compiled_only`)."""

    def __call__(self, *args, **kwargs):
        f = self.py_func
        raise TypeError(
            f"{f.__module__}.{f.__qualname__} is called from compiled code only (it is "
            "compiled without a wrapper for calls from Python); call it from a compiled "
            "function, or its Python source, .py_func"
        )


def compiled_only(func):
    """Decorator: ``njit(cache=True)`` for a function only compiled code calls, compiled
    without the wrapper for calls from Python (module docstring). Under
    ``NUMBA_DISABLE_JIT=1`` the function itself, as ``numba.njit`` gives."""
    configure_numba()
    if config.DISABLE_JIT:
        return func
    dispatcher = CompiledOnly(
        py_func=func,
        targetoptions={"nopython": True, **WITHOUT_PYTHON_WRAPPER},
    )
    dispatcher.enable_caching()
    return dispatcher
