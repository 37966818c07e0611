"""Names of a package imported on first use (PEP 562), so that importing it stays cheap.

A package whose modules need Numba or SciPy exports their names through
:func:`exports`: ``import spacerobot`` and the commands' ``--help``, ``--list``
and input checks then load no compiled code.
"""

from __future__ import annotations

import importlib
import sys

__all__ = ["exports"]


def exports(package, table):
    """A module ``__getattr__`` for `package` that imports ``table[name]`` on first use of name.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict of str to str
        Exported name -> the module that defines it.
    """

    def __getattr__(name):
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)  # later uses are plain attribute reads
        return value

    return __getattr__
