"""Symbolic derivation of the flexible space robot and the kernel generator.

Run ``python -m derive`` (or ``make derive``) to regenerate ``generated/``.
"""

from spacerobot.lazy import renamed

from .generate import SymbolicModel, generate  # noqa: F401

#: The old name, for a release (the runtime's robot model is ``spacerobot.Model``).
__getattr__ = renamed(__name__, {"Model": "SymbolicModel"})
