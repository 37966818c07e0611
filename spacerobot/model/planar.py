"""The constants of a planar robot (Model) and the buffers its algorithms compute in (Workspace).

As in Pinocchio's Model/Data split, a :class:`Model` holds what never changes
during a run (the description, modal integrals, the constant vector ``p`` of the
generated kernels, K, G and G^-1), shared by every algorithm and run; build it with
``spacerobot.model.kinds.build_model``, which builds one per description.
``model.create_data()`` allocates a :class:`Workspace`. The facade over either kind is
``spacerobot.Robot`` (``spacerobot.model.robot``); the closed loop has its own
workspace (``spacerobot.simulation.workspace``).
"""

from __future__ import annotations

import re

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.model import kernels as _kernels
from spacerobot.model.description import SINGULAR_G, as_description
from spacerobot.model.protocol import Described, check_fastest_mode, check_rest_mass

__all__ = ["Model", "Workspace"]


class Model(Described):
    """Constants of one robot, shared by every run and never changed.

    Parameters
    ----------
    description : Description, optional
        Any planar chain (`spacerobot.model.description`); its kernels are
        built into the user's cache on first use (`spacerobot.model.build`).
        The dissertation's robot (``Description.dissertation()``) by default;
        its `Parameters` or its N are taken as that preset with those values.

    Attributes
    ----------
    description : Description
    chain : Chain
        The structure; ``chain.n_rigid`` rigid coordinates come first in q.
    modes : tuple of int
        N of each flexible link, in order.
    n_modes : int or None
        N when every flexible link has N modes (5 for the dissertation's robot),
        None for a chain whose flexible links differ.
    n, n_rigid : int
        Coordinates and rigid coordinates (6 + 2N and 6 for the dissertation's).
    integrals : dict
        ``{i: ModalIntegrals}`` of the flexible links; ``arms`` is their tuple.
    kernels : Kernels
        The generated kernels of the chain.
    p : (len(CONSTANTS),) ndarray
        Constant vector every kernel takes.
    K, G, G_inv : (n, n) ndarray
        Stiffness (2.14), input matrix (2.17) and its inverse (docs/model.md
        sec. 4); G_inv is None when G is singular (G_condition >= 1e12).
    """

    def __init__(self, description=None):
        self.description = description = as_description(description)
        self.chain = description.chain
        self.integrals = description.integrals()
        self.arms = tuple(self.integrals.values())
        self._check_modes()  # before the kernels: a first use may derive them
        self.kernels = k = _kernels.load_chain(self.chain)
        self.n, self.n_rigid = k.n, self.chain.n_rigid
        self.p = description.constant_vector(k.constants, self.integrals)
        self._check_constants(k.constants)
        # K and G are constant: evaluated once, by the generated Python (compiling them would
        # add about 4 s to a cold start for one call each); M at rest checked the same way
        self.K = np.zeros((self.n, self.n))
        k.stiffness_matrix.py_func(self.p, self.K)
        self.G = np.zeros((self.n, self.n))
        k.input_matrix.py_func(self.p, self.G)
        M = np.zeros((self.n, self.n))
        with np.errstate(all="ignore"):
            k.mass_matrix.py_func(self.zero_configuration(), self.p, M)
        check_rest_mass(self, M)
        # With the default actuators and N = 2, G is singular: phi_2 (clamped-
        # clamped) has zero slope at L/2 and at L. Then F = G^-1 Q is undefined.
        cond = np.linalg.cond(self.G)
        self.G_inv = np.linalg.inv(self.G) if cond < SINGULAR_G else None
        self.G_condition = cond

    def _check_modes(self):
        """Each flexible link's fastest clamped mode resolvable (``check_fastest_mode``)."""
        d = self.description
        source = f"{d.source or d.name}: " if (d.source or d.name) else ""
        for i, arm in self.integrals.items():
            lk = d.links[i - 1]
            who = (f"{source}link {lk.name or i!r} (EI = {lk.EI!r}, mass = {lk.mass!r}, "
                   f"length = {lk.length!r})")  # fmt: skip
            with np.errstate(all="ignore"):
                if not (np.isfinite(arm.stiffness).all() and np.isfinite(arm.mass_matrix).all()):
                    continue  # _check_constants names it
                check_fastest_mode(who, arm.stiffness, arm.mass_matrix)

    def _check_constants(self, names):
        """ParameterError naming the body whose derived constant (a moment of inertia, a
        modal integral, a stiffness) is not finite."""
        bad = ~np.isfinite(self.p)
        if not bad.any():
            return
        j = int(bad.argmax())
        digits = re.match(r"[A-Za-z]+?(\d+)", names[j])
        i = int(digits.group(1)) if digits else 0
        body = self.body_of(0 if i == 0 else 2 + i)  # the base, or link i's joint angle
        raise ParameterError(
            f"{self.description.source or self.description.name}: {body}: the kernels' "
            f"constant {names[j]} = {self.p[j]}: expected values whose derived quantities "
            "(moments of inertia, modal integrals, stiffnesses) are finite"
        )

    def body_of(self, k):
        """The body of coordinate k and its inputs, for messages: the base (x0, y0, th0),
        the link a joint angle turns (and what it carries), the link a mode deforms."""
        d, nr = self.description, self.n_rigid
        if k < 3:
            b = d.base
            return (f"base (mass = {b.mass!r}, inertia = {b.inertia!r}, first_moment = "
                    f"{list(b.first_moment)!r})")  # fmt: skip
        if k < nr:
            i = k - 2
        else:
            i = next(i for i, sl in self.chain.elastic_slices().items() if sl.start <= k < sl.stop)
        lk = d.links[i - 1]
        keys = ("mass", "length", "EI") if lk.flexible else ("mass", "length", "inertia")
        shown = ", ".join(f"{key} = {getattr(lk, key)!r}" for key in keys)
        return f"link {lk.name or i!r} ({shown})"

    @property
    def modes(self):
        """N of each flexible link, in order (the description's)."""
        return self.description.modes()

    @property
    def n_modes(self):
        """N when every flexible link has N modes, else None (the description's)."""
        return self.description.n_modes

    @property
    def coordinates(self):
        """Names of q in order (docs/model.md §1)."""
        return self.kernels.module.COORDINATES

    # the sizes of the protocol of both kinds (spacerobot.model.kinds; the names: Described)
    @property
    def nq(self):
        return self.n

    nv = nu = nq

    def zero_configuration(self):
        """q at rest: every coordinate 0."""
        return np.zeros(self.n)

    def inverse_input_matrix(self):
        """G^-1, for the real forces F = G^-1 Q (docs/model.md §4).

        Raises
        ------
        ParameterError
            When G is singular, naming its condition, the chain and the actuators.
        """
        if self.G_inv is None:
            d = self.description
            acts = " and ".join(
                str([float(x) for x in lk.actuator_positions()]) for lk in d.links if lk.flexible
            )
            where = (
                "[robot] actuators1, actuators2" if d.preset else "the flexible links' actuators"
            )
            raise ParameterError(
                f"G is singular (condition number {self.G_condition:.1e}) with actuators {acts} "
                f"on chain {self.chain.key}: the real forces F = G^-1 Q are undefined; expected "
                f"abscissae where every shape function has a nonzero slope combination ({where})"
            )
        return self.G_inv

    def create_data(self):
        """New buffers for this model's algorithms (`Workspace`)."""
        return Workspace(self)

    def __repr__(self):
        return f"Model(chain={self.chain.key!r}, n={self.n})"


class Workspace:
    """Per-step buffers for one :class:`Model` (allocated once)."""

    def __init__(self, model: Model):
        n = model.n
        self.M = np.zeros((n, n))
        self.C = np.zeros((n, n))
        self.L = np.zeros((n, n))
        self.h = np.zeros(n)
        self.qdd = np.zeros(n)
        self.Q = np.zeros(n)
        self.y = np.zeros(3)
        self.J = np.zeros((3, n))
