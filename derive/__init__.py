"""Symbolic derivation of the flexible space robot and the kernel generator.

Run ``python -m derive`` (or ``make derive``) to regenerate ``generated/``.
"""

from .generate import Model, generate  # noqa: F401
