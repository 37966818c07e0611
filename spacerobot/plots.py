"""Figures of a simulation: the robot and its target, errors, deflections and forces.

Every figure function takes a results mapping (the dict a simulation returns,
or the ``results.npz`` it saves, opened with `numpy.load`) and returns a
`matplotlib.figure.Figure`; nothing here uses pyplot or its global state, and
nothing prints. Files are written by `write_figure` and `animate` only, both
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

Drawing conventions (READING.md section 1)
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

import functools
import math
import numbers
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spacerobot.errors import DimensionError, ParameterError, check_vector
from spacerobot.model.modes import shape_functions
from spacerobot.results import atomic_write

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
    "animate",
]

#: Resolution of the PNG files [dots per inch].
DPI = 120

#: File names written by `write_chapter4_figures`; ``fig4_2a.png`` is case 1's
#: time-lapse, ``fig4_2b.png`` case 2's, and only one of them is written.
CHAPTER4_FIGURES = (
    "fig4_2a.png", "fig4_2b.png",
    "fig4_3a.png", "fig4_3b.png", "fig4_3c.png",
    "fig4_4.png",
    "fig4_5a.png", "fig4_5b.png", "fig4_5c.png",
    "fig4_6.png", "fig4_7.png",
)

_ROBOT_COLOURS = "Blues"  # robot frames, lighter to darker
_TARGET_COLOURS = "Oranges"  # target frames, lighter to darker
_SHADES = (0.35, 1.0)  # range of the colour maps used, early to late
_TARGET_PATH_COLOUR = "tab:orange"
_OUTPUT_PATH_COLOUR = "0.45"

_CASES = {
    1: "base attitude and arm angles held",
    2: "bang-bang base and arm rotations",
}

_FORCE_NAMES = (  # columns 0..5 of F: symbol, unit
    (r"$F_x$", "N"), (r"$F_y$", "N"),
    (r"$M_0$", "N m"), (r"$M_1$", "N m"), (r"$M_2$", "N m"), (r"$M_3$", "N m"),
)

_ARM_PARTS = {
    "F_disturbance": "Fig. 4.6: disturbance-rejection moments of the arm actuators",
    "F_lqr": "Fig. 4.7: LQR moments of the arm actuators",
    "F_rigid": "Moments of the arm actuators, rigid-body tracking part",
    "F": "Moments of the arm actuators, total",
}


# ----------------------------------------------------------------- geometry


def _rotate(theta, local):
    """``C^T(theta) @ local`` for local vectors stacked in rows, (m, 2) -> (m, 2)."""
    c, s = math.cos(theta), math.sin(theta)
    x, y = local[..., 0], local[..., 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=-1)


@functools.lru_cache(maxsize=32)
def _arm_shapes(n_modes, n_points, length):
    """Abscissae (n_points,) and Phi at them (N, n_points) of one arm, read-only."""
    x = np.linspace(0.0, length, n_points)
    phi = shape_functions(n_modes, x, length)
    x.flags.writeable = False
    phi.flags.writeable = False
    return x, phi


def _check_count(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ParameterError(f"{name} = {value!r}: expected an int >= {minimum}")
    return int(value)


def _check_factor(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value <= 0:
        raise ParameterError(f"{name} = {value!r}: expected a positive finite number")
    return float(value)


def robot_outline(params, q, n_points=41, exaggeration=1.0):
    """Polylines of the robot in one state, in inertial axes [m].

    Parameters
    ----------
    params : spacerobot.Parameters
        Geometry: L0, L1, L2, L3 and n_modes.
    q : array_like, shape (6 + 2N,)
        Generalized coordinates ``[x0, y0, th0, th1, th2, th3, xi1 (N),
        xi2 (N)]``, angles absolute [rad].
    n_points : int, optional
        Number of points along each arm, >= 2.
    exaggeration : float, optional
        Factor applied to the elastic coordinates xi before drawing (1: to
        scale). Joints 2 and 3 and the end-effector move with the
        exaggerated tips, so the drawn output point is `y_e` only when it is 1.

    Returns
    -------
    dict of numpy.ndarray
        ``"base"`` (5, 2): the closed square of side L0 centred on R, turned
        by th0; ``"base_link"`` (2, 2): R to joint 1; ``"arm1"``,
        ``"arm2"`` (n_points, 2): the deformed arms from their roots
        (joints 1 and 2) to their tips (joints 2 and 3); ``"end_effector"``
        (2, 2): joint 3 to the output point; ``"joints"`` (4, 2): joints 1,
        2, 3 and the output point (READING.md section 1, Eq. 4.12).
    """
    N = params.n_modes
    q = check_vector(q, 6 + 2 * N, "q")
    n_points = _check_count(n_points, "n_points", 2)
    k = _check_factor(exaggeration, "exaggeration")
    x0, y0, th0, th1, th2, th3 = q[:6]
    xi1, xi2 = k * q[6:6 + N], k * q[6 + N:]

    R = np.array([x0, y0])
    h = 0.5 * params.L0
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
    base = R + _rotate(th0, corners)
    joint1 = R + _rotate(th0, np.array([0.0, params.L0]))

    x1, phi1 = _arm_shapes(N, n_points, params.L1)
    arm1 = joint1 + _rotate(th1, np.column_stack((x1, xi1 @ phi1)))
    x2, phi2 = _arm_shapes(N, n_points, params.L2)
    arm2_root = arm1[-1]  # joint 2 = root_1 + C1^T [L1, u12]
    arm2 = arm2_root + _rotate(th2, np.column_stack((x2, xi2 @ phi2)))
    joint3 = arm2[-1]  # root_2 + C2^T [L2, u23]
    output = joint3 + _rotate(th3, np.array([params.L3, 0.0]))

    return {
        "base": base,
        "base_link": np.array([R, joint1]),
        "arm1": arm1,
        "arm2": arm2,
        "end_effector": np.array([joint3, output]),
        "joints": np.array([joint1, arm2_root, joint3, output]),
    }


def docking_port(y_t, size):
    """Polyline of the target's docking-port marker, in inertial axes [m].

    Parameters
    ----------
    y_t : array_like, shape (3,)
        Target pose ``[x, y, th]`` [m, m, rad].
    size : float
        Scale of the marker [m] (the plots use L3).

    Returns
    -------
    numpy.ndarray, shape (7, 2)
        A cup of width size/2 and depth size/4 opening towards the target's
        -x axis, a NaN row (a break in the line), then a stem of length
        size/2 along its +x axis. The docked output point sits at the bottom
        of the cup.
    """
    y_t = check_vector(y_t, 3, "y_t")
    size = _check_factor(size, "size")
    d, w = 0.25 * size, 0.25 * size
    local = np.array([[-d, w], [0.0, w], [0.0, -w], [-d, -w],
                      [np.nan, np.nan], [0.0, 0.0], [2.0 * d, 0.0]])
    return y_t[:2] + _rotate(y_t[2], local)


# ------------------------------------------------------------ results access


def _series(results, key, columns=None, length=None):
    """``results[key]`` as a float array of shape (length,) or (length, columns)."""
    if not isinstance(results, Mapping) and not hasattr(results, "files"):
        raise TypeError(f"results: expected a mapping of arrays, got {type(results).__name__}")
    if key not in results:
        raise KeyError(f"results has no {key!r}: expected the keys of a simulation result")
    a = np.asarray(results[key], dtype=float)
    if columns is None:
        ok = a.ndim == 1
        expected = "(K+1,)" if length is None else f"({length},)"
    else:
        ok = a.ndim == 2 and (columns == "n" or a.shape[1] == columns)
        expected = f"(K+1, {columns})" if length is None else f"({length}, {columns})"
    if not ok or (length is not None and a.shape[0] != length):
        raise DimensionError(f"results[{key!r}]: expected shape {expected}, got {a.shape}")
    return a


def _time(results):
    t = _series(results, "t")
    if t.shape[0] < 1:
        raise DimensionError("results['t']: expected at least one sample, got none")
    return t


def _generalized(results, key, t):
    """An (K+1, n) array of generalized quantities and N, checked against each other."""
    a = _series(results, key, "n", t.shape[0])
    n = a.shape[1]
    if n < 8 or n % 2:
        raise DimensionError(f"results[{key!r}]: expected n = 6 + 2N >= 8 columns, got {n}")
    return a, (n - 6) // 2


def _nearest(t, times):
    """Indices of the samples of t nearest to each of `times` (t increasing)."""
    if t.shape[0] == 1:
        return np.zeros(len(times), dtype=int)
    i = np.clip(np.searchsorted(t, times), 1, t.shape[0] - 1)
    left_closer = (times - t[i - 1]) <= (t[i] - times)
    return np.where(left_closer, i - 1, i)


# ----------------------------------------------------------- figure helpers


def _new_figure(figsize, nrows=1, ncols=1, title=""):
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if title:
        fig.suptitle(title)
    return fig, axes


def _with_case(title, case):
    return title if case is None else f"{title} (case {case})"


def _exaggeration_note(k):
    return "" if k == 1.0 else f" (deflections exaggerated \u00d7{k:g})"


def _shades(name, count):
    cmap = colormaps[name]
    return [cmap(s) for s in np.linspace(*_SHADES, count)] if count > 1 else [cmap(_SHADES[1])]


def _finish_axes(ax, ylabel, xlabel="t [s]", outside=False):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if outside:  # many curves: keep the legend off the data
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
    else:
        ax.legend(loc="best", fontsize="small")


def _differs(a, b):
    scale = max(float(np.nanmax(np.abs(a), initial=0.0)), float(np.nanmax(np.abs(b), initial=0.0)))
    return not np.allclose(a, b, rtol=1e-9, atol=1e-12 * scale, equal_nan=True)


def _draw_robot(ax, outline, colour, label=None):
    ax.fill(*outline["base"].T, color=colour, alpha=0.25, linewidth=0)
    ax.plot(*outline["base"].T, color=colour, linewidth=1.2, label=label)
    for key in ("base_link", "arm1", "arm2"):
        ax.plot(*outline[key].T, color=colour, linewidth=1.5)
    ax.plot(*outline["end_effector"].T, color=colour, linewidth=2.5, solid_capstyle="butt")
    ax.plot(*outline["joints"][:3].T, linestyle="none", marker="o", markersize=3, color=colour)


# ---------------------------------------------------------------- figures


def time_lapse(results, params, n_frames=8, title=None, exaggeration=1.0):
    """The robot at evenly spaced times and the target's motion (Figs. 3.1a-b, 4.2a-b).

    Parameters
    ----------
    results : mapping
        A simulation result with ``t``, ``q``, ``y_t`` (and ``y_e``, drawn
        when present).
    params : spacerobot.Parameters
        Robot geometry; ``params.n_modes`` must match ``q``.
    n_frames : int, optional
        Number of robot drawings, at times evenly spaced from the first to
        the last sample (the nearest samples are drawn), lighter to darker.
    title : str, optional
        Figure title; the default names Fig. 4.2. A note is appended when
        `exaggeration` is not 1.
    exaggeration : float, optional
        Factor on the elastic coordinates (1: to scale), see `robot_outline`.

    Returns
    -------
    matplotlib.figure.Figure
        Equal-aspect axes in metres: the robot drawings, the target
        trajectory (dashed) and its docking port at the drawn times, the
        end-effector path (grey), and a colour bar of the drawn times.
    """
    t = _time(results)
    q, N = _generalized(results, "q", t)
    if N != params.n_modes:
        raise DimensionError(f"results['q']: {q.shape[1]} columns are N = {N} modes per arm, "
                             f"but params.n_modes = {params.n_modes}")
    y_t = _series(results, "y_t", 3, t.shape[0])
    n_frames = _check_count(n_frames, "n_frames", 1)
    k = _check_factor(exaggeration, "exaggeration")
    title = "Fig. 4.2: time-lapse of the robot and the target" if title is None else title

    times = np.linspace(t[0], t[-1], n_frames)
    frames = np.unique(_nearest(t, times))
    robot_colours = _shades(_ROBOT_COLOURS, len(frames))
    target_colours = _shades(_TARGET_COLOURS, len(frames))

    fig, axes = _new_figure((7.5, 7.5), title=title + _exaggeration_note(k))
    ax = axes[0, 0]
    ax.plot(y_t[:, 0], y_t[:, 1], linestyle="--", color=_TARGET_PATH_COLOUR, linewidth=1.2,
            label="target trajectory")
    if "y_e" in results:
        y_e = _series(results, "y_e", 3, t.shape[0])
        ax.plot(y_e[:, 0], y_e[:, 1], color=_OUTPUT_PATH_COLOUR, linewidth=0.8,
                label="end-effector path")
    for j, (i, rc, tc) in enumerate(zip(frames, robot_colours, target_colours)):
        last = j == len(frames) - 1
        _draw_robot(ax, robot_outline(params, q[i], exaggeration=k), rc,
                    label="robot" if last else None)
        ax.plot(*docking_port(y_t[i], params.L3).T, color=tc, linewidth=1.8,
                label="target (docking port)" if last else None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")

    # One colour patch per drawn time, ticked at that time.
    drawn = t[frames]
    if len(drawn) > 1:
        mid = 0.5 * (drawn[1:] + drawn[:-1])
        bounds = np.concatenate(([2 * drawn[0] - mid[0]], mid, [2 * drawn[-1] - mid[-1]]))
    else:
        bounds = np.array([drawn[0] - 0.5, drawn[0] + 0.5])
    mappable = ScalarMappable(BoundaryNorm(bounds, len(drawn)), ListedColormap(robot_colours))
    bar = fig.colorbar(mappable, ax=ax, orientation="horizontal", ticks=drawn, shrink=0.8,
                       aspect=40, pad=0.02)
    bar.ax.set_xticklabels([f"{v:.2f}" for v in drawn])
    bar.set_label("t [s] of the drawings (light to dark)")
    return fig


def tracking_errors(results, case=None):
    """Tracking error e = y_t - y_e and its rate versus time (Figs. 4.3a-c).

    Parameters
    ----------
    results : mapping
        A simulation result with ``t``, ``e``, ``ed``.
    case : int, optional
        Example case, named in the titles when given.

    Returns
    -------
    list of matplotlib.figure.Figure
        Three figures (x, y, th), each with e (top) and ed (bottom).
    """
    t = _time(results)
    e = _series(results, "e", 3, t.shape[0])
    ed = _series(results, "ed", 3, t.shape[0])
    parts = (("a", "x", "x", "m", "m/s"), ("b", "y", "y", "m", "m/s"),
             ("c", "\u03b8", r"\theta", "rad", "rad/s"))
    figures = []
    for col, (letter, word, sym, unit, rate_unit) in enumerate(parts):
        fig, axes = _new_figure((7.0, 6.0), 2, 1, _with_case(
            f"Fig. 4.3{letter}: tracking error in {word} and its rate", case))
        top, bottom = axes[:, 0]
        top.plot(t, e[:, col], color="C0", label=rf"$e_{{{sym}}} = {sym}_t - {sym}_e$")
        _finish_axes(top, rf"$e_{{{sym}}}$ [{unit}]")
        bottom.plot(t, ed[:, col], color="C1", label=rf"$\dot e_{{{sym}}}$")
        _finish_axes(bottom, rf"$\dot e_{{{sym}}}$ [{rate_unit}]")
        figures.append(fig)
    return figures


def tip_deflections(results, case=None):
    """Tip elastic displacements u12 and u23 versus time (Fig. 4.4).

    Parameters
    ----------
    results : mapping
        A simulation result with ``t``, ``u12``, ``u23``.
    case : int, optional
        Example case, named in the title when given.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = _time(results)
    u12 = _series(results, "u12", None, t.shape[0])
    u23 = _series(results, "u23", None, t.shape[0])
    fig, axes = _new_figure((7.0, 4.5), title=_with_case(
        "Fig. 4.4: tip elastic displacements of the arms", case))
    ax = axes[0, 0]
    ax.plot(t, u12, label=r"$u_{12}$ (tip of arm 1)")
    ax.plot(t, u23, label=r"$u_{23}$ (tip of arm 2)")
    _finish_axes(ax, "tip deflection [m]")
    return fig


def rigid_forces(results, case=None):
    """Rigid-body tracking forces and torques versus time (Figs. 4.5a-c).

    Parameters
    ----------
    results : mapping
        A simulation result with ``t``, ``F_rigid`` and ``F``.
    case : int, optional
        Example case, named in the titles when given.

    Returns
    -------
    list of matplotlib.figure.Figure
        (a) Fx, Fy [N]; (b) M0, M1; (c) M2, M3 [N m] of ``F_rigid``
        (solid), with the total ``F`` dashed where it differs.
    """
    t = _time(results)
    F_rigid, _ = _generalized(results, "F_rigid", t)
    F, _ = _generalized(results, "F", t)
    if F.shape != F_rigid.shape:
        raise DimensionError(f"results['F']: expected shape {F_rigid.shape} like "
                             f"results['F_rigid'], got {F.shape}")
    parts = (("a", "base thrusts", (0, 1)), ("b", "base and shoulder torques", (2, 3)),
             ("c", "elbow and wrist torques", (4, 5)))
    figures = []
    for letter, words, cols in parts:
        fig, axes = _new_figure((7.0, 4.5), title=_with_case(
            f"Fig. 4.5{letter}: rigid-body tracking {words}", case))
        ax = axes[0, 0]
        for colour, c in zip(("C0", "C1"), cols):
            name = _FORCE_NAMES[c][0]
            ax.plot(t, F_rigid[:, c], color=colour, label=f"{name}, rigid-body tracking")
            if _differs(F[:, c], F_rigid[:, c]):
                ax.plot(t, F[:, c], color=colour, linestyle="--", linewidth=1.0,
                        label=f"{name}, total")
        _finish_axes(ax, f"{'force' if letter == 'a' else 'torque'} [{_FORCE_NAMES[cols[0]][1]}]",
                     outside=True)
        figures.append(fig)
    return figures


def arm_torques(results, part, case=None):
    """Moments of the N actuators of each arm versus time (Figs. 4.6, 4.7).

    Parameters
    ----------
    results : mapping
        A simulation result with ``t`` and `part`.
    part : {"F_disturbance", "F_lqr", "F_rigid", "F"}
        Which forces: disturbance rejection (Fig. 4.6), LQR (Fig. 4.7), the
        rigid-body tracking part or the total.
    case : int, optional
        Example case, named in the title when given.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, arm 1 (tau1) above arm 2 (tau2) [N m].
    """
    if part not in _ARM_PARTS:
        raise ParameterError(f"part = {part!r}: expected one of {', '.join(map(repr, _ARM_PARTS))}")
    t = _time(results)
    F, N = _generalized(results, part, t)
    fig, axes = _new_figure((7.0, 6.0), 2, 1, _with_case(_ARM_PARTS[part], case))
    for arm, ax in enumerate(axes[:, 0], start=1):
        block = F[:, 6 + (arm - 1) * N:6 + arm * N]
        for j in range(N):
            ax.plot(t, block[:, j], label=rf"$\tau_{{{arm},{j + 1}}}$ (actuator {j + 1})")
        ax.set_title(f"arm {arm}", fontsize="medium")
        _finish_axes(ax, f"moment, arm {arm} [N m]", outside=True)
    return fig


def force_comparison(results_a, results_b, labels=("continuous time", "discrete time")):
    """Control forces of the original tracking law in two runs (Fig. 4.1).

    Parameters
    ----------
    results_a, results_b : mapping
        Two simulation results with ``t`` and ``F``: the continuous-time run
        (drawn solid) and the discrete-time one (dashed), Sec. 4.1.1.
    labels : pair of str, optional
        Legend names of the two runs.

    Returns
    -------
    matplotlib.figure.Figure
        Six panels: Fx, Fy [N], M0, M1, M2, M3 [N m].
    """
    if isinstance(labels, str) or len(labels) != 2:
        raise ParameterError(f"labels = {labels!r}: expected two names")
    runs = []
    for results in (results_a, results_b):
        t = _time(results)
        F, _ = _generalized(results, "F", t)
        runs.append((t, F))
    fig, axes = _new_figure((10.0, 8.5), 3, 2, (
        f"Fig. 4.1: original tracking law, {labels[0]} (solid) vs {labels[1]} (dashed)"))
    for c, ax in enumerate(axes.ravel()):
        name, unit = _FORCE_NAMES[c]
        (ta, Fa), (tb, Fb) = runs
        ax.plot(ta, Fa[:, c], color="C0", label=f"{name}, {labels[0]}")
        ax.plot(tb, Fb[:, c], color="C3", linestyle="--", linewidth=1.0,
                label=f"{name}, {labels[1]}")
        _finish_axes(ax, f"{name} [{unit}]")
    return fig


# ------------------------------------------------------------------ files


def write_figure(fig, path, dpi=DPI):
    """Save a figure atomically; the format comes from the suffix of `path`.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
        Destination; its folder must exist. Without a suffix, PNG.
    dpi : float, optional
        Resolution [dots per inch].

    Returns
    -------
    pathlib.Path
        `path`.
    """
    fmt = Path(path).suffix[1:].lower() or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi))


def write_chapter4_figures(results, params, out_dir, case, exaggeration=1.0):
    """Write the figures of the example of Sec. 4.3 as PNG files.

    Parameters
    ----------
    results : mapping
        A simulation result of the modified tracking and vibration control.
    params : spacerobot.Parameters
        Robot geometry.
    out_dir : str or os.PathLike
        Folder, created if missing.
    case : {1, 2}
        Example case: 1 writes ``fig4_2a.png``, 2 writes ``fig4_2b.png``.
    exaggeration : float, optional
        Factor on the deflections in the time-lapse (1: to scale).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order ``fig4_2a|b, fig4_3a, fig4_3b,
        fig4_3c, fig4_4, fig4_5a, fig4_5b, fig4_5c, fig4_6, fig4_7``.
    """
    if case not in _CASES or isinstance(case, bool):
        raise ParameterError(f"case = {case!r}: expected 1 or 2")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    letter = "a" if case == 1 else "b"
    figures = [(f"fig4_2{letter}.png", time_lapse(
        results, params, title=f"Fig. 4.2{letter}: time-lapse, case {case} ({_CASES[case]})",
        exaggeration=exaggeration))]
    figures += [(f"fig4_3{x}.png", f) for x, f in zip("abc", tracking_errors(results, case))]
    figures.append(("fig4_4.png", tip_deflections(results, case)))
    figures += [(f"fig4_5{x}.png", f) for x, f in zip("abc", rigid_forces(results, case))]
    figures.append(("fig4_6.png", arm_torques(results, "F_disturbance", case)))
    figures.append(("fig4_7.png", arm_torques(results, "F_lqr", case)))
    return [write_figure(fig, out / name) for name, fig in figures]


def animate(results, params, path, fps=20, duration=None, exaggeration=1.0, dpi=80):
    """Write a GIF of the robot and the target, atomically.

    Parameters
    ----------
    results : mapping
        A simulation result with ``t``, ``q``, ``y_t`` (and ``y_e``, traced
        up to the current frame when present; the trace is the computed
        output, not exaggerated).
    params : spacerobot.Parameters
        Robot geometry.
    path : str or os.PathLike
        Destination, usually ``animation.gif``; its folder must exist.
    fps : float, optional
        Frames per second of the GIF.
    duration : float, optional
        Playing time of the GIF [s]; the default is the simulated time (real
        time). The whole run is shown either way: ``round(duration * fps) +
        1`` frames at evenly spaced simulated times (the nearest samples).
    exaggeration : float, optional
        Factor on the elastic coordinates (1: to scale), see `robot_outline`.
    dpi : float, optional
        Resolution of the 6 x 6 inch frames.

    Returns
    -------
    pathlib.Path
        `path`.
    """
    t = _time(results)
    q, N = _generalized(results, "q", t)
    if N != params.n_modes:
        raise DimensionError(f"results['q']: {q.shape[1]} columns are N = {N} modes per arm, "
                             f"but params.n_modes = {params.n_modes}")
    y_t = _series(results, "y_t", 3, t.shape[0])
    y_e = _series(results, "y_e", 3, t.shape[0]) if "y_e" in results else None
    fps = _check_factor(fps, "fps")
    k = _check_factor(exaggeration, "exaggeration")
    span = float(t[-1] - t[0])
    duration = span if duration is None else _check_factor(duration, "duration")
    n_frames = max(1, int(round(duration * fps)) + 1) if span > 0 else 1
    frames = _nearest(t, np.linspace(t[0], t[-1], n_frames))

    outlines = [robot_outline(params, q[i], exaggeration=k) for i in frames]
    ports = [docking_port(y_t[i], params.L3) for i in frames]
    points = np.vstack([np.vstack(list(o.values())) for o in outlines] + ports + [y_t[:, :2]])
    lo, hi = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
    centre, half = 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo)) + 0.5 * params.L3

    fig = Figure(figsize=(6.0, 6.0), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title("Robot and target" + _exaggeration_note(k))
    robot_colour = colormaps[_ROBOT_COLOURS](_SHADES[1])
    target_colour = colormaps[_TARGET_COLOURS](0.8)
    ax.plot(y_t[:, 0], y_t[:, 1], linestyle="--", color=_TARGET_PATH_COLOUR, linewidth=1.0,
            label="target trajectory")
    (trace,) = ax.plot([], [], color=_OUTPUT_PATH_COLOUR, linewidth=0.8, label="end-effector path")
    (base_fill,) = ax.fill([0.0], [0.0], color=robot_colour, alpha=0.25, linewidth=0)
    lines = {key: ax.plot([], [], color=robot_colour, linewidth=width)[0]
             for key, width in (("base", 1.2), ("base_link", 1.5), ("arm1", 1.5), ("arm2", 1.5),
                                ("end_effector", 2.5))}
    (joints,) = ax.plot([], [], linestyle="none", marker="o", markersize=3, color=robot_colour)
    (port,) = ax.plot([], [], color=target_colour, linewidth=1.8, label="target (docking port)")
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top")
    ax.legend(handles=[Line2D([], [], color=robot_colour, label="robot"), port,
                       ax.lines[0], trace], loc="lower right", fontsize="small")

    def update(j):
        o = outlines[j]
        base_fill.set_xy(o["base"])
        for key, line in lines.items():
            line.set_data(*o[key].T)
        joints.set_data(*o["joints"][:3].T)
        port.set_data(*ports[j].T)
        if y_e is not None:
            trace.set_data(*y_e[:frames[j] + 1, :2].T)
        clock.set_text(f"t = {t[frames[j]]:.2f} s")
        return []

    # Lay the figure out once (the limits are fixed) instead of at every frame.
    update(0)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    animation = FuncAnimation(fig, update, frames=len(frames), interval=1000.0 / fps,
                              repeat=False, cache_frame_data=False)
    return atomic_write(
        path, lambda tmp: animation.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi))


# ------------------------------------------------------------- Chapter 3


def _force_name(c, N):
    """Label of column c of F = [Fx, Fy, M0..M3, tau1 (N), tau2 (N)]."""
    if c < 6:
        return _FORCE_NAMES[c][0]
    arm, j = (1, c - 5) if c < 6 + N else (2, c - 5 - N)
    return rf"$\tau_{{{arm},{j}}}$"


def _series_figure(title, t, curves, ylabel):
    """One panel: curves is a list of (label, values, linestyle)."""
    fig, axes = _new_figure((7.0, 4.5), title=title)
    ax = axes[0, 0]
    for k, (label, values, style) in enumerate(curves):
        ax.plot(t, values, linestyle=style, color=f"C{k % 10}" if style == "-" else None,
                label=label)
    _finish_axes(ax, ylabel, outside=len(curves) > 4)
    return fig


def _paired_figure(title, t, solid, dashed, labels, ylabel):
    """Controlled (solid) against uncontrolled (dashed) responses, one colour per quantity."""
    fig, axes = _new_figure((7.0, 4.5), title=title)
    ax = axes[0, 0]
    for k, label in enumerate(labels):
        ax.plot(t, solid[:, k], color=f"C{k}", label=f"{label}, controlled")
        ax.plot(t, dashed[:, k], color=f"C{k}", linestyle="--", linewidth=1.0,
                label=f"{label}, uncontrolled")
    _finish_axes(ax, ylabel, outside=True)
    return fig


def write_chapter3_figures(data, params, out_dir, case):
    """Write the figures of the known-target example of Sec. 3.4 as PNG files.

    Parameters
    ----------
    data : mapping
        ``t`` (K,), ``q`` (K, n) the planned rigid motion with zero elastic
        part, ``y_t`` (K, 3) the desired output [x, y, th3], ``F0`` (K, n) the
        zero-order real forces, ``t1`` (S,), ``x_uncontrolled`` and
        ``x_controlled`` (S, 2n) first-order states, ``F_rejection`` and
        ``F_lqr`` (S, n) the first-order real forces.
    params : spacerobot.Parameters
    out_dir : str or os.PathLike
    case : {1, 2}

    Returns
    -------
    list of pathlib.Path: fig3_1a|b, fig3_2a-c, fig3_3a-d, fig3_4, fig3_5a-d.
    """
    if case not in _CASES or isinstance(case, bool):
        raise ParameterError(f"case = {case!r}: expected 1 or 2")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = data["q"].shape[1]
    N = (n - 6) // 2
    t, t1 = np.asarray(data["t"]), np.asarray(data["t1"])
    letter = "a" if case == 1 else "b"
    lapse = {"t": t, "q": data["q"], "y_t": data["y_t"], "y_e": data["y_t"]}
    figures = [(f"fig3_1{letter}.png", time_lapse(
        lapse, params, title=f"Fig. 3.1{letter}: optimal robot configuration trajectory, case {case}"))]
    F0 = np.asarray(data["F0"])
    groups = (("a", "base thrusts", (0, 1), "force [N]"), ("b", "base and shoulder torques", (2, 3),
              "torque [N m]"), ("c", "elbow and wrist torques", (4, 5), "torque [N m]"))
    for x, words, cols, unit in groups:
        figures.append((f"fig3_2{x}.png", _series_figure(
            f"Fig. 3.2{x}: zero-order {words}, case {case}", t,
            [(_force_name(c, N), F0[:, c], "-") for c in cols], unit)))
    xu, xc = np.asarray(data["x_uncontrolled"]), np.asarray(data["x_controlled"])
    from spacerobot.model.modes import arm_integrals
    tip1, tip2 = arm_integrals(params, 1).tip, arm_integrals(params, 2).tip

    def tips(x):
        return np.c_[x[:, 6:6 + N] @ tip1, x[:, 6 + N:n] @ tip2]

    figures.append(("fig3_3a.png", _paired_figure(
        f"Fig. 3.3a: first-order base translations, case {case}", t1, xc[:, :2], xu[:, :2],
        ["x10", "y10"], "perturbation [m]")))
    figures.append(("fig3_3b.png", _paired_figure(
        f"Fig. 3.3b: first-order angle perturbations, case {case}", t1, xc[:, 2:6], xu[:, 2:6],
        ["th10", "th11", "th12", "th13"], "perturbation [rad]")))
    figures.append(("fig3_3c.png", _paired_figure(
        f"Fig. 3.3c: tip elastic displacement of arm 1, case {case}", t1, tips(xc)[:, :1],
        tips(xu)[:, :1], ["u12"], "displacement [m]")))
    figures.append(("fig3_3d.png", _paired_figure(
        f"Fig. 3.3d: tip elastic displacement of arm 2, case {case}", t1, tips(xc)[:, 1:],
        tips(xu)[:, 1:], ["u23"], "displacement [m]")))
    Fp, Fc = np.asarray(data["F_rejection"]), np.asarray(data["F_lqr"])
    figures.append(("fig3_4.png", _series_figure(
        f"Fig. 3.4: first-order disturbance-rejection torques, case {case}", t1,
        [(_force_name(c, N), Fp[:, c], "-") for c in range(4, n)], "torque [N m]")))
    for x, words, cols, unit in groups:
        figures.append((f"fig3_5{x}.png", _series_figure(
            f"Fig. 3.5{x}: first-order LQR {words}, case {case}", t1,
            [(_force_name(c, N), Fc[:, c], "-") for c in cols], unit)))
    figures.append(("fig3_5d.png", _series_figure(
        f"Fig. 3.5d: first-order LQR actuator torques, case {case}", t1,
        [(_force_name(c, N), Fc[:, c], "-") for c in range(6, n)], "torque [N m]")))
    return [write_figure(fig, out / name) for name, fig in figures]
