"""The runtime model: constants (Model), the facade's buffers (Workspace) and the Robot facade.

As in Pinocchio's Model/Data split, a :class:`Model` holds what never changes
during a run (parameters, modal integrals, the constant vector ``p`` of the
generated kernels, K, G and G^-1), shared by every algorithm and run.
:class:`Robot` is the convenience facade for people: it checks its inputs and
returns new arrays, computing in the buffers of its :class:`Workspace`. The
closed loop has its own workspace (``spacerobot.simulation.workspace``).
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from spacerobot.codes import ForwardStatus
from spacerobot.errors import ParameterError, SolverError, check_vector
from spacerobot.model import held as _held
from spacerobot.model import kernels as _kernels
from spacerobot.model.description import (
    SINGULAR_G,
    Description,
    as_description,
    load_description,
)
from spacerobot.model.linalg import natural_frequencies
from spacerobot.model.parameters import Parameters
from spacerobot.model.spatial.description import (
    SHIPPED_SPATIAL,
    SpatialDescription,
    is_spatial_document,
    load_spatial,
)

__all__ = ["Model", "Workspace", "Robot", "SINGULAR_G", "natural_frequencies"]


class Model:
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
        self.kernels = k = _kernels.load_chain(self.chain)
        self.n, self.n_rigid = k.n, self.chain.n_rigid
        self.integrals = description.integrals()
        self.arms = tuple(self.integrals.values())
        self.p = description.constant_vector(k.constants, self.integrals)
        # K and G are constant: evaluated once, by the generated Python (compiling them would
        # add about 4 s to a cold start for one call each)
        self.K = np.zeros((self.n, self.n))
        k.stiffness_matrix.py_func(self.p, self.K)
        self.G = np.zeros((self.n, self.n))
        k.input_matrix.py_func(self.p, self.G)
        # With the default actuators and N = 2, G is singular: phi_2 (clamped-
        # clamped) has zero slope at L/2 and at L. Then F = G^-1 Q is undefined.
        cond = np.linalg.cond(self.G)
        self.G_inv = np.linalg.inv(self.G) if cond < SINGULAR_G else None
        self.G_condition = cond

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


def _is_spatial(description):
    """Whether `description` names a spatial robot: a SpatialDescription, a shipped spatial
    name, or a TOML file with ``spatial = true``."""
    if isinstance(description, SpatialDescription):
        return True
    if isinstance(description, (str, Path)):
        if str(description) in SHIPPED_SPATIAL:
            return True
        path = Path(description)
        if path.suffix == ".toml" and path.is_file():
            import tomllib

            try:
                with open(path, "rb") as f:
                    return is_spatial_document(tomllib.load(f))
            except (OSError, tomllib.TOMLDecodeError):
                return False
    return False


class Robot:
    """The flexible space robot: a checked facade over Model and Workspace.

    Parameters
    ----------
    n_modes : int, optional
        N modes on every flexible link (default actuators where N changes); by
        default the description's (5 for the dissertation's robot).
    params : Parameters, optional
        The dissertation's robot with these values (the preset
        ``Description.dissertation``); Sec. 3.4's by default.
    description : Description or str, optional
        Any planar chain instead (`spacerobot.model.description`): a
        Description, the name of a shipped one or a file path.

    Examples
    --------
    >>> robot = Robot()
    >>> robot.n_modes, robot.n
    (5, 16)
    >>> Robot(description="one-flexible-arm", n_modes=3).chain.key
    'F3-R'
    """

    def __new__(cls, n_modes=None, params=None, description=None):
        if _is_spatial(description):  # a spatial description: its own facade
            from spacerobot.model.spatial.robot import SpatialRobot

            if n_modes is not None or params is not None:
                raise ParameterError(
                    f"Robot(description={description!r}): n_modes = {n_modes!r}, params: a "
                    "spatial description gives each link's modes itself; leave them out"
                )
            return SpatialRobot(description)
        return super().__new__(cls)

    def __init__(
        self, n_modes: int | None = None, params: Parameters | None = None, description=None
    ):
        if description is not None and params is not None:
            raise ParameterError("Robot: expected params or description, got both")
        if description is None:
            description = as_description(params)
        elif not isinstance(description, Description):
            description = load_description(description)
        if n_modes is not None:
            description = description.with_modes(n_modes)
        self.model = Model(description)
        self.data = Workspace(self.model)

    @functools.cached_property
    def held(self):
        """The kernels, constants and buffers bound for compiled code (``model.held``).

        Bound on the first call of :meth:`forward_dynamics`: binding compiles the two
        dynamics kernels for the first-class function type on a cold cache, which a
        robot that only evaluates its matrices does not need.
        """
        return _held.bind(self.model, self.data)

    @classmethod
    def from_toml(cls, path: str | Path, n_modes: int | None = None):
        """A robot read from a TOML file: a robot description (``[[link]]`` tables, see
        ``spacerobot.model.description``) or the dissertation's parameters
        (Parameters.from_toml)."""
        import tomllib

        with open(path, "rb") as f:
            try:
                document = tomllib.load(f)
            except tomllib.TOMLDecodeError:
                document = {}  # Parameters.from_toml names the error
        if is_spatial_document(document):
            if n_modes is not None:
                raise ParameterError(
                    f"{path}: n_modes = {n_modes!r}: a spatial description gives each link's "
                    "modes itself"
                )
            return cls(description=load_spatial(path))
        is_description = "link" in document
        if is_description:
            return cls(n_modes=n_modes, description=Description.from_toml(path))
        return cls(n_modes=n_modes, params=Parameters.from_toml(path))

    # sizes and constants

    @property
    def description(self) -> Description:
        return self.model.description

    @property
    def chain(self):
        """The structure (``spacerobot.model.chain.Chain``); its ``key`` names it: ``F5-F5-R``."""
        return self.model.chain

    @property
    def n_rigid(self) -> int:
        """Rigid coordinates x0, y0, th0 and one angle per link, first in q."""
        return self.model.n_rigid

    @property
    def n_modes(self) -> int | None:
        """N when every flexible link has N modes (`Model.n_modes`), else None."""
        return self.model.n_modes

    @property
    def modes(self) -> tuple:
        """N of each flexible link, in order."""
        return self.model.modes

    @property
    def n(self) -> int:
        return self.model.n

    def __repr__(self):
        return f"Robot(chain={self.chain.key!r})"

    def _q(self, q, name="q"):
        return check_vector(q, self.n, name)

    # equations of motion
    def mass_matrix(self, q):
        """M(q) of Eq. (2.12), shape (n, n)."""
        out = np.empty((self.n, self.n))
        self.model.kernels.mass_matrix(self._q(q), self.model.p, out)
        return out

    def coriolis_matrix(self, q, qd):
        """C(q, qd) of Eq. (2.19) in Christoffel form; ``C @ qd`` is the velocity term."""
        out = np.empty((self.n, self.n))
        self.model.kernels.coriolis_matrix(self._q(q), self._q(qd, "qd"), self.model.p, out)
        return out

    def velocity_term(self, q, qd):
        """h = C(q, qd) qd of Eq. (2.19), shape (n,)."""
        out = np.empty(self.n)
        self.model.kernels.velocity_term(self._q(q), self._q(qd, "qd"), self.model.p, out)
        return out

    def stiffness_matrix(self):
        """K = block-diag(0, K1, K2) of Eq. (2.14), shape (n, n)."""
        return self.model.K.copy()

    def input_matrix(self, q=None):
        """G of Eq. (2.17), Q = G F, shape (n, 6 + 2m); constant (q is accepted, unused)."""
        if q is not None:
            self._q(q)
        return self.model.G.copy()

    def generalized_forces(self, F):
        """Q = G F (Eq. 2.17)."""
        return self.model.G @ check_vector(F, self.n, "F")

    def real_forces(self, Q):
        """F = G^-1 Q (docs/model.md §4).

        Raises ParameterError when the actuator abscissae make G singular.
        """
        Q = check_vector(Q, self.n, "Q")
        if self.model.G_inv is None:
            acts = " and ".join(
                str([float(x) for x in lk.actuator_positions()])
                for lk in self.description.links
                if lk.flexible
            )
            raise ParameterError(
                f"G is singular (condition number {self.model.G_condition:.1e}) with actuators "
                f"{acts}: "
                "expected abscissae where every shape function has a nonzero slope combination"
            )
        return self.model.G_inv @ Q

    # outputs
    def end_effector(self, q):
        """Output [x_e, y_e, th3] of Eq. (4.12)."""
        out = np.empty(3)
        self.model.kernels.end_effector(self._q(q), self.model.p, out)
        return out

    def jacobian(self, q):
        """d[x_e, y_e, th3]/dq, shape (3, n)."""
        out = np.empty((3, self.n))
        self.model.kernels.jacobian(self._q(q), self.model.p, out)
        return out

    def joint_positions(self, q):
        """Joints 1, 2, 3 and the output point in inertial axes, shape (4, 2).

        For any chain: joints 1..L and the output point, shape (L + 1, 2).
        """
        out = np.empty((self.chain.n_links + 1, 2))
        self.model.kernels.joint_positions(self._q(q), self.model.p, out)
        return out

    def tip_deflections(self, q):
        """[u12, u23] of Eq. (2.9): the tip deflection of each flexible link."""
        q = self._q(q)
        slices = self.chain.elastic_slices()
        return np.array([arm.tip @ q[slices[i]] for i, arm in self.model.integrals.items()])

    # energy
    def kinetic_energy(self, q, qd):
        """T = 1/2 qd^T M(q) qd (Eq. 2.12)."""
        qd = self._q(qd, "qd")
        return 0.5 * qd @ self.mass_matrix(q) @ qd

    def strain_energy(self, q):
        """V = 1/2 q^T K q (Eq. 2.13)."""
        q = self._q(q)
        return 0.5 * q @ self.model.K @ q

    def energy(self, q, qd):
        """Kinetic plus strain energy."""
        return self.kinetic_energy(q, qd) + self.strain_energy(q)

    # dynamics
    def forward_dynamics(self, q, qd, F):
        """qdd of Eq. (2.19) with Q = G F, shape (n,).

        One compiled call (``spacerobot.model.held.forward``: Q = G F, then
        ``spacerobot.model.dynamics.forward_dynamics``) on the robot's kernels
        and workspace, bound once. Contiguous float64 vectors of length n go
        straight in and are checked there; anything else goes through the full
        checks (and their messages) first.
        """
        qdd = np.empty(self.n)
        try:
            code = _held.forward(self.held, q, qd, F, qdd)
        except TypeError:  # not C-contiguous float64 vectors: convert and check them
            code = ForwardStatus.BAD_LENGTH
        if code in (ForwardStatus.BAD_LENGTH, ForwardStatus.NON_FINITE):
            q, qd, F = self._q(q), self._q(qd, "qd"), check_vector(F, self.n, "F")
            code = _held.forward(self.held, q, qd, F, qdd)
        if code != ForwardStatus.OK:
            raise SolverError(f"M(q) is not positive definite at q = {q!r}")
        return qdd

    def natural_frequencies(self, q=None, locked=True):
        """Natural frequencies [rad/s] of the linearised robot at q (rest, zero deflection).

        Parameters
        ----------
        q : (n,) array_like, optional
            The configuration (zeros by default).
        locked : bool, optional
            True: the rigid coordinates are locked, ``K_e x = w^2 M_e(q) x`` for
            the elastic block. False: every coordinate is free (a floating base and
            joints without torque), ``K x = w^2 M(q) x`` without its ``n_rigid``
            zero frequencies.

        Returns
        -------
        (n - n_rigid,) ndarray
            Ascending.
        """
        q = np.zeros(self.n) if q is None else self._q(q)
        return natural_frequencies(self.mass_matrix(q), self.model.K, self.n_rigid, locked)
