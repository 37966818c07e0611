"""The names every robot answers, planar or spatial, read from its description.

Descriptions of both kinds define the protocol of ``spacerobot.model.kinds``; a model and
the facade hold a description and answer its structure's key and the names of q, v, u
and the tip deflections through :class:`Described` (their sizes ``nq``, ``nv``, ``nu``,
``n_rigid`` are their own attributes).
"""

from __future__ import annotations

__all__ = ["Described"]


class Described:
    """``key`` and the names of q, v, u and the tips, read from ``self.description``."""

    @property
    def key(self) -> str:
        """The structure's name: ``F5-F5-R``, ``S-R-F3.3-R``."""
        return self.description.key

    def coordinate_names(self):
        """Names of q."""
        return self.description.coordinate_names()

    def speed_names(self):
        """Names of v."""
        return self.description.speed_names()

    def input_names(self):
        """Names of u."""
        return self.description.input_names()

    def tip_names(self):
        """Names of the tip deflections."""
        return self.description.tip_names()
