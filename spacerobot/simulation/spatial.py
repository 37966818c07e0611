"""The closed loop of a spatial robot with a law of one's own (docs/spatial.md §6).

A law is a :class:`spacerobot.control.law.Law`, the type a planar run takes too (or a bare
function ``law(t, meas, params, u)``): it writes the inputs u (``Robot.nu``: base force and
torque, joint torques, piezo moments) from

- ``t``: the sample time [s];
- ``meas``: the measured state ``[q; v]`` (nq + nv);
- ``params``: the law's float vector.

It is called once per sample of period ``dt`` and held over it (zero-order hold); the
plant moves by ``substeps`` RK4 steps per sample, the quaternion renormalised after each.
:class:`SpatialSimulator` runs the loop in chunks of samples, as the planar ``Simulator``
does (the same ``advance``/``result`` API): a law compiled with ``numba.njit`` runs inside
the compiled loop (one call from Python a chunk), a plain Python function is called from
Python once a sample, and Ctrl-C stops the run between two chunks, keeping the samples
done. :func:`joint_pd` is the shipped example: a joint-space PD that holds a pose, with
the piezo actuators damping the vibrations by rate feedback.
"""

from __future__ import annotations

import functools
import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import types

from spacerobot.cache import Entry, PointerEntry, njit
from spacerobot.codes import STATUS_MESSAGES, Status
from spacerobot.control import pose as _pose
from spacerobot.control.law import LAW_SIGNATURE, as_law
from spacerobot.errors import ParameterError, SolverError, check_vector
from spacerobot.model.spatial import dynamics as _dyn
from spacerobot.simulation import spatial_faults as _faults
from spacerobot.simulation.limits import check_spatial_run
from spacerobot.simulation.result import Result, renamed, run_to_end

__all__ = [
    "SpatialResult",
    "SpatialSimulator",
    "simulate",
    "integrate_free",
    "joint_pd",
    "joint_pd_params",
    "sampled_loop_radius",
    "largest_stable_piezo",
    "LAW_SIGNATURE",
]

_VEC = types.float64[::1]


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
class SpatialResult(Result):
    """A closed-loop run of a spatial robot (``spacerobot.simulation.result.Result``: what a
    planar run's result has too).

    Attributes
    ----------
    t : ndarray (k + 1,)
        Sample times [s] (k samples done).
    x : ndarray (k + 1, nq + nv)
        The state ``[q; v]`` at each sample (``q`` and ``v`` are its parts).
    u : ndarray (k, nu)
        The inputs held over each sample (``inputs`` is the same).
    status : Status
        FINISHED, DIVERGED (a non-finite state or law output), SINGULAR (M not positive
        definite) or INTERRUPTED; the samples done so far are kept.
    message : str
    wall_time : float
        Wall time of the run [s] (``wall`` is deprecated).
    nq : int
        Length of q in the state.
    substeps : int
        RK4 steps per sample.
    names : dict
        The names of the coordinates, speeds, inputs and tips.
    robot : Robot
        The robot that ran (for ``tips``).
    logs : dict
        A Chapter 4 run's (``spacerobot.control.pose``) per-sample logs, (k, ...) each:
        ``e``, ``ed``, ``V`` (the pose error, its rate, the Liapunov functions), ``p_t``,
        ``Q_t`` (the target), ``riccati_iterations``, ``cold_start``, ``gain_error``.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    status: Status
    message: str
    wall_time: float
    nq: int
    substeps: int = 1
    names: dict = field(default_factory=dict)
    robot: object = field(default=None, repr=False, compare=False)
    logs: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def q(self):
        return self.x[:, : self.nq]

    @property
    def v(self):
        return self.x[:, self.nq :]

    @property
    def inputs(self):
        return self.u

    @functools.cached_property
    def tips(self):
        """The tip deflections (k + 1, f) [m], named by ``names["tips"]``."""
        return np.array([self.robot.tip_deflections(q) for q in self.q]).reshape(len(self.t), -1)

    @property
    def nu(self):
        """Deprecated: the speeds ``v``."""
        return renamed("nu", "v", self.v)

    @property
    def wall(self):
        """Deprecated: ``wall_time``."""
        return renamed("wall", "wall_time", self.wall_time)

    def save(self, folder, extra=None):
        """Write ``results.npz`` and ``summary.json`` into `folder`, each atomically."""
        from spacerobot.simulation.results import atomic_write, write_text

        folder = Path(folder)
        arrays = {"t": self.t, "q": self.q, "nu": self.v, "u": self.u, **self.logs}
        atomic_write(folder / "results.npz", lambda tmp: np.savez_compressed(tmp, **arrays))
        summary = {
            "status": self.status.name,
            "message": self.message,
            "samples": int(self.u.shape[0]),
            "t_end": float(self.t[-1]),
            "wall_s": round(self.wall_time, 3),
            **{k: list(v) for k, v in self.names.items()},
            **(extra or {}),
        }
        write_text(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
        return folder


@njit(cache=True)
def _plant_sample(x, u, h, substeps, A, W):
    """The plant over one sample under the held u: `substeps` RK4 steps of h. 0, 3 (M not
    positive definite) or 2 (a state not finite), `_loop`'s codes."""
    for _ in range(substeps):
        if not _dyn.rk4_step(x, u, h, A, W):
            return 3
    for a in range(x.shape[0]):
        if not np.isfinite(x[a]):
            return 2
    return 0


def _loop(x, law, params, dt, substeps, k0, k1, A, W, meas, u, states, inputs):
    """Samples k0..k1-1 in compiled code; returns (the next sample, status: 0 running, 1
    a law output not finite, 2 a state not finite, 3 M not positive definite). Compiled on
    first use with the law as a first-class function (`_loop_signature`), so one cached
    compilation serves every law and robot."""
    h = dt / substeps
    for k in range(k0, k1):
        meas[:] = x
        u[:] = 0.0
        law(k * dt, meas, params, u)
        for a in range(u.shape[0]):
            if not np.isfinite(u[a]):
                return k, 1
        inputs[k] = u
        code = _plant_sample(x, u, h, substeps, A, W)
        if code:
            return k, code
        states[k + 1] = x
    return k1, 0


def _pose_loop(x, c, w, A, W, command, dt, substeps, k0, k1, u, u_new, states, inputs, logs, b):
    """`_loop` with the spatial Chapter 4 controller (``control.pose``: it measures, sees
    the state through the sensors' noise and faults, `b`, and commands u_new, which reaches
    the plant as u through the input faults, ``spatial_faults``) in place of a law, and its
    logs; the codes of `_loop`, and 4 the tracking system singular, 5 the Riccati solver
    failed. `command` is ``pose.command`` through a function pointer (:data:`POSE_COMMAND`):
    the loop and the controller compile as two libraries, in two processes."""
    h = dt / substeps
    nq, nr = x.shape[0] - w.v.shape[0], w.tr.M_r.shape[0]
    e_log, ed_log, V_log, p_log, Q_log, it_log, cold_log, gain_log = logs
    for k in range(k0, k1):
        if not _pose.measure(c, w, A, W, x, u):
            return k, 4
        seen = _faults.seen_state(b, x, w.vdot, k, nq, nr)
        code = command(c, w, A, W, k * dt, seen, k == 0, u_new)
        if code != _pose.RUNNING:
            return k, 4 if code == _pose.SINGULAR else 5
        for a in range(u.shape[0]):
            if not np.isfinite(u_new[a]):
                return k, 1
        _faults.apply_faults(b, u_new, k, u)
        inputs[k] = u
        tr = w.tr
        for i in range(6):
            e_log[k, i] = tr.e[i]
            ed_log[k, i] = tr.ed[i]
            V_log[k, i] = tr.V[i]
        for i in range(3):
            p_log[k, i] = w.p_t[i]
        for i in range(4):
            Q_log[k, i] = w.Q_t[i]
        it_log[k] = w.iterations[0]
        cold_log[k] = w.cold_start[0]
        gain_log[k] = w.gain_error[0]
        code = _plant_sample(x, u, h, substeps, A, W)
        if code:
            return k, code
        states[k + 1] = x
    return k1, 0


#: The logs of a Chapter 4 run, in `_pose_loop`'s order: name, shape of a sample's row.
POSE_LOGS = (
    ("e", (6,)), ("ed", (6,)), ("V", (6,)), ("p_t", (3,)), ("Q_t", (4,)),
    ("riccati_iterations", ()), ("cold_start", ()), ("gain_error", ()),
)  # fmt: skip


@functools.cache
def _pose_types():
    """The Numba types of `_pose_loop`'s arguments but `command`, the same for every spatial
    robot's Chapter 4 run: read off a one-link flexible robot (nothing runs)."""
    import numba

    from spacerobot.model.robot import Robot
    from spacerobot.model.spatial.description import (
        Bending,
        SpatialBase,
        SpatialDescription,
        SpatialLink,
    )

    link = SpatialLink(True, 1.0, 1.0, bending_y=Bending(EI=1.0, modes=1))
    robot = Robot(description=SpatialDescription(SpatialBase(), (link,)))
    ctl = _pose.PoseController(robot, _pose.PoseSettings(prescribed=()))
    sim = SpatialSimulator(robot, ctl, 1e-3)
    args = (
        sim.x, ctl.constants, ctl.workspace, robot.model.arrays, robot.data, sim.dt,
        sim.substeps, 0, 1, sim.u, sim.u_new, sim.states, sim.inputs, sim.logs, sim.faults,
    )  # fmt: skip
    return tuple(numba.typeof(a) for a in args)


def command_signature():
    """``pose.command(c, w, A, W, t, x, first, u) -> status`` for every spatial robot."""
    _, c, w, A, W = _pose_types()[:5]
    return types.int64(c, w, A, W, types.float64, _VEC, types.boolean, _VEC)


def _pose_loop_signature():
    t = _pose_types()
    command = types.FunctionType(command_signature())
    return types.UniTuple(types.int64, 2)(*t[:5], command, *t[5:])


#: The spatial Chapter 4 controller, compiled on its own (the loop calls it through a pointer;
#: ``pose.control`` calls it directly).
POSE_COMMAND = PointerEntry(_pose.command.py_func, command_signature)
_pose_loop = Entry(_pose_loop, _pose_loop_signature)


def compile_pose_loop():
    """Compile `_pose_loop` (or load it from the cache) for the types every spatial robot's
    Chapter 4 run passes: one compilation for all (its controller: :func:`compile_pose_command`)."""
    return _pose_loop.dispatcher


def compile_pose_command():
    """Compile the spatial Chapter 4 controller, :data:`POSE_COMMAND` (or load it)."""
    return POSE_COMMAND.dispatcher


def smallest_description():
    """A spatial robot of one rigid link on the base: the compiled recursion and loop take
    the same types for every description, so compiling for it compiles for all."""
    from spacerobot.model.spatial.description import SpatialBase, SpatialDescription, SpatialLink

    return SpatialDescription(SpatialBase(), (SpatialLink(False, 1.0, 1.0, inertia=(1, 1, 1)),))


def _loop_signature():
    """The types of `_loop`'s arguments: those of every robot's Arrays and Workspace (the
    same for every description, so they are read off the smallest one)."""
    import numba

    from spacerobot.model.spatial.model import SpatialModel

    tiny = SpatialModel(smallest_description())
    A, W = numba.typeof(tiny.arrays), numba.typeof(_dyn.workspace(tiny))
    mat, i64 = types.float64[:, ::1], types.int64
    return types.UniTuple(i64, 2)(
        _VEC, LAW_SIGNATURE, _VEC, types.float64, i64, i64, i64, A, W, _VEC, _VEC, mat, mat
    )


_loop = Entry(_loop, _loop_signature)


def compile_loop():
    """Compile the spatial loop's entry (or load it from the cache): one compilation for
    every spatial robot and law (``simulation.warmup`` calls it ahead of a first run)."""
    return _loop.dispatcher


#: What stopped a spatial run, by the loop's code (spatial terms, not the planar loop's).
_STOPPED = {
    1: (Status.DIVERGED, "the law's output is not finite"),
    2: (Status.DIVERGED, "the state is not finite"),
    3: (Status.SINGULAR, "the mass matrix M(q) lost positive definiteness"),
    4: (Status.SINGULAR, "a mass matrix or the tracking system (Eq. 4.32) was singular"),
    5: (Status.RICCATI_FAILED, "the Riccati solver did not converge"),
}


class SpatialSimulator:
    """A configured closed-loop run of a spatial robot, advanced in chunks.

    The same API as the planar ``Simulator``: :meth:`advance`, :meth:`interrupt`,
    :meth:`result`, ``k``, ``n_samples``, ``status``, ``wall_time``; :func:`simulate` runs
    one to its end (``spacerobot.simulation.result.run_to_end``).

    Parameters
    ----------
    robot : Robot
        A spatial ``spacerobot.Robot``.
    law : Law or callable
        A ``spacerobot.control.law.Law`` writing u, or a function ``law(t, meas, params, u)``
        (module docstring); compiled or plain Python.
    duration : float
        [s], a whole number of samples.
    params : array_like, optional
        Handed to a bare function (a Law holds its own).
    q0, v0 : array_like, optional
        The initial state (default: the zero configuration at rest).
    dt : float
        The sample period [s] (1 ms by default, the planar loop's).
    substeps : int
        RK4 steps per sample.
    limits : RunLimits, optional
        What the run may need in memory and estimated time
        (``spacerobot.simulation.limits.check_spatial_run``).
    noise, faults : optional
        A spatial scenario's ``[noise]`` and ``[faults]`` sections
        (``spatial_scenario.SpatialNoise``, ``SpatialFaults``; ``spatial_faults``), for a
        Chapter 4 controller (a ``PoseController`` law) only.

    Raises
    ------
    ParameterError
        For a malformed option, or a run beyond the limits, before anything is allocated.
    """

    def __init__(
        self, robot, law, duration, params=None, q0=None, v0=None, dt=1e-3, substeps=1,
        limits=None, noise=None, faults=None,
    ):  # fmt: skip
        if not getattr(robot, "spatial", False):
            raise ParameterError(f"robot = {robot!r}: expected a spatial spacerobot.Robot")
        self.pose = law if isinstance(law, _pose.PoseController) else None
        self.law = law if self.pose is not None else as_law(law, params, spatial=True)
        if self.law is None:
            raise ParameterError("law = None: expected a Law or a function law(t, meas, params, u)")
        _check_number("duration", duration, "a positive number of seconds")
        _check_number("dt", dt, "a positive sample period [s]")
        if dt > duration:
            raise ParameterError(f"dt = {dt!r}: expected a sample period at most duration")
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError(f"substeps = {substeps!r}: expected an int >= 1")
        if self.pose is None and (noise is not None or faults is not None):
            raise ParameterError(
                "noise, faults: a law of one's own reads the state itself, expected them "
                "with a Chapter 4 controller (spacerobot.control.pose.PoseController) only"
            )
        check_spatial_run(robot.description, duration, dt, substeps, limits)
        q0 = robot.zero_configuration() if q0 is None else q0
        v0 = np.zeros(robot.nv) if v0 is None else v0
        self.robot, self.dt, self.substeps = robot, float(dt), substeps
        self.x = robot.state(q0, v0)
        self.n_samples = int(round(duration / dt))
        self.states = np.full((self.n_samples + 1, self.x.size), np.nan)
        self.states[0] = self.x
        self.inputs = np.full((self.n_samples, robot.nu), np.nan)
        self.meas = np.empty(self.x.size)
        self.u = np.zeros(robot.nu)
        if self.pose is not None:
            if self.pose.robot is not robot:
                raise ParameterError(f"law = {law!r}: built for another robot than {robot!r}")
            self.u_new = np.zeros(robot.nu)
            self.faults = _faults.workspace(robot, self.n_samples, self.dt, noise, faults)
            self.logs = tuple(np.full((self.n_samples, *shape), np.nan) for _, shape in POSE_LOGS)
        self.k = 0
        self.status = Status.RUNNING
        self.reason = ""
        self.wall_time = 0.0

    def advance(self, samples):
        """Run up to `samples` more samples; returns the status (RUNNING if not done)."""
        if self.status != Status.RUNNING:
            return self.status
        k1 = min(self.k + int(samples), self.n_samples)
        t = time.perf_counter()
        try:
            if self.pose is not None:
                self.k, code = _pose_loop(
                    self.x, self.pose.constants, self.pose.workspace, self.robot.model.arrays,
                    self.robot.data, POSE_COMMAND.dispatcher, self.dt, self.substeps, self.k,
                    k1, self.u, self.u_new, self.states, self.inputs, self.logs, self.faults,
                )  # fmt: skip
            elif self.law.compiled:
                self.k, code = _loop(
                    self.x, self.law.function, self.law.params, self.dt, self.substeps, self.k,
                    k1, self.robot.model.arrays, self.robot.data, self.meas, self.u,
                    self.states, self.inputs,
                )  # fmt: skip
            else:
                code = self._advance_python(k1)
        finally:
            self.wall_time += time.perf_counter() - t
        if code:
            self.status, self.reason = _STOPPED[code]
        elif self.k >= self.n_samples:
            self.status = Status.FINISHED
        return self.status

    def _advance_python(self, k1):
        """`_loop` with a law that is a plain Python function (the plant compiled); the
        samples done counted one by one, so that Ctrl-C within the chunk keeps them."""
        x, u, meas, law, params = self.x, self.u, self.meas, self.law.function, self.law.params
        A, W, h = self.robot.model.arrays, self.robot.data, self.dt / self.substeps
        for k in range(self.k, k1):
            meas[:] = x
            u[:] = 0.0
            law(k * self.dt, meas, params, u)
            if not np.all(np.isfinite(u)):
                return 1
            self.inputs[k] = u
            code = _plant_sample(x, u, h, self.substeps, A, W)
            if code:
                return code
            self.states[k + 1] = x
            self.k = k + 1
        return 0

    def interrupt(self):
        """Mark a run still going as interrupted (Ctrl-C); the samples done are kept."""
        if self.status == Status.RUNNING:
            self.status = Status.INTERRUPTED

    def message(self):
        t = self.k * self.dt
        if self.status == Status.FINISHED:
            return f"{STATUS_MESSAGES[Status.FINISHED]} (t = {t:.6g} s)"
        if self.status == Status.INTERRUPTED:
            return f"{STATUS_MESSAGES[Status.INTERRUPTED]} at t = {t:.6g} s"
        if self.status == Status.RUNNING:
            return f"running (t = {t:.6g} s)"
        return f"{self.reason} at t = {t:.6g} s"

    def result(self):
        """The result so far: the samples done (k) and the k + 1 states they reached."""
        k, d = self.k, self.robot.description
        names = {
            "coordinates": d.coordinate_names(),
            "speeds": d.speed_names(),
            "inputs": d.input_names(),
            "tips": d.tip_names(),
        }
        return SpatialResult(
            t=self.dt * np.arange(k + 1), x=self.states[: k + 1].copy(),
            u=self.inputs[:k].copy(), status=self.status, message=self.message(),
            wall_time=self.wall_time, nq=self.robot.nq, substeps=self.substeps, names=names,
            robot=self.robot, logs=self._logs(k),
        )  # fmt: skip

    def _logs(self, k):
        if self.pose is None:
            return {}
        return {name: log[:k].copy() for (name, _), log in zip(POSE_LOGS, self.logs, strict=True)}


def _check_number(name, value, expected):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} = {value!r}: expected {expected}")
    if not (value > 0 and math.isfinite(value)):
        raise ParameterError(f"{name} = {value!r}: expected {expected}")


def simulate(
    robot, law, duration, params=None, q0=None, nu0=None, dt=1e-3, substeps=1, *,
    v0=None, chunk=None, progress=None, limits=None, noise=None, faults=None,
):  # fmt: skip
    """Run the closed loop of a spatial `robot` (a `spacerobot.Robot`) with `law` for `duration` s.

    Parameters
    ----------
    robot, law, duration, params, q0, dt, substeps, limits, noise, faults
        As :class:`SpatialSimulator`.
    v0 : array_like, optional
        The initial speeds (``nu0`` is its deprecated name).
    chunk : int, optional
        Samples per compiled call (default: about 0.1 s of work, ``1000 // substeps``);
        Ctrl-C stops the run between two.
    progress : callable(done_samples, total_samples), optional

    Returns
    -------
    SpatialResult
        Whatever happens, with the samples done; never raises for a run that fails.
    """
    if nu0 is not None:
        if v0 is not None:
            raise ParameterError("nu0 and v0 both given: expected v0 only (nu0 is its old name)")
        warnings.warn("nu0 is deprecated: use v0", FutureWarning, stacklevel=2)
        v0 = nu0
    sim = SpatialSimulator(
        robot, law, duration, params, q0, v0, dt, substeps, limits, noise, faults
    )
    if chunk is None:
        chunk = max(1, 1000 // substeps)
    return run_to_end(sim, chunk, progress)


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


def joint_pd_params(robot, ref, bandwidth=0.5, damping=1.0, piezo=0.0, q=None, dt=1e-3):
    """`joint_pd`'s params: per joint ``kp = I w^2`` and ``kd = 2 zeta I w`` with I the
    joint's inertia with the base free (the diagonal of the joints' block of M less the
    base's share, ``M_jj - M_jb M_bb^-1 M_bj``) at q (the reference pose by default),
    w = `bandwidth` [rad/s] and zeta = `damping`; `piezo` is the rate-feedback gain c
    [N m s].

    Raises
    ------
    ParameterError
        If the gains do not respect the sample period `dt`: the loop sampled at `dt`,
        linearised at rest at q (:func:`sampled_loop_radius`), grows; the message names the
        largest stable piezo gain (:func:`largest_stable_piezo`).
    """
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
    params = np.concatenate([[L, nq], kp, kd, ref, [piezo, Bt.shape[0], Bt.shape[1]], Bt.ravel()])
    radius = sampled_loop_radius(robot, params, dt, q)
    if radius > 1.0 + STABLE:
        if sampled_loop_radius(robot, _with_piezo(params, 0.0), dt, q) > 1.0 + STABLE:
            raise ParameterError(
                f"bandwidth = {bandwidth!r}, damping = {damping!r}: the joints' PD sampled at "
                f"dt = {dt!r} s grows by {radius:.6g} a sample (linearised at rest at the "
                "pose, the base free): expected a lower bandwidth"
            )
        c_max = largest_stable_piezo(robot, params, dt, q)
        raise ParameterError(
            f"piezo = {piezo!r}: the loop sampled at dt = {dt!r} s grows by {radius:.6g} a "
            f"sample (linearised at rest at the pose, the base free): expected piezo <= "
            f"{c_max:.4g} N m s at this period"
        )
    return params


#: Spectral radius per sample above which a sampled loop counts as growing (1 + this): the
#: piezo-free loop has undamped modes at radius 1 to rounding.
STABLE = 1e-9


def _with_piezo(params, c):
    out = params.copy()
    out[2 + 3 * int(params[0])] = c
    return out


def sampled_loop_radius(robot, params, dt=1e-3, q=None):
    """Spectral radius per sample of `joint_pd`'s loop, sampled at `dt` with a zero-order
    hold, linearised at rest at q (the pose `params` holds by default).

    At rest the velocity terms vanish to first order, so ``M vdot = -K dq + G u``. The base,
    free and unforced, is eliminated with the momentum: the joints and elastic coordinates r
    move with ``(M_rr - M_rb M_bb^-1 M_br) rdd = -K_r r + G_r u``, u = -F [r; rd] the PD on
    the joints and the piezo rate feedback; the hold gives ``Phi, Gamma = expm([[A, B], [0,
    0]] dt)`` and the radius is that of ``Phi - Gamma F``. Above 1 + `STABLE` the sampled
    loop grows, whatever the continuous loop does.
    """
    import scipy.linalg

    L = int(params[0])
    kp, kd, ref = params[2 : 2 + L], params[2 + L : 2 + 2 * L], params[2 + 2 * L : 2 + 3 * L]
    c, n_p, ne = params[2 + 3 * L], int(params[3 + 3 * L]), int(params[4 + 3 * L])
    B = params[5 + 3 * L : 5 + 3 * L + n_p * ne].reshape(n_p, ne)
    if q is None:
        q = robot.zero_configuration()
        q[7 : 7 + L] = ref
    M = robot.mass_matrix(q)
    Mbb, Mbr, Mrr = M[:6, :6], M[:6, 6:], M[6:, 6:]
    Mr = Mrr - Mbr.T @ np.linalg.solve(Mbb, Mbr)
    r = Mr.shape[0]
    K = np.zeros((r, r))
    K[L:, L:] = robot.model.arrays.K
    G = robot.model.G[6:, 6:]
    m = G.shape[1]
    F = np.zeros((m, 2 * r))
    F[np.arange(L), np.arange(L)] = kp
    F[np.arange(L), r + np.arange(L)] = kd
    F[L : L + n_p, r + L :] = c * B
    Z = np.zeros((2 * r + m, 2 * r + m))
    Z[:r, r : 2 * r] = np.eye(r) * dt
    Z[r : 2 * r, :r] = -np.linalg.solve(Mr, K) * dt
    Z[r : 2 * r, 2 * r :] = np.linalg.solve(Mr, G) * dt
    hold = scipy.linalg.expm(Z)
    Phi, Gamma = hold[: 2 * r, : 2 * r], hold[: 2 * r, 2 * r :]
    return float(np.abs(np.linalg.eigvals(Phi - Gamma @ F)).max())


def largest_stable_piezo(robot, params, dt=1e-3, q=None, rtol=1e-3):
    """The largest piezo gain c <= params' own whose sampled loop does not grow
    (:func:`sampled_loop_radius`), by bisection to `rtol` (the stable gains start at 0)."""
    lo, hi = 0.0, float(params[2 + 3 * int(params[0])])
    if sampled_loop_radius(robot, _with_piezo(params, hi), dt, q) <= 1.0 + STABLE:
        return hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        stable = sampled_loop_radius(robot, _with_piezo(params, mid), dt, q) <= 1.0 + STABLE
        lo, hi = (mid, hi) if stable else (lo, mid)
    return lo
