"""Figures of a spatial run (docs/spatial.md §6): a 3-D time-lapse, the response, an
animation, and a spatial Chapter 4 run's pose errors, inputs and tip deflections
(docs/spatial_control.md, "Spatial scenarios")."""

from __future__ import annotations

import numpy as np

from spacerobot.plots.common import finish_axes, new_figure, shades, write_figure
from spacerobot.simulation.results import atomic_write

__all__ = [
    "write_timelapse",
    "write_response",
    "write_animation",
    "write_pose_errors",
    "write_pose_inputs",
    "write_tip_deflections",
    "write_pose_figures",
]


def _frames(result, count):
    n = result.t.size
    return np.unique(np.linspace(0, n - 1, count).round().astype(int))


def _draw(ax, robot, q, colour, alpha=1.0, label=None):
    pts = robot.frames(q)[:, :3, 3]
    ax.plot(*pts[:1].T, marker="s", markersize=7, color=colour, alpha=alpha, linestyle="none",
            label=label)  # fmt: skip
    ax.plot(*pts[:2].T, color=colour, alpha=alpha, linewidth=1, linestyle=":")  # the mount
    for line in robot.link_points(q):
        ax.plot(*line.T, color=colour, alpha=alpha, linewidth=2)
    ax.plot(*pts[1:-1].T, marker="o", markersize=2.5, color=colour, alpha=alpha,
            linestyle="none")  # fmt: skip


def _equal(ax, points):
    lo, hi = points.min(0), points.max(0)
    c, r = (lo + hi) / 2, max((hi - lo).max() / 2, 1e-3) * 1.05
    ax.set(xlim=(c[0] - r, c[0] + r), ylim=(c[1] - r, c[1] + r), zlim=(c[2] - r, c[2] + r))
    ax.set_box_aspect((1, 1, 1))
    ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]")


def _all_points(robot, result, idx):
    return np.vstack(
        [np.vstack([robot.frames(result.q[k])[:, :3, 3]] + robot.link_points(result.q[k]))
         for k in idx]
    )  # fmt: skip


def write_timelapse(robot, result, path, count=7, title=""):
    """The robot at `count` times of the run, lighter to darker, in 3-D."""
    fig = new_figure((7, 6.5), title=title)[0]
    fig.clear()
    ax = fig.add_subplot(projection="3d")
    idx = _frames(result, count)
    colours = shades("viridis", len(idx))
    for c, k in zip(colours, idx):
        _draw(ax, robot, result.q[k], c, label=f"t = {result.t[k]:.1f} s")
    _equal(ax, _all_points(robot, result, idx))
    ax.legend(loc="upper left", fontsize="small")
    if title:
        fig.suptitle(title)
    return write_figure(fig, path)


def write_response(robot, result, pose, path, title=""):
    """Joint errors, the flexible links' tip deflections in both planes and the base's
    attitude (angle of its rotation from the start) against time."""
    fig, axes = new_figure((8, 8), 3, 1, title=title)
    t, q = result.t, result.q
    L = robot.model.n_links
    ax = axes[0, 0]
    for i in range(L):
        ax.plot(t, q[:, 7 + i] - pose[i], label=f"th{i + 1}")
    finish_axes(ax, "joint error [rad]", outside=True)
    ax = axes[1, 0]
    tips = np.array([robot.tip_deflections(x).reshape(-1, 2) for x in q])
    names = [lk.name for lk in robot.description.links if lk.flexible]
    for j, name in enumerate(names):
        ax.plot(t, tips[:, j, 0], label=f"{name}: along y")
        ax.plot(t, tips[:, j, 1], linestyle="--", label=f"{name}: along z")
    finish_axes(ax, "tip deflection [m]", outside=True)
    ax = axes[2, 0]
    quat = q[:, 3:7]
    dot = np.clip(np.abs(quat @ quat[0]), 0.0, 1.0)
    ax.plot(t, np.degrees(2 * np.arccos(dot)), label="base rotation from the start")
    ax.plot(t, np.linalg.norm(q[:, :3] - q[0, :3], axis=1), label="base drift [m]")
    finish_axes(ax, "[deg], [m]", outside=True)
    return write_figure(fig, path)


def write_animation(robot, result, path, fps=5, seconds=None, title="", dpi=72):
    """A GIF of the run, `fps` frames a simulated second, played in real time (Pillow's
    writer, as matplotlib ships it)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig = new_figure((4.8, 4.8))[0]
    fig.clear()
    ax = fig.add_subplot(projection="3d")
    dt = result.t[1] - result.t[0] if result.t.size > 1 else 1.0
    step = max(1, int(round(1.0 / (fps * dt))))
    idx = np.arange(0, result.t.size, step)
    if seconds is not None:
        idx = idx[result.t[idx] <= seconds]
    box = _all_points(robot, result, idx[:: max(1, len(idx) // 20)])

    def frame(j):
        ax.clear()
        k = idx[j]
        _draw(ax, robot, result.q[k], "tab:blue")
        _equal(ax, box)
        ax.set_title(f"{title}  t = {result.t[k]:.1f} s")

    anim = FuncAnimation(fig, frame, frames=len(idx))
    atomic_write(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi))
    return path


def write_pose_errors(result, path, title=""):
    """A Chapter 4 run's pose error per axis: position p_t - p_e and attitude (the rotation
    vector), at the sample times."""
    fig, axes = new_figure((8, 6), 2, 1, title=title)
    e = result.logs["e"]
    t = result.t[: len(e)]
    for i, axis in enumerate("xyz"):
        axes[0, 0].plot(t, e[:, i], label=f"e_{axis}")
        axes[1, 0].plot(t, e[:, 3 + i], label=f"e_att,{axis}")
    finish_axes(axes[0, 0], "position error [m]")
    finish_axes(axes[1, 0], "attitude error [rad]")
    return write_figure(fig, path)


def write_pose_inputs(result, groups, path, title=""):
    """The inputs held over each sample, a panel per group ({label: slice of u})."""
    fig, axes = new_figure((8, 2.4 * len(groups)), len(groups), 1, title=title)
    names = result.names.get("inputs", ())
    t = result.t[: len(result.u)]
    units = {"base_force": "[N]"}
    for ax, (label, part) in zip(axes[:, 0], groups.items()):
        for j in range(part.start, part.stop):
            ax.plot(t, result.u[:, j], label=names[j] if j < len(names) else str(j))
        finish_axes(ax, f"{label.replace('_', ' ')} {units.get(label, '[N m]')}", outside=True)
    return write_figure(fig, path)


def write_tip_deflections(result, path, title=""):
    """The flexible links' tip deflections (``result.tips``): along y (in the plane of the
    joints' axes) and along z (out of it)."""
    fig, axes = new_figure((8, 5), 2, 1, title=title)
    tips, names = result.tips, result.names.get("tips", ())
    for j, name in enumerate(names):
        ax = axes[0 if name.endswith("y") else 1, 0]
        ax.plot(result.t, tips[:, j], label=name)
    finish_axes(axes[0, 0], "tip deflection along y [m]")
    finish_axes(axes[1, 0], "tip deflection along z [m]")
    return write_figure(fig, path)


def write_pose_figures(robot, result, groups, folder, title="", animate=False):
    """A spatial Chapter 4 run's figures into `folder`: pose_errors.png, inputs.png,
    tip_deflections.png, timelapse.png (and animation.gif with `animate`); their paths."""
    from pathlib import Path

    folder = Path(folder)
    paths = [
        write_pose_errors(result, folder / "pose_errors.png", title),
        write_pose_inputs(result, groups, folder / "inputs.png", title),
        write_tip_deflections(result, folder / "tip_deflections.png", title),
        write_timelapse(robot, result, folder / "timelapse.png", title=title),
    ]
    if animate:
        paths.append(write_animation(robot, result, folder / "animation.gif", title=title))
    return paths
