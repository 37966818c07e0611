"""The Chapter 3 planner on any chain: n = L + 2 planning coordinates [x0, y0, th1, ..., th_L]
(Eq. 3.40 with L0), the dissertation's robot being n = 5, and the known-target study on a
robot description."""

import math

import numpy as np
import pytest

from spacerobot.errors import DimensionError, ParameterError, ScenarioError
from spacerobot.model.description import load_planar
from spacerobot.planning import (
    CASES,
    Planner,
    PlanningKinematics,
    dependent,
    example_output,
    redundant,
    shooting,
    transcribe,
)
from spacerobot.planning.kinematics import DEPENDENT, REDUNDANT

#: A chain of four links (n = 6) and its start: the output at y_d(0) = (15, 0), psi = cos 45 deg.
FOUR = PlanningKinematics(2.5, links=(6.0, 8.0, 5.0, 2.0))
C_FOUR = (-3.5, -7.0, 1.0, 0.5, -0.3, math.pi / 4)
#: The description one-flexible-arm (n = 4: one redundant coordinate) and its start.
ONE = PlanningKinematics.from_description("one-flexible-arm")
C_ONE = (-2.0, -5.0, 0.3, math.pi / 4)


def _dissertation_geometry(q, L):
    """Eqs. (3.40), (3.42) as written for n = 5, in the order of operations of the planner."""
    L0, L1, L2, L3 = L
    c1, s1, c2, s2, c3, s3 = (f(q[k]) for k in (2, 3, 4) for f in (math.cos, math.sin))
    y = [q[0] + L1 * c1 + L2 * c2 + L3 * c3, q[1] + L0 + L1 * s1 + L2 * s2 + L3 * s3, c3]
    J = np.zeros((3, 5))
    D = np.zeros((3, 5))
    J[0, 0] = J[1, 1] = 1.0
    J[0, 2:], J[1, 2:], J[2, 4] = [-L1 * s1, -L2 * s2, -L3 * s3], [L1 * c1, L2 * c2, L3 * c3], -s3
    D[0, 2:], D[1, 2:], D[2, 4] = (
        [-L1 * c1, -L2 * c2, -L3 * c3],
        [-L1 * s1, -L2 * s2, -L3 * s3],
        -c3,
    )
    return np.array(y), J, D


def _geometry(kin, q):
    n = kin.n
    y, J, D, T = np.empty(3), np.empty((3, n)), np.empty((3, n)), np.empty((3, n))
    shooting.geometry(np.asarray(q, float), kin.lengths, y, J, D, T)
    return y, J, D, T


def test_the_general_geometry_is_the_dissertations_bitwise():
    """On the dissertation's robot (n = 5) the general output map, Jacobian and column
    derivatives are the n = 5 formulas to the last bit: same operations, same order."""
    kin = PlanningKinematics()
    assert (
        kin.n == 5
        and kin.links == (10.0, 10.0, 2.0)
        and kin.lengths.tolist()
        == [
            2.5,
            10.0,
            10.0,
            2.0,
        ]
    )
    assert PlanningKinematics.from_description("dissertation") == kin
    assert (redundant(5), dependent(5)) == (REDUNDANT, DEPENDENT) == ((2, 3), (0, 1, 4))
    Q = np.random.default_rng(3).uniform(-4.0, 4.0, (50, 5))
    for q in Q:
        y, J, D, T = _geometry(kin, q)
        y0, J0, D0 = _dissertation_geometry(q, (2.5, 10.0, 10.0, 2.0))
        assert np.array_equal(y, y0) and np.array_equal(J, J0) and np.array_equal(D, D0)
        T0 = -J0
        T0[:, :2] = 0.0
        assert np.array_equal(T, T0)
    c, s = np.cos(Q[:, 2:]), np.sin(Q[:, 2:])
    x_e = Q[:, 0] + 10.0 * c[:, 0] + 10.0 * c[:, 1] + 2.0 * c[:, 2]
    y_e = Q[:, 1] + 2.5 + 10.0 * s[:, 0] + 10.0 * s[:, 1] + 2.0 * s[:, 2]
    assert np.array_equal(kin.output(Q), np.stack([x_e, y_e, c[:, 2]], axis=-1))


@pytest.mark.parametrize("kin", [ONE, FOUR], ids=["n4", "n6"])
def test_jacobian_and_hessians_by_finite_differences(kin):
    """J (3.42), dJ/dq and f''' against central differences of f and J, on chains with 4 and
    6 planning coordinates; the compiled geometry against the vectorised one.

    Central differences with h = 1e-5 err by h^2 |f'''| / 6 ~ 1e-10 * L (L <= 15 m) plus
    rounding eps |f| / h ~ 1e-10: 1e-7 leaves a margin of 100 and catches any wrong entry.
    """
    rng = np.random.default_rng(7)
    n, h = kin.n, 1e-5
    for q in rng.uniform(-3.0, 3.0, (4, n)):
        J, H = kin.jacobian(q), kin.jacobian_derivative(q)
        E = np.eye(n) * h
        J_fd = np.stack([(kin.output(q + e) - kin.output(q - e)) / (2 * h) for e in E], -1)
        H_fd = np.stack([(kin.jacobian(q + e) - kin.jacobian(q - e)) / (2 * h) for e in E], -1)
        assert J.shape == (3, n) and H.shape == (3, n, n)
        assert np.abs(J - J_fd).max() < 1e-7 and np.abs(H - H_fd).max() < 1e-7
        y, Jc, D, T = _geometry(kin, q)
        assert np.allclose(y, kin.output(q), rtol=0, atol=1e-12)
        assert np.allclose(Jc, J, rtol=0, atol=1e-12)
        assert np.allclose(D, np.einsum("ikk->ik", H), rtol=0, atol=1e-12)
        D_fd = np.stack(
            [(_geometry(kin, q + e)[2][:, k] - _geometry(kin, q - e)[2][:, k]) / (2 * h)
             for k, e in enumerate(E)], -1,
        )  # fmt: skip
        assert np.abs(T - D_fd).max() < 1e-7
        v = rng.standard_normal(n)
        assert np.allclose(kin.jdot_v(q, v), D @ (v * v), rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "kin, c, unknowns", [(ONE, C_ONE, "velocity"), (FOUR, C_FOUR, "redundant")], ids=["n4", "n6"]
)
def test_the_variational_jacobian_by_finite_differences(kin, c, unknowns):
    """DF of the shooting map (the variational equations, (2n)^2 entries of A) against central
    differences of F, on chains with n = 4 and 6 (Euler form).

    The RK4 map is smooth; with h = 1e-6, truncation ~ h^2 |F'''| and rounding ~ 1e-14 / h
    ~ 1e-8 against entries of order 1 to 10: 1e-5 relative to max |DF| catches a wrong
    entry of A (the first version with a mis-sized A failed by O(1))."""
    p = Planner(c, example_output(), kinematics=kin, unknowns=unknowns, n_steps=60)
    x = p.guess("min-norm")
    assert x.shape == (kin.n if unknowns == "velocity" else kin.n - 3,)
    DF = p.jacobian(x)
    h = 1e-6
    DF_fd = np.stack(
        [(p.residual(x + e) - p.residual(x - e)) / (2 * h) for e in np.eye(x.size) * h], -1
    )
    assert np.isfinite(DF).all()
    assert np.abs(DF - DF_fd).max() < 1e-5 * np.abs(DF).max()


@pytest.mark.parametrize("kin, c", [(ONE, C_ONE), (FOUR, C_FOUR)], ids=["n4", "n6"])
def test_a_homotopy_plan_on_another_chain_realises_the_output(kin, c):
    """Homotopy plans on chains with 4 and 6 planning coordinates realise y_d (Eq. 3.41), and
    the three shooting systems (Euler on v(0) and on the n - 3 arm rates, Pontryagin on p(0))
    find one extremal.

    300 RK4 steps realise y_d to about 1e-9 (the error falls as h^4), well inside the
    planner's output_tol 1e-6; the costs agree to the end tolerances (1e-8 relative)."""
    plans = [
        Planner(c, example_output(), kinematics=kin, n_steps=300, **options).solve("homotopy")
        for options in ({}, {"unknowns": "redundant"}, {"formulation": "pontryagin"})
    ]
    for plan in plans:
        assert plan.success, plan.message
        assert plan.q.shape == (301, kin.n) and plan.output_error < 1e-6
        assert plan.residual < 1e-8 and plan.end_condition < 1e-8
    assert plans[1].unknowns.shape == (kin.n - 3,)
    costs = [plan.cost for plan in plans]
    assert max(costs) - min(costs) < 1e-8 * costs[0]
    assert np.abs(plans[0].q - plans[2].q).max() < 1e-6


def test_the_transcription_on_a_chain_of_four_links():
    """Both transcriptions of a chain with n = 6 (3 free angles per grid point in the least
    squares form, with its analytic Jacobian) meet the constraints and find one minimiser.

    K = 6 intervals; both optimisers stop at tol 1e-14 on a smooth problem, so their costs
    agree to 1e-6 relative (a wrong Jacobian stops LM elsewhere or not at all)."""
    a = transcribe(C_FOUR, n_intervals=6, kinematics=FOUR)
    b = transcribe(C_FOUR, n_intervals=6, kinematics=FOUR, method="slsqp")
    assert a.success and a.q.shape == (7, 6)
    assert a.constraint_error < 1e-10 and b.constraint_error < 1e-8
    assert abs(a.cost - b.cost) < 1e-6 * a.cost


def test_kinematics_and_planner_refuse_mismatched_sizes():
    with pytest.raises(ParameterError, match="at least two links"):
        PlanningKinematics(2.5, links=(3.0,))
    with pytest.raises(ParameterError, match="either L1, L2, L3 or links"):
        PlanningKinematics(2.5, 10.0, links=(3.0, 2.0))
    with pytest.raises(DimensionError):
        ONE.output(np.zeros(5))
    with pytest.raises(DimensionError):
        Planner(CASES[1], kinematics=ONE)
    with pytest.raises(AttributeError, match="L3"):
        ONE.L3  # noqa: B018
    assert ONE.links == (15.0, 2.0) and ONE.L0 == 2.5 and ONE.n_redundant == 1


def test_the_known_three_link_scenario_end_to_end():
    """known-three-link (robot description three-link, R-F-R) runs plan -> inverse dynamics
    -> LQR on the first-order system -> the nonlinear check, here with 3 modes, a coarse plan
    and design grid and a 2 ms feedback period to stay short.

    The plan meets the planner's output tolerance (1e-6); the LQR reduces the first-order
    vibration from xi = 0.01 (the uncontrolled one grows); the nonlinear response differs
    from q0 + q1 by much less than q1 itself (second order in xi, Sec. 3.4: the shipped run
    gives 0.04 against 0.19)."""
    from spacerobot.studies.known_target import load_any, solve_known_target

    sc = load_any("known-three-link")
    assert sc.robot.chain.key == "R-F5-R" and len(sc.plan.c) == 5
    for key, value in (
        ("robot.n_modes", 3),
        ("plan.n_steps", 300),
        ("control.grid", 41),
        ("simulation.period", 0.002),
        ("simulation.substeps", 2),
    ):
        sc = sc.override(key, value)
    r = solve_known_target(sc)
    assert r.success, r.message
    s, a = r.summary, r.arrays
    assert s["plan"]["output_error"] < 1e-6
    assert a["q0"].shape == (41, 6) and a["F0"].shape == (41, sc.robot.n)
    assert np.array_equal(a["q0"][:, 2], np.zeros(41))  # th0 = 0 on the plan
    fo = s["first_order"]
    assert fo["final_elastic_controlled"] < 0.01 < fo["max_elastic_uncontrolled"]
    nl = s["nonlinear"]
    assert nl["status"] == 0
    assert nl["max_mismatch_elastic"] < 0.5 * nl["max_first_order_elastic"]


def test_known_target_files_on_a_description():
    """A known-target file takes a description whose chain the study can run, sizes plan.c by
    its chain and refuses one it cannot (a single link: no redundancy to resolve)."""
    from spacerobot.studies.known_scenario import KnownScenario, chapter3_problem

    doc = {"kind": "known-target", "robot": {"description": "one-flexible-arm"}}
    with pytest.raises(ScenarioError, match="expected a list of 4 numbers"):
        KnownScenario.from_dict(doc, source="k.toml")
    doc["plan"] = {"c": list(C_ONE)}
    assert KnownScenario.from_dict(doc, source="k.toml").robot.chain.key == "F5-R"
    d = load_planar("one-flexible-arm")
    assert chapter3_problem(d) is None
    one_link = d.__class__(base=d.base, links=d.links[:1], name="one link")
    assert "at least two links" in chapter3_problem(one_link)
