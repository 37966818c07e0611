"""Chapter 3 end to end: a target whose motion is known a priori (Secs. 3.1-3.4).

plan (homotopy or Newton shooting, ``spacerobot.planning``) -> zero-order
motion -> inverse dynamics Q0, F0 (Eq. 2.22) -> first-order system,
disturbance rejection and finite-horizon LQR (``spacerobot.planning.perturbation``)
-> uncontrolled and controlled first-order responses -> F0 + F1 applied to the
full nonlinear model, compared with the first-order prediction.

Scenario files (``spacerobot/scenarios/known-case*.toml``) carry
``kind = "known-target"`` and the tables ``[robot]``, ``[plan]``,
``[control]`` and ``[simulation]`` below. The robot is the dissertation's
(the ``[robot]`` parameters of Sec. 3.4) or a robot description (``[robot]
description = ...``, e.g. ``known-three-link.toml``): the plan is then made on
its chain (n = L + 2 planning coordinates ``[x0, y0, th1, ..., th_L]``, th0 = 0)
and the design on its n_r rigid and its elastic coordinates.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spacerobot import planning
from spacerobot.control.controller import measurement_layout
from spacerobot.control.law import Law
from spacerobot.planning.perturbation import (
    FirstOrderSystem,
    ZeroOrderMotion,
    first_order_system,
    inverse_dynamics,
    riccati_differential,
    simulate_first_order,
    weights,
)
from spacerobot.simulation import simulate
from spacerobot.simulation.metrics import robot_of
from spacerobot.simulation.results import atomic_write, versions, write_text
from spacerobot.simulation.scenario import Initial, Scenario, Simulation
from spacerobot.studies.known_scenario import KnownScenario, load_any, planning_kinematics

__all__ = [
    "KnownScenario",
    "KnownTargetResult",
    "solve_known_target",
    "write_known_target",
    "write_known_figures",
    "run_known_target",
    "open_loop_law",
    "load_any",
]


def _interpolate(t_grid, values, t):
    k = min(max(np.searchsorted(t_grid, t, side="right") - 1, 0), len(t_grid) - 2)
    s = min(max((t - t_grid[k]) / (t_grid[k + 1] - t_grid[k]), 0.0), 1.0)
    return (1 - s) * values[k] + s * values[k + 1]


def open_loop_law(
    motion: ZeroOrderMotion, Q0, system: FirstOrderSystem, K=None, R=None, *, n_tips=2
):
    """A law writing Q (``spacerobot.control.law``): Q = [Q0; 0] + u_p + u_c on the full model.

    u_p = -d (Eq. 3.35) and u_c = -R^-1 B^T K x1 (Eq. 3.38), with the first-order state
    x1 = [q - q0; qd - qd0] measured on the nonlinear plant (q0 has no elastic part).
    Used to compare the first-order prediction with the nonlinear response. The robot
    has the motion's n_r rigid coordinates and `n_tips` flexible links (the
    dissertation's 6 and 2; ``len(Model.arms)`` on a chain).
    """
    n, n_r = system.B.shape[2], motion.q.shape[1]
    lay = measurement_layout(n_rigid=n_r, n_elastic=n - n_r, n_tips=n_tips)
    Rinv = None if R is None else np.linalg.inv(R)
    x1 = np.zeros(2 * n)

    def law(t, meas, params, Q):
        A, B, d = system.at(t)
        x1[:n_r] = meas[lay["q_r"]] - _interpolate(motion.t, motion.q, t)
        x1[n_r:n] = meas[lay["q_e"]]
        x1[n : n + n_r] = meas[lay["qd_r"]] - _interpolate(motion.t, motion.qd, t)
        x1[n + n_r :] = meas[lay["qd_e"]]
        Q[:] = -d
        Q[:n_r] += _interpolate(motion.t, Q0, t)
        if K is not None:
            Q -= Rinv @ (B.T @ (_interpolate(system.t, K, t) @ x1))

    return law


def _rigid(q):
    """Planning coordinates [x0, y0, th1, ..., th_L] -> rigid ones [x0, y0, th0 = 0, th1, ...]."""
    q = np.atleast_2d(q)
    return np.hstack([q[:, :2], np.zeros((len(q), 1)), q[:, 2:]])


def _chain_sections(sim_sc, description):
    """The Chapter 4 sections of the nonlinear check sized for the robot's chain.

    The check runs its own law (:func:`open_loop_law`), so the tracking and
    vibration laws are unused, but the scenario's checks want their sizes: the
    prescribed coordinates th0 .. th_(L-1) (n_r - 3 of them, never the output
    angle) and one pair of vibration weights per flexible link.
    """
    rigid = description.rigid_names()
    tracking = dataclasses.replace(sim_sc.tracking, prescribed=tuple(rigid[2 : len(rigid) - 1]))
    weights_ = (sim_sc.vibration.q_weight[0],) * (2 * len(description.modes()))
    vibration = dataclasses.replace(sim_sc.vibration, q_weight=weights_)
    return sim_sc.replace(tracking=tracking, vibration=vibration)


@dataclass
class KnownTargetResult:
    """Outcome of a known-target run (plan, design, first-order and nonlinear responses).

    Attributes
    ----------
    status : int
        The plan's (``spacerobot.codes.PlanStatus``).
    message : str
    success : bool
        The plan converged and, if it ran, the nonlinear check reached its end.
    summary : dict
        Plain numbers for summary.json (the plan, the first-order responses, the
        nonlinear check, the wall time, the versions and the scenario).
    arrays : dict
        The arrays of results.npz.
    figures : dict or None
        What ``spacerobot.plots.write_chapter3_figures`` draws (None if the plan failed).
    scenario : KnownScenario
    """

    status: int
    message: str
    success: bool
    summary: dict
    arrays: dict
    figures: dict | None
    scenario: KnownScenario = field(repr=False)


def solve_known_target(sc: KnownScenario) -> KnownTargetResult:
    """Plan, design and simulate one known-target scenario (Secs. 3.1-3.4), writing nothing."""
    wall = time.perf_counter()
    robot = robot_of(sc.robot)
    n, N, n_r = robot.n, robot.n_modes, robot.n_rigid
    planner = planning.Planner(
        sc.plan.c,
        formulation=sc.plan.formulation,
        n_steps=sc.plan.n_steps,
        kinematics=planning_kinematics(sc.robot),
    )
    plan = planner.solve(method=sc.plan.method)
    arrays = {
        "t": plan.t,
        "q_plan": plan.q,
        "qd_plan": plan.qd,
        "qdd_plan": plan.qdd,
        "cost": np.array(plan.cost),
    }
    summary = {
        "status": int(plan.status),
        "message": f"plan: {plan.message}",
        "success": bool(plan.success),
        "plan": {
            "cost": float(plan.cost),
            "method": plan.method,
            "formulation": plan.formulation,
            "nfev": int(plan.nfev),
            "njev": int(plan.njev),
            "residual": float(plan.residual),
            "end_condition": float(plan.end_condition),
            "output_error": float(plan.output_error),
            "wall_time_s": float(plan.wall_time),
        },
    }
    figures = None
    if plan.success:
        idx = np.linspace(0, len(plan.t) - 1, sc.control.grid).round().astype(int)
        motion = ZeroOrderMotion(
            plan.t[idx], _rigid(plan.q[idx]), _rigid(plan.qd[idx]), _rigid(plan.qdd[idx])
        )
        Q0, F0 = inverse_dynamics(robot, motion)
        system = first_order_system(robot, motion)
        Qw, Rw = weights(
            n, sc.control.position_weight, sc.control.velocity_weight, sc.control.r_weight
        )
        K = riccati_differential(system, Qw, Rw, substeps=sc.control.riccati_substeps)
        x0 = np.zeros(2 * n)
        x0[n_r:n] = sc.control.xi
        dt = 1e-3
        t1, xu, _, _ = simulate_first_order(system, x0, reject=False, dt=dt)
        _, xc, up, uc = simulate_first_order(system, x0, K=K, R=Rw, dt=dt)
        Gi = robot.model.G_inv
        arrays.update(
            {
                "t_design": motion.t,
                "q0": motion.q,
                "Q0": Q0,
                "F0": F0,
                "t1": t1,
                "x_uncontrolled": xu,
                "x_controlled": xc,
                "F_rejection": up @ Gi.T,
                "F_lqr": uc @ Gi.T,
            }
        )
        summary["first_order"] = {
            "max_elastic_uncontrolled": float(np.abs(xu[:, n_r:n]).max()),
            "final_elastic_uncontrolled": float(np.abs(xu[-1, n_r:n]).max()),
            "max_elastic_controlled": float(np.abs(xc[:, n_r:n]).max()),
            "final_elastic_controlled": float(np.abs(xc[-1, n_r:n]).max()),
            "max_rejection_force": float(np.abs(up @ Gi.T).max()),
            "max_lqr_force": float(np.abs(uc @ Gi.T).max()),
        }
        summary["message"] = f"planned and designed (cost {plan.cost:.6g})"
        if sc.simulation.enabled:
            t_f = float(plan.t[-1])
            sim_sc = Scenario(
                name=sc.name,
                robot=sc.robot,
                simulation=Simulation(
                    duration=t_f, period=sc.simulation.period, substeps=sc.simulation.substeps
                ),
                initial=Initial(
                    q_r=tuple(motion.q[0]), qd_r=tuple(motion.qd[0]), xi=sc.control.xi, xi_rate=0.0
                ),
            )
            sim_sc = sim_sc.replace(vibration=dataclasses.replace(sim_sc.vibration, law="none"))
            sim_sc = _chain_sections(sim_sc, sc.robot)
            n_tips = len(robot.model.arms)
            law = open_loop_law(motion, Q0, system, K, Rw, n_tips=n_tips)
            r = simulate(sim_sc, law=Law(law, writes="Q"))
            q0 = np.array([np.interp(r.t, motion.t, motion.q[:, i]) for i in range(n_r)]).T
            q1 = np.array([np.interp(r.t, t1, xc[:, i]) for i in range(n)]).T
            mis = r.q - np.hstack([q0, np.zeros((len(r.t), n - n_r))]) - q1
            arrays.update(
                {
                    "t_nonlinear": r.t,
                    "q_nonlinear": r.q,
                    "qd_nonlinear": r.qd,
                    "F_nonlinear": r.F,
                    "first_order_mismatch": mis,
                }
            )
            summary["nonlinear"] = {
                "status": int(r.status),
                "message": r.message,
                "max_mismatch_rigid": float(np.abs(mis[:, :n_r]).max()),
                "max_mismatch_elastic": float(np.abs(mis[:, n_r:]).max()),
                "max_first_order_rigid": float(np.abs(q1[:, :n_r]).max()),
                "max_first_order_elastic": float(np.abs(q1[:, n_r:]).max()),
            }
            if not r.success:
                summary["success"] = False
                summary["message"] += f"; nonlinear run: {r.message}"
        figures = {
            "t": arrays["t_design"],
            "q": np.hstack([arrays["q0"], np.zeros((len(idx), n - n_r))]),
            "y_t": _desired_angles(planner, arrays["t_design"]),
            "F0": F0,
            "t1": t1,
            "x_uncontrolled": xu,
            "x_controlled": xc,
            "F_rejection": arrays["F_rejection"],
            "F_lqr": arrays["F_lqr"],
        }
    summary.update(
        {
            "wall_time_s": time.perf_counter() - wall,
            "versions": versions(),
            "scenario": sc.to_dict(),
            "n_modes": N,
        }
    )
    return KnownTargetResult(
        int(plan.status), summary["message"], summary["success"], summary, arrays, figures, sc
    )


def write_known_target(result: KnownTargetResult, out_dir, plots=True, figures=None):
    """Write results.npz, summary.json, scenario.toml (and fig3_*.png) of a run into out_dir;
    the figures by `figures` (a ``spacerobot.plots.run.FigureWriter``) when given, else in
    place."""
    sc = result.scenario
    out = Path(out_dir)
    atomic_write(out / "results.npz", lambda tmp: np.savez_compressed(tmp, **result.arrays))
    write_text(out / "summary.json", json.dumps(result.summary, indent=2, default=list) + "\n")
    write_text(out / "scenario.toml", sc.to_toml())
    if plots and result.figures is not None:
        case = 2 if np.allclose(sc.plan.c, planning.CASES[2], atol=1e-3) else 1
        if figures is None:
            write_known_figures(result.figures, sc.robot, out, case)
        else:
            figures.submit_call(write_known_figures, result.figures, sc.robot, out, case)


def write_known_figures(figures, description, out_dir, case):
    """The figures of a known-target run: Figs. 3.1-3.5 for the dissertation's robot
    (``spacerobot.plots.write_chapter3_figures``, case 1 or 2), a chain's own otherwise;
    the list of files written."""
    out = Path(out_dir)
    if not description.fits_parameters():
        return _write_chain_figures(figures, description, out)
    from spacerobot import plots as P

    return P.write_chapter3_figures(figures, description.to_parameters(), out, case)


def _write_chain_figures(figures, description, out):
    """The figures of a known-target run on a chain (``spacerobot.plots.chain``).

    ``timelapse.png`` (the planned motion and the desired output),
    ``forces_F0.png`` (Eq. 2.22), ``forces_rejection.png`` (Eq. 3.35) and
    ``forces_lqr.png`` (Eq. 3.38); the Figs. 3.1-3.5 are drawn for the
    dissertation's robot.
    """
    from spacerobot.plots.chain import chain_forces, chain_time_lapse
    from spacerobot.plots.common import write_figure

    out.mkdir(parents=True, exist_ok=True)
    y_t = np.array(figures["y_t"], dtype=float)
    design = {"t": figures["t"], "q": figures["q"], "y_t": y_t, "F0": figures["F0"]}
    first = {k: figures[k] for k in ("F_rejection", "F_lqr")}
    first["t"] = figures["t1"]
    drawn = [
        ("timelapse.png", chain_time_lapse(design, description)),
        ("forces_F0.png", chain_forces(design, description, "F0")),
        ("forces_rejection.png", chain_forces(first, description, "F_rejection")),
        ("forces_lqr.png", chain_forces(first, description, "F_lqr")),
    ]
    return [write_figure(fig, out / name) for name, fig in drawn]


def run_known_target(
    sc: KnownScenario, out_dir=None, plots=True, figures=None
) -> KnownTargetResult:
    """:func:`solve_known_target`, then :func:`write_known_target` into out_dir if given
    (its figures by `figures`, a ``spacerobot.plots.run.FigureWriter``, when given).

    The outputs are written whether or not the plan succeeded (the partial
    arrays of a failed plan are kept).
    """
    result = solve_known_target(sc)
    if out_dir is not None:
        write_known_target(result, out_dir, plots, figures)
    return result


def compile_planner(sc: KnownScenario):
    """Plan `sc` once (the shooting map compiles for its method, formulation and chain)."""
    planning.Planner(
        sc.plan.c,
        formulation=sc.plan.formulation,
        n_steps=sc.plan.n_steps,
        kinematics=planning_kinematics(sc.robot),
    ).solve(method=sc.plan.method)


def compile_perturbation(robot):
    """The perturbation kernels of `robot`'s chain, for the arrays the design passes."""
    robot_of(robot).model.kernels.compile_for_python(*PERTURBATION_KERNELS)


#: The kernels of the first-order system (Eqs. B.1-B.5), called from Python.
PERTURBATION_KERNELS = (
    "perturbation_mass",
    "perturbation_damping",
    "perturbation_stiffness",
    "disturbance",
)


def _desired_angles(planner, t):
    """Desired [x, y, th3] (th3 = arccos psi) for drawing the target."""
    y, _, _ = planner.desired.sample(np.asarray(t))
    y = np.array(y, dtype=float)
    y[:, 2] = np.arccos(np.clip(y[:, 2], -1, 1))
    return y
