"""The dissertation's robot with and without the stiffening (docs/model.md §11).

Two measures of what the option changes on the robot of Sec. 3.4:

- the free-floating natural frequencies at rest (`frequencies`). The
  stiffening's terms are of second order in the deflection or carry the rates,
  so the linearisation at rest is the same: the frequencies differ by rounding only;
- a free transient (`free_transient`): the angles ``th = [0.3, -0.2, 0.1]``
  (arms and end-effector; base at the origin, straight arms), the whole robot turning
  as one rigid body at a rate about the base's origin, no torques, for 2 s. It is
  integrated by RK4 with and without the option and the end-effector and base angle
  compared, for several N and rates (`RATES`: at 0.04 rad/s the end-effector
  travels 1.7 m in the 2 s).

``python -m spacerobot stiffening`` prints both tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spacerobot.errors import SolverError
from spacerobot.model.description import Description
from spacerobot.model.dynamics import Stages, rk4_run

__all__ = ["RATES", "ANGLES", "frequencies", "Transient", "free_transient", "transient_table"]

#: The transient's initial angles th1, th2, th3 [rad].
ANGLES = (0.3, -0.2, 0.1)
#: The transients' initial rigid rotation rates [rad/s], every body turning with it.
RATES = (0.04, 0.1, 0.2)


def frequencies(n_modes=5):
    """(linear, stiffened) free-floating natural frequencies [rad/s] at rest."""
    from spacerobot.model.robot import Robot

    d = Description.dissertation(n_modes=n_modes)
    lin = Robot(description=d).natural_frequencies(locked=False)
    stiff = Robot(description=d.with_stiffening()).natural_frequencies(locked=False)
    return lin, stiff


@dataclass(frozen=True)
class Transient:
    """The free transient of one model.

    Attributes
    ----------
    t : (k,) ndarray
    end_effector : (k, 3) ndarray
        ``[x_e, y_e, th3]`` of the model's own output kernel (with the foreshortening
        when the model has it).
    base_angle : (k,) ndarray
    tip_deflections : (k, 2) ndarray
        u12, u23 [m].
    """

    t: np.ndarray
    end_effector: np.ndarray
    base_angle: np.ndarray
    tip_deflections: np.ndarray


def free_transient(description, rate, duration=2.0, dt=1e-4, every=100):
    """The free transient (module docstring) of `description` at `rate` [rad/s], by RK4
    with step `dt`."""
    from spacerobot.model.robot import Robot

    robot = Robot(description=description)
    n, nr = robot.n, robot.n_rigid
    q = np.zeros(n)
    q[3:nr] = ANGLES
    qd = np.zeros(n)
    # a rigid rotation about the base's origin: every angle turns at RATE, the base's
    # origin stays
    qd[2:nr] = rate
    x = np.concatenate([q, qd])
    k = robot.model.kernels
    steps = int(round(duration / dt))
    out = np.empty((steps, 2 * n))
    st = Stages(n)
    taken = rk4_run(
        k.mass_matrix,
        k.velocity_term,
        x,
        np.zeros(n),
        robot.model.p,
        robot.model.K,
        dt,
        steps,
        out,
        *st.args(),
    )
    if taken != steps:
        raise SolverError(
            f"the free transient of {description.name!r} stopped after {taken} of {steps} "
            "RK4 steps: M lost positive definiteness or the state stopped being finite"
        )
    states = np.vstack([np.concatenate([q, qd]), out])[::every]
    t = dt * every * np.arange(len(states))
    ee = np.array([robot.output(s[:n]) for s in states])
    tips = np.array([robot.tip_deflections(s[:n]) for s in states])
    return Transient(t, ee, states[:, 2], tips)


def transient_table(modes=(3, 5), rates=RATES):
    """Rows (N, rate [rad/s], end-effector travel [m], max |tip| / L, max |EE difference|
    [m], max |base angle difference| [rad], max |tip difference| [m]) of the stiffened
    model against the linear one."""
    rows = []
    for N in modes:
        d = Description.dissertation(n_modes=N)
        lengths = np.array([lk.length for lk in d.links if lk.flexible])
        for rate in rates:
            lin = free_transient(d, rate)
            stiff = free_transient(d.with_stiffening(), rate)
            ee = lin.end_effector[:, :2]
            rows.append(
                (
                    N,
                    rate,
                    float(np.hypot(*(ee[-1] - ee[0]))),
                    float((np.abs(lin.tip_deflections) / lengths).max()),
                    float(np.abs(stiff.end_effector[:, :2] - ee).max()),
                    float(np.abs(stiff.base_angle - lin.base_angle).max()),
                    float(np.abs(stiff.tip_deflections - lin.tip_deflections).max()),
                )
            )
    return rows


def format_tables(frequency_pair, rows):
    """The two tables in markdown."""
    lin, stiff = frequency_pair
    out = [
        "| mode | linear [rad/s] | stiffened [rad/s] | relative difference |",
        "|---|---|---|---|",
    ]
    for k, (a, b) in enumerate(zip(lin, stiff), start=1):
        out.append(f"| {k} | {a:.10g} | {b:.10g} | {abs(b / a - 1):.1e} |")
    out += [
        "",
        "| N | rate [rad/s] | end-effector travel [m] | max tip / L | max EE difference [m] "
        "| max base angle difference [rad] | max tip difference [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for N, rate, travel, tip, dee, dth, dtip in rows:
        out.append(
            f"| {N} | {rate:g} | {travel:.2f} | {tip:.2e} | {dee:.2e} | {dth:.2e} | {dtip:.2e} |"
        )
    return "\n".join(out)
