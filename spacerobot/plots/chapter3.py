"""The figures of Sec. 3.4 (Figs. 3.1-3.5) from the outputs of a known-target run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.plots.common import CASE_TITLES, FORCE_NAMES, finish_axes, new_figure, write_figure
from spacerobot.plots.robot import time_lapse


def force_name(c, N):
    """Label of column c of F = [Fx, Fy, M0..M3, tau1 (N), tau2 (N)]."""
    if c < 6:
        return FORCE_NAMES[c][0]
    arm, j = (1, c - 5) if c < 6 + N else (2, c - 5 - N)
    return rf"$\tau_{{{arm},{j}}}$"


def series_figure(title, t, curves, ylabel):
    """One panel: curves is a list of (label, values, linestyle)."""
    fig, axes = new_figure((7.0, 4.5), title=title)
    ax = axes[0, 0]
    for k, (label, values, style) in enumerate(curves):
        ax.plot(
            t, values, linestyle=style, color=f"C{k % 10}" if style == "-" else None, label=label
        )
    finish_axes(ax, ylabel, outside=len(curves) > 4)
    return fig


def paired_figure(title, t, solid, dashed, labels, ylabel):
    """Controlled (solid) against uncontrolled (dashed) responses, one colour per quantity."""
    fig, axes = new_figure((7.0, 4.5), title=title)
    ax = axes[0, 0]
    for k, label in enumerate(labels):
        ax.plot(t, solid[:, k], color=f"C{k}", label=f"{label}, controlled")
        ax.plot(
            t,
            dashed[:, k],
            color=f"C{k}",
            linestyle="--",
            linewidth=1.0,
            label=f"{label}, uncontrolled",
        )
    finish_axes(ax, ylabel, outside=True)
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
    if case not in CASE_TITLES or isinstance(case, bool):
        raise ParameterError(f"case = {case!r}: expected 1 or 2")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = data["q"].shape[1]
    N = (n - 6) // 2
    t, t1 = np.asarray(data["t"]), np.asarray(data["t1"])
    letter = "a" if case == 1 else "b"
    lapse = {"t": t, "q": data["q"], "y_t": data["y_t"], "y_e": data["y_t"]}
    figures = [
        (
            f"fig3_1{letter}.png",
            time_lapse(
                lapse,
                params,
                title=f"Fig. 3.1{letter}: optimal robot configuration trajectory, case {case}",
            ),
        )
    ]
    F0 = np.asarray(data["F0"])
    groups = (
        ("a", "base thrusts", (0, 1), "force [N]"),
        ("b", "base and shoulder torques", (2, 3), "torque [N m]"),
        ("c", "elbow and wrist torques", (4, 5), "torque [N m]"),
    )
    for x, words, cols, unit in groups:
        figures.append(
            (
                f"fig3_2{x}.png",
                series_figure(
                    f"Fig. 3.2{x}: zero-order {words}, case {case}",
                    t,
                    [(force_name(c, N), F0[:, c], "-") for c in cols],
                    unit,
                ),
            )
        )
    xu, xc = np.asarray(data["x_uncontrolled"]), np.asarray(data["x_controlled"])
    from spacerobot.model.modes import arm_integrals

    tip1, tip2 = arm_integrals(params, 1).tip, arm_integrals(params, 2).tip

    def tips(x):
        return np.c_[x[:, 6 : 6 + N] @ tip1, x[:, 6 + N : n] @ tip2]

    figures.append(
        (
            "fig3_3a.png",
            paired_figure(
                f"Fig. 3.3a: first-order base translations, case {case}",
                t1,
                xc[:, :2],
                xu[:, :2],
                ["x10", "y10"],
                "perturbation [m]",
            ),
        )
    )
    figures.append(
        (
            "fig3_3b.png",
            paired_figure(
                f"Fig. 3.3b: first-order angle perturbations, case {case}",
                t1,
                xc[:, 2:6],
                xu[:, 2:6],
                ["th10", "th11", "th12", "th13"],
                "perturbation [rad]",
            ),
        )
    )
    figures.append(
        (
            "fig3_3c.png",
            paired_figure(
                f"Fig. 3.3c: tip elastic displacement of arm 1, case {case}",
                t1,
                tips(xc)[:, :1],
                tips(xu)[:, :1],
                ["u12"],
                "displacement [m]",
            ),
        )
    )
    figures.append(
        (
            "fig3_3d.png",
            paired_figure(
                f"Fig. 3.3d: tip elastic displacement of arm 2, case {case}",
                t1,
                tips(xc)[:, 1:],
                tips(xu)[:, 1:],
                ["u23"],
                "displacement [m]",
            ),
        )
    )
    Fp, Fc = np.asarray(data["F_rejection"]), np.asarray(data["F_lqr"])
    figures.append(
        (
            "fig3_4.png",
            series_figure(
                f"Fig. 3.4: first-order disturbance-rejection torques, case {case}",
                t1,
                [(force_name(c, N), Fp[:, c], "-") for c in range(4, n)],
                "torque [N m]",
            ),
        )
    )
    for x, words, cols, unit in groups:
        figures.append(
            (
                f"fig3_5{x}.png",
                series_figure(
                    f"Fig. 3.5{x}: first-order LQR {words}, case {case}",
                    t1,
                    [(force_name(c, N), Fc[:, c], "-") for c in cols],
                    unit,
                ),
            )
        )
    figures.append(
        (
            "fig3_5d.png",
            series_figure(
                f"Fig. 3.5d: first-order LQR actuator torques, case {case}",
                t1,
                [(force_name(c, N), Fc[:, c], "-") for c in range(6, n)],
                "torque [N m]",
            ),
        )
    )
    return [write_figure(fig, out / name) for name, fig in figures]
