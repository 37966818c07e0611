"""The benchmark's scenario and a real sample of it: the loop's workspace at sample k.

Part of ``python -m benchmarks.bench`` (``benchmarks/bench.py``).
"""

from __future__ import annotations

import numpy as np

from spacerobot import simulation
from spacerobot.control import riccati
from spacerobot.simulation import loop
from spacerobot.simulation.scenario import load_scenario

#: The scenario every per-sample figure is measured on.
SCENARIO = "unknown-case2"

# ---------------------------------------------------------------------------
# scenario and a real sample
# ---------------------------------------------------------------------------


def scenario(n_modes=5, substeps=None):
    """The shipped unknown-case2 with N modes."""
    sc = load_scenario(SCENARIO).override("robot.n_modes", n_modes)
    if n_modes == 2:
        # default abscissae make G singular at N = 2 (README, notes on the reading)
        sc = sc.override("robot.actuators1", [3.0, 7.0]).override("robot.actuators2", [3.0, 7.0])
    if substeps is not None:
        sc = sc.override("simulation.substeps", int(substeps))
    return sc


class Sample:
    """The loop's workspace at a real sample k: matrices of sample k, state x_k, inputs.

    Attributes: sim (Simulator), w (its workspace), k, t, x (state at k), Q_prev (the held
    input under which the accelerations are measured at k), warm and have_older (the loop's
    two warm starts at k: X, X_older, their Ad's, stacked), X_prev (the one the loop starts
    sample k's Newton steps from), Q (the input computed at k), X, Kd (sample k's solution
    and gain).

    With ``allow_failure``, a run whose controller fails at or before sample k gives its
    failing sample instead, with scipy's solve_discrete_are standing in for the Riccati
    solution that the loop could not find (``stand_in`` says so).
    """

    def __init__(self, sc, k, allow_failure=False):
        sim = simulation.Simulator(sc)
        self.stand_in = None
        self.sim = sim
        self.w = w = sim.w
        k = max(k, 1)
        sim.advance(k - 1)
        if sim.status == simulation.RUNNING:
            sim.advance(1)
        if sim.status == simulation.RUNNING:
            self.k = sim.k
            self.x, self.Q_prev = w.state.x.copy(), w.state.Q.copy()
            self._keep_warm_starts(w)
            sim.advance(1)
        if sim.status != simulation.RUNNING:
            if not allow_failure:
                raise RuntimeError(
                    f"{sc.name} N = {sc.robot.n_modes} stopped before sample "
                    f"{k + 1}: {sim.message()}"
                )
            self._stand_in(sc, sim)
        else:
            self.Q, self.X, self.Kd = w.state.Q.copy(), w.state.X.copy(), w.riccati.Kd.copy()
            # the start the loop chose, by its own rule, for sample k's Ad
            older = riccati.prefers_older(self.have_older, w.riccati.Ad, self.warm[2], self.warm[3])
            self.X_prev = self.warm[1 if older else 0].copy()
        self.t = self.k * sc.simulation.period

    def _keep_warm_starts(self, w):
        st = w.state
        self.warm = np.stack([st.X, st.X_older, st.Ad_of_X, st.Ad_of_X_older])
        self.have_older = int(st.have_X_older[0])
        self.X_prev = st.X.copy()

    def _stand_in(self, sc, sim):
        """Replay the failing sample up to its Riccati solve; scipy's solution in its place."""
        import scipy.linalg

        failed = sim.k
        again = simulation.Simulator(sc)
        if failed > 0:
            again.advance(failed)
        w = again.w
        self.sim, self.w, self.k = again, w, failed
        self.x, self.Q_prev = w.state.x.copy(), w.state.Q.copy()
        self._keep_warm_starts(w)
        # fails in the Riccati solve
        loop.entry("run")(
            again.kernels, again.held, again.control, failed, failed + 1, failed + 1, loop.BEGIN
        )
        X = scipy.linalg.solve_discrete_are(w.riccati.Ad, w.riccati.Bd, w.model.Qw, w.model.Rw)
        riccati.dare_gain(w.riccati.Ad, w.riccati.Bd, w.model.Rw, X, w.riccati.Kd, w.riccati.ric)
        w.state.X[:, :] = X
        self.X, self.Kd, self.Q = X.copy(), w.riccati.Kd.copy(), w.state.Q.copy()
        if failed == 0 or not np.any(self.X_prev):
            self.X_prev = X.copy()
        self.stand_in = (
            f"the loop fails at sample {failed} ({sim.message()}): parts timed on "
            "that sample's matrices, the Riccati solve from scipy's "
            "solve_discrete_are solution (an estimate)"
        )
