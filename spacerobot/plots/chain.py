"""Figures of a Chapter 4 run of any chain (a robot description): the robot to scale, the
tracking errors, the tip deflections and the real forces.

The dissertation's robot has the figures of Sec. 4.3 (``spacerobot.plots.chapter4``); a
robot of another structure (``spacerobot.model.description``) gets these, which read its
links from the description.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spacerobot.errors import DimensionError, check_vector
from spacerobot.model.modes import shape_functions
from spacerobot.plots.chapter4 import tracking_errors
from spacerobot.plots.common import (
    OUTPUT_PATH_COLOUR,
    ROBOT_COLOURS,
    TARGET_PATH_COLOUR,
    check_at_least,
    check_factor,
    finish_axes,
    nearest,
    new_figure,
    rotate,
    sample_times,
    series,
    shades,
    write_figure,
)

__all__ = ["chain_outline", "chain_time_lapse", "chain_tips", "chain_forces", "write_chain_figures"]


def chain_outline(description, q, n_points=41, exaggeration=1.0):
    """Polylines of a chain in one state, in inertial axes [m].

    Parameters
    ----------
    description : Description
    q : array_like, shape (n,)
        ``[x0, y0, th0, th1..th_L, xi of each flexible link]``, angles absolute.
    n_points : int, optional
        Points along each flexible link, >= 2.
    exaggeration : float, optional
        Factor on the elastic coordinates (1: to scale).

    Returns
    -------
    dict
        ``"base"`` (5, 2) the square of side L0 centred on R; ``"base_link"`` (2, 2) R to
        joint 1; ``"links"`` a list of (k, 2) polylines from each link's joint to its far
        end (``root_i + C_i^T [x, w_i(x)]``, docs/model.md §1); ``"joints"`` (L + 1, 2)
        joints 1..L and the output point.
    """
    d = description
    q = check_vector(q, d.n, "q")
    n_points = check_at_least(n_points, "n_points", 2)
    k = check_factor(exaggeration, "exaggeration")
    slices = d.chain.elastic_slices()
    R = q[:2]
    th = q[2 : d.n_rigid]
    h = 0.5 * d.base.mount
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]])
    joint = R + rotate(th[0], np.array([0.0, d.base.mount]))
    out = {"base": R + rotate(th[0], corners), "base_link": np.array([R, joint]), "links": []}
    joints = [joint]
    for i, lk in enumerate(d.links, start=1):
        if lk.flexible:
            x = np.linspace(0.0, lk.length, n_points)
            w = (k * q[slices[i]]) @ shape_functions(lk.n_modes, x, lk.length, family=lk.shapes)
            local = np.column_stack((x, w))
        else:
            local = np.array([[0.0, 0.0], [lk.length, 0.0]])
        line = joint + rotate(th[i], local)
        out["links"].append(line)
        joint = line[-1]
        joints.append(joint)
    out["joints"] = np.array(joints)
    return out


def _draw(ax, outline, description, colour, label=None):
    ax.fill(*outline["base"].T, color=colour, alpha=0.25, linewidth=0)
    ax.plot(*outline["base"].T, color=colour, linewidth=1.2, label=label)
    ax.plot(*outline["base_link"].T, color=colour, linewidth=1.5)
    for lk, line in zip(description.links, outline["links"]):
        ax.plot(*line.T, color=colour, linewidth=1.5 if lk.flexible else 2.5)
    ax.plot(*outline["joints"][:-1].T, linestyle="none", marker="o", markersize=3, color=colour)


def chain_time_lapse(results, description, n_frames=8):
    """The robot at evenly spaced times with the target's and the output point's paths."""
    t = sample_times(results)
    q = series(results, "q", description.n, t.shape[0])
    y_t = series(results, "y_t", 3, t.shape[0])
    frames = np.unique(
        nearest(t, np.linspace(t[0], t[-1], check_at_least(n_frames, "n_frames", 1)))
    )
    name = description.name or description.chain.key
    fig, axes = new_figure((7.5, 7.5), title=f"{name}: time-lapse of the robot and the target")
    ax = axes[0, 0]
    ax.plot(*y_t[:, :2].T, linestyle="--", color=TARGET_PATH_COLOUR, label="target trajectory")
    if "y_e" in results:
        y_e = series(results, "y_e", 3, t.shape[0])
        ax.plot(*y_e[:, :2].T, color=OUTPUT_PATH_COLOUR, linewidth=0.8, label="end-effector path")
    for j, (i, colour) in enumerate(zip(frames, shades(ROBOT_COLOURS, len(frames)))):
        label = f"robot (t = {t[frames[0]]:.2g}..{t[frames[-1]]:.2g} s)" if j == 0 else None
        _draw(ax, chain_outline(description, q[i]), description, colour, label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def chain_tips(results, description):
    """The tip deflection of each flexible link versus time (``u12``, ``u23``, ...)."""
    t = sample_times(results)
    fig, axes = new_figure((7.0, 4.5), title="tip elastic displacements of the flexible links")
    ax = axes[0, 0]
    for name, lk in zip(description.tip_names(), [lk for lk in description.links if lk.flexible]):
        u = series(results, name, None, t.shape[0])
        ax.plot(t, u, label=f"${name[0]}_{{{name[1:]}}}$ (tip of {lk.name})")
    finish_axes(ax, "tip deflection [m]")
    return fig


def chain_forces(results, description, part="F_rigid"):
    """Real forces of `part` by group: base thrusts, joint torques, actuator moments."""
    t = sample_times(results)
    F = series(results, part, description.n, t.shape[0])
    names = description.channel_names()
    nr = description.n_rigid
    groups = [("thrust [N]", range(0, 2)), ("torque [N m]", range(2, nr))]
    if description.n > nr:
        groups.append(("actuator moment [N m]", range(nr, description.n)))
    fig, axes = new_figure((7.0, 2.6 * len(groups) + 1.0), len(groups), 1, f"real forces, {part}")
    for ax, (unit, cols) in zip(axes[:, 0], groups):
        for c in cols:
            ax.plot(t, F[:, c], linewidth=1.0, label=names[c])
        finish_axes(ax, unit, outside=True)
    return fig


def write_chain_figures(results, description, out_dir):
    """Write the figures of a run of any chain as PNG files; returns the paths.

    ``timelapse.png``, ``errors_{x,y,th}.png`` (as Figs. 4.3a-c), ``tips.png``,
    ``forces_rigid.png``, ``forces_disturbance.png``, ``forces_lqr.png``.
    """
    if results["q"].shape[1] != description.n:
        raise DimensionError(
            f"results['q']: {results['q'].shape[1]} columns, expected n = {description.n} of "
            f"the chain {description.chain.key}"
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = [("timelapse.png", chain_time_lapse(results, description))]
    figures += [(f"errors_{c}.png", f) for c, f in zip(("x", "y", "th"), tracking_errors(results))]
    figures.append(("tips.png", chain_tips(results, description)))
    for part, name in (("F_rigid", "rigid"), ("F_disturbance", "disturbance"), ("F_lqr", "lqr")):
        figures.append((f"forces_{name}.png", chain_forces(results, description, part)))
    return [write_figure(fig, out / name) for name, fig in figures]
