"""The closed loop's data, by role: settings, constants, state, buffers and logs.

Every sample of the loop (``spacerobot.simulation.loop``) runs compiled on one
:class:`LoopWorkspace`, a named tuple of named tuples, each with an
``allocate(...)``:

=======================  =====================================================
part                     holds
=======================  =====================================================
``settings``             the run's immutable configuration (:class:`Settings`:
                         the laws, flags, periods, tolerances), scalars only
``model``                the controller's model: kernel constants, K, G^-1,
                         tip values, the target, the law constants, LQR weights
``plant``                the simulated plant's constants (they differ under
                         ``[plant]`` mismatch) and the drawn sensor noise
``faults``               the limits, offsets, input queue and held values of
                         ``[faults]``
``state``                what one sample hands the next: the plant state, the
                         held input, the Riccati solution of the warm start,
                         the decay rates alpha, the signs of z
``measurement``          what the controller sees at a sample
``tracking``             buffers of the tracking law (Sec. 4.1)
``vibration``            buffers of the vibration control (Sec. 4.2)
``riccati``              the hold, the DARE and the gain (Eqs. 4.45-4.48)
``integrator``           buffers of the plant's RK4 and forward dynamics
``report``               the run's status, the sample reached and its details
``logs``                 one row per sample, one named array per quantity
=======================  =====================================================

The Python side builds it once per run (:func:`allocate`) and never
allocates during the run.
"""

from __future__ import annotations

import typing
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from spacerobot.control import controller
from spacerobot.control.riccati import RiccatiWorkspace
from spacerobot.control.tracking import TrackingWorkspace
from spacerobot.control.vibration import VibrationWorkspace
from spacerobot.control.zoh import DiscretizeWorkspace
from spacerobot.lazy import renamed
from spacerobot.model.linalg import int_zeros, zeros

__all__ = [
    "Settings",
    "ModelConstants",
    "PlantConstants",
    "FaultWorkspace",
    "LoopState",
    "Measurement",
    "TrackingWorkspace",
    "VibrationWorkspace",
    "GainWorkspace",
    "IntegratorWorkspace",
    "Report",
    "Logs",
    "LoopWorkspace",
    "allocate",
    "buffers",
]


class Settings(NamedTuple):
    """The run's configuration; immutable (a change makes a new Settings, ``_replace``).

    Integers are codes of ``spacerobot.codes``; every field has one type, so
    that every run shares one compiled loop.
    """

    tracking: int  # TrackingLaw
    vibration: int  # VibrationLaw
    full_modification: bool  # Eqs. (4.54a-c), or M_e* only (Eq. 4.55)
    continuous: bool  # the controller at every RK4 stage
    redundancy: int  # Redundancy: zero or bang-bang
    substeps: int  # RK4 steps of the plant per sample
    tip_acceleration: bool  # the [J_u qdd_u] term of Eq. (4.30) measured
    warm_start: bool  # Newton-Hewer from the previous sample's X
    check_gain: bool  # solve each DARE to full convergence as well
    noise: bool  # the controller sees the drawn noise
    freeze_sgn: bool  # hold sgn(z) (the loop diagnosis linearises with it)
    faults: bool  # a fault or limit alters the plant's input ([faults])
    failed_channel: int  # index of the failed real force (-1: none)
    failure_sample: int  # from this sample
    failure_hold: bool  # it holds its last value (else gives zero)
    delay: int  # samples between computing an input and applying it
    skip_every: int  # every k-th sample's new input is lost (0: none)
    bias: bool  # the controller sees constant sensor offsets
    stuck_start: int  # the sensors stick from this sample ...
    stuck_samples: int  # ... for this many (0: never)
    riccati_max_iter: int
    riccati_fallback: bool  # scipy's solver when the compiled one fails
    period: float  # T [s]
    beta: float
    eps: float
    t_s: float
    bang_bang_time: float  # t_f of Eq. (4.59) [s]
    divergence_bound: float
    riccati_tol: float
    newton_tol: float
    residual_tol: float

    @classmethod
    def zero(cls):
        """Settings with every field zero of its type (the compiled loop's type needs one)."""
        hints = typing.get_type_hints(cls)
        return cls(*(hints[f]() for f in cls._fields))  # int() = 0, bool() = False, ...


class TargetRow(IntEnum):
    """The rows of ``ModelConstants.target``, each (3,) over x, y, th of Eq. (4.57):
    ``y_t = offset + amplitude sin(frequency t + phase) + rate t``."""

    OFFSET = 0
    AMPLITUDE = 1
    FREQUENCY = 2
    PHASE = 3
    RATE = 4


class ModelConstants(NamedTuple):
    """The controller's model and the constants of its laws (never written by the loop)."""

    p: np.ndarray  # constant vector of the kernels
    K: np.ndarray  # (n, n) stiffness
    G_inv: np.ndarray  # (n, n), F = G^-1 Q
    n_rigid: np.ndarray  # int64 (1,): n_r, the rigid coordinates first in q (6 for the robot)
    tips: np.ndarray  # (m,) Phi_i(L_i) of each flexible link, end to end (m = n - n_r)
    tip_start: np.ndarray  # int64 (f + 1,): link k's entries are tips[tip_start[k]:[k + 1]]
    target: np.ndarray  # (5, 3): the rows TargetRow (Eq. 4.57)
    delta: np.ndarray  # (3,) bounds of Eq. (4.24)
    change: np.ndarray  # (n_r - 3,) bang-bang changes D (Eq. 4.59)
    prescribed: np.ndarray  # int64 (n_r - 3,) prescribed components of u_r
    free: np.ndarray  # int64 (3,) the solved ones
    Qw: np.ndarray  # (2m, 2m) LQR Q
    Rw: np.ndarray  # (m, m) LQR R

    @classmethod
    def allocate(cls, model):
        n, nr = model.n, model.n_rigid
        m = n - nr
        G_inv = np.zeros((n, n)) if model.G_inv is None else np.ascontiguousarray(model.G_inv)
        start = np.cumsum([0] + [arm.tip.shape[0] for arm in model.arms]).astype(np.int64)
        return cls(
            p=np.ascontiguousarray(model.p),
            K=np.ascontiguousarray(model.K),
            G_inv=G_inv,
            n_rigid=np.array([nr], np.int64),
            tips=np.concatenate([arm.tip for arm in model.arms]).astype(np.float64),
            tip_start=start,
            target=zeros(len(TargetRow), 3),
            delta=zeros(3),
            change=zeros(nr - 3),
            prescribed=int_zeros(nr - 3),
            free=int_zeros(3),
            Qw=zeros(2 * m, 2 * m),
            Rw=zeros(m, m),
        )


class PlantConstants(NamedTuple):
    """The simulated plant: its own constants, and the sensor noise drawn for the run."""

    p: np.ndarray
    K: np.ndarray
    noise: np.ndarray  # (K+1, 2n+f) per sample (one zero row when there is none)

    @classmethod
    def allocate(cls, plant, noise=None):
        n, f = plant.n, len(plant.arms)
        return cls(
            p=np.ascontiguousarray(plant.p),
            K=np.ascontiguousarray(plant.K),
            noise=zeros(1, 2 * n + f) if noise is None else np.ascontiguousarray(noise),
        )


class FaultWorkspace(NamedTuple):
    """What the faults of ``[faults]`` need: limits, offsets, the input queue, held values."""

    G: np.ndarray  # (n, n) input matrix: Q = G F
    limits: np.ndarray  # (n,) of the real forces, inf where none
    bias: np.ndarray  # (2n + f,) sensor offsets, laid out as the noise
    queue: np.ndarray  # (delay + 1, n) real forces computed, not yet applied
    F_command: np.ndarray  # (n,) the real forces the controller computed
    F_applied: np.ndarray  # (n,) the real forces applied to the plant
    held: np.ndarray  # (1,) the failed channel's last value
    last_xm: np.ndarray  # (2n,) the last state seen (stuck sensors)
    last_udd: np.ndarray  # (f,) the last tip accelerations seen

    @classmethod
    def allocate(cls, model, n, delay=0):
        G = np.ascontiguousarray(model.G)
        f = len(model.arms)
        return cls(
            G=G,
            limits=np.full(n, np.inf),
            bias=zeros(2 * n + f),
            queue=zeros(delay + 1, n),
            F_command=zeros(n),
            F_applied=zeros(n),
            held=zeros(1),
            last_xm=zeros(2 * n),
            last_udd=zeros(f),
        )


class LoopState(NamedTuple):
    """What one sample hands the next."""

    x: np.ndarray  # plant state [q; qd] (2n,)
    Q: np.ndarray  # held generalized force (n,)
    X: np.ndarray  # (2m, 2m) the last Riccati solution (warm start), m = n - n_r
    have_X: np.ndarray  # int64 (1,): X solves a nearby DARE
    Ad_of_X: np.ndarray  # (2m, 2m) the Ad of the DARE X solves
    X_older: np.ndarray  # (2m, 2m) the Riccati solution before X (the other warm start)
    have_X_older: np.ndarray  # int64 (1,): X_older solves a nearby DARE
    Ad_of_X_older: np.ndarray  # (2m, 2m) the Ad of the DARE X_older solves
    alpha: np.ndarray  # (3,) decay rates of Eq. (4.3) (alpha[0] for the original law)
    sgn: np.ndarray  # (3,) sgn(z_i) of Eq. (4.30)
    gain_error: np.ndarray  # (1,) relative gain error at the last sample (check_gain)
    fallback: np.ndarray  # int64 (1,): scipy solved this sample's DARE
    cold_start: np.ndarray  # int64 (1,): this sample's DARE was solved from scratch

    @classmethod
    def allocate(cls, n, m):
        nx = 2 * m
        return cls(
            x=zeros(2 * n),
            Q=zeros(n),
            X=zeros(nx, nx),
            have_X=int_zeros(1),
            Ad_of_X=zeros(nx, nx),
            X_older=zeros(nx, nx),
            have_X_older=int_zeros(1),
            Ad_of_X_older=zeros(nx, nx),
            alpha=zeros(3),
            sgn=zeros(3),
            gain_error=zeros(1),
            fallback=int_zeros(1),
            cold_start=int_zeros(1),
        )


class Measurement(NamedTuple):
    """What the controller sees at a sample (Sec. 4.1.2)."""

    qdd: np.ndarray  # (n,) the plant's accelerations under the held input
    u: np.ndarray  # (f,) tip deflections u12, u23 (of each flexible link)
    ud: np.ndarray  # (f,) their rates
    udd: np.ndarray  # (f,) their accelerations
    xm: np.ndarray  # (2n,) the state plus that sample's noise
    meas: np.ndarray  # handed to a law of one's own (controller.measurement_layout)

    @classmethod
    def allocate(cls, n, nr, f):
        size = controller.measurement_size(nr, n - nr, f)
        return cls(
            qdd=zeros(n), u=zeros(f), ud=zeros(f), udd=zeros(f), xm=zeros(2 * n), meas=zeros(size)
        )


class GainWorkspace(NamedTuple):
    """The hold, the DARE and the gain (Eqs. 4.45-4.48)."""

    Ad: np.ndarray
    Bd: np.ndarray
    Kd: np.ndarray  # (m, 2m) the gain the loop applies
    X_ref: np.ndarray  # fully converged solution, when the gain is checked
    Kd_ref: np.ndarray
    X_swap: np.ndarray  # (2m, 2m) scratch of the warm start's bookkeeping
    disc: DiscretizeWorkspace
    ric: RiccatiWorkspace

    @classmethod
    def allocate(cls, m):
        nx = 2 * m
        return cls(
            Ad=zeros(nx, nx),
            Bd=zeros(nx, m),
            Kd=zeros(m, nx),
            X_ref=zeros(nx, nx),
            Kd_ref=zeros(m, nx),
            X_swap=zeros(nx, nx),
            disc=DiscretizeWorkspace.allocate(nx, m),
            ric=RiccatiWorkspace.allocate(nx, m),
        )


class IntegratorWorkspace(NamedTuple):
    """Buffers of the plant's forward dynamics and RK4 (``spacerobot.model.dynamics``)."""

    M: np.ndarray  # (n, n)
    L: np.ndarray  # (n, n) Cholesky factor
    h: np.ndarray  # (n,) C qd
    k: np.ndarray  # (4, 2n) RK4 slopes
    xs: np.ndarray  # (2n,) RK4 stage state

    @classmethod
    def allocate(cls, n):
        return cls(M=zeros(n, n), L=zeros(n, n), h=zeros(n), k=zeros(4, 2 * n), xs=zeros(2 * n))


class Report(NamedTuple):
    """How the run stands: one-element arrays, so that compiled code can write them."""

    status: np.ndarray  # int64: a spacerobot.codes.Status
    sample: np.ndarray  # int64: the last sample computed (or the next to compute)
    state_index: np.ndarray  # int64: the state entry that diverged (-1 if none)
    riccati_iterations: np.ndarray  # int64: doublings of the last Riccati solve
    riccati_fallbacks: np.ndarray  # int64: samples whose DARE scipy solved

    @classmethod
    def allocate(cls):
        return cls(**{name: int_zeros(1) for name in cls._fields})


class Logs(NamedTuple):
    """One row per sample."""

    q: np.ndarray  # (K+1, n)
    qd: np.ndarray
    F: np.ndarray  # (K+1, n) total real forces
    F_rigid: np.ndarray
    F_disturbance: np.ndarray
    F_lqr: np.ndarray
    e: np.ndarray  # (K+1, 3)
    ed: np.ndarray
    y_t: np.ndarray
    y_e: np.ndarray
    V: np.ndarray
    tips: np.ndarray  # (K+1, f) tip deflections u12, u23 (of each flexible link)
    riccati_iterations: np.ndarray
    gain_error: np.ndarray
    riccati_fallback: np.ndarray  # 1 where scipy solved the sample's DARE
    riccati_cold_start: np.ndarray  # 1 where the sample's DARE was solved from scratch (SDA)

    @classmethod
    def allocate(cls, rows, n, f):
        per_coordinate = ("q", "qd", "F", "F_rigid", "F_disturbance", "F_lqr")
        per_output = ("e", "ed", "y_t", "y_e", "V")
        per_sample = ("riccati_iterations", "gain_error", "riccati_fallback", "riccati_cold_start")
        return cls(
            **{name: zeros(rows, n) for name in per_coordinate},
            **{name: zeros(rows, 3) for name in per_output},
            tips=zeros(rows, f),
            **{name: zeros(rows) for name in per_sample},
        )


class LoopWorkspace(NamedTuple):
    """Everything the compiled loop reads and writes (see the module's table)."""

    settings: Settings
    model: ModelConstants
    plant: PlantConstants
    faults: FaultWorkspace
    state: LoopState
    measurement: Measurement
    tracking: TrackingWorkspace
    vibration: VibrationWorkspace
    riccati: GainWorkspace
    integrator: IntegratorWorkspace
    report: Report
    logs: Logs


def allocate(settings: Settings, model, n_samples, plant=None, noise=None, n_params=1):
    """A zeroed LoopWorkspace for `model` (a ``spacerobot.model.Model``) over n_samples.

    `plant` is the simulated plant's Model (the model itself without mismatch);
    `noise` the (n_samples + 1, 2n + f) draw, or None (f flexible links).
    """
    n, nr, f = model.n, model.n_rigid, len(model.arms)
    m = n - nr
    return LoopWorkspace(
        settings=settings,
        model=ModelConstants.allocate(model),
        plant=PlantConstants.allocate(model if plant is None else plant, noise),
        faults=FaultWorkspace.allocate(model, n, settings.delay),
        state=LoopState.allocate(n, m),
        measurement=Measurement.allocate(n, nr, f),
        tracking=TrackingWorkspace.allocate(nr, f, n_params),
        vibration=VibrationWorkspace.allocate(nr, m),
        riccati=GainWorkspace.allocate(m),
        integrator=IntegratorWorkspace.allocate(n),
        report=Report.allocate(),
        logs=Logs.allocate(n_samples + 1, n, f),
    )


def buffers(w: LoopWorkspace):
    """Every array of the workspace by its name, for tools that inspect a sample (the
    benchmark, the naive pipeline): the parts' fields, the plant's as ``plant_p``,
    ``plant_K``, ``noise``; the logs left out."""
    out = {}
    for part in w._fields:
        if part in ("settings", "logs"):
            continue
        tup = getattr(w, part)
        for name in tup._fields:
            value = getattr(tup, name)
            if isinstance(value, np.ndarray):
                out[f"plant_{name}" if part == "plant" and name in ("p", "K") else name] = value
    return out


#: The old names, for a release (one suffix per role: Workspace for buffers, Constants
#: for what no algorithm writes).
__getattr__ = renamed(
    __name__,
    {
        "RiccatiBuffers": "GainWorkspace",
        "IntegratorBuffers": "IntegratorWorkspace",
        "ModelData": "ModelConstants",
        "PlantData": "PlantConstants",
        "FaultData": "FaultWorkspace",
    },
)
