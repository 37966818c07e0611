"""The Chapter 3 planner (Sec. 3.1, Eqs. 3.1-3.30; example Sec. 3.4).

Every claim is checked against something computed another way: the closed
forms against the generated kernel and finite differences, the variational
Jacobian against central differences of the shooting function, the Euler
form against the Pontryagin form, both against a direct transcription that
knows nothing of the optimality conditions, and the integrator against its
own order. Grids are as coarse as each claim allows.
"""

import inspect
import math

import numpy as np
import pytest

import spacerobot
from spacerobot import planning
from spacerobot.errors import DimensionError, NonFiniteError, ParameterError
from spacerobot.planning import (
    CASES,
    NOT_CONVERGED,
    OUTPUT_MISMATCH,
    SINGULAR,
    UNREACHABLE,
    DesiredOutput,
    Planner,
    PlanningKinematics,
    example_output,
    project_onto_output,
    shooting,
    transcribe,
)

#: Costs of the minimum plans (W = I), measured at n_steps = 2000 (RK4 error below 1e-10).
COST = {1: 1.6059115965, 2: 2.7061537429}
#: A symmetric positive definite weight with off-diagonal terms.
W_FULL = np.diag([1.0, 2.0, 3.0, 4.0, 5.0]) + 0.3
KIN = PlanningKinematics.from_parameters()


def homotopy_available():
    try:
        import spacerobot.planning.homotopy
    except ImportError:
        return False
    return hasattr(spacerobot.planning.homotopy, "homotopy_solve")


needs_homotopy = pytest.mark.skipif(
    not homotopy_available(), reason="spacerobot.planning.homotopy is not available"
)


@pytest.fixture(scope="module")
def plans():
    """The minimum plans of cases 1 and 2 (Newton from the transcription start), n = 1000."""
    return {case: Planner(CASES[case]).solve("newton") for case in (1, 2)}


# -- kinematics -----------------------------------------------------------------


def test_lengths_come_from_the_parameters():
    p = spacerobot.Parameters()
    assert (KIN.L0, KIN.L1, KIN.L2, KIN.L3) == (p.L0, p.L1, p.L2, p.L3) == (2.5, 10.0, 10.0, 2.0)


def test_closed_forms_match_the_generated_kernel():
    robot = spacerobot.Robot()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-3, 3, 5)
        v = rng.uniform(-2, 2, 5)
        y, J, Jdv = np.empty(3), np.empty((3, 5)), np.empty(3)
        robot.model.kernels.planning_kinematics(q, v, robot.model.p, y, J, Jdv)
        np.testing.assert_allclose(KIN.output(q), y, rtol=0, atol=1e-13)
        np.testing.assert_allclose(KIN.jacobian(q), J, rtol=0, atol=1e-13)
        np.testing.assert_allclose(KIN.jdot_v(q, v), Jdv, rtol=0, atol=1e-12)
        # and the compiled closed forms the integrator uses
        yc, Jc, D, T = np.empty(3), np.empty((3, 5)), np.empty((3, 5)), np.empty((3, 5))
        shooting.geometry(q, KIN.lengths, yc, Jc, D, T)
        np.testing.assert_allclose(yc, y, atol=1e-13)
        np.testing.assert_allclose(Jc, J, atol=1e-13)
        np.testing.assert_allclose(D @ (v * v), Jdv, atol=1e-12)


def test_derivatives_match_central_differences():
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(-3, 3, 5)
        v = rng.uniform(-2, 2, 5)
        E = np.eye(5)
        fd_J = np.stack([(KIN.output(q + h * e) - KIN.output(q - h * e)) / (2 * h) for e in E], -1)
        np.testing.assert_allclose(KIN.jacobian(q), fd_J, atol=1e-8)
        fd_H = np.stack(
            [(KIN.jacobian(q + h * e) - KIN.jacobian(q - h * e)) / (2 * h) for e in E], -1
        )
        np.testing.assert_allclose(KIN.jacobian_derivative(q), fd_H, atol=1e-8)
        dq, dv = KIN.jdot_v_derivatives(q, v)
        fd_q = np.stack(
            [(KIN.jdot_v(q + h * e, v) - KIN.jdot_v(q - h * e, v)) / (2 * h) for e in E], -1
        )
        fd_v = np.stack(
            [(KIN.jdot_v(q, v + h * e) - KIN.jdot_v(q, v - h * e)) / (2 * h) for e in E], -1
        )
        np.testing.assert_allclose(dq, fd_q, atol=1e-7)
        np.testing.assert_allclose(dv, fd_v, atol=1e-7)
        # Jdot = sum_k dJ/dq_k v_k is also d/dt J(q + t v)
        fd_Jdot = (KIN.jacobian(q + h * v) - KIN.jacobian(q - h * v)) / (2 * h)
        np.testing.assert_allclose(dv / 2, fd_Jdot, atol=1e-7)


def test_desired_output_is_eq_3_41_and_its_derivatives_agree():
    d = example_output()
    assert d.t_f == 5.0
    np.testing.assert_allclose(d.position(0.0), [15.0, 0.0, math.cos(math.pi / 4)], atol=1e-14)
    np.testing.assert_allclose(d.position(5.0), [0.0, 15.0, math.cos(3 * math.pi / 4)], atol=1e-14)
    np.testing.assert_allclose(d.velocity(0.0)[:2], 0.0, atol=1e-14)
    np.testing.assert_allclose(d.velocity(5.0)[:2], 0.0, atol=1e-14)
    h = 1e-5
    for t in (0.7, 2.5, 4.1):
        np.testing.assert_allclose(
            d.velocity(t), (d.position(t + h) - d.position(t - h)) / (2 * h), atol=1e-8
        )
        np.testing.assert_allclose(
            d.acceleration(t), (d.velocity(t + h) - d.velocity(t - h)) / (2 * h), atol=1e-8
        )


# -- initial configurations -----------------------------------------------------


@pytest.mark.parametrize("case", [1, 2])
def test_initial_configurations_are_projected_onto_the_output(case):
    y0 = example_output().position(0.0)
    miss = np.max(np.abs(KIN.output(np.array(CASES[case])) - y0))
    assert 1e-6 < miss < 1e-4  # the printed 4 digits
    c, steps = project_onto_output(CASES[case], y0)
    assert np.max(np.abs(KIN.output(c) - y0)) <= 1e-13 and steps <= 3
    assert np.max(np.abs(c - np.array(CASES[case]))) < 1e-4
    assert Planner(CASES[case]).projection[0] < 1e-4


def test_unprojected_start_is_reported_not_hidden():
    plan = Planner(CASES[1], project=False, n_steps=250).solve("newton")
    assert plan.status == OUTPUT_MISMATCH and not plan.success
    assert "output_tol" in plan.message and plan.output_error > 1e-6


# -- the plans --------------------------------------------------------------------


@pytest.mark.parametrize("case", [1, 2])
def test_plan_realises_the_output_and_meets_both_end_conditions(plans, case):
    plan = plans[case]
    assert plan.success, plan.message
    planner_c = Planner(CASES[case]).c
    np.testing.assert_array_equal(plan.q[0], planner_c)  # q(0) = c
    assert plan.end_condition < 1e-8  # v(t_f) = J^+ y_d'(t_f)
    assert plan.output_error < 1e-8 and plan.velocity_error < 1e-8
    assert plan.cost == pytest.approx(COST[case], abs=1e-8)
    # the realised qdd is the derivative of the realised qd (fourth-order differences)
    h = plan.t[1] - plan.t[0]
    qd = plan.qd
    dqd = (-qd[4:] + 8 * qd[3:-1] - 8 * qd[1:-3] + qd[:-4]) / (12 * h)
    np.testing.assert_allclose(dqd, plan.qdd[2:-2], atol=1e-6)
    # and the cost is the integral of qd^T qd (Simpson on the grid)
    integrand = np.sum(plan.qd**2, axis=1)
    simpson = (
        h
        / 3
        * (integrand[0] + integrand[-1] + 4 * integrand[1:-1:2].sum() + 2 * integrand[2:-1:2].sum())
    )
    assert simpson == pytest.approx(plan.cost, abs=1e-9)


def test_output_error_falls_with_the_order_of_rk4():
    errors = []
    for n in (200, 400):
        planner = Planner(CASES[1], n_steps=n)
        errors.append(planner.solve("newton").output_error)
    assert 12 < errors[0] / errors[1] < 20  # 2^4 = 16


def test_the_system_keeps_J_v_minus_yd_constant_off_the_solution():
    """An iterate with J(c) w != y_d'(0) drifts as f(q(t)) = y_d(t) + e t (module notes).

    Off the solution the arms whirl (rates up to 5 rad/s), so the invariant holds to the
    RK4 error, which falls as h^4.
    """
    deviations = []
    for n in (500, 1000):
        planner = Planner(CASES[2], n_steps=n)
        w = planner.initial_rate(planner.guess("min-norm")) + np.array([0.01, -0.01, 0, 0, 0.005])
        e = KIN.jacobian(planner.c) @ w - example_output().velocity(0.0)
        assert np.max(np.abs(e)) > 1e-3
        traj = planner.trajectory(w)
        assert traj.complete
        Y = np.array([example_output().position(t) for t in traj.t])
        deviations.append(np.max(np.abs(KIN.output(traj.q) - Y - np.outer(traj.t, e))))
    assert 12 < deviations[0] / deviations[1] < 20 and deviations[1] < 1e-5


@pytest.mark.parametrize(
    "formulation, unknowns",
    [("euler", "velocity"), ("euler", "redundant"), ("pontryagin", "velocity")],
)
def test_unknowns_and_initial_rates_correspond(formulation, unknowns):
    planner = Planner(CASES[2], W=W_FULL, formulation=formulation, unknowns=unknowns, n_steps=10)
    J = KIN.jacobian(planner.c)
    rng = np.random.default_rng(6)
    N = np.linalg.svd(J)[2][3:].T  # null space of J(c)
    w = planner.initial_rate(planner.guess("min-norm")) + N @ rng.standard_normal(2)
    np.testing.assert_allclose(planner.initial_rate(planner.unknowns_from_rate(w)), w, atol=1e-12)


def test_F_zero_implies_J_w_equals_yd(plans):
    for case in (1, 2):
        J = KIN.jacobian(plans[case].q[0])
        np.testing.assert_allclose(J @ plans[case].w, example_output().velocity(0.0), atol=1e-9)


@pytest.mark.parametrize(
    "formulation, unknowns",
    [("euler", "velocity"), ("euler", "redundant"), ("pontryagin", "velocity")],
)
@pytest.mark.parametrize("W", [None, W_FULL], ids=["W=I", "W full"])
def test_variational_jacobian_matches_central_differences(formulation, unknowns, W):
    planner = Planner(CASES[2], W=W, formulation=formulation, unknowns=unknowns, n_steps=200)
    rng = np.random.default_rng(5)
    x = planner.guess("min-norm") + 0.05 * rng.standard_normal(planner.n_unknowns)
    DF = planner.jacobian(x)
    h = 1e-6
    fd = np.column_stack(
        [
            (planner.residual(x + h * e) - planner.residual(x - h * e)) / (2 * h)
            for e in np.eye(planner.n_unknowns)
        ]
    )
    assert np.max(np.abs(DF - fd)) <= 1e-6 * np.max(np.abs(DF))


@pytest.mark.parametrize("case", [1, 2])
def test_euler_and_pontryagin_forms_give_one_trajectory(plans, case):
    euler = plans[case]
    pontryagin = Planner(CASES[case], formulation="pontryagin").solve("newton")
    assert pontryagin.success, pontryagin.message
    assert np.max(np.abs(euler.q - pontryagin.q)) < 1e-8
    assert np.max(np.abs(euler.qd - pontryagin.qd)) < 1e-8
    assert pontryagin.cost == pytest.approx(euler.cost, abs=1e-9)
    # p(t_f) = 0, and p_x0, p_y0 are constant (f does not depend on x0, y0 beyond J's identity)
    assert np.max(np.abs(pontryagin.costate[-1])) < 1e-10
    assert np.max(np.abs(pontryagin.costate[:, :2])) < 1e-10


def test_weighted_cost_forms_agree_and_weighted_plan_is_cheaper_in_its_own_weight(plans):
    euler = Planner(CASES[1], W=W_FULL).solve("newton")
    pontryagin = Planner(CASES[1], W=W_FULL, formulation="pontryagin").solve(
        "newton", guess="transcription"
    )
    assert euler.success and pontryagin.success
    assert np.max(np.abs(euler.q - pontryagin.q)) < 1e-8
    # the plan for W = I, costed with W_FULL, costs more than the plan for W_FULL
    unweighted = plans[1]
    integrand = np.einsum("ki,ij,kj->k", unweighted.qd, W_FULL, unweighted.qd)
    h = unweighted.t[1] - unweighted.t[0]
    cost_W = (
        h
        / 3
        * (integrand[0] + integrand[-1] + 4 * integrand[1:-1:2].sum() + 2 * integrand[2:-1:2].sum())
    )
    assert euler.cost < cost_W


@pytest.mark.parametrize("case", [1, 2])
def test_direct_transcription_agrees_within_its_discretisation_error(plans, case):
    """Against the nearer of the minima: case 1 has two, mirror images of equal cost, and
    which one a transcription from the default start reaches can change with K (and with
    the version of scipy's least_squares)."""
    minima = [plans[case]]
    if case == 1:
        planner = Planner(CASES[1], unknowns="redundant")
        first = planner.solve("newton")
        mirror = planner.solve("newton", guess=first.unknowns[::-1])
        assert mirror.success and mirror.cost == pytest.approx(plans[1].cost, abs=1e-7)
        minima.append(mirror)
    plan = plans[case]
    errors, cost_errors = [], []
    for K in (10, 20, 40):
        tr = transcribe(CASES[case], n_intervals=K)
        assert tr.success and tr.constraint_error < 1e-12
        stride = (plan.t.size - 1) // K
        errors.append(min(np.max(np.abs(tr.q - m.q[::stride])) for m in minima))
        cost_errors.append(abs(tr.cost - plan.cost))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 3.0) and errors[-1] < 2e-3  # O(h^2): 4 per halving
    assert cost_errors[-1] < 3e-3 and cost_errors[0] / cost_errors[-1] > 10


def test_transcription_with_constraints_agrees_with_the_eliminated_one():
    a = transcribe(CASES[2], n_intervals=8)
    b = transcribe(CASES[2], n_intervals=8, method="slsqp")
    assert a.success and b.success
    assert np.max(np.abs(a.q - b.q)) < 1e-6 and a.cost == pytest.approx(b.cost, abs=1e-9)


def test_case_1_has_a_symmetric_saddle_and_two_mirror_minima():
    planner = Planner(CASES[1], unknowns="redundant", n_steps=500)
    symmetric = planner.solve("newton", guess=[0.02, 0.02])
    assert symmetric.success
    np.testing.assert_allclose(symmetric.q[:, 2], symmetric.q[:, 3], atol=1e-12)
    assert symmetric.cost == pytest.approx(12.2692852, abs=1e-5)
    minimum = planner.solve("newton")
    mirror = planner.solve("newton", guess=minimum.unknowns[::-1])
    assert minimum.success and mirror.success
    assert minimum.cost == pytest.approx(COST[1], abs=1e-7)
    assert mirror.cost == pytest.approx(minimum.cost, abs=1e-9)
    np.testing.assert_allclose(mirror.q[:, [3, 2]], minimum.q[:, [2, 3]], atol=1e-8)
    # the transcription started on the symmetric extremal leaves it: not a minimum
    K = 20
    start = symmetric.q[:: (symmetric.t.size - 1) // K].copy()
    start[1:, 2] += 1e-4
    start[1:, 3] -= 1e-4
    tr = transcribe(CASES[1], n_intervals=K, guess=start)
    assert tr.cost < 0.2 * symmetric.cost


# -- solvers ----------------------------------------------------------------------


@needs_homotopy
@pytest.mark.parametrize("case", [1, 2])
def test_homotopy_finds_the_same_plan(plans, case):
    plan = Planner(CASES[case]).solve("homotopy")
    assert plan.success, plan.message
    assert plan.lam == 1.0 and plan.arclength > 0
    np.testing.assert_allclose(plan.q, plans[case].q, atol=1e-8)
    assert plan.nfev < 100 and plan.njev < 100


@needs_homotopy
def test_homotopy_reaches_lambda_1_from_a_guess_where_newton_fails():
    # the arm rates of w* + 0.3 xi, xi = numpy.random.default_rng(17).standard_normal(5)
    guess = np.array([-0.2194, -0.4443])
    planner = Planner(CASES[2], unknowns="redundant", n_steps=500)
    newton = planner.solve("newton", guess)
    assert not newton.success and newton.status == NOT_CONVERGED
    homotopy = planner.solve("homotopy", guess)
    assert homotopy.success, homotopy.message
    assert homotopy.lam == 1.0 and homotopy.nfev < 150
    assert homotopy.cost == pytest.approx(COST[2], abs=1e-7)


@needs_homotopy
def test_homotopy_out_of_budget_reports():
    planner = Planner(CASES[2], unknowns="redundant", n_steps=200)
    plan = planner.solve("homotopy", [-0.2194, -0.4443], max_steps=3)
    assert plan.status == NOT_CONVERGED and not plan.success
    assert "max_steps" in plan.message and plan.lam < 1.0
    from spacerobot.planning.homotopy import STEP_BUDGET

    assert plan.solver_status == STEP_BUDGET
    assert plan.q.shape == (201, 5)  # the last iterate's trajectory is kept


def test_iterate_outside_the_domain_of_F_reports():
    planner = Planner(CASES[1], n_steps=200)
    w = planner.initial_rate(planner.guess("min-norm"))
    w[4] = 1.0  # th3 rate: psi drifts out of [-1, 1] before t_f
    assert np.all(np.isnan(planner.residual(w))) and np.all(np.isnan(planner.jacobian(w)))
    traj = planner.trajectory(w)
    assert traj.status == SINGULAR and traj.t[-1] < 5.0
    plan = planner.solve("newton", w)
    assert plan.status == SINGULAR and "singular" in plan.message and not plan.success
    assert 0 < plan.q.shape[0] < 201  # rows up to the singularity are kept


def test_newton_with_a_small_budget_reports():
    plan = Planner(CASES[2], n_steps=200).solve("newton", guess="min-norm", maxfev=3)
    assert plan.status == NOT_CONVERGED and not plan.success and plan.nfev <= 4


# -- bad input ----------------------------------------------------------------------


def _desired(psi, dpsi, ddpsi, t_f=5.0):
    base = example_output()
    return DesiredOutput(
        lambda t: np.r_[base.position(t)[:2], psi(t)],
        lambda t: np.r_[base.velocity(t)[:2], dpsi(t)],
        lambda t: np.r_[base.acceleration(t)[:2], ddpsi(t)],
        t_f,
    )


def test_unreachable_trajectory_reports():
    # psi falls twice as fast: below -1 (cos th3 cannot) at t = 3.02 s
    s = 0.4 * math.sqrt(2)
    d = _desired(lambda t: math.sqrt(2) / 2 - s * t, lambda t: -s, lambda t: 0.0)
    plan = Planner(CASES[1], d, n_steps=200).solve("homotopy")
    assert plan.status == UNREACHABLE and not plan.success
    assert "t = 3.0" in plan.message and plan.q.shape == (0, 5)


def test_trajectory_through_a_singular_J_reports():
    # th3 from pi/4 to pi: psi = cos th3 reaches -1 at t_f, where sin th3 = 0 and J J^T is singular
    r = 0.15 * math.pi
    th3 = lambda t: math.pi / 4 + r * t  # noqa: E731
    d = _desired(
        lambda t: math.cos(th3(t)),
        lambda t: -r * math.sin(th3(t)),
        lambda t: -r * r * math.cos(th3(t)),
    )
    plan = Planner(CASES[1], d, n_steps=200).solve("newton")
    assert plan.status == SINGULAR and "singular" in plan.message and not plan.success


@pytest.mark.parametrize(
    "W, error",
    [
        (np.diag([1.0, 1.0, 1.0, 1.0, -1.0]), ParameterError),  # indefinite
        (np.diag([1.0, 1.0, 0.0, 1.0, 1.0]), ParameterError),  # semidefinite
        (np.eye(5) + np.triu(np.ones((5, 5)), 1), ParameterError),  # not symmetric
        (np.eye(4), DimensionError),
    ],
)
def test_bad_weight_raises(W, error):
    with pytest.raises(error, match="W"):
        Planner(CASES[1], W=W)
    with pytest.raises(error, match="W"):
        transcribe(CASES[1], W=W, n_intervals=4)


def test_bad_arguments_raise():
    with pytest.raises(ParameterError, match="formulation"):
        Planner(CASES[1], formulation="lagrange")
    with pytest.raises(ParameterError, match="unknowns"):
        Planner(CASES[1], formulation="pontryagin", unknowns="redundant")
    with pytest.raises(ParameterError, match="n_steps"):
        Planner(CASES[1], n_steps=0)
    with pytest.raises(DimensionError, match="c"):
        Planner(CASES[1][:4])
    with pytest.raises(ParameterError, match="method"):
        Planner(CASES[1], n_steps=10).solve("bisection")
    with pytest.raises(DimensionError, match="guess"):
        Planner(CASES[1], n_steps=10).solve("newton", guess=np.zeros(2))
    bad = DesiredOutput(lambda t: np.zeros(2), lambda t: np.zeros(3), lambda t: np.zeros(3), 1.0)
    with pytest.raises(DimensionError, match="position"):
        Planner(CASES[1], bad)
    with pytest.raises(ParameterError, match="t_f"):
        DesiredOutput(np.sin, np.cos, np.sin, -1.0)


def test_every_keyword_is_documented():
    for fn in (Planner, Planner.solve, planning.transcribe, planning.robustness_table):
        doc = inspect.getdoc(fn)
        names = [n for n in inspect.signature(fn).parameters if n != "self"]
        missing = [n for n in names if n not in doc]
        assert not missing, f"{fn.__qualname__}: undocumented {missing}"


def test_plan_shortcut():
    p = planning.plan(2, "newton", n_steps=250, guess="transcription")
    assert p.success and p.cost == pytest.approx(COST[2], abs=1e-6) and p.t.size == 251


def test_robustness_table_rows():
    rows = planning.robustness_table(
        2,
        n_guesses=2,
        sigmas=(0.3,),
        center="reference",
        unknowns=("redundant",),
        methods=("newton",),
        n_steps=200,
    )
    assert len(rows) == 1
    row = rows[0]
    assert row["runs"] == 2 and 0 <= row["successes"] <= 2 and row["defined"] == 2
    assert sum(row["failures"].values()) == row["runs"] - row["successes"]
    assert row["reference_cost"] == pytest.approx(COST[2], abs=1e-6)
    assert "| 2 | redundant | w* + N(0, 0.3^2 I) | newton |" in planning.format_robustness(rows)


def test_vectorized_desired_output_samples_like_the_pointwise_one():
    """A vectorized y_d is called once per derivative and gives the pointwise values."""
    base = example_output()
    assert base.vectorized
    pointwise = DesiredOutput(
        lambda t: base.position(t), lambda t: base.velocity(t), lambda t: base.acceleration(t), 5.0
    )
    t = np.linspace(0.0, 5.0, 41)
    for a, b in zip(base.sample(t), pointwise.sample(t), strict=True):
        assert a.shape == (41, 3) and a.flags.c_contiguous
        assert np.array_equal(a, b)


def test_vectorized_desired_output_bad_values_raise():
    base = example_output()
    wrong = DesiredOutput(
        base.position, lambda t: np.zeros((t.size, 3)), base.acceleration, 5.0, vectorized=True
    )
    with pytest.raises(DimensionError, match=r"velocity\(t\).*expected shape \(3, 11\)"):
        wrong.sample(np.linspace(0.0, 5.0, 11))

    def position(t):
        y = base.position(t)
        y[1, t > 2.0] = np.nan
        return y

    bad = DesiredOutput(position, base.velocity, base.acceleration, 5.0, vectorized=True)
    with pytest.raises(NonFiniteError, match=r"position\(2\.5\): entry 1 is nan"):
        bad.sample(np.linspace(0.0, 5.0, 11))
    with pytest.raises(ParameterError, match="vectorized"):
        DesiredOutput(base.position, base.velocity, base.acceleration, 5.0, vectorized="yes")
