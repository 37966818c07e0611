"""The planning coordinates, the output map and the desired output (Secs. 3.1, 3.4).

The robot is rigid and its base does not rotate (th0 = 0): ``q = [x0, y0, th1,
th2, th3]`` (n = 5), output ``y_e = f(q) = [x_e, y_e, psi]`` (Eq. 3.40 with the
base offset L0, ``psi = cos th3``) and its Jacobian (Eq. 3.42). The desired
output of the example is Eq. (3.41); the initial configurations of Sec. 3.4
are :data:`CASES` (see ``spacerobot.planning.planner`` for how they are
projected onto the output manifold).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import (
    DimensionError,
    NonFiniteError,
    ParameterError,
    SolverError,
    check_matrix,
    check_positive,
    check_vector,
)
from spacerobot.model.parameters import Parameters

__all__ = [
    "N_COORDINATES",
    "N_OUTPUTS",
    "CASES",
    "REDUNDANT",
    "DEPENDENT",
    "PlanningKinematics",
    "DesiredOutput",
    "example_output",
    "project_onto_output",
    "check_weight",
]

N_COORDINATES = 5
N_OUTPUTS = 3

#: Initial configurations of Sec. 3.4 (th0 = 0), as printed (4 digits):
#: ``[x0, y0, th1, th2, th3]`` [m, m, rad, rad, rad].
CASES = {
    1: (-6.4142, -3.9142, 0.0, 0.0, math.pi / 4),
    2: (-3.4853, -10.9853, 0.0, math.pi / 4, math.pi / 4),
}

#: Coordinates whose initial rates are the unknowns of ``unknowns="redundant"``
#: (th1, th2); the others (x0, y0, th3) follow from ``J(c) w = y_d'(0)``.
REDUNDANT = (2, 3)
DEPENDENT = (0, 1, 4)


@dataclass(frozen=True)
class PlanningKinematics:
    """Output map of the planning problem (Eq. 3.40 with L0) and its derivatives, vectorised.

    Every method takes arrays whose last axis is the coordinate axis
    (``q[..., 5]``) and returns arrays with the same leading axes.

    Attributes
    ----------
    L0, L1, L2, L3 : float
        Base offset, arm lengths and the joint-3-to-tip distance [m].
    """

    L0: float = 2.5
    L1: float = 10.0
    L2: float = 10.0
    L3: float = 2.0

    def __post_init__(self):
        for name in ("L0", "L1", "L2", "L3"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))

    @classmethod
    def from_parameters(cls, params: Parameters | None = None) -> PlanningKinematics:
        """The lengths of a :class:`~spacerobot.Parameters` (default: Sec. 3.4)."""
        params = Parameters() if params is None else params
        return cls(params.L0, params.L1, params.L2, params.L3)

    @property
    def lengths(self) -> np.ndarray:
        """``[L0, L1, L2, L3]`` as the compiled kernels take them."""
        return np.array([self.L0, self.L1, self.L2, self.L3])

    def _angles(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (N_COORDINATES,):
            raise DimensionError(f"q: expected shape (..., 5), got {q.shape}")
        return q, np.cos(q[..., 2:]), np.sin(q[..., 2:])

    def output(self, q) -> np.ndarray:
        """``f(q) = [x_e, y_e, cos th3]`` (Eq. 3.40 with L0), shape (..., 3)."""
        q, c, s = self._angles(q)
        L1, L2, L3 = self.L1, self.L2, self.L3
        return np.stack(
            [
                q[..., 0] + L1 * c[..., 0] + L2 * c[..., 1] + L3 * c[..., 2],
                q[..., 1] + self.L0 + L1 * s[..., 0] + L2 * s[..., 1] + L3 * s[..., 2],
                c[..., 2],
            ],
            axis=-1,
        )

    def jacobian(self, q) -> np.ndarray:
        """``J = df/dq`` (Eq. 3.42), shape (..., 3, 5)."""
        q, c, s = self._angles(q)
        lengths = np.array([self.L1, self.L2, self.L3])
        J = np.zeros(q.shape[:-1] + (3, 5))
        J[..., 0, 0] = 1.0
        J[..., 1, 1] = 1.0
        J[..., 0, 2:] = -lengths * s
        J[..., 1, 2:] = lengths * c
        J[..., 2, 4] = -s[..., 2]
        return J

    def jacobian_derivative(self, q) -> np.ndarray:
        """``dJ_ij / dq_k`` (the output Hessians), shape (..., 3, 5, 5); zero unless j = k."""
        q, c, s = self._angles(q)
        lengths = np.array([self.L1, self.L2, self.L3])
        H = np.zeros(q.shape[:-1] + (3, 5, 5))
        for a in range(3):
            k = 2 + a
            H[..., 0, k, k] = -lengths[a] * c[..., a]
            H[..., 1, k, k] = -lengths[a] * s[..., a]
        H[..., 2, 4, 4] = -c[..., 2]
        return H

    def jdot_v(self, q, v) -> np.ndarray:
        """``Jdot(q, v) v = sum_k f_k''(q_k) v_k^2`` (Eq. 3.3), shape (..., 3)."""
        v = np.asarray(v, dtype=float)
        return np.einsum("...ijk,...j,...k->...i", self.jacobian_derivative(q), v, v)

    def jdot_v_derivatives(self, q, v):
        """``d(Jdot v)/dq`` and ``d(Jdot v)/dv = 2 Jdot``, each (..., 3, 5).

        ``d(Jdot v)/dq_k = f_k'''(q_k) v_k^2`` with ``f_k''' = -f_k' = -J[:, k]``
        for the angles (zero for x0, y0).
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        third = -self.jacobian(q)
        third[..., :, :2] = 0.0
        dq = third * (v * v)[..., None, :]
        dv = 2.0 * np.einsum("...ijk,...k->...ij", self.jacobian_derivative(q), v)
        return dq, dv


@dataclass(frozen=True)
class DesiredOutput:
    """A desired output ``y_d(t) = [x, y, psi]`` on [0, t_f] with its first two derivatives.

    Attributes
    ----------
    position, velocity, acceleration : callable
        ``t -> array_like (3,)``: y_d, y_d' and y_d'' at time t [s] (m, m/s,
        m/s^2 for x and y; psi = cos th3 and its rates).
    t_f : float
        Final time [s].
    vectorized : bool, optional
        The callables also take an array t of shape (K,) and return (3, K),
        column k at t[k] (the convention of ``scipy.integrate.solve_ivp``'s
        ``vectorized``): :meth:`sample` then calls each once instead of once
        per time (about 2000 times per plan). Default False.
    """

    position: Callable
    velocity: Callable
    acceleration: Callable
    t_f: float
    vectorized: bool = False

    def __post_init__(self):
        for name in ("position", "velocity", "acceleration"):
            if not callable(getattr(self, name)):
                raise ParameterError(
                    f"DesiredOutput.{name}: expected a callable t -> (3,), "
                    f"got {type(getattr(self, name)).__name__}"
                )
        object.__setattr__(self, "t_f", check_positive(self.t_f, "DesiredOutput.t_f"))
        if not isinstance(self.vectorized, (bool, np.bool_)):
            raise ParameterError(
                f"DesiredOutput.vectorized = {self.vectorized!r}: expected True or False"
            )

    def sample(self, t):
        """``(y_d, y_d', y_d'')`` at the times t, each (len(t), 3); checks shape and finiteness."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = []
        for name in ("position", "velocity", "acceleration"):
            fn = getattr(self, name)
            if self.vectorized:
                out.append(_columns(fn(t), t, f"DesiredOutput.{name}"))
                continue
            rows = np.empty((t.size, 3))
            for i, ti in enumerate(t):
                rows[i] = check_vector(fn(float(ti)), 3, f"DesiredOutput.{name}({ti:g})")
            out.append(rows)
        return tuple(out)


def _columns(values, t, name):
    """(K, 3) rows from a vectorized y_d's (3, K) values at the times t, checked."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != (3, t.size):
        raise DimensionError(
            f"{name}(t) for t of shape ({t.size},): expected shape (3, {t.size}), got {arr.shape}"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        i, k = (int(v) for v in np.argwhere(bad)[0])
        raise NonFiniteError(f"{name}({t[k]:g}): entry {i} is {arr[i, k]}: expected finite values")
    return np.ascontiguousarray(arr.T)


_OMEGA = 0.2 * math.pi
_SQRT2 = math.sqrt(2.0)


# t a float (values (3,)) or an array (K,) (values (3, K)): the example is vectorized


def _example_position(t):
    c = np.cos(_OMEGA * t)
    return np.array([7.5 * c + 7.5, -7.5 * c + 7.5, _SQRT2 / 2.0 - 0.2 * _SQRT2 * t])


def _example_velocity(t):
    s = 7.5 * _OMEGA * np.sin(_OMEGA * t)
    return np.array([-s, s, np.full_like(s, -0.2 * _SQRT2)])


def _example_acceleration(t):
    c = 7.5 * _OMEGA**2 * np.cos(_OMEGA * t)
    return np.array([-c, c, np.zeros_like(c)])


def example_output() -> DesiredOutput:
    """The desired output of Eq. (3.41), t in [0, 5] s.

    ``x = 7.5 cos(0.2 pi t) + 7.5``, ``y = -7.5 cos(0.2 pi t) + 7.5``,
    ``psi = sqrt(2)/2 - 0.2 sqrt(2) t``: the tip from (15, 0) m at 45 deg to
    (0, 15) m at 135 deg, at rest at both ends; psi falls at a constant rate.
    """
    return DesiredOutput(
        _example_position, _example_velocity, _example_acceleration, 5.0, vectorized=True
    )


def project_onto_output(q, y, kinematics=None, *, tol=1e-13, max_iter=20):
    """Move q onto the manifold ``f(q) = y`` by minimum-norm Newton steps.

    ``q <- q - J^+(q) (f(q) - y)`` until ``||f(q) - y||_inf <= tol``; from a
    point near the manifold this converges quadratically to a point near the
    closest one.

    Parameters
    ----------
    q : array_like, shape (5,)
    y : array_like, shape (3,)
        The output to reach; ``|psi| < 1`` for J to have full rank.
    kinematics : PlanningKinematics, optional
    tol : float, optional
    max_iter : int, optional

    Returns
    -------
    q : numpy.ndarray, shape (5,)
    iterations : int

    Raises
    ------
    SolverError
        If the iteration does not reach `tol` in `max_iter` steps (e.g. y is
        unreachable, ``|psi| > 1``).
    """
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    q = check_vector(q, N_COORDINATES, "q").copy()
    y = check_vector(y, N_OUTPUTS, "y")
    for it in range(max_iter + 1):
        e = kin.output(q) - y
        if np.max(np.abs(e)) <= tol:
            return q, it
        if it == max_iter:
            break
        J = kin.jacobian(q)
        try:
            q -= J.T @ np.linalg.solve(J @ J.T, e)
        except np.linalg.LinAlgError:
            break
    raise SolverError(
        f"cannot project q onto f(q) = {y.tolist()}: |f(q) - y| = "
        f"{np.max(np.abs(e)):.3g} after {it} Newton steps (|psi| must be < 1)"
    )


def check_weight(W):
    """W as a symmetric positive definite (5, 5) float array, and its inverse."""
    if W is None:
        return np.eye(N_COORDINATES), np.eye(N_COORDINATES)
    W = check_matrix(W, (N_COORDINATES, N_COORDINATES), "W")
    if not np.allclose(W, W.T, rtol=1e-12, atol=1e-14 * np.max(np.abs(W))):
        raise ParameterError(
            "W: expected a symmetric positive definite matrix, got a non-symmetric one"
        )
    lowest = float(np.linalg.eigvalsh(W)[0])
    if not lowest > 1e-12 * float(np.max(np.abs(W))):
        raise ParameterError(
            f"W: expected a symmetric positive definite matrix, smallest eigenvalue {lowest:.3g}"
        )
    Winv = np.linalg.inv(W)
    return np.ascontiguousarray(W), np.ascontiguousarray(0.5 * (Winv + Winv.T))
