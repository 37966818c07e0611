"""The probability-one homotopy of Sec. 3.1.3 (Eqs. 3.22-3.28): spacerobot.planning.homotopy.

The dissertation's claim (docs/model.md §10) is that the homotopy converges
from guesses where Newton's method does not. Each classic problem below is
solved from a start where scipy's MINPACK hybrid method (``root(method=
'hybr')``) fails, or where a plain Newton iteration cannot start or is slow,
and the answer is checked against something known independently: a closed
form, the published output of HOMPACK90's test drivers (Watson et al. 1997,
drivers for FIXPNF and FIXPNS), or ``F(w) = 0`` itself. Evaluation counts are
asserted against budgets (as scipy's tests assert ``nfev``), so a slower
tracker fails without timing; each budget says where its number comes from:
the count published for FIXPNF where there is one, else the count measured
here plus about 25 %. The parts (tangent, predictor, step size, acceptance,
end game) are tested one by one at the end.

Problems (each with its Jacobian, checked against finite differences):

- Freudenstein-Roth (Moré, Garbow and Hillstrom 1981, problem 2), start
  (0.5, -2): one real zero (5, 4) and a local minimiser of ``|F|`` near
  (11.41, -0.897) that attracts MINPACK;
- a one-dimensional fold ``F(w) = w + 1 / (1 + w + 0.3 w^2)`` from a = 0, where
  ``F'(0) = 0`` and whose zero curve is known in closed form, with lambda
  rising to 0.314, falling to 0.263 and rising again to 1;
- Brown's almost-linear function, in HOMPACK90's ordering (``F_1 = prod x - 1``,
  ``F_i = x_i + sum x - (n + 1)``), from a = 0 (HOMPACK90's driver for FIXPNF)
  and from a = 5 (n = 10), where Newton's method needs 103 iterations;
- HOMPACK90's eight-equation polynomial test problem (driver for FIXPNS), from
  a = 0.5;
- ``F_i(x) = x_i - exp(cos(i sum x))``: ``G = exp(cos(.))`` lies in [1/e, e], so
  ``x . F(x) > 0`` on large spheres, every zero curve is bounded and the
  probability-one theorem holds for almost every a: the random-start test
  uses it.
"""

import inspect
import math

import numpy as np
import pytest
import scipy.optimize

from spacerobot.errors import DimensionError, NonFiniteError, ParameterError, SolverError
from spacerobot.planning import homotopy
from spacerobot.planning.homotopy import STATUS, HomotopyResult, StepControl, homotopy_solve

# ---------------------------------------------------------------------------
# problems
# ---------------------------------------------------------------------------


def freudenstein_roth(x):
    x1, x2 = x
    return np.array(
        [-13.0 + x1 + ((5.0 - x2) * x2 - 2.0) * x2, -29.0 + x1 + ((x2 + 1.0) * x2 - 14.0) * x2]
    )


def freudenstein_roth_jac(x):
    _, x2 = x
    return np.array([[1.0, 10.0 * x2 - 3.0 * x2**2 - 2.0], [1.0, 3.0 * x2**2 + 2.0 * x2 - 14.0]])


def fold(w):
    return np.array([w[0] + 1.0 / (1.0 + w[0] + 0.3 * w[0] ** 2)])


def fold_jac(w):
    q = 1.0 + w[0] + 0.3 * w[0] ** 2
    return np.array([[1.0 - (1.0 + 0.6 * w[0]) / q**2]])


def fold_curve_lambda(w):
    """lambda on the zero curve of rho_0 for the fold: rho = 0 gives lambda = -w q(w)."""
    return -w * (1.0 + w + 0.3 * w**2)


def brown(x):
    v = np.empty_like(x)
    v[0] = np.prod(x) - 1.0
    v[1:] = x.sum() - (x.size + 1) + x[1:]
    return v


def brown_jac(x):
    n = x.size
    J = np.ones((n, n))
    J[1:, 1:] += np.eye(n - 1)
    J[0] = [np.prod(np.delete(x, k)) for k in range(n)]
    return J


def hompack8(x):
    x1, x2, x3, x4, x5, x6, x7, x8 = x
    return np.array(
        [
            x1**3 + 6 * x2 * x3 - 1 + 2 * x1,
            6 * x1 * x3 + x2**4 * x5 - 1 + 3 * x2,
            6 * x1 * x2 + x3 * x5 - 1 + 4 * x3,
            x4**3 * x8 - 1 + 2 * x4,
            x2**5 / 5 + x3**2 / 2 + x8 * x5 - 1 + 3 * x5,
            x6 * x8 - 1 + 4 * x6,
            x7**2 * x8**3 - 1 + 2 * x7,
            x4**4 / 4 + x5**2 / 2 + x6**2 / 2 + x7**3 * x8**2 - 1 + 3 * x8,
        ]
    )


def hompack8_jac(x):
    x1, x2, x3, x4, x5, x6, x7, x8 = x
    J = np.zeros((8, 8))
    J[0, [0, 1, 2]] = [3 * x1**2 + 2, 6 * x3, 6 * x2]
    J[1, [0, 1, 2, 4]] = [6 * x3, 4 * x2**3 * x5 + 3, 6 * x1, x2**4]
    J[2, [0, 1, 2, 4]] = [6 * x2, 6 * x1, x5 + 4, x3]
    J[3, [3, 7]] = [3 * x4**2 * x8 + 2, x4**3]
    J[4, [1, 2, 4, 7]] = [x2**4, x3, x8 + 3, x5]
    J[5, [5, 7]] = [x8 + 4, x6]
    J[6, [6, 7]] = [2 * x7 * x8**3 + 2, 3 * x7**2 * x8**2]
    J[7, [3, 4, 5, 6, 7]] = [x4**3, x5, x6, 3 * x7**2 * x8**2, 2 * x7**3 * x8 + 3]
    return J


#: The solution printed by HOMPACK90's driver for FIXPNS (8 significant digits).
HOMPACK8_SOLUTION = np.array(
    [
        4.00864019e-01,
        2.65454893e-01,
        8.40421103e-02,
        4.83042527e-01,
        3.01797132e-01,
        2.32508994e-01,
        4.96639853e-01,
        3.00908894e-01,
    ]
)


def trig_exp(x):
    i = np.arange(1, x.size + 1)
    return x - np.exp(np.cos(i * x.sum()))


def trig_exp_jac(x):
    i = np.arange(1, x.size + 1)
    u = i * x.sum()
    return np.eye(x.size) + (i * np.sin(u) * np.exp(np.cos(u)))[:, None] * np.ones(x.size)


PROBLEMS = {
    "freudenstein_roth": (freudenstein_roth, freudenstein_roth_jac, 2),
    "fold": (fold, fold_jac, 1),
    "brown5": (brown, brown_jac, 5),
    "brown10": (brown, brown_jac, 10),
    "hompack8": (hompack8, hompack8_jac, 8),
    "trig_exp10": (trig_exp, trig_exp_jac, 10),
}


def newton(F, DF, x, iterations=100, tol=1e-10):
    """Plain Newton's method: returns (converged, x); stops on a singular Jacobian."""
    x = np.array(x, dtype=float)
    for _ in range(iterations):
        J = DF(x)
        if np.linalg.matrix_rank(J) < x.size:
            return False, x
        x = x - np.linalg.solve(J, F(x))
        if not np.all(np.isfinite(x)):
            return False, x
        if np.linalg.norm(F(x)) <= tol:
            return True, x
    return False, x


def residual_ok(F, result, tol=1e-10):
    """The solve's own success criterion, recomputed: ||F(w)|| <= tol (1 + ||w||)."""
    return np.linalg.norm(F(result.w)) <= tol * (1.0 + np.linalg.norm(result.w))


def lambda_drop(path):
    """Largest fall of lambda between consecutive points of the curve (end-game point left out)."""
    return float(-np.diff(path[:-1, 0]).min())


# ---------------------------------------------------------------------------
# the problems themselves
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_problem_jacobians_match_finite_differences(name):
    F, DF, n = PROBLEMS[name]
    x = np.random.default_rng(7).uniform(0.2, 1.2, n)
    numeric = np.array(
        [scipy.optimize.approx_fprime(x, lambda z, i=i: F(z)[i], 1e-7) for i in range(n)]
    )
    assert np.allclose(DF(x), numeric, rtol=1e-5, atol=1e-5)


# ---------------------------------------------------------------------------
# Newton fails, the homotopy does not
# ---------------------------------------------------------------------------


def test_freudenstein_roth_where_hybr_stalls_at_a_local_minimiser():
    a = np.array([0.5, -2.0])
    hybr = scipy.optimize.root(freudenstein_roth, a, jac=freudenstein_roth_jac, method="hybr")
    assert not hybr.success
    assert np.allclose(hybr.x, [11.41, -0.8968], atol=0.01)  # the local minimiser
    assert np.linalg.norm(freudenstein_roth(hybr.x)) > 6.9  # |F|^2 = 48.98 there

    result = homotopy_solve(freudenstein_roth, freudenstein_roth_jac, a, record_path=True)
    assert result.success, result.message
    assert result.status == 0 and result.lam == 1.0
    assert np.allclose(result.w, [5.0, 4.0], atol=1e-9)
    assert residual_ok(freudenstein_roth, result)
    # measured: 22 steps, njev = 65, nfev = 67; budgets about 25 % above
    assert result.njev <= 80
    assert result.nfev <= 82


def test_fold_lambda_turns_back_along_the_closed_form_curve():
    a = np.zeros(1)
    assert fold_jac(a)[0, 0] == 0.0  # Newton's first step divides by zero
    assert not newton(fold, fold_jac, a)[0]
    assert not scipy.optimize.root(fold, a, jac=fold_jac, method="hybr").success

    result = homotopy_solve(fold, fold_jac, a, record_path=True)
    assert result.success, result.message
    root = np.roots([0.3, 1.0, 1.0, 1.0])  # w q(w) + 1 = 0
    assert result.w[0] == pytest.approx(root[np.isreal(root)].real[0], abs=1e-10)
    # every point followed lies on lambda = -w q(w), the zero curve of rho_0
    lam, w = result.path[:, 0], result.path[:, 1]
    assert np.allclose(lam, fold_curve_lambda(w), atol=1e-5)
    # lambda rises to 0.314 (w = -0.760), falls to 0.263 (w = -1.462), rises to 1
    falling = np.diff(lam[:-1]) < 0.0
    assert falling.any()
    assert lambda_drop(result.path) > 0.02
    ends = w[1:-1][falling]  # where the falling segments end
    assert np.all((ends < -0.6) & (ends > -1.6))
    # measured: 7 steps, njev = 21, nfev = 23; budgets about 25 % above
    assert result.njev <= 26
    assert result.nfev <= 28


def test_trigonometric_exponential_where_hybr_fails():
    n = 10
    a = np.zeros(n)
    # MINPACK fails from a and from starts within 1e-9 of it; plain Newton
    # wanders chaotically (it converges after 17 to more than 200 iterations,
    # depending on the last digits of the start), so it is not asserted here.
    for start in [a] + list(np.random.default_rng(0).normal(scale=1e-9, size=(4, n))):
        assert not scipy.optimize.root(trig_exp, start, jac=trig_exp_jac, method="hybr").success

    result = homotopy_solve(trig_exp, trig_exp_jac, a, record_path=True)
    assert result.success, result.message
    assert residual_ok(trig_exp, result)
    assert lambda_drop(result.path) > 0.05
    # The curve is long and winding: followed with steps of at most 0.02 (4400
    # steps) its length is 87.5; chords of longer steps cut its corners, so the
    # sum of chords lies a little below. A step that jumped a bend would show
    # here (FIXPNF's rules alone turn back towards (0, a) on this problem).
    assert 84.0 < result.arclength < 87.6
    # measured: 244 steps, njev = 791 (the count moves by a few per cent with
    # the last digits of DF: the curve has many sharp bends); budget 25 % above
    assert result.njev <= 1000


def test_brown_from_zero_matches_hompack90():
    a = np.zeros(5)
    assert np.linalg.matrix_rank(brown_jac(a)) < 5  # Newton cannot start
    # the tolerances of HOMPACK90's driver for FIXPNF
    result = homotopy_solve(brown, brown_jac, a, tol=1e-10, arc_tol=0.5e-4)
    assert result.success, result.message
    assert np.allclose(result.w, 1.0, atol=1e-10)
    assert result.arclength == pytest.approx(2.676, abs=0.0015)  # HOMPACK90: ARCLEN = 2.676
    # HOMPACK90 reports 19 Jacobian evaluations, its one at (0, a) included;
    # here the start costs one call of F and no DF: no more than FIXPNF.
    assert result.njev + 1 <= 19


def test_hompack90_eight_equation_problem():
    # the tolerances of HOMPACK90's driver for FIXPNS
    result = homotopy_solve(hompack8, hompack8_jac, np.full(8, 0.5), tol=1e-12, arc_tol=0.5e-4)
    assert result.success, result.message
    assert np.allclose(result.w, HOMPACK8_SOLUTION, rtol=1e-8, atol=1e-9)
    assert result.arclength == pytest.approx(1.275, abs=0.0015)  # HOMPACK90: 1.275
    assert result.njev + 1 <= 20  # HOMPACK90: 20


def test_brown_ten_from_five_where_newton_is_slow():
    a = np.full(10, 5.0)
    assert not newton(brown, brown_jac, a, iterations=50)[0]  # it needs 103
    # At the start dlambda/ds ~ 1e-7: lambda stays near 0 while w_1 falls from 5
    # to about 5^-9, where the curve turns sharply towards lambda = 1. Steps of
    # the size taken before the bend land on the branch of rho's zeros with
    # lambda < 0 (FIXPNF stops there, IFLAG = 5) or behind the last point;
    # they are retried shorter.
    result = homotopy_solve(brown, brown_jac, a)
    assert result.success, result.message
    assert residual_ok(brown, result)
    # measured: 38 steps, njev = 129; budget 25 % above
    assert result.njev <= 160


# ---------------------------------------------------------------------------
# accuracy and counts
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("tol", [1e-6, 1e-10, 1e-13])
def test_solution_meets_the_tolerance_on_F(tol):
    result = homotopy_solve(freudenstein_roth, freudenstein_roth_jac, [0.5, -2.0], tol=tol)
    assert result.success, result.message
    assert residual_ok(freudenstein_roth, result, tol)
    assert np.allclose(result.w, [5.0, 4.0], atol=100 * tol)


def test_evaluation_counts_are_exact():
    calls = {"F": 0, "DF": 0}

    def F(w):
        calls["F"] += 1
        return freudenstein_roth(w)

    def DF(w):
        calls["DF"] += 1
        return freudenstein_roth_jac(w)

    result = homotopy_solve(F, DF, [0.5, -2.0])
    assert (result.nfev, result.njev) == (calls["F"], calls["DF"])
    # one F at the start, one F and one DF per corrector iteration, and an end
    # game that evaluates F once more than DF (its last F meets the tolerance)
    assert result.nfev == result.njev + 2


def test_path_lies_on_the_zero_curve():
    a = np.array([0.5, -2.0])
    result = homotopy_solve(freudenstein_roth, freudenstein_roth_jac, a, record_path=True)
    path = result.path
    assert path.shape == (result.steps + 2, 3)  # start, one row per step, end game
    assert np.array_equal(path[0], np.r_[0.0, a])
    assert np.array_equal(path[-1], np.r_[1.0, result.w])
    assert path[1, 0] > 0.0  # the first tangent has dlambda/ds > 0
    assert np.all(path[:-2, 0] < 1.0) and path[-2, 0] >= 1.0
    lam, w = path[:, :1], path[:, 1:]
    rho = lam * np.array([freudenstein_roth(x) for x in w]) + (1.0 - lam) * (w - a)
    scale = 1.0 + np.linalg.norm(path, axis=1)
    assert np.all(np.linalg.norm(rho, axis=1) <= 1e-6 * scale)
    chords = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert np.linalg.norm(path[-1] - path[0]) <= result.arclength <= chords.sum()


def test_no_path_unless_asked():
    result = homotopy_solve(freudenstein_roth, freudenstein_roth_jac, [0.5, -2.0])
    assert result.path is None


# ---------------------------------------------------------------------------
# many starts
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, F, DF, n, half_width, seed",
    [
        ("trig_exp5", trig_exp, trig_exp_jac, 5, 3.0, 20240601),
        ("freudenstein_roth", freudenstein_roth, freudenstein_roth_jac, 2, 10.0, 20240602),
    ],
)
def test_success_rate_from_random_starts(name, F, DF, n, half_width, seed):
    """100 starts a drawn uniformly from the cube [-half_width, half_width]^n.

    Measured: 100 of 100 succeed on both problems (mean njev 185 and 61,
    largest 479 and 142).
    """
    rng = np.random.default_rng(seed)
    results = [homotopy_solve(F, DF, rng.uniform(-half_width, half_width, n)) for _ in range(100)]
    good = [r.success and residual_ok(F, r) for r in results]
    rate = sum(good) / len(good)
    failures = sorted({r.message for r in results if not r.success})
    assert rate >= 0.95, f"{name}: success rate {rate:.0%}; {failures}"


# ---------------------------------------------------------------------------
# failures end with a status
# ---------------------------------------------------------------------------


def square_plus_one(w):
    return w**2 + 1.0


def square_plus_one_jac(w):
    return np.diag(2.0 * w)


def test_no_solution_ends_at_the_arc_length_budget():
    result = homotopy_solve(
        square_plus_one, square_plus_one_jac, [0.3], max_arclength=100.0, record_path=True
    )
    assert result.status == homotopy.ARC_BUDGET == 2
    assert not result.success
    assert "max_arclength" in result.message and "lambda = " in result.message
    assert result.arclength >= 100.0
    # the curve goes to infinity with lambda -> 0, never near 1
    assert result.path[:, 0].max() < 0.5
    assert abs(result.w[0]) > 90.0


def test_no_solution_ends_at_the_step_budget():
    result = homotopy_solve(square_plus_one, square_plus_one_jac, [0.3], max_steps=50)
    assert result.status == homotopy.STEP_BUDGET == 1
    assert result.steps == 50
    assert "max_steps" in result.message


def test_raise_on_failure_raises_solver_error_with_the_message():
    with pytest.raises(SolverError, match="max_arclength"):
        homotopy_solve(
            square_plus_one, square_plus_one_jac, [0.3], max_arclength=10.0, raise_on_failure=True
        )
    # and a success does not raise
    assert homotopy_solve(fold, fold_jac, [0.0], raise_on_failure=True).success


def test_nan_jacobian_gives_status_5():
    """DF undefined everywhere: every shorter step is tried in vain, then status 5."""
    result = homotopy_solve(freudenstein_roth, lambda w: np.full((2, 2), np.nan), [0.5, -2.0])
    assert result.status == homotopy.NON_FINITE == 5
    assert "DF(w) returned nan" in result.message and "left the domain of F" in result.message
    assert result.njev < 100


def _bounded(w):
    """w - 2 scaled, defined only for w < 2.05 (NaN beyond), like Eq. (3.30) on its slab."""
    return np.where(w < 2.05, (w - 2.0) * (1 + 0.3 * np.sin(3 * w)), np.nan)


def _bounded_jacobian(w):
    d = (1 + 0.3 * np.sin(3 * w)) + (w - 2.0) * 0.9 * np.cos(3 * w)
    return np.diag(np.where(w < 2.05, d, np.nan))


@pytest.mark.parametrize("a", [[0.0], [-3.0], [0.0, 0.0]])
def test_a_step_out_of_the_domain_of_F_is_retried_shorter(a):
    """The zero curve from a stays where F is defined, but the predictor overshoots past
    w = 2.05, where F is NaN: without the retry the solve ended there with status 5 (at
    lambda = 1.38, 0.94 and 1.07 for these starts); shorter steps reach the root."""
    result = homotopy_solve(_bounded, _bounded_jacobian, a)
    assert result.status == homotopy.CONVERGED, result.message
    np.testing.assert_allclose(result.w, 2.0, atol=1e-10)


def test_nan_function_value_gives_status_5():
    def F(w):
        return square_plus_one(w) if abs(w[0]) < 5.0 else np.full(1, np.nan)

    result = homotopy_solve(F, square_plus_one_jac, [0.3])
    assert result.status == 5
    assert "F(w) returned nan" in result.message
    assert abs(result.w[0]) < 5.0  # the last point on the curve


def test_jacobian_budget_gives_status_6():
    result = homotopy_solve(freudenstein_roth, freudenstein_roth_jac, [0.5, -2.0], max_jev=10)
    assert result.status == homotopy.JACOBIAN_BUDGET == 6
    assert result.njev == 10
    assert "max_jev" in result.message


def test_numerically_rank_deficient_jacobian_gives_status_4():
    # F has a rank-one Jacobian everywhere, scaled by 1e17: the rows of
    # D rho = [F(a), I] at the start agree to 17 digits once scaled.
    scale = 1e17

    def F(w):
        return scale * (w[0] + w[1] - 1.0) * np.ones(2)

    result = homotopy_solve(F, lambda w: scale * np.ones((2, 2)), [0.0, 0.0])
    assert result.status == homotopy.RANK_DEFICIENT == 4
    assert "lost full rank" in result.message


def test_curve_ending_at_a_jump_gives_status_3():
    # rho = w - 2 lambda for w < 1 and w + 3 lambda beyond: the zero curve ends
    # at the jump (lambda, w) = (0.5, 1), and every step across it fails.
    def F(w):
        return np.where(w < 1.0, w - 2.0, w + 3.0)

    result = homotopy_solve(F, lambda w: np.eye(1), [0.0])
    assert result.status == homotopy.STEP_TOO_SMALL == 3
    assert result.lam == pytest.approx(0.5, abs=1e-12)
    assert result.w[0] == pytest.approx(1.0, abs=1e-12)


def test_tolerance_below_rounding_gives_status_8():
    # |F| = 1e8 |w^2 - 2| cannot fall below about 1e8 eps in floating point
    def F(w):
        return 1e8 * (w**2 - 2.0)

    result = homotopy_solve(F, lambda w: np.diag(2e8 * w), [0.5], tol=1e-15)
    assert result.status == homotopy.END_GAME_FAILED == 8
    assert result.lam == 1.0
    assert result.w[0] == pytest.approx(math.sqrt(2.0), abs=1e-14)
    assert "rounding" in result.message


def test_status_table():
    assert sorted(STATUS) == list(range(9))
    assert all(isinstance(text, str) and text for text in STATUS.values())
    result = homotopy_solve(fold, fold_jac, [0.0])
    assert isinstance(result, HomotopyResult)
    assert result.message == STATUS[0]


# ---------------------------------------------------------------------------
# bad inputs raise
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        (dict(a=[0.0, np.nan]), NonFiniteError, "a: entry 1 is nan"),
        (dict(a=[[0.5, -2.0]]), DimensionError, "a: expected shape"),
        (dict(a=[]), DimensionError, "n >= 1"),
        (
            dict(a=[0.5, -2.0, 1.0], F=lambda w: np.ones(2)),
            DimensionError,
            r"F\(w\): expected shape \(3,\), got \(2,\)",
        ),
        (dict(F="f"), ParameterError, "F: expected a callable"),
        (dict(DF=None), ParameterError, "DF: expected a callable"),
        (dict(F=lambda w: w[:1]), DimensionError, r"F\(w\): expected shape \(2,\), got \(1,\)"),
        (dict(DF=lambda w: np.eye(3)), DimensionError, r"DF\(w\): expected shape \(2, 2\)"),
        (dict(tol=0.0), ParameterError, "tol"),
        (dict(tol=np.nan), ParameterError, "tol"),
        (dict(arc_tol=-1.0), ParameterError, "arc_tol"),
        (dict(max_steps=0), ParameterError, "max_steps"),
        (dict(max_steps=10.5), ParameterError, "max_steps"),
        (dict(max_steps=True), ParameterError, "max_steps"),
        (dict(max_arclength=0.0), ParameterError, "max_arclength"),
        (dict(max_jev=0), ParameterError, "max_jev"),
        (dict(record_path="yes"), ParameterError, "record_path"),
        (dict(raise_on_failure=1), ParameterError, "raise_on_failure"),
        (dict(step_control={"hmax": 1.0}), ParameterError, "step_control"),
    ],
)
def test_bad_inputs_raise(kwargs, error, text):
    arguments = dict(F=freudenstein_roth, DF=freudenstein_roth_jac, a=[0.5, -2.0])
    arguments.update(kwargs)
    F, DF, a = arguments.pop("F"), arguments.pop("DF"), arguments.pop("a")
    with pytest.raises(error, match=text):
        homotopy_solve(F, DF, a, **arguments)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(bmin=1.5),
        dict(bmax=0.5),
        dict(hmax=0.0),
        dict(max_corrector=0),
        dict(curvature_switch=0.0),
        dict(hmin=-1.0),
        dict(order=np.inf),
    ],
)
def test_bad_step_control_raises(kwargs):
    with pytest.raises(ParameterError, match="StepControl"):
        StepControl(**kwargs)


def test_unknown_keyword_is_rejected():
    with pytest.raises(TypeError):
        homotopy_solve(freudenstein_roth, freudenstein_roth_jac, [0.5, -2.0], xtol=1e-8)


def test_every_keyword_is_documented():
    doc = homotopy_solve.__doc__
    for name in inspect.signature(homotopy_solve).parameters:
        assert f"\n    {name} : " in doc, name


# ---------------------------------------------------------------------------
# the parts
# ---------------------------------------------------------------------------


def test_hermite_predictor_reproduces_cubics():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(4, 3))  # three cubic components

    def p(s):
        return c[0] + c[1] * s + c[2] * s**2 + c[3] * s**3

    def dp(s):
        return c[1] + 2 * c[2] * s + 3 * c[3] * s**2

    dels = 0.7
    for s in (0.0, 0.3, dels, 1.5):
        assert np.allclose(homotopy._hermite(p(0.0), dp(0.0), p(dels), dp(dels), dels, s), p(s))


def test_tangent_and_newton_step_agree_with_the_svd():
    rng = np.random.default_rng(5)
    D = rng.normal(size=(4, 5)) * np.array([[1e6], [1.0], [1e-3], [10.0]])  # badly scaled rows
    rho = rng.normal(size=4)
    tangent, step = homotopy._tangent_and_newton_step(D, rho, 1.0)
    kernel = np.linalg.svd(D)[2][-1]
    assert np.linalg.norm(tangent) == pytest.approx(1.0)
    assert abs(tangent @ kernel) == pytest.approx(1.0)
    assert np.linalg.det(np.vstack([D, tangent])) > 0.0
    assert np.allclose(homotopy._tangent_and_newton_step(D, rho, -1.0)[0], -tangent)
    assert np.allclose(step, -np.linalg.pinv(D) @ rho)  # the minimum-norm Newton step


def test_rejection_reasons():
    t = np.array([0.6, 0.8])
    track = homotopy._Track(
        y=np.array([0.5, 1.0]), tangent=t, y_old=np.array([0.44, 0.92]), tangent_old=t, h=0.1
    )

    def correction(y, tangent=t, converged=True):
        return homotopy._Correction(converged, np.asarray(y), tangent, 2, np.asarray(y), 0.1, 0.01)

    ahead = track.y + 0.1 * t
    assert homotopy._rejection(track, correction(ahead), ahead, 0.1) is None
    assert (
        homotopy._rejection(track, correction(ahead, converged=False), ahead, 0.1)
        == "no convergence"
    )
    assert (
        homotopy._rejection(track, correction(ahead), ahead + [0.0, 0.2], 0.1)
        == "far from the prediction"
    )
    behind = track.y - 0.05 * t
    assert homotopy._rejection(track, correction(behind), behind, 0.1) == "behind"
    assert homotopy._rejection(track, correction(ahead, -t), ahead, 0.1) == "behind"
    low = homotopy._Track(
        y=np.array([0.01, 1.0]), tangent=np.array([-0.6, 0.8]), y_old=None, tangent_old=t, h=0.1
    )
    below = low.y + 0.1 * low.tangent
    assert homotopy._rejection(low, correction(below, low.tangent), below, 0.1) == "lambda < 0"


def test_next_step_size_follows_fixpnf():
    control = StepControl()  # lideal 0.5, rideal 0.01, dideal 0.5, p = 2
    hold, y = 0.1, np.array([0.5, 1.0])
    z0 = y + [0.0, 1e-3]

    def step(iterations, contraction, residual_ratio, first_offset, h_failed=None, hold=hold):
        c = homotopy._Correction(
            True,
            y,
            np.array([0.6, 0.8]),
            iterations,
            y + [0.0, first_offset],
            contraction,
            residual_ratio,
        )
        return homotopy._next_step_size(control, hold, c, z0, 1e-15, h_failed)

    # l / lideal = 0.5, r / rideal = 0.25, d / dideal = 0.2: ht = hold 0.5 ** (-1/2)
    assert step(2, 0.25, 0.0025, 1e-4) == pytest.approx(hold / math.sqrt(0.5))
    assert step(2, 500.0, 0.0, 0.0) == pytest.approx(control.bmin * hold)  # shrink bound
    assert step(1, 0.0, 0.0, 0.0) == pytest.approx(control.bmax * hold)  # growth bound
    assert step(1, 0.0, 0.0, 0.0, hold=0.9) == control.hmax  # hmax
    assert step(4, 0.01, 0.0, 0.0) == pytest.approx(hold)  # all iterations used: no growth
    assert step(2, 0.01, 0.0, 0.0, h_failed=0.05) == 0.05  # never above a failed step


def test_one_large_equation_does_not_look_rank_deficient():
    # At a = 50 (n = 10) Brown's first equation is 50^10 - 1 ~ 1e17 and the
    # others ~ 540: without scaling the rows of D rho = [F(a), I], its pivoted
    # QR has |R_nn| / |R_11| ~ 1e-17 and the start looks rank deficient.
    result = homotopy_solve(brown, brown_jac, np.full(10, 50.0))
    assert result.success, result.message
    assert residual_ok(brown, result)


def test_end_game_estimate_on_the_hermite_cubic():
    # two exact points of the fold's zero curve bracketing lambda = 1, with
    # their unit tangents (w falls as s grows)
    def point(w):
        tangent = -np.array([-(1.0 + 2.0 * w + 0.9 * w**2), 1.0])
        return np.array([fold_curve_lambda(w), w]), tangent / np.linalg.norm(tangent)

    (y0, t0), (y1, t1) = point(-2.4), point(-2.7)  # lambda = 0.787 and 1.315
    track = homotopy._Track(
        y=y1, tangent=t1, y_old=y0, tangent_old=t0, h=0.1, hold=float(np.linalg.norm(y1 - y0))
    )
    root = np.roots([0.3, 1.0, 1.0, 1.0])
    root = root[np.isreal(root)].real[0]
    secant = y0[1] + (1.0 - y0[0]) / (y1[0] - y0[0]) * (y1[1] - y0[1])
    estimate = homotopy._estimate_at_lambda_one(track)[0]
    assert abs(estimate - root) < 5e-4  # measured 2.5e-4
    assert abs(estimate - root) < abs(secant - root) / 20  # the secant: 1.6e-2
