"""The figures of the modal convergence study (``spacerobot.studies.convergence``).

Each function takes the study's results (the dict `convergence_study` returns, or its JSON
file read back) and returns a `matplotlib.figure.Figure`; `write_convergence_figures` writes
them as PNG files, atomically (`common.write_figure`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spacerobot.errors import ParameterError
from spacerobot.plots.common import new_figure, write_figure

__all__ = [
    "FIGURES",
    "FAMILY_STYLES",
    "frequency_errors",
    "response_errors",
    "conditioning",
    "write_convergence_figures",
]

#: The files `write_convergence_figures` writes, by figure function name.
FIGURES = {
    "frequency_errors": "convergence_frequencies.png",
    "response_errors": "convergence_response.png",
    "conditioning": "convergence_conditioning.png",
}

#: Colour and marker of each shape-function family.
FAMILY_STYLES = {
    "quasi-comparison": ("tab:blue", "o"),
    "clamped-free": ("tab:red", "s"),
    "orthonormal": ("tab:green", "x"),
}

#: Marker sizes: the orthonormal set has the quasi-comparison set's span, so its points fall
#: on the quasi-comparison ones; drawn smaller, on top.
MARKER_SIZES = {"quasi-comparison": 7, "clamped-free": 4, "orthonormal": 4}


def _robots(results):
    try:
        robots = results["robots"]
        families = results["settings"]["families"]
    except (KeyError, TypeError):
        raise ParameterError(
            "results: expected the dict of spacerobot.studies.convergence.convergence_study "
            "(keys 'settings' and 'robots')"
        ) from None
    if not robots:
        raise ParameterError("results['robots'] is empty: expected at least one robot")
    return robots, families


def _positive(values):
    """Absolute values as floats, None and zeros as NaN (not drawn on a log axis)."""
    a = np.array([np.nan if v is None else abs(v) for v in values], dtype=float)
    return np.where(a > 0.0, a, np.nan)


def _by_family(robot, family):
    models = [m for m in robot["models"] if m["family"] == family]
    return models, np.array([m["N"] for m in models])


def _style(family):
    return FAMILY_STYLES.get(family, ("0.3", "."))


def _size(family):
    return MARKER_SIZES.get(family, 4)


def _frame(ax, title, xlabel="N per flexible link"):
    ax.set_title(title, fontsize=8)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, alpha=0.3)


def frequency_errors(results):
    """|relative error| of the first frequencies against N, locked and free, per family.

    One row per robot and kind (locked, free), one column per frequency; the
    grey dashed line is the reference's estimated error.
    """
    robots, families = _robots(results)
    k = results["settings"]["frequencies"]
    fig, axes = new_figure(
        (3.0 * k, 2.4 * 2 * len(robots)),
        2 * len(robots),
        k,
        "Natural frequencies: |relative error| against the finite-element reference",
    )
    for r, robot in enumerate(robots):
        for row, kind in enumerate(("locked", "free")):
            for j in range(k):
                ax = axes[2 * r + row, j]
                for family in families:
                    models, N = _by_family(robot, family)
                    colour, marker = _style(family)
                    err = _positive([m[f"{kind}_error"][j] for m in models])
                    ax.semilogy(N, err, marker=marker, color=colour, label=family, ms=_size(family))
                floor = robot["reference"][f"{kind}_error_estimate"][j]
                if floor:
                    ax.axhline(floor, color="0.5", ls="--", lw=0.8, label="reference error")
                ax.set_xlim(0.5, max(results["settings"]["modes"]) + 0.5)
                _frame(ax, f"{robot['robot']}, {kind}, $\\omega_{j + 1}$")
    axes[0, 0].legend(fontsize=7)
    return fig


def response_errors(results):
    """The reference's tip deflections, and the response errors against N, per family.

    One row per robot. First columns, one per manoeuvre: u_i(t) of the
    reference (solid) and of N = 1 (dashed), the torque on the right axis.
    Last two: the largest tip error over the flexible links, and the output
    point's error, against N (solid: the first manoeuvre; dashed: the second; ...).
    """
    robots, families = _robots(results)
    labels = [m["label"] for m in results["settings"]["manoeuvres"]]
    joint = results["settings"]["manoeuvres"][0]["joint"]
    cols = len(labels) + 2
    fig, axes = new_figure(
        (3.6 * cols, 3.2 * len(robots)),
        len(robots),
        cols,
        f"Linear response to a bang-bang torque on joint {joint}",
    )
    colours = ("k", "tab:purple", "tab:orange", "tab:cyan")
    dashes = ("-", "--", "-.", ":")
    for r, robot in enumerate(robots):
        for c, label in enumerate(labels):
            ax = axes[r, c]
            h = robot["history"][label]
            t = np.array(h["t"], dtype=float)
            key = f"{families[0]} N=1"
            for j, (i, u) in enumerate(sorted(h["reference"].items(), key=lambda kv: int(kv[0]))):
                ax.plot(t, u, color=colours[j % 4], lw=1.2, label=f"$u_{i}$, reference")
                if key in h["models"]:
                    ax.plot(
                        t,
                        h["models"][key][i],
                        color=colours[j % 4],
                        ls="--",
                        lw=0.9,
                        label=f"$u_{i}$, {key}",
                    )
            twin = ax.twinx()
            twin.plot(t, h["torque"], color="0.6", lw=0.8)
            twin.set_ylabel("torque [N m]", color="0.5", fontsize=8)
            _frame(ax, f"{robot['robot']}: tip deflections,\ntorque switching by {label}", "t [s]")
            ax.set_ylabel("[m]", fontsize=8)
            ax.legend(fontsize=6)
        for c, (what, title) in enumerate(
            (("tips", "tip deflections"), ("output", "output point"))
        ):
            ax = axes[r, len(labels) + c]
            for family in families:
                models, N = _by_family(robot, family)
                colour, marker = _style(family)
                for j, label in enumerate(labels):
                    x = [m["response"][label][what] for m in models]
                    err = _positive([max(v.values()) if what == "tips" else v for v in x])
                    ax.semilogy(
                        N,
                        err,
                        marker=marker,
                        color=colour,
                        ls=dashes[j % 4],
                        ms=_size(family) - 1,
                        label=f"{family}, {label}",
                    )
            _frame(ax, f"{robot['robot']}: {title},\nmax error / max |reference|")
            ax.legend(fontsize=6, loc="upper right")
    return fig


def conditioning(results):
    """Condition numbers against N, and quasi-comparison against orthonormal.

    Left: cond of the arm mass matrix E (solid), of M_e (dashed) and of M
    (dotted) at rest, per family. Right: the largest relative difference
    between the quasi-comparison and orthonormal models (the same span): over
    every frequency, over the first ones, and of the tip response; the wide
    pale lines are the truncation error of the highest frequency (against the
    reference), which the rounding is to be set beside.
    """
    robots, families = _robots(results)
    fig, axes = new_figure((13.0, 3.2 * len(robots)), len(robots), 2, "Conditioning and its effect")
    for r, robot in enumerate(robots):
        ax = axes[r, 0]
        for family in families:
            models, N = _by_family(robot, family)
            colour, marker = _style(family)
            for key, ls in (("cond_E", "-"), ("cond_Me", "--"), ("cond_M", ":")):
                label = f"{family}: {key.replace('cond_', 'cond ')}"
                ax.semilogy(
                    N,
                    [m[key] for m in models],
                    color=colour,
                    ls=ls,
                    marker=marker,
                    ms=_size(family) - 1,
                    label=label,
                )
        _frame(ax, f"{robot['robot']}: condition numbers at rest")
        ax.legend(fontsize=6, ncol=3)
        ax = axes[r, 1]
        span = robot["span"]
        if span:
            N = np.array([s["N"] for s in span])
            for key, style, label in (
                ("locked", ("tab:blue", "-"), "locked, every frequency"),
                ("free", ("tab:red", "-"), "free, every frequency"),
                ("locked_low", ("tab:blue", "--"), "locked, first frequencies"),
                ("free_low", ("tab:red", "--"), "free, first frequencies"),
            ):
                ax.semilogy(
                    N,
                    _positive([s[key] for s in span]),
                    color=style[0],
                    ls=style[1],
                    marker=".",
                    label=label,
                )
            for key, colour in (("locked_top_error", "tab:blue"), ("free_top_error", "tab:red")):
                ax.semilogy(
                    N,
                    _positive([s[key] for s in span]),
                    color=colour,
                    lw=3,
                    alpha=0.3,
                    label=f"{key.split('_')[0]}, highest frequency: truncation error",
                )
            for j, label in enumerate(m["label"] for m in results["settings"]["manoeuvres"]):
                tips = [max(s["response"][label]["tips"].values()) for s in span]
                ax.semilogy(
                    N,
                    _positive(tips),
                    color="k",
                    ls=(":", "-.")[j % 2],
                    marker=".",
                    label=f"tip response, {label}",
                )
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        _frame(ax, f"{robot['robot']}: quasi-comparison against orthonormal (same span)")
        ax.set_ylabel("max relative difference", fontsize=8)
    return fig


def write_convergence_figures(results, folder):
    """Write the figures of `FIGURES` into `folder` (created if needed); their paths."""
    folder = Path(folder)
    figures = {
        "frequency_errors": frequency_errors,
        "response_errors": response_errors,
        "conditioning": conditioning,
    }
    return [write_figure(draw(results), folder / FIGURES[name]) for name, draw in figures.items()]
