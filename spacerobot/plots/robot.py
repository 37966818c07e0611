"""The robot and its target drawn to scale: outlines, the time-lapse (Figs. 3.1, 4.2) and the
animation."""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spacerobot.errors import DimensionError, check_vector
from spacerobot.plots.common import (
    OUTPUT_PATH_COLOUR,
    ROBOT_COLOURS,
    SHADES,
    TARGET_COLOURS,
    TARGET_PATH_COLOUR,
    arm_shapes,
    check_at_least,
    check_factor,
    draw_robot,
    exaggeration_note,
    generalized,
    nearest,
    new_figure,
    rotate,
    sample_times,
    series,
    shades,
)
from spacerobot.simulation.results import atomic_write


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
        2, 3 and the output point (docs/model.md §1, Eq. 4.12).
    """
    N = params.n_modes
    q = check_vector(q, 6 + 2 * N, "q")
    n_points = check_at_least(n_points, "n_points", 2)
    k = check_factor(exaggeration, "exaggeration")
    x0, y0, th0, th1, th2, th3 = q[:6]
    xi1, xi2 = k * q[6 : 6 + N], k * q[6 + N :]

    R = np.array([x0, y0])
    h = 0.5 * params.L0
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
    base = R + rotate(th0, corners)
    joint1 = R + rotate(th0, np.array([0.0, params.L0]))

    x1, phi1 = arm_shapes(N, n_points, params.L1)
    arm1 = joint1 + rotate(th1, np.column_stack((x1, xi1 @ phi1)))
    x2, phi2 = arm_shapes(N, n_points, params.L2)
    arm2_root = arm1[-1]  # joint 2 = root_1 + C1^T [L1, u12]
    arm2 = arm2_root + rotate(th2, np.column_stack((x2, xi2 @ phi2)))
    joint3 = arm2[-1]  # root_2 + C2^T [L2, u23]
    output = joint3 + rotate(th3, np.array([params.L3, 0.0]))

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
    size = check_factor(size, "size")
    d, w = 0.25 * size, 0.25 * size
    local = np.array(
        [[-d, w], [0.0, w], [0.0, -w], [-d, -w], [np.nan, np.nan], [0.0, 0.0], [2.0 * d, 0.0]]
    )
    return y_t[:2] + rotate(y_t[2], local)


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
    t = sample_times(results)
    q, N = generalized(results, "q", t)
    if N != params.n_modes:
        raise DimensionError(
            f"results['q']: {q.shape[1]} columns are N = {N} modes per arm, "
            f"but params.n_modes = {params.n_modes}"
        )
    y_t = series(results, "y_t", 3, t.shape[0])
    n_frames = check_at_least(n_frames, "n_frames", 1)
    k = check_factor(exaggeration, "exaggeration")
    title = "Fig. 4.2: time-lapse of the robot and the target" if title is None else title

    times = np.linspace(t[0], t[-1], n_frames)
    frames = np.unique(nearest(t, times))
    robot_colours = shades(ROBOT_COLOURS, len(frames))
    target_colours = shades(TARGET_COLOURS, len(frames))

    fig, axes = new_figure((7.5, 7.5), title=title + exaggeration_note(k))
    ax = axes[0, 0]
    ax.plot(
        y_t[:, 0],
        y_t[:, 1],
        linestyle="--",
        color=TARGET_PATH_COLOUR,
        linewidth=1.2,
        label="target trajectory",
    )
    if "y_e" in results:
        y_e = series(results, "y_e", 3, t.shape[0])
        ax.plot(
            y_e[:, 0], y_e[:, 1], color=OUTPUT_PATH_COLOUR, linewidth=0.8, label="end-effector path"
        )
    for j, (i, rc, tc) in enumerate(zip(frames, robot_colours, target_colours)):
        last = j == len(frames) - 1
        draw_robot(
            ax, robot_outline(params, q[i], exaggeration=k), rc, label="robot" if last else None
        )
        ax.plot(
            *docking_port(y_t[i], params.L3).T,
            color=tc,
            linewidth=1.8,
            label="target (docking port)" if last else None,
        )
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
    bar = fig.colorbar(
        mappable, ax=ax, orientation="horizontal", ticks=drawn, shrink=0.8, aspect=40, pad=0.02
    )
    bar.ax.set_xticklabels([f"{v:.2f}" for v in drawn])
    bar.set_label("t [s] of the drawings (light to dark)")
    return fig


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
    t = sample_times(results)
    q, N = generalized(results, "q", t)
    if N != params.n_modes:
        raise DimensionError(
            f"results['q']: {q.shape[1]} columns are N = {N} modes per arm, "
            f"but params.n_modes = {params.n_modes}"
        )
    y_t = series(results, "y_t", 3, t.shape[0])
    y_e = series(results, "y_e", 3, t.shape[0]) if "y_e" in results else None
    fps = check_factor(fps, "fps")
    k = check_factor(exaggeration, "exaggeration")
    span = float(t[-1] - t[0])
    duration = span if duration is None else check_factor(duration, "duration")
    n_frames = max(1, int(round(duration * fps)) + 1) if span > 0 else 1
    frames = nearest(t, np.linspace(t[0], t[-1], n_frames))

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
    ax.set_title("Robot and target" + exaggeration_note(k))
    robot_colour = colormaps[ROBOT_COLOURS](SHADES[1])
    target_colour = colormaps[TARGET_COLOURS](0.8)
    ax.plot(
        y_t[:, 0],
        y_t[:, 1],
        linestyle="--",
        color=TARGET_PATH_COLOUR,
        linewidth=1.0,
        label="target trajectory",
    )
    (trace,) = ax.plot([], [], color=OUTPUT_PATH_COLOUR, linewidth=0.8, label="end-effector path")
    (base_fill,) = ax.fill([0.0], [0.0], color=robot_colour, alpha=0.25, linewidth=0)
    lines = {
        key: ax.plot([], [], color=robot_colour, linewidth=width)[0]
        for key, width in (
            ("base", 1.2),
            ("base_link", 1.5),
            ("arm1", 1.5),
            ("arm2", 1.5),
            ("end_effector", 2.5),
        )
    }
    (joints,) = ax.plot([], [], linestyle="none", marker="o", markersize=3, color=robot_colour)
    (port,) = ax.plot([], [], color=target_colour, linewidth=1.8, label="target (docking port)")
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top")
    ax.legend(
        handles=[Line2D([], [], color=robot_colour, label="robot"), port, ax.lines[0], trace],
        loc="lower right",
        fontsize="small",
    )

    def update(j):
        o = outlines[j]
        base_fill.set_xy(o["base"])
        for key, line in lines.items():
            line.set_data(*o[key].T)
        joints.set_data(*o["joints"][:3].T)
        port.set_data(*ports[j].T)
        if y_e is not None:
            trace.set_data(*y_e[: frames[j] + 1, :2].T)
        clock.set_text(f"t = {t[frames[j]]:.2f} s")
        return []

    # Lay the figure out once (the limits are fixed) instead of at every frame.
    update(0)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    animation = FuncAnimation(
        fig, update, frames=len(frames), interval=1000.0 / fps, repeat=False, cache_frame_data=False
    )
    return atomic_write(
        path, lambda tmp: animation.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
    )
