"""A planar robot's states and inputs in its spatial form (``SpatialDescription.from_planar``).

The planar coordinates' angles are absolute (Sec. 2.1); the spatial joint angle i is
``th_i - th_{i-1}`` less the tip slope of a flexible link i - 1 (docs/spatial.md §5), and
the planar elastic coordinates are the in-plane ``bending_y`` modes. So the speeds map
linearly, ``v = A pdot``, and so do the angles and deflections; the base's angle th0
becomes the quaternion ``[cos th0/2, 0, 0, sin th0/2]``.
"""

from __future__ import annotations

import math

import numpy as np

from spacerobot.model.description import Description
from spacerobot.model.spatial.description import SpatialDescription

__all__ = ["PlanarEmbedding"]


class PlanarEmbedding:
    """The map of a planar description's q, v and F onto its spatial form's q, v and u.

    Parameters
    ----------
    planar : Description
    spatial : SpatialDescription
        ``SpatialDescription.from_planar(planar, ...)`` (out-of-plane modes allowed).

    Attributes
    ----------
    A : (nv, n) ndarray
        ``v = A pdot``.
    """

    def __init__(self, planar: Description, spatial: SpatialDescription):
        if len(planar.links) != spatial.n_links:
            raise ValueError(
                f"spatial = {spatial.key}: expected the spatial form of the planar "
                f"{planar.key} (from_planar)"
            )
        self.planar, self.spatial = planar, spatial
        L, n = len(planar.links), planar.n
        A = np.zeros((spatial.nv, n))
        A[0, 0] = A[1, 1] = A[5, 2] = 1.0
        slices = planar.chain.elastic_slices()
        integrals = planar.integrals()
        k = 6 + L
        for i, lk in enumerate(spatial.links, start=1):
            A[6 + i - 1, 3 + i - 1] = 1.0
            A[6 + i - 1, 3 + i - 2] = -1.0
            if i > 1 and planar.links[i - 2].flexible:
                A[6 + i - 1, slices[i - 1]] -= integrals[i - 1].tip_slope
            if lk.flexible:
                ny = lk.bending_y.modes
                A[k : k + ny, slices[i]] = np.eye(ny)
                k += lk.n_modes
        self.A = A

    def configuration(self, p):
        """The spatial q of the planar q `p`."""
        p = np.asarray(p, dtype=np.float64)
        q = np.zeros(self.spatial.nq)
        q[:2] = p[:2]
        q[3], q[6] = math.cos(p[2] / 2), math.sin(p[2] / 2)
        q[7:] = (self.A @ p)[6:]  # linear in the angles and deflections
        return q

    def speeds(self, pdot):
        """The spatial v of the planar speeds `pdot`."""
        return self.A @ np.asarray(pdot, dtype=np.float64)

    def inputs(self, F):
        """The spatial u of the planar real forces F (the out-of-plane ones zero)."""
        L = len(self.planar.links)
        u = np.zeros(self.spatial.nu)
        u[0:2], u[5], u[6 : 6 + L] = F[0:2], F[2], F[3 : 3 + L]
        k, ku = 3 + L, 6 + L
        for lk in self.spatial.links:
            if lk.flexible:
                ny = lk.bending_y.modes
                u[ku : ku + ny] = F[k : k + ny]
                k += ny
                ku += ny + (lk.bending_z.modes if lk.bending_z else 0)
        return u
