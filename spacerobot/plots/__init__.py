"""Figures of a simulation: the robot and its target, errors, deflections and forces.

Every figure function takes a results mapping (the dict a simulation returns,
or the ``results.npz`` it saves, opened with `numpy.load`) and returns a
`matplotlib.figure.Figure`; nothing here uses pyplot or its global state, and
nothing prints. Files are written by `common.write_figure` and `robot.animate` only, both
through one helper that writes atomically (a temporary file in the target
folder, then `os.replace`), so a reader never sees half a PNG or GIF.

The results keys used here (n = 6 + 2N, K + 1 samples):

======================  ===========  ==========================================
key                     shape        meaning
======================  ===========  ==========================================
``t``                   (K+1,)       time [s]
``q``                   (K+1, n)     [x0, y0, th0, th1, th2, th3, xi1, xi2]
``F``, ``F_rigid``,     (K+1, n)     [Fx, Fy, M0, M1, M2, M3, tau1 (N), tau2
``F_disturbance``,                   (N)] [N, N m]: the total and its parts
``F_lqr``                            (rigid tracking, disturbance rejection,
                                     LQR)
``e``, ``ed``           (K+1, 3)     y_t - y_e and its rate, [x, y, th]
``y_t``, ``y_e``        (K+1, 3)     target and end-effector output [x, y, th]
``u12``, ``u23``        (K+1,)       tip deflections of arms 1 and 2 [m]
======================  ===========  ==========================================

Drawing conventions (docs/model.md §1)
------------------------------------------
- The base is drawn as a square of side L0 centred on its origin
  ``R = (x0, y0)`` and turned by th0, with a segment from R to joint 1 at
  ``R + C0^T [0, L0]`` (the base's y axis).
- A point at abscissa x of arm i is at ``root_i + C_i^T [x, w_i(x)]`` with
  ``w_i = Phi_i^T xi_i`` (Eq. 2.11); joint 2 is at ``root_1 + C1^T [L1,
  u12]``, joint 3 at ``root_2 + C2^T [L2, u23]``.
- The end-effector is the bar from joint 3 to ``joint 3 + C3^T [L3, 0]``,
  the output point of Eq. (4.12).
- The target is a docking port: a cup of width L3/2 and depth L3/4 open
  towards its -x axis (where the end-effector docks from) with a stem of
  length L3/2 along its +x axis, at ``(y_t[0], y_t[1])`` turned by
  ``y_t[2]``.
- The robot is drawn in blues, the target in oranges, lighter to darker as
  time goes on. The arms' deflections (0.01-0.1 m on a robot 25 m across)
  are invisible to scale: `time_lapse` and `animate` take an
  ``exaggeration`` factor (default 1, to scale) and say so in the title when
  it is not 1.

Figures of the dissertation
---------------------------
=========================  ===================================================
function                   figure
=========================  ===================================================
`time_lapse`               3.1a-b, 4.2a-b: the robot at evenly spaced times
`tracking_errors`          4.3a-c: e and ed for x, y, th
`tip_deflections`          4.4: u12, u23
`rigid_forces`             4.5a-c: Fx, Fy; M0, M1; M2, M3 of F_rigid
`arm_torques`              4.6 (F_disturbance), 4.7 (F_lqr): actuator moments
`force_comparison`         4.1: original tracking law, continuous vs discrete
`write_chapter4_figures`   4.2a or 4.2b, 4.3a-c, 4.4, 4.5a-c, 4.6, 4.7 as PNG
`animate`                  a GIF of the robot and the target
=========================  ===================================================
"""

from spacerobot.plots.chapter3 import write_chapter3_figures
from spacerobot.plots.chapter4 import (
    arm_torques,
    force_comparison,
    rigid_forces,
    tip_deflections,
    tracking_errors,
    write_chapter4_figures,
)
from spacerobot.plots.common import CHAPTER4_FIGURES, DPI, write_figure
from spacerobot.plots.robot import animate, docking_port, robot_outline, time_lapse
from spacerobot.plots.sweep import plot_sweep

__all__ = [
    "DPI",
    "CHAPTER4_FIGURES",
    "robot_outline",
    "docking_port",
    "time_lapse",
    "tracking_errors",
    "tip_deflections",
    "rigid_forces",
    "arm_torques",
    "force_comparison",
    "write_figure",
    "write_chapter4_figures",
    "write_chapter3_figures",
    "animate",
    "plot_sweep",
]
