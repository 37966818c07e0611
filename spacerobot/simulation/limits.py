"""What a run will need, checked before it starts: memory, time, and finite derived quantities.

A scenario can be well formed and still impossible: a duration whose logs need
more memory than the machine has, a substep count that would run for years, a
target whose motion overflows, an initial state whose energy does. :func:`check_run`
refuses each with a :class:`~spacerobot.errors.ParameterError` that names the key,
its value and the limit or the estimate, before anything is allocated.

The limits (:class:`RunLimits`) are half the machine's memory and 24 hours of
estimated run time by default; ``python -m spacerobot.sim --max-memory GB
--max-hours H`` or ``Simulator(..., limits=RunLimits(...))`` raise them.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from spacerobot.errors import ParameterError

__all__ = [
    "RunLimits",
    "estimate",
    "check_budget",
    "check_size",
    "check_run",
    "spatial_estimate",
    "check_spatial_run",
    "physical_memory",
    "size_text",
    "duration_text",
]

#: Bytes of the logs per sample and coordinate (6 (n,) arrays of float64), per sample
#: (five (3,) arrays and five scalars), and of the noise per sample and state entry.
_PER_COORDINATE, _PER_SAMPLE = 6 * 8, (5 * 3 + 5) * 8

#: Cost model of one sample [us]: c_plant n^2 per RK4 substep, c_control (4N)^2 for the
#: controller (hold, Riccati, gain). Fitted to make bench at N = 5 (8 and 500 us); an
#: estimate, meant to tell an hour from a year.
_C_PLANT, _C_CONTROL = 0.03, 1.25

#: The finest RK4 step, as the angle it spans of the fastest motion [rad]: RK4's error per
#: step goes as (w h)^5, so that from here on (1e-30) a finer step adds only rounding.
FINEST_STEP_ANGLE = 1e-6


def physical_memory():
    """The machine's memory in bytes (8 GiB if it cannot be read)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


@dataclass(frozen=True)
class RunLimits:
    """What a run may need: ``memory_bytes`` for its logs, ``run_time_s`` of estimated time.

    None for a field means its default: half the machine's memory, 24 hours.
    """

    memory_bytes: float | None = None
    run_time_s: float | None = None

    @property
    def memory(self):
        return physical_memory() / 2 if self.memory_bytes is None else float(self.memory_bytes)

    @property
    def run_time(self):
        return 24 * 3600.0 if self.run_time_s is None else float(self.run_time_s)


def estimate(scenario):
    """(bytes of the logs and noise, seconds of run time) a scenario will need, estimated."""
    sim, d = scenario.simulation, scenario.robot
    m, f = sum(d.modes()), len(d.modes())
    n = len(d.rigid_names()) + m  # 6 + 2N for the dissertation's robot
    rows = sim.duration / sim.period + 1.0
    memory = rows * (n * _PER_COORDINATE + _PER_SAMPLE)
    if scenario.noise.active:
        memory += rows * (2 * n + f) * 8
    per_sample = sim.substeps * _C_PLANT * n * n + _C_CONTROL * (2 * m) ** 2
    if sim.continuous:  # the controller at every stage (its gain once a sample)
        per_sample += 4 * sim.substeps * 20.0
    return memory, rows * per_sample * 1e-6


def size_text(b):
    """`b` bytes for people: ``"1.2 GiB"``."""
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if b >= scale:
            return f"{b / scale:.3g} {unit}"
    return f"{b / 2**10:.3g} KiB"


def duration_text(s):
    """`s` seconds for people: ``"3.5 hours"``, ``"12 s"``."""
    for unit, scale, above in (
        ("years", 365.25 * 86400, 1.0),
        ("days", 86400, 2.0),
        ("hours", 3600, 1.0),
    ):
        if s >= above * scale:
            return f"{s / scale:.3g} {unit}"
    return f"{s:.3g} s"


def check_budget(memory, seconds, limits: RunLimits | None = None, memory_of="", time_of=""):
    """Refuse a job whose estimated memory or run time is beyond `limits`.

    The one rule of every long job (a run, a study, a reference): `memory` bytes at most
    ``limits.memory``, `seconds` at most ``limits.run_time``, raised by ``--max-memory`` and
    ``--max-hours``.

    Parameters
    ----------
    memory, seconds : float
        The job's estimate: bytes it keeps, seconds it runs.
    limits : RunLimits, optional
        The defaults (half the machine's memory, 24 hours) when None.
    memory_of, time_of : str
        What is estimated, naming the key or option and its value, for example
        ``"--elements 100000: the reference's matrices"``; they open the messages.

    Raises
    ------
    ParameterError
        E.g. ``"--elements 100000: the reference's matrices need 1.2 TiB, more than the
        limit 3.8 GiB (raise it with --max-memory GB)"``.
    """
    limits = limits or RunLimits()
    if not memory <= limits.memory:
        raise ParameterError(
            f"{memory_of} need {size_text(memory)}, more than the limit {size_text(limits.memory)} "
            "(raise it with --max-memory GB)"
        )
    if not seconds <= limits.run_time:
        raise ParameterError(
            f"{time_of} would take about {duration_text(seconds)}, more than the limit "
            f"{duration_text(limits.run_time)} (raise it with --max-hours H)"
        )


#: Seconds of one RK4 step of a spatial robot: c nv^2 (the recursion's four evaluations),
#: measured on the project's 2-core machine (spatial-dissertation with its earlier 3 modes
#: a plane, nv = 21: 93 us; seven-joint-booms, nv = 27: 165 us).
_C_SPATIAL = 2.3e-7


def spatial_estimate(description, duration, dt, substeps=1):
    """(bytes, seconds) of a spatial closed-loop run (``spacerobot.simulation.spatial``): its
    logs, the states ``(samples + 1) x (nq + nv)`` and the inputs ``samples x nu`` of
    float64, and ``samples x substeps`` RK4 steps."""
    samples = duration / dt
    memory = ((samples + 1) * (description.nq + description.nv) + samples * description.nu) * 8
    return memory, samples * substeps * _C_SPATIAL * description.nv**2


def check_spatial_run(description, duration, dt, substeps=1, limits=None, names=("duration", "dt")):
    """Refuse a spatial run beyond `limits` (`check_budget`); its (bytes, seconds) estimate.

    `names` name the duration and the sample period in the messages (``"--duration"``).

    Raises
    ------
    ParameterError
    """
    for name, value in zip(names, (duration, dt)):
        if not (isinstance(value, (int, float)) and 0 < value < math.inf):
            raise ParameterError(f"{name} = {value!r}: expected a positive number of seconds")
    if duration < dt:
        raise ParameterError(
            f"{names[0]} = {duration!r}: expected at least one sample of {names[1]} = {dt!r} s"
        )
    memory, seconds = spatial_estimate(description, duration, dt, substeps)
    samples = duration / dt
    check_budget(
        memory,
        seconds,
        limits,
        f"{names[0]} = {duration!r} at {names[1]} = {dt!r}: the logs of {samples:.3g} samples",
        f"{names[0]} = {duration!r} at {names[1]} = {dt!r}: {samples:.3g} samples of "
        f"{substeps} RK4 steps",
    )
    return memory, seconds


def check_run(scenario, limits: RunLimits | None = None, model=None):
    """Refuse a scenario that cannot fit in memory, would run too long, or overflows.

    `model` is the controller's model of ``scenario.robot`` (``build_model``, which builds
    it when not given); the memory and time checks come first and need none.

    Raises
    ------
    ParameterError
        Naming the key and its value and the estimate against the limit, or the
        derived quantity that is not finite and where.
    """
    check_size(scenario, limits, model)
    if model is None:
        from spacerobot.model.kinds import build_model

        model = build_model(scenario.robot)
    _check_initial_energy(scenario, model)


def check_size(scenario, limits: RunLimits | None = None, model=None):
    """The checks of `check_run` that need no kernels: the memory and time of the run
    (`check_budget`), its RK4 step against the links' modes (`model`'s integrals, or the
    description's when None) and its target. ``--dry-run`` runs these alone."""
    sim = scenario.simulation
    memory, seconds = estimate(scenario)
    samples = sim.duration / sim.period
    check_budget(
        memory,
        seconds,
        limits,
        f"simulation.duration = {sim.duration!r} at simulation.period = {sim.period!r}: "
        f"the logs of {samples:.3g} samples",
        f"simulation.substeps = {sim.substeps!r} over {samples:.3g} samples "
        f"(simulation.duration = {sim.duration!r}): the run",
    )
    _check_step(scenario, model)
    _check_target(scenario)


def fastest_frequency(scenario, model=None):
    """(w [rad/s], what it is) of the fastest motion a run of `scenario` on `model`
    resolves: the highest clamped frequency of the flexible links' modes (``K_i x = w^2
    E_i x``), or the sampling frequency 2 pi / T where that is higher (a rigid chain).
    Without `model`, the modal integrals come from the scenario's description."""
    import scipy.linalg

    sim = scenario.simulation
    integrals = scenario.robot.integrals() if model is None else model.integrals
    w, what = 2.0 * np.pi / sim.period, "the sampling frequency 2 pi / T"
    for i, arm in integrals.items():
        w_i = float(np.sqrt(scipy.linalg.eigh(arm.stiffness, arm.mass_matrix)[0].max()))
        if w_i > w:
            w, what = w_i, f"the fastest mode of link {i} (clamped)"
    return w, what


def _check_step(scenario, model):
    """The RK4 step T / substeps is not finer than anything the run can resolve."""
    sim = scenario.simulation
    h = sim.period / sim.substeps
    w, what = fastest_frequency(scenario, model)
    if w * h < FINEST_STEP_ANGLE:
        most = max(1, int(sim.period * w / FINEST_STEP_ANGLE))
        raise ParameterError(
            f"simulation.substeps = {sim.substeps!r}: the RK4 step T / substeps = {h:.3g} s "
            f"spans {w * h:.2g} rad of {what} ({w:.4g} rad/s), below {FINEST_STEP_ANGLE:g} "
            f"rad, where a finer step only adds rounding; expected at most {most} substeps "
            f"at simulation.period = {sim.period!r}"
        )


def _check_target(scenario):
    """The target's position, velocity and acceleration stay finite over the run."""
    tg, sim = scenario.target, scenario.simulation
    rows = int(round(sim.duration / sim.period)) + 1
    t = np.arange(rows) * sim.period
    a, w, ph = (np.array(v, dtype=float) for v in (tg.amplitude, tg.frequency, tg.phase))
    off, rate = np.array(tg.offset, dtype=float), np.array(tg.rate, dtype=float)
    with np.errstate(all="ignore"):
        arg = np.outer(t, w) + ph
        derived = {
            "position": off + a * np.sin(arg) + np.outer(t, rate),
            "velocity": a * w * np.cos(arg) + rate,
            "acceleration": -a * w * w * np.sin(arg),
        }
    first = []
    for what, values in derived.items():
        bad = ~np.isfinite(values)
        if bad.any():
            k, i = (int(v) for v in np.argwhere(bad)[0])
            first.append((k, what, i, values[k, i]))
    if first:
        k, what, i, value = min(first)
        culprits = ", ".join(
            f"target.{key}[{i}] = {getattr(tg, key)[i]!r}"
            for key in ("amplitude", "frequency", "phase", "offset", "rate")
            if getattr(tg, key)[i] != 0.0
        )
        raise ParameterError(
            f"{culprits}: the target's {what} is {value} at t = {t[k]:g} s: expected a "
            "target whose motion stays finite over the run"
        )


def _check_initial_energy(scenario, model):
    """The initial state's kinetic and strain energy are finite."""
    n, nr, ini = model.n, model.n_rigid, scenario.initial
    q, qd = np.zeros(n), np.zeros(n)
    q[:nr], q[nr:], qd[:nr], qd[nr:] = ini.q_r, ini.xi, ini.qd_r, ini.xi_rate
    with np.errstate(all="ignore"):
        try:
            # M by the generated Python, not the compiled kernel: checking a scenario
            # compiles nothing (the run compiles, or loads, the kernel)
            M = np.empty((n, n))
            model.kernels.mass_matrix.py_func(q, model.p, M)
            energy = 0.5 * qd @ M @ qd + 0.5 * q @ model.K @ q
        except ValueError:
            energy = math.inf
    if not math.isfinite(energy):
        raise ParameterError(
            f"initial.xi = {ini.xi!r}, initial.xi_rate = {ini.xi_rate!r}, initial.qd_r = "
            f"{list(ini.qd_r)!r}: the initial energy is {energy}: expected a state whose kinetic "
            "and strain energy are finite"
        )
