"""The bounded docking law (docs/bounded.md): its rigid model, its plan, its limits, its docking."""

import numpy as np
import pytest
import scipy.integrate

from spacerobot.control.bounded import BoundedLaw
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.robot import Robot
from spacerobot.planning.approach import RigidChain, plan_approach
from spacerobot.simulation import load_scenario
from spacerobot.simulation.simulator import Simulator

FORCE, PIEZO = 1e3, 1e2


@pytest.fixture(scope="module")
def case1():
    sc = load_scenario("unknown-case1")
    return sc, Robot(description=sc.robot)


def _limits(robot):
    nr = robot.n_rigid
    return np.r_[np.full(nr, FORCE), np.full(robot.nu - nr, PIEZO)]


@pytest.mark.parametrize("name", ["unknown-case1", "dock-three-link"])
def test_rigid_chain_is_the_model_at_zero_deflection(name):
    robot = Robot(description=load_scenario(name).robot)
    chain, nr, n = RigidChain(robot), robot.n_rigid, robot.n
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v = rng.normal(size=nr), rng.normal(size=nr)
        Q, V = np.r_[q, np.zeros(n - nr)], np.r_[v, np.zeros(n - nr)]
        M = robot.mass_matrix(Q)[:nr, :nr]
        assert np.allclose(np.array(chain.M(q)), M, rtol=0, atol=1e-10 * np.abs(M).max())
        h = robot.velocity_term(Q, V)[:nr]
        assert np.allclose(np.array(chain.h(q, v)).ravel(), h, rtol=0, atol=1e-9)
        assert np.allclose(np.array(chain.y(q)).ravel(), robot.output(Q), rtol=0, atol=1e-12)


def test_plan_starts_at_the_robot_docks_and_obeys_the_dynamics(case1):
    sc, robot = case1
    nr = robot.n_rigid
    plan = plan_approach(
        robot, sc.initial.q_r, sc.initial.qd_r, sc.target.evaluate, t_dock=3.0, horizon=5.0,
        limits=_limits(robot)[:nr],
    )  # fmt: skip
    assert plan.success, plan.message
    assert np.allclose(plan.q[0], sc.initial.q_r) and np.allclose(plan.v[0], sc.initial.qd_r)
    assert plan.target_error < 1e-6
    k = np.searchsorted(plan.t, 3.0 - 1e-9)
    Q = np.r_[plan.q[k], np.zeros(robot.n - nr)]
    V = np.r_[plan.v[k], np.zeros(robot.n - nr)]
    assert np.allclose(robot.output_jacobian(Q) @ V, sc.target.evaluate(plan.t[k])[1], atol=1e-6)
    G = robot.input_matrix()[:nr, :nr]
    for k in (0, 7, plan.t.size - 1):  # the plan's forces are the model's inverse dynamics
        Q[:nr], V[:nr] = plan.q[k], plan.v[k]
        Qf = robot.mass_matrix(Q)[:nr, :nr] @ plan.a[k] + robot.velocity_term(Q, V)[:nr]
        assert np.allclose(G @ plan.F[k], Qf, atol=1e-6 * max(1.0, np.abs(Qf).max()))
    q, v, a = plan.reference(plan.t[7])
    assert np.allclose(q, plan.q[7]) and np.allclose(v, plan.v[7]) and np.allclose(a, plan.a[7])
    assert plan.peak == pytest.approx(np.abs(plan.F / plan.limits).max())


def test_plan_within_a_bound_and_refused_when_none_exists(case1):
    """``bound`` keeps the plan's forces within that share of each limit; a bound below the
    least peak that docks (docs/bounded.md §3) is reported, not met by a plan that breaks it."""
    sc, robot = case1
    args = (robot, sc.initial.q_r, sc.initial.qd_r, sc.target.evaluate)
    kw = dict(t_dock=3.0, horizon=5.0, limits=np.full(robot.n_rigid, 1e3))
    free = plan_approach(*args, **kw)
    bounded = plan_approach(*args, bound=0.9 * free.peak, **kw)
    assert bounded.success, bounded.message
    assert free.peak > 0.9 * free.peak >= bounded.peak - 1e-8
    least = plan_approach(*args, objective="peak", start=free, **kw)
    assert least.success and least.peak < bounded.peak
    none = plan_approach(*args, bound=0.5 * least.peak, **kw)
    assert not none.success and "Infeasible" in none.message


@pytest.mark.parametrize(
    "key, value, match",
    [("horizon", 2.0, "horizon = 2.0: expected more than t_dock"),
     ("t_dock", -1.0, "t_dock"),
     ("limits", [1.0, 1.0, 0.0, 1.0, 1.0, 1.0], "expected positive limits")],
)  # fmt: skip
def test_plan_refuses_bad_input(case1, key, value, match):
    sc, robot = case1
    kw = dict(t_dock=3.0, horizon=5.0)
    kw[key] = value
    with pytest.raises(ParameterError, match=match):
        plan_approach(robot, sc.initial.q_r, sc.initial.qd_r, sc.target.evaluate, **kw)


@pytest.mark.parametrize(
    "overrides, match",
    [({"tracking.law": "bounded", "limits.force": 1e3, "limits.torque": 1e3},
      "limits.piezo = inf: the bounded law plans within"),
     ({"bounded.t_dock": 40.0}, "bounded.t_dock = 40.0: expected less than"),
     ({"simulation.continuous": True}, "expected simulation.continuous = false")],
)  # fmt: skip
def test_bounded_scenario_refuses_bad_input(overrides, match):
    """unknown-case1 has no [limits] (every limit infinite, the default)."""
    name = "unknown-case1" if "tracking.law" in overrides else "dock-within-limits-case1"
    sc = load_scenario(name).override("simulation.duration", 30.0)
    for key, value in overrides.items():
        sc = sc.override(key, value)
    with pytest.raises(ScenarioError, match=match):
        Simulator(sc)


@pytest.mark.parametrize(
    "argv, match",
    [(["dock-within-limits-case1", "--duration", "0.01"],
      "dock-within-limits-case1: bounded.t_dock = 15.0: expected less than simulation.duration"),
     (["unknown-case1", "--tracking", "bounded"], "limits.force = inf: the bounded law plans"),
     (["dock-within-limits-case1", "--continuous"], "expected simulation.continuous = false")],
)  # fmt: skip
def test_the_sim_command_refuses_them_before_any_work(argv, match, tmp_path, capsys, monkeypatch):
    """One line, exit status 2, before the warm-up compiles anything (it compiled 80 s first)."""
    from spacerobot.cli import sim

    def no_work(*args):
        raise AssertionError("the command compiled before refusing its input")

    monkeypatch.setattr(sim, "warm_up", no_work)
    code = sim.main([*argv, "--no-plots", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and match in err[0], err
    assert not (tmp_path / "out").exists()


def test_limits_table_is_checked():
    with pytest.raises(ScenarioError, match="limits.force = -1.0: expected a positive number"):
        load_scenario("dock-within-limits-case1").override("limits.force", -1.0)
    sc = load_scenario("dock-within-limits-case1")
    assert sc.limits.vector(sc.robot).tolist() == [1e3] * 6 + [1e2] * 10


def test_case_2_is_case_1_for_the_bounded_law():
    """docs/chapter4.md: the two scenarios differ only in their names (the dissertation's
    case 2 differs from case 1 in its redundancy prescription, which this law does not use),
    so the table's case-2 rows are case 1's; and their start and target are the
    dissertation's unknown-case1 and unknown-case2's."""
    one, two = (load_scenario(f"dock-within-limits-case{k}").to_dict() for k in (1, 2))
    for d in (one, two):
        d.pop("name"), d.pop("description")
    assert one == two
    for k in (1, 2):
        a, b = load_scenario(f"unknown-case{k}"), load_scenario(f"dock-within-limits-case{k}")
        assert (a.robot, a.initial, a.target) == (b.robot, b.initial, b.target)


def test_delay_prediction_integrates_the_sent_inputs(case1):
    """With delay d the law acts on the state d samples ahead: the model integrated under
    the inputs sent and not yet applied (here: one sample of a constant thrust)."""
    sc, robot = case1
    nr = robot.n_rigid
    plan = plan_approach(
        robot, sc.initial.q_r, sc.initial.qd_r, sc.target.evaluate, t_dock=3.0, horizon=5.0
    )
    law = BoundedLaw(robot, plan, sc.target.evaluate, _limits(robot), 1e-3, delay=1)
    u = np.zeros(robot.nu)
    u[0] = 500.0
    law._sent = [u]
    q = np.r_[sc.initial.q_r, np.zeros(robot.n - nr)]
    v = np.zeros(robot.n)
    qp, vp = law.predict(q, v)
    n = robot.n
    ref = scipy.integrate.solve_ivp(
        lambda t, x: np.r_[x[n:], robot.forward_dynamics(x[:n], x[n:], u)],
        (0.0, 1e-3), np.r_[q, v], method="DOP853", rtol=1e-12, atol=1e-14,
    )  # fmt: skip
    # RK4 at 0.25 ms, the plant's own step: (w h)^5 ~ 1e-6 of the fastest mode (250 rad/s)
    assert np.allclose(np.r_[qp, vp], ref.y[:, -1], rtol=1e-5, atol=1e-9)
    assert abs(vp[0]) > 1e-3  # the thrust moved it
    with pytest.raises(ParameterError, match="delay = -1: expected a whole number"):
        BoundedLaw(robot, plan, sc.target.evaluate, _limits(robot), 1e-3, delay=-1)
