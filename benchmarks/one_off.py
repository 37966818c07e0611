"""4. One-off costs, each in a subprocess: the derivation, the cold and cached first
run, the import and the quick commands.

Part of ``python -m benchmarks.bench`` (``benchmarks/bench.py``).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.first_use import first_use
from benchmarks.sample import SCENARIO

# ---------------------------------------------------------------------------
# 4. one-off costs (subprocesses)
# ---------------------------------------------------------------------------


def timed(cmd, env=None, cwd=None, ok=(0,)):
    """Wall time of a subprocess (its CPU time, user + system, in timed.cpu)."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    timed.cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if p.returncode not in ok:
        raise RuntimeError(f"{' '.join(cmd)} exited with {p.returncode}: {p.stderr[-2000:]}")
    return dt


def one_off(cfg, log=print):
    repo = Path(__file__).resolve().parents[1]
    env = dict(os.environ)
    out = {}
    sim_cmd = [
        sys.executable,
        "-m",
        "spacerobot.cli.sim",
        SCENARIO,
        "--no-plots",
        "--duration",
        "0.01",
    ]
    with tempfile.TemporaryDirectory(prefix="spacerobot-bench-") as tmp:
        tmp = Path(tmp)
        if cfg["one_off"]:
            if (repo / "derive" / "__init__.py").exists():
                out["derive_n5_s"] = timed(
                    [
                        sys.executable,
                        "-m",
                        "derive",
                        "--modes",
                        "5",
                        "--out",
                        str(tmp / "generated"),
                    ],
                    env=env,
                    cwd=repo,
                )
                out["derive_n5_cpu_s"] = timed.cpu
                log(f"  make derive (N = 5): {out['derive_n5_s']:.1f} s")
                out["stiffened_first_use"] = first_use(5, log)
            else:
                out["derive_n5_s"] = None
                out["derive_note"] = "derive/ not found beside spacerobot/"
            cache = tmp / "numba-cache"
            cache.mkdir()
            out["cold_compile_s"] = timed(
                sim_cmd + ["--out", str(tmp / "cold")],
                env={**env, "NUMBA_CACHE_DIR": str(cache)},
                ok=(0, 1),
            )
            out["cold_compile_cpu_s"] = timed.cpu
            log(f"  cold start (empty Numba cache): {out['cold_compile_s']:.1f} s")
            # the first case1 of a new user: every cache empty, then the same again, cached
            case1 = [sys.executable, "-m", "spacerobot.sim", "case1", "--no-plots"]
            fresh = {k: v for k, v in env.items() if k != "NUMBA_CACHE_DIR"}
            fresh["XDG_CACHE_HOME"] = str(tmp / "xdg")
            out["cold_case1_s"] = timed(case1 + ["--out", str(tmp / "c1")], env=fresh)
            out["cold_case1_cpu_s"] = timed.cpu
            out["cached_case1_s"] = timed(case1 + ["--out", str(tmp / "c2")], env=fresh)
            log(
                f"  case1 --no-plots, empty caches: {out['cold_case1_s']:.1f} s "
                f"(CPU {out['cold_case1_cpu_s']:.0f} s); cached {out['cached_case1_s']:.1f} s"
            )
        else:
            out["derive_n5_s"] = out["cold_compile_s"] = None
            out["note"] = "derive and cold compile skipped with --quick"
        timed(sim_cmd + ["--out", str(tmp / "warm0")], env=env, ok=(0, 1))  # fills the cache
        starts, cpus = [], []
        for i in range(cfg["cached_repeats"]):
            starts.append(timed(sim_cmd + ["--out", str(tmp / f"warm{i + 1}")], env=env, ok=(0, 1)))
            cpus.append(timed.cpu)
        out["cached_start_s"] = statistics.median(starts)
        out["cached_start_cpu_s"] = statistics.median(cpus)
        if out.get("cold_compile_s"):
            out["compile_s"] = out["cold_compile_s"] - out["cached_start_s"]
        log(f"  cached start: {out['cached_start_s']:.2f} s")
    quick = {
        "import_s": [sys.executable, "-c", "import spacerobot"],
        "help_s": [sys.executable, "-m", "spacerobot.sim", "--help"],
        "list_s": [sys.executable, "-m", "spacerobot.sim", "--list"],
    }
    for key, cmd in quick.items():
        out[key] = statistics.median(timed(cmd, env=env) for _ in range(5))
    log(
        f"  import spacerobot {out['import_s']:.2f} s, --help {out['help_s']:.2f} s, "
        f"--list {out['list_s']:.2f} s (median of 5)"
    )
    out["command"] = " ".join(["python"] + sim_cmd[1:])
    return out
