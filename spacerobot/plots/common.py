"""What the figures share: constants, checks, access to a results mapping, figure helpers,
and the one writer of figure files (atomic)."""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from spacerobot.errors import DimensionError, ParameterError
from spacerobot.model.modes import shape_functions
from spacerobot.simulation.results import atomic_write

__all__ = [
    "DPI",
    "CHAPTER4_FIGURES",
    "ROBOT_COLOURS",
    "TARGET_COLOURS",
    "SHADES",
    "TARGET_PATH_COLOUR",
    "OUTPUT_PATH_COLOUR",
    "CASE_TITLES",
    "FORCE_NAMES",
    "ARM_PARTS",
    "rotate",
    "arm_shapes",
    "check_at_least",
    "check_factor",
    "series",
    "sample_times",
    "generalized",
    "nearest",
    "new_figure",
    "with_case",
    "exaggeration_note",
    "shades",
    "finish_axes",
    "differs",
    "draw_robot",
    "write_figure",
]

#: Resolution of the PNG files [dots per inch].
DPI = 120

#: File names written by `write_chapter4_figures`; ``fig4_2a.png`` is case 1's
#: time-lapse, ``fig4_2b.png`` case 2's, and only one of them is written.
CHAPTER4_FIGURES = (
    "fig4_2a.png",
    "fig4_2b.png",
    "fig4_3a.png",
    "fig4_3b.png",
    "fig4_3c.png",
    "fig4_4.png",
    "fig4_5a.png",
    "fig4_5b.png",
    "fig4_5c.png",
    "fig4_6.png",
    "fig4_7.png",
)

ROBOT_COLOURS = "Blues"  # robot frames, lighter to darker
TARGET_COLOURS = "Oranges"  # target frames, lighter to darker
SHADES = (0.35, 1.0)  # range of the colour maps used, early to late
TARGET_PATH_COLOUR = "tab:orange"
OUTPUT_PATH_COLOUR = "0.45"

CASE_TITLES = {
    1: "base attitude and arm angles held",
    2: "bang-bang base and arm rotations",
}

FORCE_NAMES = (  # columns 0..5 of F: symbol, unit
    (r"$F_x$", "N"),
    (r"$F_y$", "N"),
    (r"$M_0$", "N m"),
    (r"$M_1$", "N m"),
    (r"$M_2$", "N m"),
    (r"$M_3$", "N m"),
)

ARM_PARTS = {
    "F_disturbance": "Fig. 4.6: disturbance-rejection moments of the arm actuators",
    "F_lqr": "Fig. 4.7: LQR moments of the arm actuators",
    "F_rigid": "Moments of the arm actuators, rigid-body tracking part",
    "F": "Moments of the arm actuators, total",
}


def rotate(theta, local):
    """``C^T(theta) @ local`` for local vectors stacked in rows, (m, 2) -> (m, 2)."""
    c, s = math.cos(theta), math.sin(theta)
    x, y = local[..., 0], local[..., 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=-1)


@functools.lru_cache(maxsize=32)
def arm_shapes(n_modes, n_points, length):
    """Abscissae (n_points,) and Phi at them (N, n_points) of one arm, read-only."""
    x = np.linspace(0.0, length, n_points)
    phi = shape_functions(n_modes, x, length)
    x.flags.writeable = False
    phi.flags.writeable = False
    return x, phi


def check_at_least(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ParameterError(f"{name} = {value!r}: expected an int >= {minimum}")
    return int(value)


def check_factor(value, name):
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ParameterError(f"{name} = {value!r}: expected a positive finite number")
    return float(value)


def series(results, key, columns=None, length=None):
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


def sample_times(results):
    t = series(results, "t")
    if t.shape[0] < 1:
        raise DimensionError("results['t']: expected at least one sample, got none")
    return t


def generalized(results, key, t):
    """An (K+1, n) array of generalized quantities and N, checked against each other."""
    a = series(results, key, "n", t.shape[0])
    n = a.shape[1]
    if n < 8 or n % 2:
        raise DimensionError(f"results[{key!r}]: expected n = 6 + 2N >= 8 columns, got {n}")
    return a, (n - 6) // 2


def nearest(t, times):
    """Indices of the samples of t nearest to each of `times` (t increasing)."""
    if t.shape[0] == 1:
        return np.zeros(len(times), dtype=int)
    i = np.clip(np.searchsorted(t, times), 1, t.shape[0] - 1)
    left_closer = (times - t[i - 1]) <= (t[i] - times)
    return np.where(left_closer, i - 1, i)


def new_figure(figsize, nrows=1, ncols=1, title=""):
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    if title:
        fig.suptitle(title)
    return fig, axes


def with_case(title, case):
    return title if case is None else f"{title} (case {case})"


def exaggeration_note(k):
    return "" if k == 1.0 else f" (deflections exaggerated \u00d7{k:g})"


def shades(name, count):
    cmap = colormaps[name]
    return [cmap(s) for s in np.linspace(*SHADES, count)] if count > 1 else [cmap(SHADES[1])]


def finish_axes(ax, ylabel, xlabel="t [s]", outside=False):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if outside:  # many curves: keep the legend off the data
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
    else:
        ax.legend(loc="best", fontsize="small")


def differs(a, b):
    scale = max(float(np.nanmax(np.abs(a), initial=0.0)), float(np.nanmax(np.abs(b), initial=0.0)))
    return not np.allclose(a, b, rtol=1e-9, atol=1e-12 * scale, equal_nan=True)


def draw_robot(ax, outline, colour, label=None):
    ax.fill(*outline["base"].T, color=colour, alpha=0.25, linewidth=0)
    ax.plot(*outline["base"].T, color=colour, linewidth=1.2, label=label)
    for key in ("base_link", "arm1", "arm2"):
        ax.plot(*outline[key].T, color=colour, linewidth=1.5)
    ax.plot(*outline["end_effector"].T, color=colour, linewidth=2.5, solid_capstyle="butt")
    ax.plot(*outline["joints"][:3].T, linestyle="none", marker="o", markersize=3, color=colour)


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
