"""The first use of a stiffened robot: deriving its kernels and compiling them, from empty caches.

``python -m benchmarks.first_use [N ...]`` prints, for the dissertation's robot with N
modes per arm and the stiffening on (docs/model.md §11), the seconds of its first
``Robot`` (the derivation into the cache) and of the first calls of ``mass_matrix``,
``velocity_term`` and ``coriolis_matrix`` (the Numba compilation), each run in a fresh
subprocess with its own empty cache folder, and then the compiled kernels' time per call
from Python (the best of 9 interleaved rounds at a random state). Part of ``make bench``
at N = 5. At the N whose kernels ship (``generated.STIFFENED_MODES``) a first use derives
nothing; the derivation is then timed as a first use of an unshipped chain of that size
does it (``derive.generate.generate_chain``, the first modules), and said so.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

#: What the subprocess runs: the two phases of a first use, timed apart.
_SNIPPET = """
import json, sys, time
import numpy as np
from spacerobot import Robot
from spacerobot.model.description import Description
import os
from spacerobot.model import build
d = Description.dissertation(n_modes={n}).with_stiffening()
shipped = not build.needs_derivation(d.chain)
t = time.perf_counter()
if shipped:  # generated/s{n}: derived here as a first use of an unshipped chain would
    from derive.generate import generate_chain
    folder = os.path.join(os.environ["XDG_CACHE_HOME"], "derived")
    generate_chain(folder, d.chain, log=lambda *a: None, later=True)
robot = Robot(description=d)
derived = time.perf_counter() - t
q = np.zeros(robot.n)
t = time.perf_counter()
robot.mass_matrix(q), robot.velocity_term(q, q), robot.coriolis_matrix(q, q)
compiled = time.perf_counter() - t
rng = np.random.default_rng(0)
q, qd = 0.1 * rng.standard_normal(robot.n), 0.1 * rng.standard_normal(robot.n)
k, p = robot.model.kernels, robot.model.p
M, h = np.zeros((robot.n, robot.n)), np.zeros(robot.n)
calls = {{
    "mass_matrix_us": (k.mass_matrix, (q, p, M)),
    "velocity_term_us": (k.velocity_term, (q, qd, p, h)),
    "coriolis_matrix_us": (k.coriolis_matrix, (q, qd, p, M)),
}}
out = {{"derive_s": derived, "compile_s": compiled, "shipped": shipped}}
for _ in range(9):  # the rounds interleaved, so that a slow spell of the machine hits all
    for key, (f, args) in calls.items():
        t = time.perf_counter()
        for _ in range(20000):
            f(*args)
        us = (time.perf_counter() - t) / 20000 * 1e6
        out[key] = min(out.get(key, us), us)
print(json.dumps(out))
"""


def first_use(n_modes, log=print):
    """{"derive_s", "compile_s", "total_s", "<kernel>_us"} of a stiffened robot's first use
    and its kernels' times per call (module docstring)."""
    with tempfile.TemporaryDirectory(prefix="spacerobot-first-use-") as tmp:
        env = {**os.environ, "XDG_CACHE_HOME": tmp}
        env.pop("NUMBA_CACHE_DIR", None)
        p = subprocess.run(
            [sys.executable, "-c", _SNIPPET.format(n=n_modes)],
            env=env,
            capture_output=True,
            text=True,
        )
    if p.returncode != 0:
        raise RuntimeError(f"first use at N = {n_modes} failed: {p.stderr[-2000:]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["total_s"] = out["derive_s"] + out["compile_s"]
    shipped = out.pop("shipped")
    spared = f" (shipped as generated/s{n_modes}: a first use does not derive)" if shipped else ""
    log(
        f"  stiffened robot, N = {n_modes}, first use: derive {out['derive_s']:.1f} s{spared}, "
        f"compile M, h, C {out['compile_s']:.1f} s, total {out['total_s']:.1f} s; per call "
        f"mass_matrix {out['mass_matrix_us']:.2f} us, velocity_term "
        f"{out['velocity_term_us']:.2f} us, coriolis_matrix {out['coriolis_matrix_us']:.2f} us"
    )
    return out


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.first_use", description=__doc__)
    ap.add_argument("modes", type=int, nargs="*", default=[5], help="N (default 5)")
    for n in ap.parse_args(argv).modes:
        first_use(n)


if __name__ == "__main__":
    main()
