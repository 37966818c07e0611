"""The closed-loop simulator of Chapter 4: the full nonlinear plant (Eq. 2.19) under on-line
control, its scenarios, results and measures.

The plant is integrated with fixed-step RK4, ``substeps`` steps per sampling
period T. The controller (Sec. 4.1-4.2) runs in discrete time with a
zero-order hold (default), or in continuous time: evaluated at every RK4
stage, its LQR gain refreshed once per period.

What the controller sees (Sec. 4.1.2, conditions 1-5): q_r, qd_r; the tip
deflections u12, u23, their rates and accelerations (the accelerations are the
plant's at the sample instant under the held input); the elastic state
[q_e; qd_e] for the LQR (Sec. 4.2.2); the target's y_t, yd_t, ydd_t.

Model mismatch (the scenario's ``[plant]``): the plant integrates its own
constants, the controller keeps the ``[robot]`` model. Sensor noise
(``[noise]``): the controller sees the state plus a per-sample draw, held over
the sample; the plant and the logged states are the true ones, the logged
errors e, ed those the controller saw.

``scenario``
    Scenario files (TOML) and their checked sections.
``workspace``
    The loop's data by role (settings, constants, state, buffers, logs).
``loop``
    The compiled sample: measure, control, log, plant.
``run``
    :func:`prepare`: a scenario checked and its models built once (a :class:`Run`).
``simulator``
    :class:`Simulator`, :func:`simulate`, :class:`SimulationResult`.
``spatial``
    :class:`SpatialSimulator` (the same API for a spatial robot and a law of one's own),
    :class:`SpatialResult`.
``result``
    :class:`Result`, the base of both kinds' results, and ``run_to_end``.
``metrics``
    Docking, the true outcome, bursting.
``results``
    results.npz, summary.json, scenario.toml, written atomically.
"""

from spacerobot import lazy
from spacerobot.codes import Status
from spacerobot.simulation.scenario import Scenario, list_scenarios, load_scenario

RUNNING = Status.RUNNING
FINISHED = Status.FINISHED
DIVERGED = Status.DIVERGED
RICCATI_FAILED = Status.RICCATI_FAILED
SINGULAR = Status.SINGULAR
INTERRUPTED = Status.INTERRUPTED

_SIMULATOR = ("simulate", "Simulator", "SimulationResult", "STATUS")

__all__ = [
    "prepare",
    "Run",
    "simulate",
    "Simulator",
    "SimulationResult",
    "SpatialSimulator",
    "SpatialResult",
    "Result",
    "Scenario",
    "load_scenario",
    "list_scenarios",
    "STATUS",
    "Status",
    "RUNNING",
    "FINISHED",
    "DIVERGED",
    "RICCATI_FAILED",
    "SINGULAR",
    "INTERRUPTED",
]

# The simulator and its compiled loop load on first use of these names: scenarios load,
# check and list without Numba.
__getattr__ = lazy.exports(
    __name__,
    {
        **{name: "spacerobot.simulation.simulator" for name in _SIMULATOR},
        "prepare": "spacerobot.simulation.run",
        "Run": "spacerobot.simulation.run",
        "SpatialSimulator": "spacerobot.simulation.spatial",
        "SpatialResult": "spacerobot.simulation.spatial",
        "Result": "spacerobot.simulation.result",
    },
)
