"""The structure of a planar chain: what the derivation needs to know of a robot.

A robot is a floating rigid base (body 0, coordinates x0, y0, th0) carrying a
serial chain of links 1..L, each rigid or flexible (an Euler-Bernoulli beam
with N_i assumed modes). Joint 1 sits on the base at ``R + C0^T [0, L0]``,
joint i + 1 at the tip of link i; every angle th_i is absolute (Sec. 2.1). The
output point is the far end of the last link.

Only this structure enters the symbolic model: masses, lengths, moments,
stiffnesses and the modal integrals of the shape functions are symbols, given
numbers at run time. So one set of kernels serves every robot of one
structure, whatever its numbers and its shape-function family.

The dissertation's robot is ``Chain.dissertation(N)``: flexible, flexible,
rigid (two arms of N modes each and the end-effector).

``stiffening`` selects the model of the flexible links: False (the dissertation's,
docs/model.md §1) keeps their deflection lateral and linear; True adds each link's
foreshortening and the geometric stiffening it brings (docs/model.md §11). It is part of
the structure, since it changes the equations, not only their numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Largest number of links after the base (link indices are one digit in symbol names).
MAX_LINKS = 9
#: Largest number of modes of one flexible link.
MAX_MODES = 8
#: The suffix of the key of a chain with geometric stiffening (``F5-R-GS``).
STIFFENING_KEY = "GS"


@dataclass(frozen=True)
class Link:
    """One link of the chain: rigid (``n_modes = 0``) or flexible with N modes."""

    n_modes: int = 0

    def __post_init__(self):
        n = self.n_modes
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_MODES:
            raise ValueError(
                f"n_modes = {n!r}: expected an int in 0..{MAX_MODES} (0 for a rigid link)"
            )

    @property
    def flexible(self):
        return self.n_modes > 0


@dataclass(frozen=True)
class Chain:
    """The links after the base, in order from the base to the output point.

    Parameters
    ----------
    links : tuple of Link
        At least one link, at most `MAX_LINKS`.
    stiffening : bool
        Foreshortening and geometric stiffening of the flexible links (docs/model.md §11).
    """

    links: tuple
    stiffening: bool = False

    def __post_init__(self):
        if not isinstance(self.stiffening, bool):
            raise ValueError(f"stiffening = {self.stiffening!r}: expected True or False")
        links = tuple(self.links)
        if not 1 <= len(links) <= MAX_LINKS:
            raise ValueError(f"{len(links)} links: expected 1..{MAX_LINKS} links after the base")
        for k, link in enumerate(links):
            if not isinstance(link, Link):
                raise ValueError(f"links[{k}] = {link!r}: expected a Link")
        object.__setattr__(self, "links", links)

    @classmethod
    def dissertation(cls, n_modes):
        """Two flexible arms of N modes each and a rigid end-effector (Sec. 2.1)."""
        return cls((Link(n_modes), Link(n_modes), Link(0)))

    @classmethod
    def from_key(cls, key):
        """The inverse of `key`: ``"F5-F5-R"`` -> flexible 5, flexible 5, rigid; a final
        ``-GS`` turns on the stiffening."""
        links, parts = [], key.split("-")
        stiffening = parts[-1] == STIFFENING_KEY
        for part in parts[:-1] if stiffening else parts:
            if part == "R":
                links.append(Link(0))
            elif part[:1] == "F" and part[1:].isdigit():
                links.append(Link(int(part[1:])))
            else:
                raise ValueError(
                    f"chain key {key!r}: part {part!r} is not 'R' or 'F<N>' "
                    f"(or a final {STIFFENING_KEY!r})"
                )
        return cls(tuple(links), stiffening)

    @property
    def key(self):
        """A short name of the structure, e.g. ``"F5-F5-R"``, ``"F5-F5-R-GS"`` with the
        stiffening (also the cache folder's name)."""
        parts = [f"F{link.n_modes}" if link.flexible else "R" for link in self.links]
        return "-".join(parts + ([STIFFENING_KEY] if self.stiffening else []))

    @property
    def n_links(self):
        return len(self.links)

    @property
    def n_rigid(self):
        """Rigid coordinates: x0, y0, th0 and one angle per link."""
        return 3 + self.n_links

    @property
    def n_elastic(self):
        return sum(link.n_modes for link in self.links)

    @property
    def n(self):
        return self.n_rigid + self.n_elastic

    @property
    def flexible(self):
        """Indices i (1-based) of the flexible links."""
        return [i for i, link in enumerate(self.links, start=1) if link.flexible]

    def elastic_slices(self):
        """{link index i: slice of q holding xi_i} for the flexible links."""
        out, start = {}, self.n_rigid
        for i, link in enumerate(self.links, start=1):
            if link.flexible:
                out[i] = slice(start, start + link.n_modes)
                start += link.n_modes
        return out

    def dissertation_modes(self):
        """N if this is the dissertation's structure with N modes per arm, else None."""
        lk = self.links
        if len(lk) == 3 and lk[0].flexible and lk[1] == lk[0] and not lk[2].flexible:
            return lk[0].n_modes
        return None


#: The modules of a chain's kernel package (``derive.generate``).
KERNEL_MODULES = ("dynamics", "kinematics", "perturbation", "partition")


def first_modules(chain: Chain) -> tuple:
    """The modules a chain built on first use derives at once (``spacerobot.model.build``):
    all of them, but for a stiffened chain only the dynamics and kinematics. Derived apart, a
    module repeats most of the derivation (the Lagrange equations), so only the stiffened
    chain's two costly ones, which a simulated plant never reads, wait for their first use
    (docs/robots.md)."""
    return KERNEL_MODULES[:2] if chain.stiffening else KERNEL_MODULES
