"""The figures of Sec. 4.3 (Figs. 4.1-4.7) from the results of a closed-loop run."""

from __future__ import annotations

from pathlib import Path

from spacerobot.errors import DimensionError, ParameterError
from spacerobot.plots.common import (
    ARM_PARTS,
    CASE_TITLES,
    FORCE_NAMES,
    differs,
    finish_axes,
    generalized,
    new_figure,
    sample_times,
    series,
    with_case,
    write_figure,
)
from spacerobot.plots.robot import time_lapse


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
    t = sample_times(results)
    e = series(results, "e", 3, t.shape[0])
    ed = series(results, "ed", 3, t.shape[0])
    parts = (
        ("a", "x", "x", "m", "m/s"),
        ("b", "y", "y", "m", "m/s"),
        ("c", "\u03b8", r"\theta", "rad", "rad/s"),
    )
    figures = []
    for col, (letter, word, sym, unit, rate_unit) in enumerate(parts):
        fig, axes = new_figure(
            (7.0, 6.0),
            2,
            1,
            with_case(f"Fig. 4.3{letter}: tracking error in {word} and its rate", case),
        )
        top, bottom = axes[:, 0]
        top.plot(t, e[:, col], color="C0", label=rf"$e_{{{sym}}} = {sym}_t - {sym}_e$")
        finish_axes(top, rf"$e_{{{sym}}}$ [{unit}]")
        bottom.plot(t, ed[:, col], color="C1", label=rf"$\dot e_{{{sym}}}$")
        finish_axes(bottom, rf"$\dot e_{{{sym}}}$ [{rate_unit}]")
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
    t = sample_times(results)
    u12 = series(results, "u12", None, t.shape[0])
    u23 = series(results, "u23", None, t.shape[0])
    fig, axes = new_figure(
        (7.0, 4.5), title=with_case("Fig. 4.4: tip elastic displacements of the arms", case)
    )
    ax = axes[0, 0]
    ax.plot(t, u12, label=r"$u_{12}$ (tip of arm 1)")
    ax.plot(t, u23, label=r"$u_{23}$ (tip of arm 2)")
    finish_axes(ax, "tip deflection [m]")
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
    t = sample_times(results)
    F_rigid, _ = generalized(results, "F_rigid", t)
    F, _ = generalized(results, "F", t)
    if F.shape != F_rigid.shape:
        raise DimensionError(
            f"results['F']: expected shape {F_rigid.shape} like results['F_rigid'], got {F.shape}"
        )
    parts = (
        ("a", "base thrusts", (0, 1)),
        ("b", "base and shoulder torques", (2, 3)),
        ("c", "elbow and wrist torques", (4, 5)),
    )
    figures = []
    for letter, words, cols in parts:
        fig, axes = new_figure(
            (7.0, 4.5), title=with_case(f"Fig. 4.5{letter}: rigid-body tracking {words}", case)
        )
        ax = axes[0, 0]
        for colour, c in zip(("C0", "C1"), cols):
            name = FORCE_NAMES[c][0]
            ax.plot(t, F_rigid[:, c], color=colour, label=f"{name}, rigid-body tracking")
            if differs(F[:, c], F_rigid[:, c]):
                ax.plot(
                    t, F[:, c], color=colour, linestyle="--", linewidth=1.0, label=f"{name}, total"
                )
        finish_axes(
            ax,
            f"{'force' if letter == 'a' else 'torque'} [{FORCE_NAMES[cols[0]][1]}]",
            outside=True,
        )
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
    if part not in ARM_PARTS:
        raise ParameterError(f"part = {part!r}: expected one of {', '.join(map(repr, ARM_PARTS))}")
    t = sample_times(results)
    F, N = generalized(results, part, t)
    fig, axes = new_figure((7.0, 6.0), 2, 1, with_case(ARM_PARTS[part], case))
    for arm, ax in enumerate(axes[:, 0], start=1):
        block = F[:, 6 + (arm - 1) * N : 6 + arm * N]
        for j in range(N):
            ax.plot(t, block[:, j], label=rf"$\tau_{{{arm},{j + 1}}}$ (actuator {j + 1})")
        ax.set_title(f"arm {arm}", fontsize="medium")
        finish_axes(ax, f"moment, arm {arm} [N m]", outside=True)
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
        t = sample_times(results)
        F, _ = generalized(results, "F", t)
        runs.append((t, F))
    fig, axes = new_figure(
        (10.0, 8.5),
        3,
        2,
        (f"Fig. 4.1: original tracking law, {labels[0]} (solid) vs {labels[1]} (dashed)"),
    )
    for c, ax in enumerate(axes.ravel()):
        name, unit = FORCE_NAMES[c]
        (ta, Fa), (tb, Fb) = runs
        ax.plot(ta, Fa[:, c], color="C0", label=f"{name}, {labels[0]}")
        ax.plot(
            tb, Fb[:, c], color="C3", linestyle="--", linewidth=1.0, label=f"{name}, {labels[1]}"
        )
        finish_axes(ax, f"{name} [{unit}]")
    return fig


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
    if case not in CASE_TITLES or isinstance(case, bool):
        raise ParameterError(f"case = {case!r}: expected 1 or 2")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    letter = "a" if case == 1 else "b"
    figures = [
        (
            f"fig4_2{letter}.png",
            time_lapse(
                results,
                params,
                title=f"Fig. 4.2{letter}: time-lapse, case {case} ({CASE_TITLES[case]})",
                exaggeration=exaggeration,
            ),
        )
    ]
    figures += [(f"fig4_3{x}.png", f) for x, f in zip("abc", tracking_errors(results, case))]
    figures.append(("fig4_4.png", tip_deflections(results, case)))
    figures += [(f"fig4_5{x}.png", f) for x, f in zip("abc", rigid_forces(results, case))]
    figures.append(("fig4_6.png", arm_torques(results, "F_disturbance", case)))
    figures.append(("fig4_7.png", arm_torques(results, "F_lqr", case)))
    return [write_figure(fig, out / name) for name, fig in figures]
