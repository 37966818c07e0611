"""The DARE solver on the DAREX benchmark collection (data in tests/darex_cases.py).

For every case the solver is expected to solve: the relative residual of the
DARE (with its cross term S), a stabilising gain (rho(A - B K) < 1), agreement
with scipy.linalg.solve_discrete_are and, where BB02AD states one, with the
exact solution. For the three cases whose R is singular, which rules the doubling
out: that property, the doubling's refusal to start, and ``dare``'s answer by the
pencil (QZ) method instead, a stabilising solution of the equation.

The cross term of ``dare(..., S=...)`` and the norm-wise symmetry check are
tested on their own at the end.
"""

import numpy as np
import pytest
import scipy.linalg
from darex_cases import (
    CASES,
    SINGULAR_R,
    closed_loop_radius,
    gain,
    max_rel_diff,
    relative_residual,
    solve,
    solve_scipy,
)

from spacerobot.control.riccati import RiccatiWorkspace, dare, sda
from spacerobot.errors import DimensionError, ParameterError

EPS = 2.0**-52
#: Bound on the relative residual of a solved case: ~450 unit roundoffs. Both methods
#: are backward stable in practice, so the residual does not grow with the condition.
RESIDUAL_TOL = 1e-13

SOLVABLE = [c for c in CASES if c.doubling]
PENCIL = [c for c in CASES if not c.doubling]
BY_NAME = {c.name: c for c in CASES}


def ids(cases):
    return [c.name for c in cases]


# ---------------------------------------------------------------------------
# the collection itself
# ---------------------------------------------------------------------------


def test_every_example_of_the_1995_collection_is_there():
    assert {c.darex for c in CASES if c.in_1995} == set(range(1, 16))
    assert all(c.darex is None for c in CASES if not c.in_1995)
    for c in CASES:
        assert c.A.shape == (c.n, c.n) and c.B.shape == (c.n, c.m)
        assert c.Q.shape == (c.n, c.n) and c.R.shape == (c.m, c.m)
        assert c.S is None or c.S.shape == (c.n, c.m)
        assert np.array_equal(c.R, c.R.T)
        assert np.linalg.norm(c.Q - c.Q.T, 1) <= 1e-15 * np.linalg.norm(c.Q, 1)
        assert c.doubling == (c.reason is None)


def test_transcriptions_agree_with_scipys_where_the_comments_say_so():
    """scipy writes some matrices multiplied out or scaled; the numbers are the same."""
    # darex #8 (scipy test case 11): Q = C' Q0 C multiplied out
    q_scipy = np.array([[2, 1, 3, 6], [1, 2, 2, 5], [3, 2, 6, 11], [6, 5, 11, 22]])
    np.testing.assert_allclose(BY_NAME["bb02ad_1_7"].Q, q_scipy, rtol=0, atol=1e-14)
    # darex #9 (scipy test case 12): A and B written as 0.01 times the data's entries
    assert BY_NAME["bb02ad_1_8"].A[0, 0] == pytest.approx(95.4070 * 0.01, rel=1e-15)
    assert BY_NAME["bb02ad_1_8"].B[4, 1] == pytest.approx(-0.9148 * 0.01, rel=1e-15)
    # darex #13 (scipy test case 16): A = V diag(0, 1, 3) V written out
    a_scipy = np.array([[16, 10, -2], [10, 13, -8], [-2, -8, 7]]) / 9
    np.testing.assert_allclose(BY_NAME["bb02ad_2_4"].A, a_scipy, rtol=0, atol=1e-15)
    np.testing.assert_allclose(BY_NAME["bb02ad_2_4"].Q, 1e6 * np.eye(3), rtol=0, atol=1e-9)
    # darex #11 (scipy test case 14): scipy's first row of B is 10 x BB02110.dat's
    b_scipy_row = np.array([4.7600, -0.5701, -83.6800]) * 0.001
    np.testing.assert_allclose(BY_NAME["darex_11_scipy_b"].B[0], b_scipy_row, rtol=1e-15)
    np.testing.assert_allclose(BY_NAME["bb02ad_1_10"].B[0], b_scipy_row / 10, rtol=1e-15)


def test_exact_solutions_solve_their_equations():
    """BB02AD's stated solutions (other than 1.4's, see below) satisfy the DARE."""
    for c in CASES:
        if c.X_exact is None or c.name == "bb02ad_1_4":
            continue
        assert relative_residual(c, c.X_exact) < 1e-12, c.name


def test_bb02ad_1_4_stated_solution_does_not_solve_its_data():
    """BB02AD 1.4 states X = diag(1e5, 1e3, 0), but its data give X33 = 1e-4 X22 + Q33."""
    c = BY_NAME["bb02ad_1_4"]
    residual = (
        c.A.T @ c.X_exact @ c.A - c.X_exact - (c.A.T @ c.X_exact @ c.B) @ gain(c, c.X_exact) + c.Q
    )
    assert residual[2, 2] == pytest.approx(1e-4 * 1e3 - 10.0, rel=1e-12)
    assert np.max(np.abs(np.delete(residual.ravel(), 8))) < 1e-10
    X = np.diag([1e5, 1e3, 1e-4 * 1e3 - 10.0])
    assert relative_residual(c, X) < 1e-15
    np.testing.assert_allclose(solve_scipy(c), X, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------
# the cases the method solves
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def solutions():
    """X, K, info and scipy's X per solvable case, computed once."""
    return {c.name: (*solve(c), solve_scipy(c)) for c in SOLVABLE}


@pytest.mark.parametrize("case", SOLVABLE, ids=ids(SOLVABLE))
def test_solved_case(case, solutions):
    X, K, info, X_scipy = solutions[case.name]
    assert np.array_equal(X, X.T)
    assert relative_residual(case, X) < RESIDUAL_TOL
    # the wrapper's own residual (of the equation without S) says the same
    assert info["residual"] < RESIDUAL_TOL
    np.testing.assert_allclose(K, gain(case, X), rtol=1e-12, atol=1e-14 * np.abs(K).max())
    assert closed_loop_radius(case, K) < 1.0
    assert max_rel_diff(X, X_scipy) < case.scipy_rtol
    if case.X_exact is not None:
        assert max_rel_diff(X, case.X_exact) < case.exact_rtol


LOOSE = [c for c in SOLVABLE if c.scipy_rtol > 1e-10]


def test_the_loose_scipy_comparisons_have_an_exact_solution():
    assert LOOSE and all(c.X_exact is not None for c in LOOSE)


@pytest.mark.parametrize("case", LOOSE, ids=ids(LOOSE))
def test_closer_to_the_exact_solution_than_scipy(case, solutions):
    """Where the comparison with scipy is loosened, scipy's X is the less accurate one."""
    X, _, _, X_scipy = solutions[case.name]
    assert max_rel_diff(X, case.X_exact) < 0.5 * max_rel_diff(X_scipy, case.X_exact)


# ---------------------------------------------------------------------------
# the cases the doubling cannot start: R singular, solved by the pencil method
# ---------------------------------------------------------------------------


def test_all_22_problems_are_solved():
    assert len(SOLVABLE) + len(PENCIL) == len(CASES) == 22
    assert len(PENCIL) == 3


@pytest.mark.parametrize("case", PENCIL, ids=ids(PENCIL))
def test_singular_R_takes_the_pencil_method(case):
    assert case.reason == SINGULAR_R
    # the defining property: R is singular (its entries are small integers, det exactly 0)
    assert np.linalg.matrix_rank(case.R) < case.m
    assert round(np.linalg.det(case.R), 12) == 0.0
    # the compiled doubling, called directly, cannot start: G_0 = B R^-1 B'
    work = RiccatiWorkspace.allocate(case.n, case.m)
    X = np.zeros((case.n, case.n))
    converged, iterations, change = sda(case.A, case.B, case.Q, case.R, X, work, 1e-12, 40)
    assert (converged, iterations, change) == (False, 0, np.inf)
    # dare solves it by the pencil (QZ) method: a stabilising solution of the equation
    X, K, info = dare(case.A, case.B, case.Q, case.R, S=case.S)
    assert info["method"] == "qz" and info["reciprocal_condition_R"] < case.m * EPS
    assert relative_residual(case, X) < 1e-12
    np.testing.assert_allclose(K, gain(case, X), rtol=1e-12, atol=1e-14 * max(np.abs(K).max(), 1))
    assert closed_loop_radius(case, K) < 1.0
    assert max_rel_diff(X, solve_scipy(case)) < 1e-14


def test_van_dooren_example_has_the_exact_solution_identity():
    """darex #3 / BB02AD 1.1: X = I solves it although R = 0; scipy finds it."""
    c = BY_NAME["bb02ad_1_1"]
    assert relative_residual(c, np.eye(2)) == 0.0
    np.testing.assert_allclose(solve_scipy(c), np.eye(2), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# the cross term S of dare() and the symmetry check
# ---------------------------------------------------------------------------


def random_problem(rng, n, m):
    A = rng.standard_normal((n, n))
    A *= 1.2 / max(abs(np.linalg.eigvals(A)))  # unstable, stabilisable (B random)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    R = np.eye(m) + 0.1 * np.ones((m, m))
    S = 0.2 * rng.standard_normal((n, m))
    Q = C @ C.T + S @ np.linalg.solve(R, S.T)  # Q - S R^-1 S' >= 0
    return A, B, 0.5 * (Q + Q.T), R, S


@pytest.mark.parametrize("seed", range(4))
def test_cross_term_matches_scipy(seed):
    A, B, Q, R, S = random_problem(np.random.default_rng(seed), 5, 2)
    X, K, info = dare(A, B, Q, R, S=S)
    X_ref = scipy.linalg.solve_discrete_are(A, B, Q, R, s=S)
    assert max_rel_diff(X, X_ref) < 1e-11
    K_ref = np.linalg.solve(R + B.T @ X_ref @ B, B.T @ X_ref @ A + S.T)
    assert max_rel_diff(K, K_ref) < 1e-10
    assert max(abs(np.linalg.eigvals(A - B @ K))) < 1.0
    res = A.T @ X @ A - X - (A.T @ X @ B + S) @ K + Q
    assert np.linalg.norm(res, 1) / np.linalg.norm(X, 1) < RESIDUAL_TOL
    # the gain is the original problem's, not the one of the reduced problem
    K_reduced = K - np.linalg.solve(R, S.T)
    assert np.abs(K - K_reduced).max() > 1e-3 * np.abs(K).max()


def test_cross_term_with_newton():
    A, B, Q, R, S = random_problem(np.random.default_rng(7), 5, 2)
    X_ref, K_ref, _ = dare(A, B, Q, R, S=S)
    X0 = X_ref + 1e-3 * np.abs(X_ref).max() * np.eye(5)
    X, K, info = dare(A, B, Q, R, method="newton", X0=X0, S=S)
    assert info["iterations"] >= 2
    assert max_rel_diff(X, X_ref) < 1e-10
    assert max_rel_diff(K, K_ref) < 1e-9


def test_zero_cross_term_is_no_cross_term():
    A, B, Q, R, _ = random_problem(np.random.default_rng(1), 4, 2)
    X0, K0, _ = dare(A, B, Q, R)
    X, K, _ = dare(A, B, Q, R, S=np.zeros((4, 2)))
    np.testing.assert_array_equal(X, X0)
    np.testing.assert_allclose(K, K0, rtol=1e-13, atol=0)


def test_cross_term_checks_its_input():
    A, B, Q, R, S = random_problem(np.random.default_rng(2), 4, 2)
    with pytest.raises(DimensionError, match="S"):
        dare(A, B, Q, R, S=S.T)
    R0 = np.diag([1.0, 0.0])  # singular: solved by the pencil method, with the cross term
    X, K, info = dare(A, B, Q + S @ S.T, R0, S=S)
    assert info["method"] == "qz"
    X_ref = scipy.linalg.solve_discrete_are(A, B, Q + S @ S.T, R0, s=S)
    assert max_rel_diff(X, X_ref) < 1e-14


def test_symmetry_check_is_relative_to_the_norm():
    """Q = V' (1e6 I) V of darex #13 is symmetric up to rounding errors in entries that
    should be 0, which an entrywise relative test rejects; the norm-wise one accepts it
    and still rejects a real asymmetry."""
    c = BY_NAME["bb02ad_2_4"]
    assert not np.allclose(c.Q, c.Q.T, rtol=1e-12, atol=0.0)
    X, _, _ = dare(c.A, c.B, c.Q, c.R)
    assert relative_residual(c, X) < RESIDUAL_TOL
    Q_bad = c.Q.copy()
    Q_bad[0, 1] += 1e-9 * np.linalg.norm(c.Q, 1)
    with pytest.raises(ParameterError, match="Q: expected a symmetric matrix"):
        dare(c.A, c.B, Q_bad, c.R)
