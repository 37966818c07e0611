"""The figure of a parameter sweep: the share of runs that docked, and the final error, against
each axis (``spacerobot.studies.sweep``)."""

from __future__ import annotations

import math

import numpy as np

from spacerobot.plots.common import write_figure

__all__ = ["plot_sweep", "numeric", "TITLES"]

#: Axis titles of the derived columns.
TITLES = {"target_acceleration": "target peak accel. [m/s^2]"}


def numeric(rows, column):
    """A column as floats (true/false as 1/0; text as NaN)."""
    out = []
    for r in rows:
        v = r.get(column, "")
        if v in ("true", "false"):
            out.append(1.0 if v == "true" else 0.0)
            continue
        try:
            out.append(float(v))
        except ValueError:
            out.append(math.nan)
    return np.array(out)


def _groups(x, bins=8, most=16):
    """Bin edges grouping the values of one axis: its distinct values (up to `most`), or
    `bins` quantile bins."""
    distinct = np.unique(x[np.isfinite(x)])
    if distinct.size <= most:
        return distinct, None
    edges = np.quantile(x[np.isfinite(x)], np.linspace(0, 1, bins + 1))
    return 0.5 * (edges[:-1] + edges[1:]), edges


def plot_sweep(rows, labels, tolerance, title, path=None):
    """Success rate and final error against each axis (and the target acceleration).

    Top row: the share of runs that docked (:class:`~spacerobot.simulation.metrics.Docking`)
    per axis value
    (per quantile bin for random axes), with the share that finished without
    diverging. Bottom row: max(|e_x|, |e_y|) at the end of each run, on a log
    scale; failed runs sit at the top edge. An axis whose positive values
    span more than two decades is drawn on a log scale. An axis of words (a law, a choice)
    gets a panel of its own, and splits the other panels into one curve per
    word (the first such axis). Returns the figure (written to `path` if given).

    Parameters
    ----------
    rows : list of dict
        The rows of a sweep's results.csv (strings).
    labels : sequence of str
        The axes' columns.
    tolerance : float
        The docking tolerance on the position [m], drawn as a line.
    title : str
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(labels)
    against = [c for c in labels if np.isfinite(numeric(rows, c)).any()]
    words = [c for c in labels if c not in against]
    acc = numeric(rows, "target_acceleration")
    varies = np.nanmax(acc) - np.nanmin(acc) > 1e-9 * max(np.nanmax(acc), 1)
    if "target_acceleration" not in against and varies:
        against.append("target_acceleration")
    docked = numeric(rows, "docked")
    finished = np.array([r["status"] == "finished" for r in rows])
    err = np.maximum(np.abs(numeric(rows, "e_x")), np.abs(numeric(rows, "e_y")))
    good = finished & np.isfinite(err) & (err > 0)
    top = 3 * max(np.nanmax(err[good]) if good.any() else 0.0, tolerance)
    split = words[0] if words else None
    values = list(dict.fromkeys(r[split] for r in rows)) if split else [None]
    parts = [
        (v, np.array([r[split] == v for r in rows]) if split else np.ones(len(rows), bool))
        for v in values
    ]
    panels = against + words
    fig, axes = plt.subplots(
        2,
        max(len(panels), 1),
        figsize=(4.2 * max(len(panels), 1), 6.4),
        squeeze=False,
        constrained_layout=True,
    )
    for j, label in enumerate(panels):
        name = TITLES.get(label, label)
        categorical = label in words
        if categorical:
            cats = list(dict.fromkeys(r[label] for r in rows))
            x = np.array([cats.index(r[label]) for r in rows], dtype=float)
            centres, edges = np.arange(len(cats), dtype=float), None
        else:
            x = numeric(rows, label)
            centres, edges = _groups(x)
        if edges is None:
            member = [x == c for c in centres]
        else:
            idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(centres) - 1)
            member = [idx == i for i in range(len(centres))]
        ax = axes[0, j]
        everything = [(None, np.ones(len(rows), dtype=bool))]
        for k, (value, part) in enumerate(everything if categorical else parts):
            tag = f" ({split} = {value})" if value is not None else ""
            rate = [docked[m & part].mean() if (m & part).any() else np.nan for m in member]
            fin = [finished[m & part].mean() if (m & part).any() else np.nan for m in member]
            ax.plot(centres, rate, "o-", color=f"C{k}", label=f"docked{tag}")
            ax.plot(centres, fin, "s--", color=f"C{k}", alpha=0.5, label=f"finished{tag}")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("share of runs")
        ax.set_title(name if edges is None else f"{name} (quantile bins)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax = axes[1, j]
        for k, (value, part) in enumerate(parts):
            tag = f" ({split} = {value})" if value is not None else ""
            ok, bad = good & part, ~good & part
            ax.semilogy(x[ok], err[ok], "o", ms=4, color=f"C{k}", label=f"finished{tag}")
            if bad.any():
                ax.semilogy(
                    x[bad],
                    np.full(bad.sum(), top),
                    "x",
                    color=f"C{k}",
                    label=f"failed, drawn at the top{tag}",
                )
        ax.axhline(tolerance, color="k", lw=0.8, ls=":", label="docking tolerance")
        if categorical:
            for a_ in axes[:, j]:
                a_.set_xticks(centres, cats)
                a_.set_xlim(-0.5, len(cats) - 0.5)
        elif np.nanmin(x) > 0 and np.nanmax(x) > 100 * np.nanmin(x):  # spans decades
            for a_ in axes[:, j]:
                a_.set_xscale("log")
        ax.set_xlabel(name)
        ax.set_ylabel("final max(|e_x|, |e_y|) [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(title)
    if path is not None:
        write_figure(fig, path)
    return fig
