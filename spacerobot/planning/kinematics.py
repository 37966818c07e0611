"""The planning coordinates, the output map and the desired output (Secs. 3.1, 3.4).

The robot is rigid and its base does not rotate (th0 = 0). For a chain of L
links after the base (lengths L_1 .. L_L, base mount L0) the planning
coordinates are ``q = [x0, y0, th1, ..., th_L]`` (n = L + 2) and the output is
``y_e = f(q) = [x_e, y_e, psi]`` (Eq. 3.40 with the base offset L0)::

    x_e = x0 + sum_i L_i cos th_i,   y_e = y0 + L0 + sum_i L_i sin th_i,   psi = cos th_L

with its Jacobian (Eq. 3.42). The dissertation's robot (two arms and the
end-effector, L = 3) is the case n = 5, ``q = [x0, y0, th1, th2, th3]``:
:data:`N_PLANNING`, :data:`REDUNDANT` and :data:`DEPENDENT` are its
constants, :func:`redundant` and :func:`dependent` those of any n. The desired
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
    "N_PLANNING",
    "N_OUTPUTS",
    "CASES",
    "REDUNDANT",
    "DEPENDENT",
    "redundant",
    "dependent",
    "PlanningKinematics",
    "DesiredOutput",
    "example_output",
    "project_onto_output",
    "check_weight",
]

#: Planning coordinates of the dissertation's robot, [x0, y0, th1, th2, th3] (not the model's
#: 6 + 2N coordinates, a generated module's ``N_COORDINATES``).
N_PLANNING = 5
N_OUTPUTS = 3

#: Initial configurations of Sec. 3.4 (th0 = 0), as printed (4 digits):
#: ``[x0, y0, th1, th2, th3]`` [m, m, rad, rad, rad].
CASES = {
    1: (-6.4142, -3.9142, 0.0, 0.0, math.pi / 4),
    2: (-3.4853, -10.9853, 0.0, math.pi / 4, math.pi / 4),
}

#: Coordinates whose initial rates are the unknowns of ``unknowns="redundant"``
#: (th1, th2); the others (x0, y0, th3) follow from ``J(c) w = y_d'(0)``. The
#: dissertation's n = 5: :func:`redundant` and :func:`dependent` give them for any n.
REDUNDANT = (2, 3)
DEPENDENT = (0, 1, 4)


def redundant(n) -> tuple:
    """The redundant planning coordinates of a chain with n = L + 2: th1 .. th_(L-1).

    Their n - 3 initial rates are the unknowns of ``unknowns="redundant"``;
    ``(2, 3)`` (th1, th2) for the dissertation's n = 5 (:data:`REDUNDANT`).
    """
    return tuple(range(2, int(n) - 1))


def dependent(n) -> tuple:
    """The planning coordinates that ``J(c) w = y_d'(0)`` fixes: x0, y0 and th_L.

    Columns ``(0, 1, n - 1)`` of J (Eq. 3.42), nonsingular wherever
    ``sin th_L != 0``; ``(0, 1, 4)`` for the dissertation's n = 5
    (:data:`DEPENDENT`).
    """
    return (0, 1, int(n) - 1)


@dataclass(frozen=True, init=False)
class PlanningKinematics:
    """Output map of the planning problem (Eq. 3.40 with L0) and its derivatives, vectorised.

    A chain of L >= 2 links after the base, n = L + 2 planning coordinates.
    Every method takes arrays whose last axis is the coordinate axis
    (``q[..., n]``) and returns arrays with the same leading axes.

    Parameters
    ----------
    L0 : float, optional
        Base offset (the base's mount) [m]; default 2.5.
    L1, L2, L3 : float, optional
        The dissertation's arm lengths and joint-3-to-tip distance [m]
        (default 10, 10, 2); not with `links`.
    links : sequence of float, optional
        The lengths ``L_1 .. L_L`` of any chain [m], from the base to the output
        point, instead of L1, L2, L3.

    Attributes
    ----------
    L0 : float
    links : tuple of float
        ``(L_1, ..., L_L)``; ``(L1, L2, L3)`` for the dissertation's robot, whose
        lengths are also the properties L1, L2, L3.
    """

    L0: float
    links: tuple

    def __init__(self, L0=2.5, L1=None, L2=None, L3=None, *, links=None):
        if links is None:
            defaults = (10.0, 10.0, 2.0)
            links = tuple(d if v is None else v for d, v in zip(defaults, (L1, L2, L3)))
            names = ("L1", "L2", "L3")
        elif any(v is not None for v in (L1, L2, L3)):
            raise ParameterError("PlanningKinematics: give either L1, L2, L3 or links, not both")
        else:
            if isinstance(links, (str, bytes)) or not hasattr(links, "__len__"):
                raise ParameterError(
                    f"PlanningKinematics.links = {links!r}: expected a sequence of lengths"
                )
            links = tuple(links)
            names = tuple(f"links[{i}]" for i in range(len(links)))
        if len(links) < 2:
            raise ParameterError(
                f"PlanningKinematics.links = {links!r}: expected at least two links (with one, "
                "J is square and there is no redundancy to resolve)"
            )
        object.__setattr__(self, "L0", check_positive(L0, "L0"))
        object.__setattr__(
            self, "links", tuple(check_positive(v, name) for v, name in zip(links, names))
        )

    @classmethod
    def from_parameters(cls, params: Parameters | None = None) -> PlanningKinematics:
        """The lengths of a :class:`~spacerobot.Parameters` (default: Sec. 3.4)."""
        params = Parameters() if params is None else params
        return cls(params.L0, params.L1, params.L2, params.L3)

    @classmethod
    def from_description(cls, description) -> PlanningKinematics:
        """The lengths of a robot description (``spacerobot.model.description``).

        ``L0 = description.base.mount`` and ``L_i = description.links[i].length``
        (a flexible link is planned as its undeformed beam); a name or path is
        loaded by ``load_planar``.
        """
        from spacerobot.model.description import Description, load_planar

        if not isinstance(description, Description):
            description = load_planar(description)
        return cls(description.base.mount, links=[lk.length for lk in description.links])

    @property
    def n(self) -> int:
        """Number of planning coordinates, L + 2 (5 for the dissertation's robot)."""
        return len(self.links) + 2

    @property
    def n_redundant(self) -> int:
        """Redundant coordinates, n - 3: th1 .. th_(L-1) (2 for the dissertation's robot)."""
        return self.n - N_OUTPUTS

    def _link(self, i):
        if len(self.links) < i:
            raise AttributeError(f"L{i}: this chain has {len(self.links)} links (see links)")
        return self.links[i - 1]

    @property
    def L1(self) -> float:
        """L_1 [m]."""
        return self._link(1)

    @property
    def L2(self) -> float:
        """L_2 [m]."""
        return self._link(2)

    @property
    def L3(self) -> float:
        """L_3 [m] (the dissertation's joint-3-to-tip distance)."""
        return self._link(3)

    @property
    def lengths(self) -> np.ndarray:
        """``[L0, L1, ..., L_L]`` as the compiled kernels take them."""
        return np.array([self.L0, *self.links])

    def _angles(self, q):
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (self.n,):
            raise DimensionError(f"q: expected shape (..., {self.n}), got {q.shape}")
        return q, np.cos(q[..., 2:]), np.sin(q[..., 2:])

    def output(self, q) -> np.ndarray:
        """``f(q) = [x_e, y_e, cos th_L]`` (Eq. 3.40 with L0), shape (..., 3).

        The sums run from the base to the tip: ``((x0 + L1 c1) + L2 c2) + ...``.
        """
        q, c, s = self._angles(q)
        x = q[..., 0] + self.links[0] * c[..., 0]
        y = q[..., 1] + self.L0 + self.links[0] * s[..., 0]
        for a in range(1, len(self.links)):
            x = x + self.links[a] * c[..., a]
            y = y + self.links[a] * s[..., a]
        return np.stack([x, y, c[..., -1]], axis=-1)

    def jacobian(self, q) -> np.ndarray:
        """``J = df/dq`` (Eq. 3.42), shape (..., 3, n)."""
        q, c, s = self._angles(q)
        n = self.n
        lengths = np.array(self.links)
        J = np.zeros(q.shape[:-1] + (3, n))
        J[..., 0, 0] = 1.0
        J[..., 1, 1] = 1.0
        J[..., 0, 2:] = -lengths * s
        J[..., 1, 2:] = lengths * c
        J[..., 2, n - 1] = -s[..., -1]
        return J

    def jacobian_derivative(self, q) -> np.ndarray:
        """``dJ_ij / dq_k`` (the output Hessians), shape (..., 3, n, n); zero unless j = k."""
        q, c, s = self._angles(q)
        n = self.n
        lengths = np.array(self.links)
        H = np.zeros(q.shape[:-1] + (3, n, n))
        for a in range(len(self.links)):
            k = 2 + a
            H[..., 0, k, k] = -lengths[a] * c[..., a]
            H[..., 1, k, k] = -lengths[a] * s[..., a]
        H[..., 2, n - 1, n - 1] = -c[..., -1]
        return H

    def jdot_v(self, q, v) -> np.ndarray:
        """``Jdot(q, v) v = sum_k f_k''(q_k) v_k^2`` (Eq. 3.3), shape (..., 3)."""
        v = np.asarray(v, dtype=float)
        return np.einsum("...ijk,...j,...k->...i", self.jacobian_derivative(q), v, v)

    def jdot_v_derivatives(self, q, v):
        """``d(Jdot v)/dq`` and ``d(Jdot v)/dv = 2 Jdot``, each (..., 3, n).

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
        m/s^2 for x and y; psi = cos th_L and its rates).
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
    q : array_like, shape (n,)
    y : array_like, shape (3,)
        The output to reach; ``|psi| < 1`` for J to have full rank.
    kinematics : PlanningKinematics, optional
        Default: the dissertation's (n = 5).
    tol : float, optional
    max_iter : int, optional

    Returns
    -------
    q : numpy.ndarray, shape (n,)
    iterations : int

    Raises
    ------
    SolverError
        If the iteration does not reach `tol` in `max_iter` steps (e.g. y is
        unreachable, ``|psi| > 1``).
    """
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    q = check_vector(q, kin.n, "q").copy()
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


def check_weight(W, n=N_PLANNING):
    """W as a symmetric positive definite (n, n) float array, and its inverse (default n = 5)."""
    if W is None:
        return np.eye(n), np.eye(n)
    W = check_matrix(W, (n, n), "W")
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
