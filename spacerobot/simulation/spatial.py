"""The closed loop of a spatial robot with a law of one's own (docs/spatial.md §6).

As in the planar loop (``spacerobot.control.controller``), a law is a function
``law(t, meas, params, u)`` that writes the inputs u (``Robot.nu``: base
force and torque, joint torques, piezo moments) from

- ``t``: the sample time [s];
- ``meas``: the measured state ``[q; nu]`` (nq + nv);
- ``params``: a float vector handed to :func:`simulate`.

It is called once per sample of period ``dt`` and held over it (zero-order hold); the
plant moves by ``substeps`` RK4 steps per sample, the quaternion renormalised after each.
A law compiled with ``numba.njit`` runs inside the compiled loop (one call from Python
for the whole run); a plain Python function is called from Python once a sample.
:func:`joint_pd` is the shipped example: a joint-space PD that holds a pose, with the
piezo actuators damping the vibrations by rate feedback.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import types
from numba.core.registry import CPUDispatcher

from spacerobot.cache import Entry, njit
from spacerobot.codes import STATUS_MESSAGES, Status
from spacerobot.errors import ParameterError, SolverError, check_vector
from spacerobot.model.spatial import dynamics as _dyn

__all__ = [
    "SpatialResult",
    "simulate",
    "integrate_free",
    "joint_pd",
    "joint_pd_params",
    "LAW_SIGNATURE",
]

_VEC = types.float64[::1]
#: Numba type of a compiled law: law(t, meas, params, u) -> None.
LAW_SIGNATURE = types.FunctionType(types.void(types.float64, _VEC, _VEC, _VEC))


def integrate_free(robot, q0, nu0, u, dt, t_end):
    """RK4 from (q0, nu0) with the inputs u held; the states (steps + 1, nq + nv).

    Raises
    ------
    SolverError
        If M lost positive definiteness (naming the time).
    """
    x = robot.state(q0, nu0)
    u = check_vector(u, robot.nu, "u")
    steps = int(round(t_end / dt))
    out = np.empty((steps + 1, x.size))
    out[0] = x
    done = _dyn.rk4_run(x, u, float(dt), steps, robot.model.arrays, robot.data, out[1:])
    if done < steps:
        raise SolverError(f"M is not positive definite at t = {done * dt:.6g} s")
    return out


@dataclass
class SpatialResult:
    """A closed-loop run of a spatial robot.

    Attributes
    ----------
    t : ndarray (k + 1,)
        Sample times [s] (k samples done).
    x : ndarray (k + 1, nq + nv)
        The state ``[q; nu]`` at each sample.
    u : ndarray (k, n_inputs)
        The inputs held over each sample.
    status : Status
        FINISHED, DIVERGED (a non-finite state or law output), SINGULAR (M not positive
        definite) or INTERRUPTED; the samples done so far are kept.
    message : str
    wall : float
        Wall time of the run [s].
    nq : int
        Length of q in the state.
    substeps : int
        RK4 steps per sample.
    names : dict
        The names of the coordinates, speeds and inputs.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    status: Status
    message: str
    wall: float
    nq: int
    substeps: int = 1
    names: dict = field(default_factory=dict)

    @property
    def success(self):
        return self.status == Status.FINISHED

    @property
    def q(self):
        return self.x[:, : self.nq]

    @property
    def nu(self):
        return self.x[:, self.nq :]

    def save(self, folder, extra=None):
        """Write ``results.npz`` and ``summary.json`` into `folder`, each atomically."""
        from spacerobot.simulation.results import atomic_write, write_text

        folder = Path(folder)
        arrays = {"t": self.t, "q": self.q, "nu": self.nu, "u": self.u}
        atomic_write(folder / "results.npz", lambda tmp: np.savez_compressed(tmp, **arrays))
        summary = {
            "status": self.status.name,
            "message": self.message,
            "samples": int(self.u.shape[0]),
            "t_end": float(self.t[-1]),
            "wall_s": round(self.wall, 3),
            **{k: list(v) for k, v in self.names.items()},
            **(extra or {}),
        }
        write_text(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
        return folder


def _loop(x, law, params, dt, substeps, n_samples, A, W, meas, u, states, inputs):
    """The whole run in compiled code; returns (samples done, status). Compiled on first
    use with the law as a first-class function (`_loop_signature`), so one cached
    compilation serves every law and robot."""
    h = dt / substeps
    for k in range(n_samples):
        meas[:] = x
        u[:] = 0.0
        law(k * dt, meas, params, u)
        for a in range(u.shape[0]):
            if not np.isfinite(u[a]):
                return k, 1
        inputs[k] = u
        for _ in range(substeps):
            if not _dyn.rk4_step(x, u, h, A, W):
                return k, 3
        for a in range(x.shape[0]):
            if not np.isfinite(x[a]):
                return k, 1
        states[k + 1] = x
    return n_samples, 0


def _loop_signature():
    """The types of `_loop`'s arguments: those of every robot's Arrays and Workspace (the
    same for every description, so they are read off the smallest one)."""
    import numba

    from spacerobot.model.spatial.description import SpatialBase, SpatialDescription, SpatialLink
    from spacerobot.model.spatial.model import SpatialModel

    tiny = SpatialModel(
        SpatialDescription(SpatialBase(), (SpatialLink(False, 1.0, 1.0, inertia=(1, 1, 1)),))
    )
    A, W = numba.typeof(tiny.arrays), numba.typeof(_dyn.workspace(tiny))
    mat = types.float64[:, ::1]
    return types.UniTuple(types.int64, 2)(
        _VEC, LAW_SIGNATURE, _VEC, types.float64, types.int64, types.int64, A, W, _VEC, _VEC,
        mat, mat,
    )  # fmt: skip


_loop = Entry(_loop, _loop_signature)


def _is_compiled(law):
    return isinstance(law, CPUDispatcher)


def simulate(robot, law, duration, params=(), q0=None, nu0=None, dt=1e-3, substeps=1):
    """Run the closed loop of a spatial `robot` (a `spacerobot.Robot`) with `law` for `duration` s.

    Parameters
    ----------
    robot : Robot
    law : callable
        ``law(t, meas, params, u)`` (module docstring); compiled or plain Python.
    duration : float
        [s], a whole number of samples.
    params : array_like
        Handed to the law.
    q0, nu0 : array_like, optional
        The initial state (default: the zero configuration at rest).
    dt : float
        The sample period [s] (1 ms by default, the planar loop's).
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    SpatialResult
        Whatever happens, with the samples done; never raises for a run that fails.
    """
    if not (isinstance(duration, (int, float)) and duration > 0 and np.isfinite(duration)):
        raise ParameterError(f"duration = {duration!r}: expected a positive number of seconds")
    if not (isinstance(dt, (int, float)) and 0 < dt <= duration):
        raise ParameterError(f"dt = {dt!r}: expected a sample period in (0, duration]")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ParameterError(f"substeps = {substeps!r}: expected an int >= 1")
    q0 = robot.zero_configuration() if q0 is None else q0
    nu0 = np.zeros(robot.nv) if nu0 is None else nu0
    x = robot.state(q0, nu0)
    params = np.ascontiguousarray(params, dtype=np.float64).reshape(-1)
    n = int(round(duration / dt))
    states = np.full((n + 1, x.size), np.nan)
    states[0] = x
    inputs = np.full((n, robot.nu), np.nan)
    meas = np.empty(x.size)
    u = np.zeros(robot.nu)
    A, W = robot.model.arrays, robot.data
    t0 = time.perf_counter()
    done, code = 0, 0
    if _is_compiled(law):
        done, code = _loop(x, law, params, float(dt), substeps, n, A, W, meas, u, states, inputs)
    else:
        h = dt / substeps
        try:
            for k in range(n):
                meas[:] = x
                u[:] = 0.0
                law(k * dt, meas, params, u)
                if not np.all(np.isfinite(u)):
                    code = 1
                    break
                inputs[k] = u
                ok = True
                for _ in range(substeps):
                    ok = _dyn.rk4_step(x, u, h, A, W)
                    if not ok:
                        break
                if not ok:
                    code = 3
                    break
                if not np.all(np.isfinite(x)):
                    code = 1
                    break
                states[k + 1] = x
                done = k + 1
        except KeyboardInterrupt:
            code = 4
    status = {0: Status.FINISHED, 1: Status.DIVERGED, 3: Status.SINGULAR, 4: Status.INTERRUPTED}[
        code
    ]
    message = STATUS_MESSAGES[status]
    if status != Status.FINISHED:
        message += f" at t = {done * dt:.6g} s"
    wall = time.perf_counter() - t0
    d = robot.description
    names = {
        "coordinates": d.coordinate_names(),
        "speeds": d.speed_names(),
        "inputs": d.input_names(),
    }
    return SpatialResult(
        t=dt * np.arange(done + 1), x=states[: done + 1].copy(), u=inputs[:done].copy(),
        status=status, message=message, wall=wall, nq=robot.nq, substeps=substeps, names=names,
    )  # fmt: skip


# ---------------------------------------------------------------- the shipped law


@njit(cache=True)
def joint_pd(t, meas, params, u):
    """Joint-space PD that holds a pose, and piezo rate feedback that damps the booms.

    ``params = [L, nq, kp (L), kd (L), th_ref (L), c, n_p, ne, B (n_p x ne)]`` with B the
    piezo block of G transposed: ``tau = -c B etad`` (so the piezo work ``-c |B etad|^2``
    is never positive). The base is free: no force or torque on it.
    """
    L = int(params[0])
    nq = int(params[1])
    kp, kd, ref = params[2 : 2 + L], params[2 + L : 2 + 2 * L], params[2 + 2 * L : 2 + 3 * L]
    c = params[2 + 3 * L]
    n_p = int(params[3 + 3 * L])
    ne = int(params[4 + 3 * L])
    B = params[5 + 3 * L : 5 + 3 * L + n_p * ne]
    for i in range(L):
        u[6 + i] = -kp[i] * (meas[7 + i] - ref[i]) - kd[i] * meas[nq + 6 + i]
    for a in range(n_p):
        s = 0.0
        for k in range(ne):
            s += B[a * ne + k] * meas[nq + 6 + L + k]
        u[6 + L + a] = -c * s


def joint_pd_params(robot, ref, bandwidth=0.5, damping=1.0, piezo=0.0, q=None):
    """`joint_pd`'s params: per joint ``kp = I w^2`` and ``kd = 2 zeta I w`` with I the
    joint's inertia with the base free (the diagonal of the joints' block of M less the
    base's share, ``M_jj - M_jb M_bb^-1 M_bj``) at q (the reference pose by default),
    w = `bandwidth` [rad/s] and zeta = `damping`; `piezo` is the rate-feedback gain c
    [N m s]."""
    L, nq = robot.model.n_links, robot.nq
    ref = check_vector(ref, L, "ref")
    if q is None:
        q = robot.zero_configuration()
        q[7 : 7 + L] = ref
    M = robot.mass_matrix(q)
    Mbb, Mbj, Mjj = M[:6, :6], M[:6, 6 : 6 + L], M[6 : 6 + L, 6 : 6 + L]
    I = np.diag(Mjj - Mbj.T @ np.linalg.solve(Mbb, Mbj))  # noqa: E741  (the base free)
    kp, kd = I * bandwidth**2, 2 * damping * I * bandwidth
    Bt = robot.model.G[6 + L :, 6 + L :].T  # piezo block: (n_p, ne)
    return np.concatenate([[L, nq], kp, kd, ref, [piezo, Bt.shape[0], Bt.shape[1]], Bt.ravel()])
