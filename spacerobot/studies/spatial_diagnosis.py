"""The sampled-data loop of a spatial Chapter 4 run, linearised: the spatial form of
``spacerobot.studies.diagnosis.loop_spectrum`` (docs/spatial_control.md §9).

A spatial run (``spacerobot.simulation.spatial_scenario``) closes the loop of the spatial
scheme (``spacerobot.control.pose``: measure under the held input, then command) and the
plant over one period T, sample by sample, in compiled code. :func:`spatial_loop_spectrum`
linearises the map of one sample,

    z_k = [dq; v; u_held] -> z_k+1,

with ``dq`` (nv) the tangent of the configuration: the base's position, a rotation phi of
the base in base axes (the quaternion turned as ``Q exp(phi / 2)``, as the sensor offsets
of ``spatial_faults`` are laid out), the joint angles and the elastic coordinates; ``v``
(nv) the speeds; ``u_held`` (nu) the input the plant held over the sample before, which
the controller measures the accelerations under (Eq. 4.30's tip accelerations; with the
naive vibration control the rigid ones too, Eq. 4.43), so that it is part of the loop's
state. The next ``dq`` is taken about the nominal next configuration (the rotation as
``Q_k+1^-1 Q``). The map is the compiled loop itself (``SpatialSimulator.advance`` by one
sample) from every buffer it carries restored, so its derivative is that of the run, by
central differences with a step relative to each entry (``diagnosis.FD_STEP``; the held
input's relative to its largest entry, :func:`steps`), with:

- the signs of Eq. (4.30) held at the values the nominal sample set
  (``PoseWorkspace.hold_signs``): they switch, and a derivative across a switch means
  nothing;
- every Riccati solve converged to ``riccati_tol`` (the warm start's Newton steps
  otherwise stop at ``newton_tol``, which would show in the differences) and no sensor
  noise (the planar diagnosis's choices); the offsets, stuck sensors and input faults of
  ``[faults]`` act as in the run. What else they carry from sample to sample (an overrun's
  queue of inputs, the last state stuck sensors saw) is held, not a coordinate of z;
- the decay rates alpha of Eq. (4.3), which the first sample sets from its own errors, held:
  the compiled loop sets them at sample 0 whatever the state, so t = 0 is diagnosed at
  sample 1 (t = T), the first sample whose map holds them.

The run up to a sample is the scenario's own (noise included; the noise is drawn before
the run, a row a sample, so a shorter run draws the same rows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from spacerobot.codes import Status
from spacerobot.errors import ParameterError
from spacerobot.simulation.spatial import SpatialSimulator
from spacerobot.simulation.spatial_faults import NOISE
from spacerobot.simulation.spatial_scenario import SpatialScenario
from spacerobot.studies.diagnosis import (
    FD_STEP,
    LoopSpectrum,
    advance_to,
    diagnosed,
    jacobian_spectrum,
    spectra_at,
)

__all__ = [
    "SpatialLoopSpectrum",
    "SpatialProbe",
    "spatial_loop_spectrum",
    "state_names",
    "sample_of",
    "steps",
    "retract",
    "tangent",
]


@dataclass
class SpatialLoopSpectrum(LoopSpectrum):
    """The linearised sampled-data loop of a spatial run at one sample.

    The fields of :class:`~spacerobot.studies.diagnosis.LoopSpectrum` with the same
    meanings, on the spatial loop's state ``z = [dq; v; u_held]`` (module docstring):
    ``eigenvalues`` (2 nv + nu, by decreasing modulus), ``radius`` and ``growth_rate``,
    ``design_eigenvalues`` and ``design_radius`` (``eig(Ad - Bd Kd)`` on the design
    coordinates, empty with ``vibration.law = "none"``), ``vector`` (the leading
    eigenvector's ``[dq; v]``, unit norm), ``rigid_share`` and ``elastic_share`` (of its
    ``dq``: the base's six and the joints, against the elastic coordinates),
    ``elastic_eigenvalue``, ``fd_change`` (the radius from steps h and 2h), ``status``,
    ``message``, ``t`` and ``sample``. The planar-only fields, ``null_alignment``,
    ``null_alignment_arms``, ``E_condition`` and ``elastic_null_alignment`` (the arms'
    mass matrices E_i of Eq. 2.11), stay NaN.

    Attributes
    ----------
    jacobian : (2 nv + nu, 2 nv + nu) ndarray
        The map's Jacobian (step h), its rows and columns named by ``coordinates``.
    coordinates : tuple of str
        The entries of z (:func:`state_names`).
    """

    jacobian: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    coordinates: tuple = ()

    def to_dict(self, eigenvalues=8):
        """LoopSpectrum's numbers for JSON, and the size of z."""
        return {**super().to_dict(eigenvalues), "state_size": len(self.coordinates)}


def state_names(robot):
    """The names of z's entries: dq (``x0``, ``y0``, ``z0``, ``phi_x``, ``phi_y``,
    ``phi_z``, then the joints and elastic coordinates), the speeds and the inputs held."""
    q = robot.coordinate_names()
    tangent_names = ("x0", "y0", "z0", "phi_x", "phi_y", "phi_z", *q[7:])
    return (*tangent_names, *robot.speed_names(), *(f"{u}_held" for u in robot.input_names()))


def _product(a, b):
    """The quaternion product a b ([w, x, y, z])."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ]
    )


def retract(q, dq):
    """The configuration dq away from q (nq and nv entries): positions, joints and elastic
    coordinates added, the base's quaternion turned by phi = dq[3:6] in base axes,
    ``Q exp(phi / 2)``."""
    out = np.array(q, dtype=float)
    out[:3] += dq[:3]
    out[7:] += dq[6:]
    phi = np.asarray(dq[3:6], dtype=float)
    angle = float(np.linalg.norm(phi))
    if angle > 0.0:
        turn = np.r_[math.cos(0.5 * angle), math.sin(0.5 * angle) / angle * phi]
        Q = _product(q[3:7], turn)
        out[3:7] = Q / np.linalg.norm(Q)
    return out


def tangent(q_ref, q):
    """dq with ``retract(q_ref, dq) = q``: the differences, and the base's rotation vector
    ``2 log(Q_ref^-1 Q)`` in base axes."""
    dq = np.empty(q.shape[0] - 1)
    dq[:3] = q[:3] - q_ref[:3]
    dq[6:] = q[7:] - q_ref[7:]
    Q_ref = np.asarray(q_ref[3:7], dtype=float)
    r = _product(Q_ref * np.array([1.0, -1.0, -1.0, -1.0]), q[3:7])
    if r[0] < 0.0:
        r = -r
    s = float(np.linalg.norm(r[1:]))
    dq[3:6] = (2.0 * math.atan2(s, r[0]) / s) * r[1:] if s > 0.0 else 0.0
    return dq


def _arrays(tup):
    """Every array of a NamedTuple of arrays and nested NamedTuples."""
    for value in tup:
        if isinstance(value, np.ndarray):
            yield value
        elif isinstance(value, tuple):
            yield from _arrays(value)


class SpatialProbe:
    """A spatial scenario's run, advanced to a sample and evaluated there.

    The run is the one ``spatial_scenario.run`` makes (``SpatialScenario.setup``, then a
    ``SpatialSimulator`` with the scenario's period, substeps, noise and faults), for
    `samples` samples. :meth:`reach` advances it; :meth:`save` and :meth:`restore` take and
    put back, in place (the compiled loop holds the same arrays), everything the loop carries
    from one sample to the next: the state, the inputs held and commanded, every buffer of
    the controller's workspace, of the fault buffers and of the robot's recursion, and the
    simulator's sample and status.

    Parameters
    ----------
    scenario : SpatialScenario
    samples : int
        Samples of the run (at least the last one to evaluate plus one).
    """

    def __init__(self, scenario: SpatialScenario, samples: int):
        if not isinstance(scenario, SpatialScenario):
            raise ParameterError(
                f"scenario = {scenario!r}: expected a SpatialScenario "
                "(spacerobot.simulation.spatial_scenario.load_spatial_scenario)"
            )
        robot, controller, q0, v0 = scenario.setup()
        s = scenario.simulation
        self.scenario, self.robot, self.controller = scenario, robot, controller
        self.T = s.period
        self.sim = SpatialSimulator(
            robot, controller, samples * s.period, q0=q0, v0=v0, dt=s.period,
            substeps=s.substeps, noise=scenario.noise, faults=scenario.faults,
        )  # fmt: skip
        self.run_constants = controller.constants
        self.converged = controller.constants._replace(newton_tol=controller.constants.riccati_tol)
        sim = self.sim
        self._carried = [
            sim.x, sim.u, sim.u_new,
            *_arrays(controller.workspace), *_arrays(sim.faults), *_arrays(robot.data),
        ]  # fmt: skip
        self.nq, self.nv, self.nu = robot.nq, robot.nv, robot.nu

    def reach(self, k):
        """Advance the run to sample k; None, or the run's message if it stopped before."""
        return advance_to(self.sim, k)

    def save(self):
        """A copy of everything the loop carries, with the sample and status."""
        sim = self.sim
        return [a.copy() for a in self._carried], (sim.k, sim.status, sim.reason)

    def restore(self, saved):
        """Put back what :meth:`save` took, in place."""
        arrays, (k, status, reason) = saved
        for a, value in zip(self._carried, arrays, strict=True):
            a[...] = value
        sim = self.sim
        sim.k, sim.status, sim.reason = k, status, reason
        self.controller.constants = self.run_constants

    def sample(self, x, u_held, hold_signs):
        """One sample of the loop from the state x and the held input, as the diagnosis
        evaluates it (module docstring): Riccati solves converged, no noise, the signs of
        Eq. (4.30) computed (`hold_signs` 0) or kept (1). Returns ((x, u), None), the state
        and the input held after the sample, or (None, the reason) if it failed. The
        buffers are left as the sample left them."""
        sim, w = self.sim, self.controller.workspace
        k = sim.k
        sim.x[:] = x
        sim.u[:] = u_held
        w.hold_signs[0] = hold_signs
        sim.faults.flags[NOISE] = 0
        self.controller.constants = self.converged
        try:
            status = sim.advance(1)
        finally:
            self.controller.constants = self.run_constants
            w.hold_signs[0] = 0
        if sim.k != k + 1 or status not in (Status.RUNNING, Status.FINISHED):
            return None, sim.message()
        return (sim.x.copy(), sim.u.copy()), None


class _Failed(Exception):
    """A sample of the linearisation failed (its message)."""


def _fd_jacobian(f, scale, step):
    """Central differences of f at 0 with steps step * scale_j."""
    cols = []
    for j in range(scale.shape[0]):
        h = step * scale[j]
        e = np.zeros(scale.shape[0])
        e[j] = h
        cols.append((f(e) - f(-e)) / (2.0 * h))
    return np.column_stack(cols)


def steps(x, u_held, nq):
    """The scales of the finite-difference steps of z's entries (``FD_STEP`` times them):
    ``1 + |entry|`` for the configuration's (0 for the base's rotation) and the speeds; for
    the held input ``1 + max |u_held|`` every entry, since the inputs at zero (out of the
    plane of a planar motion) would step by 1e-6 N against 1e6 N in the others, below the
    rounding of the controller's own Riccati solves and central differences (1e-11 of u)."""
    own = np.abs(np.r_[x[:3], np.zeros(3), x[7:nq], x[nq:]])
    return np.r_[1.0 + own, np.full(u_held.shape[0], 1.0 + np.abs(u_held).max(initial=0.0))]


def _shares(v, nv, nr):
    """(unit v, rigid share, elastic share) of an eigenvector's [dq; v] part."""
    v = v / (np.linalg.norm(v) or 1.0)
    pos = v[:nv]
    npos = np.linalg.norm(pos) or 1.0
    return v, float(np.linalg.norm(pos[:nr]) / npos), float(np.linalg.norm(pos[nr:]) / npos)


def _spectrum_at(probe, k):
    """The SpatialLoopSpectrum of sample k (the run at k; its buffers are left changed)."""
    nq, nv = probe.nq, probe.nv
    t = k * probe.T
    saved = probe.save()
    x0, u0 = probe.sim.x.copy(), probe.sim.u.copy()
    w = probe.controller.workspace
    nominal, failure = probe.sample(x0, u0, hold_signs=0)
    if nominal is None:
        return None, f"the sample map failed at t = {t:.4f} s: {failure}"
    x1, u1 = nominal
    signs = w.sgn.copy()
    design = (
        np.linalg.eigvals(w.Ad - w.Bd @ w.Kd)
        if probe.scenario.vibration.law != "none"
        else np.zeros(0, complex)
    )

    def f(z):
        probe.restore(saved)
        w.sgn[:] = signs
        x = np.r_[retract(x0[:nq], z[:nv]), x0[nq:] + z[nv : 2 * nv]]
        out, why = probe.sample(x, u0 + z[2 * nv :], hold_signs=1)
        if out is None:
            raise _Failed(f"the sample map failed near t = {t:.4f} s while linearising: {why}")
        x, u = out
        return np.r_[tangent(x1[:nq], x[:nq]), x[nq:] - x1[nq:], u - u1]

    scale = steps(x0, u0, nq)
    try:
        J1 = _fd_jacobian(f, scale, FD_STEP)
        J2 = _fd_jacobian(f, scale, 2 * FD_STEP)
    except _Failed as exc:
        return None, str(exc)
    vals, vecs, radius, fd_change = jacobian_spectrum(J1, J2)
    nr = probe.robot.n_rigid
    parts = [_shares(vecs[: 2 * nv, i], nv, nr) for i in range(vals.shape[0])]
    elastic = [i for i, p in enumerate(parts) if p[2] > p[1]]
    e = elastic[0] if elastic else None
    return SpatialLoopSpectrum(
        **diagnosed(t, k, probe.T, vals, radius, fd_change, design, parts, e),
        jacobian=J1,
        coordinates=state_names(probe.robot),
    ), None


def sample_of(scenario: SpatialScenario, t):
    """The sample a time is diagnosed at: t / T rounded, and 1 for 0 (module docstring).

    Raises
    ------
    ParameterError
        For a time that is negative, not finite, or beyond the scenario's duration.
    """
    s = scenario.simulation
    if not (isinstance(t, (int, float)) and math.isfinite(t) and t >= 0.0):
        raise ParameterError(f"t = {t!r}: expected a time >= 0 [s]")
    k = int(round(t / s.period))
    if k > int(round(s.duration / s.period)):
        raise ParameterError(
            f"t = {t!r}: expected a time within the scenario's duration {s.duration:g} s"
        )
    return max(k, 1)


def spatial_loop_spectrum(scenario: SpatialScenario, times=(0.0,)):
    """The linearised sampled-data loop of a spatial scenario at each of `times`.

    Parameters
    ----------
    scenario : SpatialScenario
        Not changed: the run is built from it (module docstring).
    times : sequence of float
        Times [s] within the scenario's duration; each is rounded to a sample, 0 to sample 1
        (module docstring). A time equal to the duration is the sample the run would take
        next.

    Returns
    -------
    list of SpatialLoopSpectrum
        One per time, in increasing order. Where the run stopped before a time, or a sample
        of the linearisation failed, that entry has status 1 and says why.

    Raises
    ------
    ParameterError
        For a time outside the duration (:func:`sample_of`), or not a spatial scenario.

    Examples
    --------
    >>> from spacerobot.simulation.spatial_scenario import load_spatial_scenario
    >>> sc = load_spatial_scenario("dock-seven-joint-booms")
    >>> [s.radius for s in spatial_loop_spectrum(sc, [0.0])]     # doctest: +SKIP
    """
    if not isinstance(scenario, SpatialScenario):
        raise ParameterError(
            f"scenario = {scenario!r}: expected a SpatialScenario "
            "(spacerobot.simulation.spatial_scenario.load_spatial_scenario)"
        )
    asked = sorted(float(t) for t in times)
    samples = [sample_of(scenario, t) for t in asked]
    probe = SpatialProbe(scenario, max(samples, default=1) + 1)
    return spectra_at(probe, asked, samples, lambda k: _spectrum_at(probe, k), SpatialLoopSpectrum)
