"""Names of a package imported on first use (PEP 562), so that importing it stays cheap.

A package whose modules need Numba or SciPy exports their names through
:func:`exports`: ``import spacerobot`` and the commands' ``--help``, ``--list``
and input checks then load no compiled code.
"""

from __future__ import annotations

import importlib
import sys
import warnings

__all__ = ["exports", "renamed"]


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


def renamed(module, table):
    """A module ``__getattr__`` for `module` that answers each old name in `table` (old name
    -> new name) with the new name's object and a FutureWarning, as python-control keeps
    its old names for a release.
    """

    def __getattr__(name):
        new = table.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(
            f"{module}.{name} is deprecated: use {module}.{new}", FutureWarning, stacklevel=2
        )
        return getattr(sys.modules[module], new)

    return __getattr__
