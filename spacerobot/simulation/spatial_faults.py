"""Sensor noise and faults of a spatial Chapter 4 run: ``[noise]`` and ``[faults]`` as a
planar run has them (``spacerobot.simulation.scenario.Noise``, ``Faults``), on a spatial
robot (docs/spatial_control.md §6).

The controller is never changed: what it sees and what reaches the plant are.

What it sees (:func:`seen_state`) is the plant's state with offsets added, laid out in the
tangent space of the state, ``[q_r (n_r); eta (n_e); v (n_v); etadd (n_e)]``: the base's
position [m], a rotation of the base [rad] (in base axes, composed with its quaternion,
``Q exp(phi / 2)``, so that the quaternion it sees stays a unit one), the joint angles
[rad], the elastic coordinates [m], every speed, and the measured elastic accelerations
(``spacerobot.control.pose.measure``: taken from the plant's true state, as an
accelerometer would). The noise is drawn before the run, a row a sample, and held for the
sample; the offsets are constant. While the sensors are stuck the controller sees the last
state and accelerations it saw before.

What reaches the plant (:func:`apply_faults`) is the controller's input u (the real forces
themselves on a spatial robot: base force and torque, joint torques, piezo moments) after
an overrun's delay or lost sample, the saturation of each channel, and a failed channel.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.model.linalg import zeros

__all__ = ["SpatialFaultWorkspace", "workspace", "seen_state", "apply_faults"]

#: Entries of ``SpatialFaultWorkspace.flags``.
NOISE, BIAS, STUCK_START, STUCK_SAMPLES, INPUT, DELAY, SKIP, FAILED, FAILURE_SAMPLE, HOLD = range(
    10
)


class SpatialFaultWorkspace(NamedTuple):
    """What the noise and faults of a spatial run need (:func:`buffers`)."""

    flags: np.ndarray  # int64 (10,), by the names above; FAILED is -1 for none
    noise: np.ndarray  # (samples + 1, 2 nv + ne) a row a sample, (1, ...) of zeros if none
    bias: np.ndarray  # (2 nv + ne,) the sensor offsets, laid out as the noise
    limits: np.ndarray  # (nu,) of each input, inf where none
    queue: np.ndarray  # (delay + 1, nu) inputs computed, not yet applied
    F: np.ndarray  # (nu,) the input on its way to the plant
    held: np.ndarray  # (1,) the failed channel's last value
    seen: np.ndarray  # (nq + nv,) the state the controller sees
    last_x: np.ndarray  # (nq + nv,) the last state seen (stuck sensors)
    last_acc: np.ndarray  # (ne,) the last elastic accelerations seen


def workspace(robot, n_samples, period, noise=None, faults=None):
    """The SpatialFaultWorkspace of a run of `n_samples` samples of `period` on a spatial
    `robot`: `noise` and `faults` are a spatial scenario's sections
    (``spatial_scenario.SpatialNoise``, ``SpatialFaults``), None for none."""
    nq, nv, nu = robot.nq, robot.nv, robot.nu
    ne = nv - robot.n_rigid
    width = 2 * nv + ne
    flags = np.zeros(10, dtype=np.int64)
    flags[FAILED] = -1
    delay = 0
    bias, limits = zeros(width), np.full(nu, np.inf)
    drawn = zeros(1, width)
    if noise is not None and noise.active:
        flags[NOISE] = 1
        drawn = np.ascontiguousarray(noise.draw(robot.description, n_samples + 1))
    if faults is not None:
        d = robot.description
        bias[:] = faults.bias_vector(d)
        limits[:] = faults.limit_vector(d)
        n = faults.in_samples(d, period)  # as the planar loop reads them
        delay = n["delay"]
        for flag, key in (
            (INPUT, "faults"), (BIAS, "bias"), (STUCK_START, "stuck_start"),
            (STUCK_SAMPLES, "stuck_samples"), (DELAY, "delay"), (SKIP, "skip_every"),
            (FAILED, "failed_channel"), (FAILURE_SAMPLE, "failure_sample"),
            (HOLD, "failure_hold"),
        ):  # fmt: skip
            flags[flag] = int(n[key])
    return SpatialFaultWorkspace(
        flags=flags, noise=drawn, bias=bias, limits=limits, queue=zeros(delay + 1, nu),
        F=zeros(nu), held=zeros(1), seen=zeros(nq + nv), last_x=zeros(nq + nv),
        last_acc=zeros(ne),
    )  # fmt: skip


@njit(cache=True)
def _add(s, vdot, d, nq, nr):
    """Add the offsets d (the tangent layout, module docstring) to the state s and to the
    elastic accelerations in vdot."""
    nv = s.shape[0] - nq
    L, ne = nr - 6, nv - nr
    for i in range(3):
        s[i] += d[i]
    # the base turned by phi = d[3:6] in base axes: Q exp(phi / 2), renormalised
    phi = math.sqrt(d[3] * d[3] + d[4] * d[4] + d[5] * d[5])
    if phi > 0.0:
        c, k = math.cos(0.5 * phi), math.sin(0.5 * phi) / phi
        a0, a1, a2, a3 = s[3], s[4], s[5], s[6]
        b1, b2, b3 = k * d[3], k * d[4], k * d[5]
        q0 = a0 * c - a1 * b1 - a2 * b2 - a3 * b3
        q1 = a0 * b1 + a1 * c + a2 * b3 - a3 * b2
        q2 = a0 * b2 - a1 * b3 + a2 * c + a3 * b1
        q3 = a0 * b3 + a1 * b2 - a2 * b1 + a3 * c
        n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        s[3], s[4], s[5], s[6] = q0 / n, q1 / n, q2 / n, q3 / n
    for i in range(L):
        s[7 + i] += d[6 + i]
    for j in range(ne):
        s[7 + L + j] += d[nr + j]
    for a in range(nv):
        s[nq + a] += d[nv + a]
    for j in range(ne):
        vdot[nr + j] += d[2 * nv + j]


@njit(cache=True)
def seen_state(b, x, vdot, k, nq, nr):
    """The state the controller sees at sample k: x itself, or x with that sample's noise
    and the offsets added (and the elastic accelerations measured in vdot with theirs), or,
    while the sensors are stuck, the last state and accelerations seen before."""
    fl = b.flags
    if fl[NOISE] == 0 and fl[BIAS] == 0 and fl[STUCK_SAMPLES] == 0:
        return x
    ne = b.last_acc.shape[0]
    s = b.seen
    if fl[STUCK_START] <= k < fl[STUCK_START] + fl[STUCK_SAMPLES] and k > 0:
        s[:] = b.last_x
        for j in range(ne):
            vdot[nr + j] = b.last_acc[j]
        return s
    s[:] = x
    if fl[NOISE] == 1:
        _add(s, vdot, b.noise[k], nq, nr)
    if fl[BIAS] == 1:
        _add(s, vdot, b.bias, nq, nr)
    b.last_x[:] = s
    for j in range(ne):
        b.last_acc[j] = vdot[nr + j]
    return s


@njit(cache=True)
def apply_faults(b, command, k, u):
    """u, the input the plant holds over sample k (the last one on entry), from the
    controller's `command`: delayed, lost, saturated and failed as ``[faults]`` says."""
    fl = b.flags
    n = u.shape[0]
    if fl[INPUT] == 0:
        for i in range(n):
            u[i] = command[i]
        return
    F = b.F
    for i in range(n):
        F[i] = command[i]
    delay = fl[DELAY]
    if delay > 0:
        slot = k % (delay + 1)
        for i in range(n):
            b.queue[slot, i] = F[i]
        src = (k - delay) % (delay + 1)
        for i in range(n):
            F[i] = b.queue[src, i] if k >= delay else 0.0
    if fl[SKIP] > 0 and k > 0 and k % fl[SKIP] == 0:
        for i in range(n):
            F[i] = u[i]  # this sample's new input is lost: the previous one stays
    for i in range(n):
        F[i] = min(max(F[i], -b.limits[i]), b.limits[i])
    c = fl[FAILED]
    if c >= 0:
        if k >= fl[FAILURE_SAMPLE]:
            F[c] = b.held[0] if fl[HOLD] == 1 else 0.0
        else:
            b.held[0] = F[c]
    for i in range(n):
        u[i] = F[i]
