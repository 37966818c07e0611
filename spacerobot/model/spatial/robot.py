"""The facade of a spatial robot: ``spacerobot.Robot`` on a spatial description.

:class:`SpatialRobot` checks its inputs and returns new arrays, computing in the buffers
of its workspace, as the planar `spacerobot.model.robot.Robot` does. Its coordinates and
speeds are those of ``spacerobot.model.spatial.model`` (docs/spatial.md §2)::

    q  = [r (3), quaternion [w, x, y, z] (4), th_1..th_L, eta]       (nq,)
    nu = [rdot (3, inertial), omega (3, base axes), thd, etad]       (nv,)

Examples
--------
>>> from spacerobot import Robot
>>> robot = Robot(description="seven-joint-booms")
>>> robot.description.key, robot.nq, robot.nv
('S-R-R-F3.3.1-F3.3.1-R-R-R', 28, 27)
"""

from __future__ import annotations

import numpy as np

from spacerobot.errors import ParameterError, SolverError, check_vector
from spacerobot.model.linalg import natural_frequencies
from spacerobot.model.spatial import dynamics as _dyn
from spacerobot.model.spatial.model import SpatialModel

__all__ = ["SpatialRobot"]


class SpatialRobot:
    """A spatial flexible space robot (module docstring).

    Parameters
    ----------
    description : SpatialDescription or str
        A description, the name of a shipped one (``spacerobot/robots/spatial``) or a path.
    """

    def __init__(self, description):
        self.model = SpatialModel(description)
        self.data = _dyn.workspace(self.model)

    # sizes
    @property
    def description(self):
        return self.model.description

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def n(self) -> int:
        """The generalized speeds (``nv``; q has one more, the quaternion's fourth entry)."""
        return self.model.nv

    @property
    def n_rigid(self) -> int:
        return self.model.n_rigid

    @property
    def n_inputs(self) -> int:
        return self.model.nu

    def __repr__(self):
        return f"SpatialRobot({self.description.key!r})"

    def zero_configuration(self):
        """q with the base at the origin, its axes inertial, every angle and deflection 0."""
        return self.model.zero_configuration()

    def _q(self, q):
        q = check_vector(q, self.nq, "q")
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-9:
            raise ParameterError(
                f"q[3:7] = {q[3:7].tolist()!r}: expected a unit quaternion [w, x, y, z] "
                f"(norm {norm!r})"
            )
        return q

    def _nu(self, nu, name="nu"):
        return check_vector(nu, self.nv, name)

    # equations of motion
    def _evaluate(self, q, nu):
        _dyn.mass_and_bias(self._q(q), self._nu(nu), self.model.arrays, self.data)

    def mass_matrix(self, q):
        """M(q), (nv, nv): ``T = 1/2 nu^T M nu`` (docs/spatial.md §4)."""
        self._evaluate(q, np.zeros(self.nv))
        return self.data.M.copy()

    def velocity_term(self, q, nu):
        """h(q, nu) = C(q, nu) nu, (nv,): the Coriolis, centrifugal and gyroscopic forces."""
        self._evaluate(q, nu)
        return self.data.h.copy()

    def stiffness_matrix(self):
        """K, (nv, nv): zero but for the elastic coordinates' block."""
        return self.model.K.copy()

    def input_matrix(self):
        """G, (nv, nu): Q = G u for u = [F (3, inertial), M0 (3, base axes), M_1..M_L, tau]."""
        return self.model.G.copy()

    def generalized_forces(self, u):
        """Q = G u."""
        return self.model.G @ check_vector(u, self.model.nu, "u")

    def forward_dynamics(self, q, nu, u):
        """nudot = M^-1 (G u - h - K q), (nv,)."""
        q, nu = self._q(q), self._nu(nu)
        u = check_vector(u, self.model.nu, "u")
        out = np.empty(self.nv)
        if not _dyn.forward(q, nu, u, self.model.arrays, self.data, out):
            raise SolverError(f"M(q) is not positive definite at q = {q.tolist()!r}")
        return out

    def configuration_rate(self, q, nu):
        """qdot of (q, nu): rdot, the quaternion's ``1/2 quat (x) [0, omega]``, the rates."""
        x = np.concatenate([self._q(q), self._nu(nu)])
        xdot = np.empty_like(x)
        _dyn.state_derivative(x, np.zeros(self.model.nu), self.model.arrays, self.data, xdot)
        return xdot[: self.nq]

    # outputs
    def frames(self, q):
        """Every frame's pose as 4 x 4 transforms, (L + 2, 4, 4): the base, link 1..L (at
        its joint), then the output point (the last link's far end)."""
        _dyn.frames(self._q(q), np.zeros(self.nv), self.model.arrays, self.data)
        T = np.zeros((self.model.n_links + 2, 4, 4))
        T[:, :3, :3] = self.data.R
        T[:, :3, 3] = self.data.pos
        T[:, 3, 3] = 1.0
        return T

    def joint_positions(self, q):
        """The base's origin, joints 1..L and the output point, inertial, (L + 2, 3)."""
        return self.frames(q)[:, :3, 3].copy()

    def end_effector(self, q):
        """The output frame's pose, a 4 x 4 transform (its rotation follows a flexible last
        link's tip)."""
        return self.frames(q)[-1]

    def link_points(self, q, points=21):
        """Each link's centreline in inertial axes, a list of (k, 3) arrays: a rigid link from
        its joint to its far end, a flexible link at `points` abscissae with its deflection
        in both planes (for figures)."""
        from spacerobot.model.modes import shape_functions

        T = self.frames(q)
        d = self.description
        L = d.n_links
        eta = self._q(q)[7 + L :]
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

    def tip_deflections(self, q):
        """Each flexible link's tip deflection [along y, along z] in its axes, (n_flexible, 2)."""
        q = self._q(q)
        A, L = self.model.arrays, self.model.n_links
        rows = []
        for i, lk in enumerate(self.description.links, start=1):
            if lk.flexible:
                k0, n = A.start[i], A.count[i]
                d = A.tip_deflection[k0 : k0 + n].T @ q[7 + L + k0 : 7 + L + k0 + n]
                rows.append(d[1:])
        return np.array(rows).reshape(-1, 2)

    def jacobian(self, q):
        """(6, nv): the output point's velocity and its frame's angular velocity, inertial
        axes (Pinocchio's LOCAL_WORLD_ALIGNED)."""
        _dyn.frames(self._q(q), np.zeros(self.nv), self.model.arrays, self.data)
        R, J = self.data.R[-1], self.data.J[-1]
        return np.vstack([R @ J[:3], R @ J[3:]])

    def jacobian_bias(self, q, nu):
        """(6,): ``Jdot nu``, the output's acceleration at nudot = 0 (inertial axes): with
        `jacobian`, ``[a, alpha] = J nudot + Jdot nu`` (the recursion's bias of the output
        frame, rotated)."""
        _dyn.frames(self._q(q), self._nu(nu), self.model.arrays, self.data)
        R, k = self.data.R[-1], self.data.kappa[-1]
        return np.concatenate([R @ k[:3], R @ k[3:]])

    # energy and momentum
    def kinetic_energy(self, q, nu):
        nu = self._nu(nu)
        return 0.5 * nu @ self.mass_matrix(q) @ nu

    def strain_energy(self, q):
        q = self._q(q)
        eta = q[7 + self.model.n_links :]
        return 0.5 * eta @ self.model.arrays.K @ eta

    def energy(self, q, nu):
        """Kinetic plus strain energy."""
        return self.kinetic_energy(q, nu) + self.strain_energy(q)

    def momentum(self, q, nu):
        """(P, H): linear momentum and angular momentum about the inertial origin, inertial
        axes (docs/spatial.md §5)."""
        out = np.empty(8)
        _dyn.momentum(self._q(q), self._nu(nu), self.model.arrays, self.data, out)
        return out[2:5].copy(), out[5:8].copy()

    def natural_frequencies(self, q=None, locked=True):
        """Natural frequencies [rad/s] of the linearised robot at q (zero deflection).

        locked True: base and joints held, ``K_e x = w^2 M_e x``; False: all free, without
        the ``n_rigid`` zero frequencies.
        """
        q = self.zero_configuration() if q is None else self._q(q)
        return natural_frequencies(self.mass_matrix(q), self.model.K, self.n_rigid, locked)
