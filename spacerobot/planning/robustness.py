"""Robustness of the planner's solvers: success against the distance of the initial guess.

The dissertation claims that the probability-one homotopy converges from
initial guesses far from the solution, where Newton shooting may not
(Sec. 3.1.3). :func:`robustness_table` measures it on the example of Sec. 3.4.
This sits beside the solvers it measures, and needs nothing above them.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from spacerobot.codes import HomotopyStatus, PlanStatus
from spacerobot.errors import SolverError, check_choice, check_count
from spacerobot.planning.kinematics import CASES, PlanningKinematics
from spacerobot.planning.planner import Planner

__all__ = ["robustness_table", "format_robustness"]


def robustness_table(
    case,
    n_guesses=100,
    seed=0,
    *,
    sigmas=(1.0, 5.0),
    center="zero",
    unknowns=("velocity", "redundant"),
    methods=("homotopy", "newton"),
    n_steps=500,
    max_steps=1000,
    desired=None,
    kinematics=None,
):
    """Success rate and cost of the homotopy and of Newton shooting from random guesses.

    The guesses are initial rates ``w = w_c + sigma * xi``, ``xi ~ N(0, I_n)``
    drawn once from ``numpy.random.default_rng(seed)`` (the same xi for every
    sigma, method and kind of unknowns), with ``w_c = 0`` (``center="zero"``)
    or the reference plan's initial rate (``center="reference"``); for
    ``unknowns="redundant"`` the guess is the arm rates of the same w (``(w_3,
    w_4)`` for the dissertation's n = 5). A run succeeds when
    its plan has status CONVERGED (end conditions met, output realised to
    1e-6). The reference is the plan found from the transcription start
    (:meth:`Planner.guess`), the minimum of the cost as far as the
    transcription tells.

    Parameters
    ----------
    case : int or array_like (n,)
        1 or 2 (Sec. 3.4), or an initial configuration.
    n_guesses, seed : int
    sigmas : sequence of float
    center : {"zero", "reference"}
    unknowns, methods : sequence of str
    n_steps : int
        RK4 steps of the planners (default 500, coarser than the planner's
        default; the plans of Sec. 3.4 still realise y_d to about 3e-10).
    max_steps : int
        Homotopy step budget.
    desired : DesiredOutput, optional
    kinematics : PlanningKinematics, optional
        The chain (n planning coordinates); default the dissertation's (n = 5).

    Returns
    -------
    list of dict
        One row per (unknowns, sigma, method) with the keys ``case``,
        ``unknowns``, ``center``, ``sigma``, ``method``, ``runs``, ``defined`` (guesses at
        which F is defined), ``successes``, ``success_rate``, ``minimum``
        (successes at the reference's cost, mirror images included),
        ``plans`` (distinct plans found), ``mean_nfev``, ``mean_njev`` (over
        all runs), ``mean_nfev_success``, ``mean_njev_success`` (over the
        successes), ``mean_time`` [s], ``reference_cost`` and ``failures``
        (the failed runs counted by how they ended: the plan's status, and
        for the homotopy its own, e.g. ``"NOT_CONVERGED/NON_FINITE"``).
    """
    c = CASES[case] if isinstance(case, int) and case in CASES else case
    n_guesses = check_count(n_guesses, "n_guesses")
    check_choice(center, ("zero", "reference"), "center")
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    n = kin.n
    xi = np.random.default_rng(seed).standard_normal((n_guesses, n))
    rows = []
    for kind in unknowns:
        planner = Planner(c, desired, unknowns=kind, n_steps=n_steps, kinematics=kin)
        reference = planner.solve("homotopy", max_steps=max_steps)
        if not reference.success:
            reference = planner.solve("newton")
        if not reference.success:
            raise SolverError(
                f"robustness_table: no reference plan for case {case!r}: {reference.message}"
            )
        for sigma in sigmas:
            w_c = reference.w if center == "reference" else np.zeros(n)
            guesses = [planner.unknowns_from_rate(w_c + sigma * x) for x in xi]
            defined = int(sum(np.all(np.isfinite(planner.residual(g))) for g in guesses))
            for method in methods:
                plans = [planner.solve(method, g, max_steps=max_steps) for g in guesses]
                good = [p for p in plans if p.success]
                at_minimum = [
                    p for p in good if abs(p.cost - reference.cost) <= 1e-7 * (1.0 + reference.cost)
                ]
                distinct = []
                for p in good:
                    if all(np.max(np.abs(p.w - o)) >= 1e-6 for o in distinct):
                        distinct.append(p.w)
                rows.append(
                    {
                        "case": case,
                        "unknowns": kind,
                        "center": center,
                        "sigma": float(sigma),
                        "method": method,
                        "runs": n_guesses,
                        "defined": defined,
                        "successes": len(good),
                        "success_rate": len(good) / n_guesses,
                        "minimum": len(at_minimum),
                        "plans": len(distinct),
                        "mean_nfev": float(np.mean([p.nfev for p in plans])),
                        "mean_njev": float(np.mean([p.njev for p in plans])),
                        "mean_nfev_success": (
                            float(np.mean([p.nfev for p in good])) if good else math.nan
                        ),
                        "mean_njev_success": (
                            float(np.mean([p.njev for p in good])) if good else math.nan
                        ),
                        "mean_time": float(np.mean([p.wall_time for p in plans])),
                        "reference_cost": reference.cost,
                        "failures": dict(Counter(_failure(p) for p in plans if not p.success)),
                    }
                )
    return rows


def _failure(plan):
    """How a failed plan ended: its status name, with the homotopy's own after a slash."""
    name = PlanStatus(plan.status).name
    if plan.method == "homotopy" and plan.solver_status is not None:
        name += "/" + HomotopyStatus(plan.solver_status).name
    return name


def format_robustness(rows) -> str:
    """The rows of :func:`robustness_table` as a Markdown table."""
    head = (
        "| case | unknowns | guesses w | method | F defined at guess | success "
        "| at the minimum | distinct plans | mean nfev / njev "
        "| mean nfev / njev (successes) | mean time [s] |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        centre = "0" if r["center"] == "zero" else "w*"
        lines.append(
            f"| {r['case']} | {r['unknowns']} | {centre} + N(0, {r['sigma']:g}^2 I) | "
            f"{r['method']} | {r['defined']}/{r['runs']} | {r['successes']}/{r['runs']} | "
            f"{r['minimum']} | {r['plans']} | {r['mean_nfev']:.1f} / {r['mean_njev']:.1f} | "
            f"{r['mean_nfev_success']:.1f} / {r['mean_njev_success']:.1f} | "
            f"{r['mean_time']:.3f} |"
        )
    return "\n".join(lines)
