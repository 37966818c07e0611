"""The measurements a planar law of one's own sees, and an example law.

A law of one's own is a :class:`spacerobot.control.law.Law`: a function
``law(t, meas, params, out)`` writing the inputs u (the real forces F) or the
generalized forces Q (``writes="Q"``; n = 6 + 2N entries, n_r + m for any chain,
F = G^-1 Q), with ``meas`` what Sec. 4.1.2 says can be measured, in the layout of
:func:`measurement_layout` (q_r, qd_r, the tip deflections u12, u23 with their rates
and accelerations, the elastic state q_e, qd_e, and the target's y_t, yd_t, ydd_t).

It is called once per sample (held over the period), or at every RK4 stage with
``simulation.continuous = true``. Compile it with ``numba.njit`` to run it inside
the compiled loop at full speed; a plain Python function is accepted too and is
called from Python at each sample (slower, discrete time only).
:func:`station_keeping` is an example; it writes Q.

Example
-------
>>> from spacerobot.control.controller import station_keeping
>>> from spacerobot.control.law import Law
>>> from spacerobot.simulation.scenario import load_scenario
>>> from spacerobot.simulation import simulate
>>> sc = load_scenario("unknown-case1").override("robot.n_modes", 3)
>>> law = Law(station_keeping, station_keeping_gains(sc), writes="Q")
>>> result = simulate(sc, law=law)  # doctest: +SKIP
"""

from __future__ import annotations

import numpy as np

from spacerobot.cache import njit
from spacerobot.control.law import LAW_SIGNATURE, is_compiled, no_law

__all__ = [
    "LAW_SIGNATURE",
    "measurement_layout",
    "measurement_size",
    "fill_measurements",
    "station_keeping",
    "station_keeping_gains",
    "is_compiled",
    "no_law",
]


def measurement_layout(n_modes=None, *, n_rigid=6, n_elastic=None, n_tips=2):
    """{name: slice} of the measurement vector.

    Parameters
    ----------
    n_modes : int, optional
        N modes per arm of the dissertation's robot (n_rigid = 6, 2N elastic
        coordinates, two tips).
    n_rigid, n_elastic, n_tips : int, optional
        For any chain instead: its rigid and elastic coordinates and its
        flexible links (``Model.n_rigid``, ``Model.n - Model.n_rigid``,
        ``len(Model.arms)``).
    """
    m = 2 * n_modes if n_elastic is None else n_elastic
    sizes = [
        ("q_r", n_rigid),
        ("qd_r", n_rigid),
        ("u", n_tips),
        ("ud", n_tips),
        ("udd", n_tips),
        ("q_e", m),
        ("qd_e", m),
        ("y_t", 3),
        ("yd_t", 3),
        ("ydd_t", 3),
    ]
    out, k = {}, 0
    for name, size in sizes:
        out[name] = slice(k, k + size)
        k += size
    return out


def measurement_size(n_rigid, n_elastic, n_tips):
    """Length of the measurement vector (27 + 4N for the dissertation's robot)."""
    return 2 * n_rigid + 3 * n_tips + 2 * n_elastic + 9


@njit(cache=True)
def fill_measurements(x, nr, u, ud, udd, y_t, yd_t, ydd_t, meas):
    """Pack the measurements in the layout of measurement_layout (nr rigid coordinates)."""
    n = x.shape[0] // 2
    m = n - nr
    nf = u.shape[0]
    k = 0
    for i in range(nr):
        meas[k + i] = x[i]
        meas[k + nr + i] = x[n + i]
    k = 2 * nr
    for i in range(nf):
        meas[k + i] = u[i]
        meas[k + nf + i] = ud[i]
        meas[k + 2 * nf + i] = udd[i]
    k = 2 * nr + 3 * nf
    for i in range(m):
        meas[k + i] = x[nr + i]
        meas[k + m + i] = x[n + nr + i]
    k += 2 * m
    for i in range(3):
        meas[k + i] = y_t[i]
        meas[k + 3 + i] = yd_t[i]
        meas[k + 6 + i] = ydd_t[i]


@njit(cache=True)
def station_keeping(t, meas, params, Q):
    """Example law: hold the initial configuration and damp the arms.

    ``Q_r = -k_p (q_r - q_r0) - k_d qd_r`` and ``Q_e = -c qd_e`` (collocated
    rate feedback through the actuators). params = [k_p, k_d, c, q_r0 (n_r)].
    """
    kp, kd, c = params[0], params[1], params[2]
    nr = params.shape[0] - 3
    m = Q.shape[0] - nr
    nf = (meas.shape[0] - 2 * nr - 2 * m - 9) // 3
    for i in range(nr):
        Q[i] = -kp * (meas[i] - params[3 + i]) - kd * meas[nr + i]
    qd_e = 2 * nr + 3 * nf + m
    for i in range(m):
        Q[nr + i] = -c * meas[qd_e + i]


def station_keeping_gains(scenario, k_p=2.0e3, k_d=4.0e3, c=50.0):
    """params for :func:`station_keeping` holding the scenario's initial configuration."""
    return np.r_[k_p, k_d, c, np.asarray(scenario.initial.q_r, dtype=float)]
