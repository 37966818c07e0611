"""``python -m benchmarks.bench [--quick] [--out bench.json]``: the compiled pipeline against a
naive one.

Measures, for the default robot (N = 5) unless said otherwise, each figure the
median over repeated runs after a warm-up call (JIT compilation, caches):

1. **Kernels**, per call [us]: M, C qd, forward dynamics, the partitioned
   matrices, the tracking kinematics and the Jacobian: the generated kernel
   inside a compiled loop and called from Python, beside ``sympy.lambdify``
   (numpy backend, ``cse=True``) of the same expressions (``benchmarks.naive``),
   and the ratio.
2. **One sample** of the shipped ``unknown-case2`` (N = 5, the measured tip
   accelerations, the full modification), per part [us]: the compiled parts
   timed by small compiled harnesses calling the loop's own functions on the
   matrices of a real sample (t = 0.2 s), the total from ``Simulator.advance``
   over every sample the run computed; beside each the naive version
   (``scipy.linalg.expm``, ``scipy.linalg.solve_discrete_are``, solve_ivp) on
   the same inputs, and the ratio. The relative gain error of the loop's
   per-sample Riccati solution against a fully converged one (every sample).
3. **Whole runs**: wall time and real-time factor, N = 3 and N = 5 over 5 s,
   beside the naive pipeline over a short horizon, scaled.
4. **One-off costs**: ``python -m derive --modes 5``, the cold Numba
   compilation (an empty ``NUMBA_CACHE_DIR``) and the cached start of
   ``python -m spacerobot.sim unknown-case2 --no-plots --duration 0.01``, each
   in a subprocess.
5. **N = 1..8**: time per sample and its parts, a table and ``bench_modes.png``.
6. **Spatial robots** (``benchmarks.spatial``): forward dynamics per call and per simulated
   second of the shipped spatial examples, beside Pinocchio's ``aba`` on their rigid limit,
   and their inverse dynamics (O(n^2) and Newton-Euler) beside Pinocchio's ``rnea``.
7. **The spatial Chapter 4 sample** (``benchmarks.spatial_control``): one sample of the
   spatial controller and its parts (plant, measurement, tracking, partitions, M*/C*/K*,
   discretisation, Riccati, gain), on the spatial dissertation robot and
   ``seven-joint-booms``.
8. **Spatial modes** (``benchmarks.spatial_modes``): the largest relative error of each
   shipped spatial robot's first five free and held frequencies against the converged
   finite-element reference of the spatial convergence study.

BLAS runs single-threaded (set in-process for numpy's and scipy's OpenBLAS,
and through OPENBLAS_NUM_THREADS for subprocesses): the matrices are 30 x 30
at most, and on a loaded two-core machine OpenBLAS threads waiting for a
core slow ``scipy.linalg.expm`` down by two orders of magnitude.

One module per measurement: ``benchmarks.kernels`` (1), ``benchmarks.parts``
(2), ``benchmarks.runs`` (3), ``benchmarks.one_off`` and ``benchmarks.calls``
(4), ``benchmarks.modes`` (5); they share ``benchmarks.harnesses`` (the compiled
harnesses), ``benchmarks.sample`` (the scenario and a real sample) and
``benchmarks.timing`` (repetitions, clocks, BLAS threads). This module runs them
and prints the tables.

``--quick`` makes every repetition count and horizon small and skips the two
long one-off measurements (derive, cold compile): a smoke test, not a
measurement.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from benchmarks.calls import plan_time, python_calls
from benchmarks.kernels import bench_kernels
from benchmarks.modes import plot_modes, sweep_modes
from benchmarks.one_off import one_off
from benchmarks.parts import (
    PART_LABELS,
    PARTS,
    compiled_parts,
    naive_parts,
    riccati_accuracy,
    run_profile,
)
from benchmarks.runs import compiled_run, naive_run
from benchmarks.sample import SCENARIO, Sample, scenario
from benchmarks.spatial import bench_spatial
from benchmarks.spatial import table as spatial_table
from benchmarks.spatial_control import bench_spatial_control
from benchmarks.spatial_control import table as spatial_control_table
from benchmarks.spatial_modes import bench_spatial_modes
from benchmarks.spatial_modes import table as spatial_modes_table
from benchmarks.timing import CLOCK, CLOCKS, FULL, QUICK, limit_blas_threads, load, ratio
from spacerobot.simulation.results import atomic_write, versions

__all__ = ["main", "run", "REQUIRED_KEYS"]

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")

#: Keys of bench.json that are always finite positive numbers (also with --quick).
REQUIRED_KEYS = (
    "forward_dynamics_us",
    "sample_us",
    "realtime_factor",
    "ratio_vs_naive",
    "ratio_kernels_vs_lambdify",
    "riccati_us",
    "riccati_rel_error",
    "cached_start_s",
    "forward_dynamics_python_us",
    "advance1_us",
    "python_law_us",
    "plan_ms",
)


# ---------------------------------------------------------------------------
# driver
# ---------------------------------------------------------------------------


def run(quick=False, log=print, with_modes=True, with_one_off=True, clock="cpu"):
    """Every measurement; returns the bench.json document."""
    cfg = dict(QUICK if quick else FULL)
    cfg["clock"] = clock
    blas, restore = limit_blas_threads(1)
    CLOCK[0] = CLOCKS[clock]
    try:
        return _run(cfg, quick, blas, log, with_modes, with_one_off)
    finally:
        restore()
        CLOCK[0] = time.process_time


def _run(cfg, quick, blas, log, with_modes, with_one_off):
    from benchmarks.naive import naive_model

    doc = {
        "quick": quick,
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "processor": platform.processor(),
            "load_average_start": load(),
            "blas_threads": 1,
            "blas_libraries": blas,
        },
        "versions": versions(),
        "settings": cfg,
    }
    t_start = time.perf_counter()

    log("building the naive model (derive + lambdify), N = 5 ...")
    nm5 = naive_model(5)
    doc["naive_model_build_s"] = {"5": nm5.build_time}
    sc5 = scenario(5)
    sample = Sample(sc5, cfg["sample_at"])

    log("kernels, per call (N = 5):")
    doc["kernels_us"] = kern = bench_kernels(cfg, nm5, sample, log)
    doc["forward_dynamics_us"] = kern["forward_dynamics"]["compiled_loop_us"]
    doc["forward_dynamics_python_us"] = kern["forward_dynamics_facade"]["compiled_python_us"]
    doc["ratio_kernels_vs_lambdify"] = {k: v["ratio"] for k, v in kern.items() if "ratio" in v}

    log("one sample, by parts (N = 5):")
    comp, comp_info = compiled_parts(cfg, sample, log)
    nav, nav_info = naive_parts(cfg, sample, nm5, log)
    log("whole runs:")
    D = cfg["whole_duration"]  # None: the scenario's 5 s (--quick: a short run)
    run5 = compiled_run(sc5, cfg["whole_repeats"], duration=D)
    log(
        f"  compiled N = 5: {run5['wall_s']:.3f} s for {run5['simulated_s']:.3f} s simulated "
        f"({run5['message']})"
    )
    run3 = compiled_run(scenario(3), cfg["whole_repeats"], duration=D)
    log(f"  compiled N = 3: {run3['wall_s']:.3f} s for {run3['simulated_s']:.3f} s simulated")
    H = cfg["naive_horizon"]
    nrun5 = naive_run(sc5, nm5, H)
    log(f"  naive N = 5 over {H} s: {nrun5['wall_s']:.2f} s")
    same5 = compiled_run(sc5, cfg["whole_repeats"], duration=H)
    if quick:
        nrun3 = same3 = None  # (saves building the N = 3 naive model)
    else:
        nm3 = naive_model(3)
        doc["naive_model_build_s"]["3"] = nm3.build_time
        nrun3 = naive_run(scenario(3), nm3, H)
        same3 = compiled_run(scenario(3), cfg["whole_repeats"], duration=H)
        log(f"  naive N = 3 over {H} s: {nrun3['wall_s']:.2f} s")
    comp["total"] = run5["us_per_sample"]
    comp["total_same_horizon"] = same5["us_per_sample"]
    nav["total"] = nav["total_same_horizon"] = nrun5["us_per_sample"]
    doc["sample_us"] = comp["total"]
    doc["sample_parts_us"] = {
        "compiled": comp,
        "naive": nav,
        "ratio": {k: ratio(nav[k], comp[k]) for k in nav if k in comp},
        "share_of_total": {k: comp[k] / comp["total"] for k in PARTS},
        "sample_t": sample.t,
        "compiled_info": comp_info,
        "naive_info": nav_info,
        "total_note": (
            f"compiled: Simulator.advance over the "
            f"{run5['samples']} samples of the run "
            f"({run5['message']}); first samples: the "
            f"first {nrun5['samples']} ({H} s) in both "
            "pipelines"
        ),
    }
    doc["riccati_us"] = comp["riccati"]
    doc["riccati_parts_us"] = {k: comp[k] for k in ("riccati_warm", "riccati_cold", "riccati_sda")}
    doc["riccati_parts_us"]["scipy_solve_discrete_are"] = nav["riccati"]
    if not quick:
        late = Sample(sc5, 1500)
        doc["sample_parts_late_us"], doc["sample_parts_late_info"] = compiled_parts(cfg, late, log)
        doc["run_profile"] = prof = run_profile(sc5)
        log(
            "  per 100 samples [us/sample]: " + ", ".join(f"{r['us_per_sample']:.0f}" for r in prof)
        )
    log("Riccati accuracy:")
    acc = riccati_accuracy(
        cfg, sc5 if D is None else sc5.override("simulation.duration", D), sample, log
    )
    doc["riccati_accuracy"] = acc
    doc["riccati_rel_error"] = max(acc["max_over_run"], 1e-300)

    wr = doc["whole_run"] = {
        "compiled_n5": run5,
        "compiled_n3": run3,
        "naive_n5": nrun5,
        "compiled_n5_same_horizon": same5,
        "naive_n5_5s_estimate_s": nrun5["wall_per_simulated_s"] * 5.0,
        "compiled_n5_5s_estimate_s": run5["wall_per_simulated_s"] * 5.0,
    }
    doc["realtime_factor"] = run5["realtime_factor"]
    doc["realtime_factor_n3"] = run3["realtime_factor"]
    doc["ratio_vs_naive"] = ratio(nrun5["wall_per_simulated_s"], run5["wall_per_simulated_s"])
    doc["ratio_vs_naive_cpu"] = {
        "5": ratio(nrun5["cpu_per_simulated_s"], run5["cpu_per_simulated_s"])
    }
    doc["ratio_vs_naive_same_horizon"] = {
        "5": ratio(nrun5["wall_per_simulated_s"], same5["wall_per_simulated_s"])
    }
    if nrun3 is not None:
        wr.update(
            naive_n3=nrun3,
            compiled_n3_same_horizon=same3,
            naive_n3_5s_estimate_s=nrun3["wall_per_simulated_s"] * 5.0,
        )
        doc["ratio_vs_naive_n3"] = ratio(
            nrun3["wall_per_simulated_s"], run3["wall_per_simulated_s"]
        )
        doc["ratio_vs_naive_cpu"]["3"] = ratio(
            nrun3["cpu_per_simulated_s"], run3["cpu_per_simulated_s"]
        )
        doc["ratio_vs_naive_same_horizon"]["3"] = ratio(
            nrun3["wall_per_simulated_s"], same3["wall_per_simulated_s"]
        )

    log("calls from Python:")
    doc["python_calls"] = pc = python_calls(cfg, log)
    doc["advance1_us"], doc["python_law_us"] = pc["advance1_us"], pc["python_law_us"]
    doc["plan"] = plan_time(cfg, log)
    doc["plan_ms"] = doc["plan"]["plan_ms"]
    log("spatial robots:")
    doc["spatial"] = bench_spatial(quick)
    log("the spatial Chapter 4 sample:")
    doc["spatial_control"] = bench_spatial_control(quick)
    log("the shipped spatial robots' modes against the converged reference:")
    doc["spatial_modes"] = bench_spatial_modes(quick)

    if with_one_off:
        log("one-off costs:")
        doc["one_off"] = one_off(cfg, log)
        doc["cached_start_s"] = doc["one_off"]["cached_start_s"]
        doc["cold_start_s"] = doc["one_off"].get("cold_compile_s")
        doc["cold_case1_s"] = doc["one_off"].get("cold_case1_s")
        doc["import_s"] = doc["one_off"].get("import_s")
    if with_modes:
        log("N = 1..8:")
        doc["modes"] = sweep_modes(cfg, modes=cfg["modes"], log=log)
    doc["machine"]["load_average_end"] = load()
    doc["bench_wall_s"] = time.perf_counter() - t_start
    return doc


def f(v, unit="", digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if abs(v) >= 100:
        return f"{v:.0f}{unit}"
    return f"{v:.{digits}g}{unit}"


def format_table(doc):
    """The report printed at the end."""
    L = []
    L.append(
        f"spacerobot benchmark{' (--quick: smoke test, not a measurement)' if doc['quick'] else ''}"
        f": {doc['machine']['cpus']} CPUs, load {doc['machine']['load_average_start']} -> "
        f"{doc['machine'].get('load_average_end')}, BLAS single-threaded; per-call and "
        f"per-part figures on {doc['settings']['clock']} time"
    )
    L.append("")
    L.append("Kernels, N = 5, per call [us]      compiled loop  compiled call  lambdify  ratio")
    for name, r in doc["kernels_us"].items():
        if "lambdify_us" not in r:
            L.append(f"  {name:<32} {'':>13}  {f(r['compiled_python_us']):>13}")
            continue
        L.append(
            f"  {name:<32} {f(r['compiled_loop_us']):>13}  {f(r['compiled_python_us']):>13}"
            f"  {f(r['lambdify_us']):>8}  {f(r['ratio'])}"
        )
    sp = doc["sample_parts_us"]
    c, n, rt = sp["compiled"], sp["naive"], sp["ratio"]
    L.append("")
    L.append(f"One sample of {SCENARIO}, N = 5, at t = {sp['sample_t']:.3f} s [us]")
    L.append(f"  {'part':<34} {'compiled':>9} {'share':>6} {'naive':>9} {'ratio':>7}")
    for k in PARTS + ("sum_of_parts", "controller", "total", "total_same_horizon"):
        share = f"{100 * c[k] / c['total']:.0f}%" if k in PARTS else ""
        L.append(
            f"  {PART_LABELS[k]:<34} {f(c[k]):>9} {share:>6} {f(n.get(k)):>9} {f(rt.get(k)):>7}"
        )
    ci = sp["compiled_info"]
    L.append(
        f"  Riccati: warm start {f(c['riccati_warm'])} us ({ci['newton_steps']} Newton steps, "
        f"{ci['stein_doublings']} Stein doublings); cold SDA + 1 Newton {f(c['riccati_cold'])} us "
        f"(SDA alone {f(c['riccati_sda'])} us, {ci['sda_doublings']} doublings)"
    )
    L.append(f"  total: {sp['total_note']}")
    if "sample_parts_late_us" in doc:
        lt = doc["sample_parts_late_us"]
        li = doc["sample_parts_late_info"]
        L.append(
            "  the same parts at t = 1.5 s [us]: "
            + ", ".join(f"{k} {f(lt[k])}" for k in PARTS)
            + f"; sum {f(lt['sum_of_parts'])}, controller "
            f"{f(lt['controller'])} (warm start: {li['newton_steps']} Newton steps, "
            f"{li['stein_doublings']} Stein doublings)"
        )
    if "run_profile" in doc:
        L.append(
            "  along the run, per 100 samples [us/sample (Riccati iterations)]: "
            + ", ".join(
                f"{f(r['us_per_sample'])} ({r['riccati_iterations_mean']:.0f})"
                for r in doc["run_profile"]
            )
        )
    acc = doc["riccati_accuracy"]
    L.append(
        f"  gain error of the loop's Riccati solution: max {acc['max_over_run']:.2e} over "
        f"{acc['samples_checked']} samples (median {acc['median_over_run']:.2e})"
        + (
            f"; at the sample vs 40 digits {acc['sample_vs_40_digits']:.1e}, scipy "
            f"{acc['scipy_vs_40_digits']:.1e}"
            if "sample_vs_40_digits" in acc
            else ""
        )
    )
    wr = doc["whole_run"]
    L.append("")
    L.append(
        "Whole runs               simulated  wall [s]  CPU [s]  wall/sim s  real-time factor "
        "(wall, CPU)"
    )
    for key, label in (
        ("compiled_n3", "compiled N = 3"),
        ("compiled_n5", "compiled N = 5"),
        ("naive_n3", "naive N = 3"),
        ("naive_n5", "naive N = 5"),
    ):
        if key not in wr:
            continue
        r = wr[key]
        L.append(
            f"  {label:<22} {r['simulated_s']:>8.3f}s  {f(r['wall_s']):>8}  {f(r['cpu_s']):>7}  "
            f"{f(r['wall_per_simulated_s']):>10}  {f(r['realtime_factor'])}, "
            f"{f(r['realtime_factor_cpu'])}"
        )
    L.append(
        f"  5 simulated seconds: compiled N = 3 {f(wr['compiled_n3']['wall_s'])} s"
        + (
            f", naive N = 3 {f(wr['naive_n3_5s_estimate_s'])} s (scaled)"
            if "naive_n3" in wr
            else ""
        )
        + f"; compiled N = 5 {f(wr['compiled_n5_5s_estimate_s'])} s, naive N = 5 "
        f"{f(wr['naive_n5_5s_estimate_s'])} s (both scaled)"
    )
    same, cpu = doc["ratio_vs_naive_same_horizon"], doc["ratio_vs_naive_cpu"]
    L.append(
        f"  naive / compiled per simulated second, N = 5: {f(doc['ratio_vs_naive'])} (wall), "
        f"{f(cpu['5'])} (CPU), {f(same['5'])} (compiled over the same first "
        f"{doc['settings']['naive_horizon']} s)"
        + (
            f"; N = 3: {f(doc['ratio_vs_naive_n3'])}, {f(cpu['3'])}, {f(same['3'])}"
            if "3" in same
            else ""
        )
    )
    pc = doc["python_calls"]
    L.append("")
    L.append(
        f"From Python, N = {pc['n_modes']}, per sample [us]: advance(1) {f(pc['advance1_us'])}, "
        f"advance(250) {f(pc['advance250_us'])} (a compiled law of one's own); a plain-Python "
        f"law {f(pc['python_law_us'])}; the scenario's laws advance(1) "
        f"{f(pc['own_laws_advance1_us'])}, advance(250) {f(pc['own_laws_advance250_us'])}"
    )
    if "spatial" in doc:
        L.append("")
        L.append(spatial_table(doc["spatial"]))
    if "spatial_control" in doc:
        L.append("")
        L.append("The spatial Chapter 4 sample and its parts:")
        L.append(spatial_control_table(doc["spatial_control"]))
    if "spatial_modes" in doc:
        L.append("")
        L.append(spatial_modes_table(doc["spatial_modes"]))
    pl = doc["plan"]
    L.append(
        f"One plan, case 2, homotopy, warm: {f(pl['plan_ms'])} ms ({pl['nfev']} F / "
        f"{pl['njev']} DF shootings of {pl['n_steps']} RK4 steps; construction "
        f"{f(pl['construct_ms'])} ms)"
    )
    if "one_off" in doc:
        o = doc["one_off"]
        L.append("")
        L.append(
            f"One-off: derive N = 5 {f(o.get('derive_n5_s'), ' s')}, cold start with an empty "
            f"Numba cache {f(o.get('cold_compile_s'), ' s')}, cached start "
            f"{f(o['cached_start_s'], ' s')} ({o['command']})"
        )
        if o.get("stiffened_first_use"):
            s = o["stiffened_first_use"]
            L.append(
                f"Stiffened robot, N = 5, first use: derive {f(s['derive_s'], ' s')}, compile "
                f"M, h, C {f(s['compile_s'], ' s')} (python -m benchmarks.first_use 5)"
            )
    if "modes" in doc:
        L.append("")
        L.append(
            "N   substeps  omega dt  us/sample  sum of parts  plant  controller kernels  "
            "discretise  Riccati  gain"
        )
        notes = []
        for N, r in doc["modes"].items():
            if r.get("note"):
                notes.append(f"  N = {N}: {r['note']}")
            L.append(
                f"{N:<3} {r['substeps']:>8}  {r['omega_dt']:8.2f}  {f(r['us_per_sample']):>9}  "
                f"{f(r['sum_of_parts_us']):>12}  "
                f"{f(r.get('plant_us')):>5}  {f(r.get('controller_kernels_us')):>18}  "
                f"{f(r.get('discretize_us')):>10}  {f(r.get('riccati_us')):>7}  "
                f"{f(r.get('gain_us')):>4}"
            )
        L.extend(notes)
    return "\n".join(L)


def jsonable(v):
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.bench", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--quick", action="store_true", help="small repetition counts (a smoke test)")
    ap.add_argument(
        "--out",
        default="bench.json",
        help="output JSON (default bench.json); the plot bench_modes.png is written beside it",
    )
    ap.add_argument("--no-modes", action="store_true", help="skip the N = 1..8 sweep")
    ap.add_argument(
        "--clock",
        choices=sorted(CLOCKS),
        default="cpu",
        help="clock of the per-call and per-part figures (default cpu: the process's "
        "CPU time; whole runs report wall and CPU time both)",
    )
    args = ap.parse_args(argv)
    doc = jsonable(run(quick=args.quick, with_modes=not args.no_modes, clock=args.clock))
    out = Path(args.out)
    if "modes" in doc:
        png = plot_modes(
            {int(k): v for k, v in doc["modes"].items()}, out.with_name("bench_modes.png")
        )
        doc["modes_plot"] = str(png)
    text = json.dumps(doc, indent=1, allow_nan=False)
    atomic_write(out, lambda tmp: Path(tmp).write_text(text + "\n"))
    print()
    print(format_table(doc))
    print(f"\nwrote {out}" + (f" and {doc['modes_plot']}" if "modes_plot" in doc else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
