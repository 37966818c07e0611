"""The shipped spatial robots' modes against a converged reference (docs/convergence.md,
"Spatial robots").

Part of ``python -m benchmarks.bench``; ``python -m benchmarks.spatial_modes`` runs it alone.
For each robot of ``spacerobot/robots/spatial/``, as described (its own shape families and
counts):

- ``free_error`` and ``held_error``: the largest relative error of its first five free and
  held frequencies against the finite-element reference of the spatial convergence study
  (`spacerobot.studies.spatial_convergence.spatial_reference`, 64 elements per flexible
  link; ``--quick``: 16, a smoke test, not a measurement);
- ``reference_error``: the reference's own estimated error (the largest of the five);
- ``free_hz``: the robot's first five free frequencies [Hz];
- ``seconds``: the time the reference and the robot's frequencies took.
"""

from __future__ import annotations

import sys
import time
from importlib.resources import files

import numpy as np

from spacerobot.model.spatial.description import load_spatial
from spacerobot.studies.spatial_convergence import (
    FREQUENCIES,
    SPATIAL_ELEMENTS,
    frequencies,
    rest_linearisation,
    spatial_reference,
)

__all__ = ["bench_spatial_modes", "main", "table"]

#: The reference's elements per flexible link with --quick (a multiple of 4).
QUICK_ELEMENTS = 16


def shipped_spatial_robots():
    """Names of the shipped spatial descriptions (``spacerobot/robots/spatial/*.toml``)."""
    folder = files("spacerobot.robots") / "spatial"
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def bench_spatial_modes(quick=False):
    """{robot: figures} (module docstring)."""
    elements = QUICK_ELEMENTS if quick else SPATIAL_ELEMENTS
    out = {}
    for name in shipped_spatial_robots():
        description = load_spatial(name)
        t0 = time.perf_counter()
        ref = spatial_reference(description, elements)
        rest = rest_linearisation(description)
        row = {"key": description.key, "elements": elements}
        for kind in ("free", "held"):
            f = frequencies(rest, kind == "held")[:FREQUENCIES]
            r = getattr(ref, kind)
            row[f"{kind}_error"] = float(np.max(np.abs(f - r[: f.size]) / r[: f.size]))
            row[f"{kind}_hz"] = [float(x) for x in f]
        row["reference_error"] = float(max(np.max(ref.free_error), np.max(ref.held_error)))
        row["seconds"] = time.perf_counter() - t0
        out[name] = row
    return out


def table(rows):
    lines = [
        "Spatial modes            key                          free error  held error  "
        "reference's error  free f_1..f_5 [Hz]"
    ]
    for name, r in rows.items():
        hz = ", ".join(f"{x:.4g}" for x in r["free_hz"])
        lines.append(
            f"  {name:<22} {r['key']:<28} {r['free_error']:>10.1e}  {r['held_error']:>10.1e}  "
            f"{r['reference_error']:>17.1e}  {hz}"
        )
    return "\n".join(lines)


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.spatial_modes", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--quick", action="store_true", help="a coarse reference (16 elements)")
    args = ap.parse_args(argv)
    print(table(bench_spatial_modes(args.quick)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
