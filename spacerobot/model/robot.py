"""The Robot facade: one checked facade over a robot of either kind, planar or spatial.

:class:`Robot` is the convenience facade for people, as python-control's ``LTI`` is over
its two representations: it checks its inputs and returns new arrays, computing in the
buffers of its model's data (``model.create_data()``). The model is built once per
description (``spacerobot.model.kinds.build_model``) and shared. One vocabulary serves
both kinds (docs/architecture.md, "One robot, built once"):

- ``q`` the coordinates (nq), ``v`` the generalized speeds (nv), ``u`` the inputs (nu),
  with ``Q = G u`` the generalized forces. A planar robot has nq = nv = nu = n and
  ``v = qd``; a spatial robot's q holds its base attitude as a unit quaternion, so nq =
  nv + 1 (``spacerobot.model.spatial.model``).
- A method of one name means one thing on both kinds. What only one kind has is named
  apart: the planar output of Eq. (4.12) is ``output``/``output_jacobian``; the 4 x 4
  poses are ``frames``/``output_frame`` on both.

The names of the planar facade before this one (``qd=``, ``F=``, ``end_effector``,
``jacobian``, ``joint_positions``) and of the spatial one (``nu=``, ``jacobian_bias``,
``n_inputs``) still work and warn (FutureWarning), as python-control's renamed names do.
"""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import numpy as np

from spacerobot.codes import ForwardStatus
from spacerobot.errors import ParameterError, ScenarioError, SolverError, check_vector
from spacerobot.model import held as _held
from spacerobot.model.description import SINGULAR_G, Description, as_description
from spacerobot.model.kinds import build_model, load_description
from spacerobot.model.linalg import natural_frequencies
from spacerobot.model.parameters import Parameters
from spacerobot.model.planar import Model, Workspace
from spacerobot.model.protocol import Described
from spacerobot.model.spatial.description import SpatialDescription, is_spatial_document
from spacerobot.model.tables import read_toml

__all__ = ["Model", "Workspace", "Robot", "SINGULAR_G", "natural_frequencies"]


def _deprecated(old, new):
    warnings.warn(
        f"{old} is deprecated and will be removed: use {new}", FutureWarning, stacklevel=3
    )


def _renamed(value, old_value, old, new, method):
    """The value of an argument passed under its new name or (warning) its old one."""
    if old_value is not None:
        if value is not None:
            raise ParameterError(f"Robot.{method}: {new} and {old} given: expected {new} only")
        _deprecated(f"Robot.{method}({old}=...)", f"{new}=")
        return old_value
    if value is None:
        raise TypeError(f"Robot.{method}() missing the argument {new!r}")
    return value


def _speeds(v, qd, nu, method):
    """v passed as v, or (warning) under the old planar name qd or the old spatial name nu."""
    if nu is not None:
        return _renamed(v, nu, "nu", "v", method)
    return _renamed(v, qd, "qd", "v", method)


def _pose(R, p):
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def _rot_z(th):
    th = np.asarray(th, dtype=np.float64)
    c, s = np.cos(th), np.sin(th)
    R = np.zeros(th.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


class _Planar:
    """The algorithms of a planar robot on its Model (generated kernels) and Workspace."""

    def __init__(self, model, data):
        self.model, self.data = model, data
        self.n = model.n

    @functools.cached_property
    def held(self):
        """The kernels, constants and buffers bound for compiled code (``model.held``).

        Bound on the first call of :meth:`forward_dynamics`: binding compiles the two
        dynamics kernels for the first-class function type on a cold cache, which a
        robot that only evaluates its matrices does not need.
        """
        return _held.bind(self.model, self.data)

    def q(self, q, name="q"):
        return check_vector(q, self.n, name)

    v = q

    def u(self, u, name="u"):
        return check_vector(u, self.n, name)

    def mass_matrix(self, q):
        out = np.empty((self.n, self.n))
        self.model.kernels.mass_matrix(self.q(q), self.model.p, out)
        return out

    def coriolis_matrix(self, q, v):
        out = np.empty((self.n, self.n))
        self.model.kernels.coriolis_matrix(self.q(q), self.v(v, "v"), self.model.p, out)
        return out

    def velocity_term(self, q, v):
        out = np.empty(self.n)
        self.model.kernels.velocity_term(self.q(q), self.v(v, "v"), self.model.p, out)
        return out

    def real_forces(self, Q):
        Q = check_vector(Q, self.n, "Q")
        return self.model.inverse_input_matrix() @ Q

    def output(self, q):
        out = np.empty(3)
        self.model.kernels.end_effector(self.q(q), self.model.p, out)
        return out

    def output_jacobian(self, q):
        out = np.empty((3, self.n))
        self.model.kernels.jacobian(self.q(q), self.model.p, out)
        return out

    def joint_positions(self, q):
        out = np.empty((self.model.chain.n_links + 1, 2))
        self.model.kernels.joint_positions(self.q(q), self.model.p, out)
        return out

    def frames(self, q):
        # absolute angles (Sec. 2.1): the base at (x0, y0) turned by th0, link i at joint i
        # turned by th_i, the output point turned by the last link's th_L (Eq. 4.12)
        q = self.q(q)
        nr = self.model.n_rigid
        points = np.zeros((nr - 1, 3))
        points[0, :2] = q[:2]
        points[1:, :2] = self.joint_positions(q)
        angles = np.concatenate([q[2:nr], q[nr - 1 : nr]])
        return _pose(_rot_z(angles), points)

    def frame_jacobian(self, q):
        J = self.output_jacobian(q)
        out = np.zeros((6, self.n))
        out[0:2], out[5] = J[0:2], J[2]
        return out

    def tip_deflections(self, q):
        q = self.q(q)
        slices = self.model.chain.elastic_slices()
        return np.array([arm.tip @ q[slices[i]] for i, arm in self.model.integrals.items()])

    def strain_energy(self, q):
        q = self.q(q)
        return 0.5 * q @ self.model.K @ q

    def forward_dynamics(self, q, v, u):
        qdd = np.empty(self.n)
        try:
            code = _held.forward(self.held, q, v, u, qdd)
        except TypeError:  # not C-contiguous float64 vectors: convert and check them
            code = ForwardStatus.BAD_LENGTH
        if code in (ForwardStatus.BAD_LENGTH, ForwardStatus.NON_FINITE):
            q, v, u = self.q(q), self.v(v, "v"), self.u(u)
            code = _held.forward(self.held, q, v, u, qdd)
        if code != ForwardStatus.OK:
            raise SolverError(f"M(q) is not positive definite at q = {q!r}")
        return qdd

    def inverse_dynamics(self, q, v, vdot):
        q, v, vdot = self.q(q), self.v(v, "v"), self.v(vdot, "vdot")
        return self.mass_matrix(q) @ vdot + self.velocity_term(q, v) + self.model.K @ q

    def configuration_rate(self, q, v):
        self.q(q)
        return self.v(v, "v").copy()

    def momentum(self, q, v):
        # p = M v; P is the base translations' p; H about the origin is p along the whole
        # robot's rotation about it: x0, y0 turned, every absolute angle + 1 (Noether)
        q, v = self.q(q), self.v(v, "v")
        p = self.mass_matrix(q) @ v
        nr = self.model.n_rigid
        P = np.array([p[0], p[1], 0.0])
        H = np.array([0.0, 0.0, q[0] * p[1] - q[1] * p[0] + p[2:nr].sum()])
        return P, H

    def centre_of_mass(self, q):
        # sum of m_b r_b + C_b^T s_b over the bodies, s_b the body's first moment in its axes:
        # [S0x, S0y] of the base, [S_i, 0] of a rigid link (with the payload), and
        # [S_i - 1/2 xi^T D xi, rho int Phi dx . xi] of a flexible one (docs/model.md §1, §11)
        q = self.q(q)
        d = self.model.description
        value = d.body_values()
        roots = self.joint_positions(q)[:-1]
        slices = self.model.chain.elastic_slices()
        m0 = value["m0"]
        first = m0 * q[:2] + _rot_z(q[2])[:2, :2] @ [value["S0x"], value["S0y"]]
        mass = m0
        for i in range(1, len(d.links) + 1):
            m, S, lateral = value[f"m{i}"], value[f"S{i}"], 0.0
            if i in slices:
                xi = q[slices[i]]
                arm = self.model.integrals[i]
                lateral = arm.mass @ xi
                if arm.shortening_mass is not None:
                    S = S - 0.5 * xi @ arm.shortening_mass @ xi
            first = first + m * roots[i - 1] + _rot_z(q[2 + i])[:2, :2] @ [S, lateral]
            mass += m
        return np.array([first[0] / mass, first[1] / mass, 0.0])


class _Spatial:
    """The algorithms of a spatial robot on its SpatialModel (the recursion's arrays)."""

    def __init__(self, model, data):
        from spacerobot.model.spatial import dynamics

        self.model, self.data, self.dyn = model, data, dynamics
        self.n = model.nv
        self._articulated = None  # the Newton-Euler recursion's buffers, on first use

    def q(self, q, name="q"):
        q = check_vector(q, self.model.nq, name)
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-9:
            raise ParameterError(
                f"{name}[3:7] = {q[3:7].tolist()!r}: expected a unit quaternion [w, x, y, z] "
                f"(norm {norm!r})"
            )
        return q

    def v(self, v, name="v"):
        return check_vector(v, self.model.nv, name)

    def u(self, u, name="u"):
        return check_vector(u, self.model.nu, name)

    def _evaluate(self, q, v):
        self.dyn.mass_and_bias(self.q(q), self.v(v), self.model.arrays, self.data)

    def mass_matrix(self, q):
        self._evaluate(q, np.zeros(self.n))
        return self.data.M.copy()

    def velocity_term(self, q, v):
        self._evaluate(q, v)
        return self.data.h.copy()

    def forward_dynamics(self, q, v, u):
        q, v, u = self.q(q), self.v(v), self.u(u)
        out = np.empty(self.n)
        if not self.dyn.forward(q, v, u, self.model.arrays, self.data, out):
            raise SolverError(f"M(q) is not positive definite at q = {q.tolist()!r}")
        return out

    def inverse_dynamics(self, q, v, vdot):
        from spacerobot.model.spatial import articulated

        q, v, vdot = self.q(q), self.v(v), self.v(vdot, "vdot")
        if self._articulated is None:
            self._articulated = articulated.workspace(self.model)
        tau = np.empty(self.n)
        articulated.newton_euler(q, v, vdot, self.model.arrays, self._articulated, tau)
        nr = self.model.n_rigid  # K q: the elastic coordinates, after the quaternion's 4
        return tau + self.model.K[:, nr:] @ q[nr + 1 :]

    def configuration_rate(self, q, v):
        x = np.concatenate([self.q(q), self.v(v)])
        xdot = np.empty_like(x)
        self.dyn.state_derivative(x, np.zeros(self.model.nu), self.model.arrays, self.data, xdot)
        return xdot[: self.model.nq]

    def _frames(self, q, v):
        self.dyn.frames(self.q(q), v, self.model.arrays, self.data)

    def frames(self, q):
        self._frames(q, np.zeros(self.n))
        return _pose(self.data.R, self.data.pos)

    def frame_jacobian(self, q):
        self._frames(q, np.zeros(self.n))
        R, J = self.data.R[-1], self.data.J[-1]
        return np.vstack([R @ J[:3], R @ J[3:]])

    def frame_jacobian_bias(self, q, v):
        self._frames(q, self.v(v))
        R, k = self.data.R[-1], self.data.kappa[-1]
        return np.concatenate([R @ k[:3], R @ k[3:]])

    def link_points(self, q, points=21):
        from spacerobot.model.modes import shape_functions

        T = self.frames(q)
        d = self.model.description
        L = d.n_links
        eta = self.q(q)[7 + L :]
        out, k0 = [], 0
        for i, lk in enumerate(d.links, start=1):
            R, o = T[i, :3, :3], T[i, :3, 3]
            if not lk.flexible:
                out.append(np.array([o, o + R @ np.array([lk.length, 0.0, 0.0])]))
                continue
            x = np.linspace(0.0, lk.length, points)
            r = np.zeros((points, 3))
            r[:, 0] = x
            k = k0
            for axis, plane in ((1, lk.bending_y), (2, lk.bending_z)):
                if plane:
                    phi = shape_functions(plane.modes, x, lk.length, 0, plane.shapes)
                    r[:, axis] = eta[k : k + plane.modes] @ phi
                    k += plane.modes
            out.append(o + r @ R.T)
            k0 += lk.n_modes
        return out

    def tip_deflection_rows(self, q):
        q = self.q(q)
        A, L = self.model.arrays, self.model.n_links
        rows = []
        for i, lk in enumerate(self.model.description.links, start=1):
            if lk.flexible:
                k0, n = A.start[i], A.count[i]
                d = A.tip_deflection[k0 : k0 + n].T @ q[7 + L + k0 : 7 + L + k0 + n]
                rows.append(d[1:])
        return np.array(rows).reshape(-1, 2)

    def tip_deflections(self, q):
        return self.tip_deflection_rows(q).reshape(-1)

    def strain_energy(self, q):
        eta = self.q(q)[7 + self.model.n_links :]
        return 0.5 * eta @ self.model.arrays.K @ eta

    def momentum(self, q, v):
        out = np.empty(8)
        self.dyn.momentum(self.q(q), self.v(v), self.model.arrays, self.data, out)
        return out[2:5].copy(), out[5:8].copy()

    def centre_of_mass(self, q):
        # sum of m_b r_b + R_b s_b, s_b the body's first moment about its origin in its
        # axes: the rigid integrals' S plus sum_k (rho int phi_k dx) e_k eta_k of its modes
        T = self.frames(q)
        A, L = self.model.arrays, self.model.n_links
        eta = self.q(q)[7 + L :]
        first, mass = np.zeros(3), 0.0
        for b in range(L + 1):
            k0, n = A.start[b], A.count[b]
            s = A.rigid[b, 1:4].copy()
            for k in range(k0, k0 + n):
                s += A.mode[k, 0] * A.mode[k, 3:6] * eta[k]
            first += A.rigid[b, 0] * T[b, :3, 3] + T[b, :3, :3] @ s
            mass += A.rigid[b, 0]
        return first / mass


class Robot(Described):
    """A flexible space robot, planar or spatial: a checked facade over its model.

    Parameters
    ----------
    n_modes : int, optional
        N modes on every flexible link of a planar robot (default actuators where N
        changes); by default the description's (5 for the dissertation's robot).
    params : Parameters, optional
        The dissertation's robot with these values (the preset
        ``Description.dissertation``); Sec. 3.4's by default.
    description : Description, SpatialDescription, str or path-like, optional
        Any robot instead: a description, the name of a shipped one or a file path
        (``spacerobot.model.kinds.load_description``: a file's kind is read from its
        content).

    Attributes
    ----------
    model : Model or SpatialModel
        The constants, shared by every robot of an equal description.
    data : Workspace or the spatial recursion's buffers
        This robot's own buffers (``model.create_data()``).

    Examples
    --------
    >>> robot = Robot()
    >>> robot.n_modes, robot.nq, robot.nv, robot.nu
    (5, 16, 16, 16)
    >>> Robot(description="one-flexible-arm", n_modes=3).key
    'F3-R'
    >>> booms = Robot(description="seven-joint-booms")
    >>> type(booms) is Robot, booms.key, booms.nq, booms.nv
    (True, 'S-R-R-F3.3.1-F3.3.1-R-R-R', 28, 27)
    """

    def __init__(
        self, n_modes: int | None = None, params: Parameters | None = None, description=None
    ):
        if description is not None and params is not None:
            raise ParameterError("Robot: expected params or description, got both")
        if description is None:
            description = as_description(params)
        else:
            description = load_description(description)
        spatial = isinstance(description, SpatialDescription)
        if spatial and n_modes is not None:
            raise ParameterError(
                f"Robot(description={description.source or description.name!r}): n_modes = "
                f"{n_modes!r}: a spatial description gives each link's modes itself; leave it "
                "out"
            )
        if n_modes is not None:
            description = description.with_modes(n_modes)
        self.model = build_model(description)
        self.data = self.model.create_data()
        if spatial:  # the planar Model checks its own, by the generated Python
            self.model.check_rest_mass(self.data)
        self._kind = (_Spatial if spatial else _Planar)(self.model, self.data)

    @classmethod
    def from_toml(cls, path: str | Path, n_modes: int | None = None):
        """A robot read from a TOML file: a robot description of either kind (read from its
        content) or the dissertation's parameters (Parameters.from_toml)."""
        try:
            document = read_toml(path)
        except ScenarioError:
            document = {"link": None}  # load_description names the error
        if "link" in document or is_spatial_document(document):
            return cls(n_modes=n_modes, description=path)
        return cls(n_modes=n_modes, params=Parameters.from_toml(path))

    # -------------------------------------------------------------- sizes and names
    @property
    def description(self) -> Description | SpatialDescription:
        return self.model.description

    @property
    def spatial(self) -> bool:
        """Whether the robot is spatial (3-D) rather than planar."""
        return isinstance(self._kind, _Spatial)

    @property
    def nq(self) -> int:
        """Length of q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Length of v, the generalized speeds."""
        return self.model.nv

    @property
    def nu(self) -> int:
        """Length of u, the inputs (Q = G u)."""
        return self.model.nu

    @property
    def n(self) -> int:
        """The generalized speeds, nv (a planar robot's n = nq = nv = nu)."""
        return self.model.nv

    @property
    def n_rigid(self) -> int:
        """Rigid speeds, first in v: the base's (3 planar, 6 spatial) and one per joint."""
        return self.model.n_rigid

    @property
    def chain(self):
        """A planar robot's structure (``spacerobot.model.chain.Chain``)."""
        return self._planar("chain").model.chain

    @property
    def n_modes(self) -> int | None:
        """N when every flexible link of a planar robot has N modes, else None."""
        return self._planar("n_modes").model.n_modes

    @property
    def modes(self) -> tuple:
        """N of each flexible link of a planar robot, in order."""
        return self._planar("modes").model.modes

    @property
    def held(self):
        """A planar robot's kernels, constants and buffers bound for compiled code."""
        return self._planar("held").held

    def __repr__(self):
        return f"Robot(key={self.key!r})"

    def _planar(self, what):
        if self.spatial:
            raise ParameterError(
                f"Robot.{what}: {self.key} is a spatial robot; {what} is a planar robot's "
                "(Chapter 2's generated kernels)"
            )
        return self._kind

    def _spatial(self, what):
        if not self.spatial:
            raise ParameterError(
                f"Robot.{what}: {self.key} is a planar robot; {what} is a spatial robot's"
            )
        return self._kind

    def zero_configuration(self):
        """q at rest at the origin: every angle and deflection 0 (a unit quaternion)."""
        return self.model.zero_configuration()

    def state(self, q, v):
        """The state ``[q; v]``, (nq + nv,), of a checked q (a spatial robot's quaternion of
        unit norm) and v."""
        return np.concatenate([self._kind.q(q), self._kind.v(v, "v")])

    # ---------------------------------------------------------- equations of motion
    def mass_matrix(self, q):
        """M(q), (nv, nv): ``T = 1/2 v^T M v`` (Eq. 2.12; docs/spatial.md §4)."""
        return self._kind.mass_matrix(q)

    def velocity_term(self, q, v=None, *, qd=None, nu=None):
        """h(q, v) = C(q, v) v, (nv,): Coriolis, centrifugal and gyroscopic forces (2.19)."""
        v = _speeds(v, qd, nu, "velocity_term")
        return self._kind.velocity_term(q, v)

    def coriolis_matrix(self, q, v=None, *, qd=None):
        """A planar robot's C(q, v) of Eq. (2.19) in Christoffel form; ``C @ v`` is h."""
        v = _renamed(v, qd, "qd", "v", "coriolis_matrix")
        return self._planar("coriolis_matrix").coriolis_matrix(q, v)

    def stiffness_matrix(self):
        """K, (nv, nv): block-diagonal on the elastic coordinates (Eq. 2.14)."""
        return self.model.K.copy()

    def input_matrix(self, q=None):
        """G, (nv, nu), constant: Q = G u (Eq. 2.17; spatial: u = [F (3, inertial), M0 (3,
        base axes), joint torques, piezo moments])."""
        if q is not None:
            _deprecated("Robot.input_matrix(q)", "input_matrix() (G is constant)")
            self._kind.q(q)
        return self.model.G.copy()

    def generalized_forces(self, u=None, *, F=None):
        """Q = G u (Eq. 2.17), (nv,)."""
        u = _renamed(u, F, "F", "u", "generalized_forces")
        return self.model.G @ self._kind.u(u)

    def real_forces(self, Q):
        """A planar robot's u = G^-1 Q (docs/model.md §4).

        Raises ParameterError when the actuator abscissae make G singular.
        """
        return self._planar("real_forces").real_forces(Q)

    def forward_dynamics(self, q, v=None, u=None, *, qd=None, nu=None, F=None):
        """vdot = M^-1 (G u - h - K q), (nv,) (Eq. 2.19).

        A planar robot makes one compiled call (``spacerobot.model.held.forward``) on its
        kernels and buffers, bound once: contiguous float64 vectors of the right length go
        straight in and are checked there; anything else goes through the full checks
        first. A spatial robot runs the recursion (``spacerobot.model.spatial.dynamics``).
        """
        if qd is not None or nu is not None or F is not None or v is None or u is None:
            v = _speeds(v, qd, nu, "forward_dynamics")
            u = _renamed(u, F, "F", "u", "forward_dynamics")
        return self._kind.forward_dynamics(q, v, u)

    def inverse_dynamics(self, q, v, vdot):
        """Q = M(q) vdot + h(q, v) + K q, (nv,): the generalized forces ``Q = G u`` that give
        the accelerations vdot, the inverse of :meth:`forward_dynamics` (Eq. 2.19; Pinocchio's
        ``rnea`` with the stiffness).

        A spatial robot runs the recursive Newton-Euler algorithm
        (``spacerobot.model.spatial.articulated.newton_euler``, O(n), docs/spatial.md §4), a
        planar one its kernels (M and h).
        """
        return self._kind.inverse_dynamics(q, v, vdot)

    def configuration_rate(self, q, v):
        """qdot of (q, v): v for a planar robot; a spatial one's rdot, the quaternion's
        ``1/2 quat (x) [0, omega]`` and the rates."""
        return self._kind.configuration_rate(q, v)

    # ---------------------------------------------------------------------- outputs
    def frames(self, q):
        """Every frame's pose as 4 x 4 transforms in inertial axes, (L + 2, 4, 4): the base,
        link 1..L (at its joint), then the output point (the last link's far end). A planar
        robot's lie in the x-y plane, turned about z by its absolute angles."""
        return self._kind.frames(q)

    def output_frame(self, q):
        """The output frame's pose, a 4 x 4 transform (``frames(q)[-1]``)."""
        return self.frames(q)[-1]

    def frame_jacobian(self, q):
        """(6, nv): the output point's velocity and its frame's angular velocity, inertial
        axes (Pinocchio's LOCAL_WORLD_ALIGNED)."""
        return self._kind.frame_jacobian(q)

    def frame_jacobian_bias(self, q, v):
        """A spatial robot's (6,) ``Jdot v``: with `frame_jacobian`, ``[a, alpha] = J vdot +
        Jdot v`` (inertial axes)."""
        return self._spatial("frame_jacobian_bias").frame_jacobian_bias(q, v)

    def output(self, q):
        """A planar robot's output [x_e, y_e, th_L] of Eq. (4.12)."""
        return self._planar("output").output(q)

    def output_jacobian(self, q):
        """A planar robot's d[x_e, y_e, th_L]/dq, (3, n)."""
        return self._planar("output_jacobian").output_jacobian(q)

    def tip_deflections(self, q):
        """The tip deflections named by `tip_names`, (len(tip_names()),): u12, u23 (Eq. 2.9)
        of a planar robot; [along y, along z] in its axes of each flexible link of a
        spatial one."""
        return self._kind.tip_deflections(q)

    def link_points(self, q, points=21):
        """A spatial robot's links' centrelines in inertial axes, a list of (k, 3) arrays
        (a flexible link at `points` abscissae, with its deflection; for figures)."""
        return self._spatial("link_points").link_points(q, points)

    # ------------------------------------------------------------ energy and momentum
    def kinetic_energy(self, q, v=None, *, qd=None, nu=None):
        """T = 1/2 v^T M(q) v (Eq. 2.12)."""
        v = _speeds(v, qd, nu, "kinetic_energy")
        v = self._kind.v(v, "v")
        return 0.5 * v @ self.mass_matrix(q) @ v

    def strain_energy(self, q):
        """V = 1/2 q_e^T K_e q_e (Eq. 2.13)."""
        return self._kind.strain_energy(q)

    def energy(self, q, v=None, *, qd=None, nu=None):
        """Kinetic plus strain energy."""
        v = _speeds(v, qd, nu, "energy")
        return self.kinetic_energy(q, v) + self.strain_energy(q)

    def momentum(self, q, v):
        """(P, H), each (3,): linear momentum and angular momentum about the inertial origin,
        inertial axes (a planar robot's P_z, H_x and H_y are 0)."""
        return self._kind.momentum(q, v)

    def centre_of_mass(self, q):
        """The whole robot's mass centre in inertial axes, (3,) (a planar robot's z is 0):
        ``m dc/dt = P``."""
        return self._kind.centre_of_mass(q)

    def natural_frequencies(self, q=None, locked=True):
        """Natural frequencies [rad/s] of the linearised robot at q (rest, zero deflection).

        Parameters
        ----------
        q : (nq,) array_like, optional
            The configuration (`zero_configuration` by default).
        locked : bool, optional
            True: the rigid coordinates are locked, ``K_e x = w^2 M_e(q) x`` for
            the elastic block. False: every coordinate is free (a floating base and
            joints without torque), ``K x = w^2 M(q) x`` without its ``n_rigid``
            zero frequencies.

        Returns
        -------
        (nv - n_rigid,) ndarray
            Ascending.
        """
        q = self.zero_configuration() if q is None else self._kind.q(q)
        return natural_frequencies(self.mass_matrix(q), self.model.K, self.n_rigid, locked)

    # ------------------------------------------------------------- deprecated names
    def end_effector(self, q):
        """Deprecated: `output` (planar, Eq. 4.12) or `output_frame` (spatial)."""
        if self.spatial:
            _deprecated("Robot.end_effector", "output_frame(q)")
            return self.output_frame(q)
        _deprecated("Robot.end_effector", "output(q) (Eq. 4.12) or output_frame(q)")
        return self.output(q)

    def jacobian(self, q):
        """Deprecated: `output_jacobian` (planar, 3 x n) or `frame_jacobian` (6 x nv)."""
        if self.spatial:
            _deprecated("Robot.jacobian", "frame_jacobian(q)")
            return self.frame_jacobian(q)
        _deprecated("Robot.jacobian", "output_jacobian(q) or frame_jacobian(q)")
        return self.output_jacobian(q)

    def jacobian_bias(self, q, nu):
        """Deprecated: `frame_jacobian_bias`."""
        _deprecated("Robot.jacobian_bias", "frame_jacobian_bias(q, v)")
        return self.frame_jacobian_bias(q, nu)

    def joint_positions(self, q):
        """Deprecated: ``frames(q)[:, :3, 3]`` (the base, joints 1..L, the output point)."""
        _deprecated("Robot.joint_positions", "frames(q)[:, :3, 3]")
        if self.spatial:
            return self.frames(q)[:, :3, 3].copy()
        return self._kind.joint_positions(q)

    @property
    def n_inputs(self) -> int:
        """Deprecated: `nu`."""
        _deprecated("Robot.n_inputs", "nu")
        return self.nu
