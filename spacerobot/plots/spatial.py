"""Figures of a spatial run (docs/spatial.md §6): a 3-D time-lapse, the response, an
animation."""

from __future__ import annotations

import numpy as np

from spacerobot.plots.common import finish_axes, new_figure, shades, write_figure
from spacerobot.simulation.results import atomic_write

__all__ = ["write_timelapse", "write_response", "write_animation"]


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
