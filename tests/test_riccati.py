"""The discrete LQR of the vibration controller (Eqs. 4.45-4.48): expm, ZOH, DARE, Newton.

Every result is compared with something computed another way: scipy's expm
and solve_discrete_are, the A^-1 formula of Eq. (4.45b), scipy's Stein
(discrete Lyapunov) solver, a 40-digit reference, the DARE residual. The
iteration counts are asserted against budgets derived from the spectral
radius of the closed loop, so a slower algorithm fails without timing.

The robot problem is the elastic block of the default robot (N = 5, nx = 20,
nu = 10) at the configuration of the Chapter 4 example, undamped (Ce = 0)
unless a test says otherwise, at T = 1 ms, with the weights of Sec. 4.3.
"""

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import scipy.linalg

import spacerobot
from spacerobot.control import riccati
from spacerobot.control.riccati import (
    RiccatiWorkspace,
    dare,
    dare_gain,
    dare_residual,
    newton_step,
    sda,
    stein_doubling,
)
from spacerobot.control.zoh import (
    THETA_13,
    DiscretizeWorkspace,
    ExpmWorkspace,
    balance,
    discretize,
    expm,
)
from spacerobot.errors import DimensionError, ParameterError, SolverError
from spacerobot.model.linalg import lu_factor, lu_solve_many

T = 1e-3
N_MODES = 5
NX, NU = 4 * N_MODES, 2 * N_MODES
EPS = 2.0**-52
#: Rigid configuration of the Chapter 4 example: th1, th2, th3 (q[3:6]).
ANGLES = (0.5 * np.pi, 0.4775 * np.pi, 0.25 * np.pi)
Q_ROBOT = np.diag(
    np.r_[
        2e4 * np.ones(N_MODES),
        1e4 * np.ones(N_MODES),
        2e4 * np.ones(N_MODES),
        1e4 * np.ones(N_MODES),
    ]
)
R_ROBOT = np.eye(NU)


def rel(a, b):
    """Relative difference in the 1-norm."""
    return np.linalg.norm(a - b, 1) / np.linalg.norm(b, 1)


def spectral_radius(A):
    return max(abs(np.linalg.eigvals(A)))


def doubling_budget(rho):
    """Doublings after which rho^(2^k) reaches unit roundoff: ceil(log2(ln eps / ln rho)).

    SDA's and Smith's errors after k doublings fall like rho^(2^(k+1)), where
    rho is the spectral radius of the (closed-loop) matrix, and the relative
    change tested at step k is about the error of step k - 1.
    """
    return math.ceil(math.log2(math.log(EPS) / math.log(rho)))


@pytest.fixture(scope="module")
def robot():
    return spacerobot.Robot(n_modes=N_MODES)


def configuration(angles=ANGLES):
    q = np.zeros(6 + 2 * N_MODES)
    q[3:6] = angles
    return q


def robot_continuous(robot, angles=ANGLES, damping=0.0):
    """(A, B) of xd = A x + B u for x = [q_e; qd_e], Ce = damping * Ke."""
    Me = robot.mass_matrix(configuration(angles))[6:, 6:]
    Ke = robot.stiffness_matrix()[6:, 6:]
    Mi = np.linalg.inv(Me)
    n = 2 * N_MODES
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ Ke, -damping * Mi @ Ke]])
    B = np.vstack([np.zeros((n, n)), Mi])
    return A, B


def robot_discrete(robot, angles=ANGLES, damping=0.0):
    """(Ad, Bd) of Eq. (4.45) at T by ``discretize``."""
    A, B = robot_continuous(robot, angles, damping)
    Ad, Bd = np.zeros((NX, NX)), np.zeros((NX, NU))
    discretize(A, B, T, Ad, Bd, DiscretizeWorkspace.allocate(NX, NU))
    return Ad, Bd


@pytest.fixture(scope="module")
def robot_problem(robot):
    Ad, Bd = robot_discrete(robot)
    return Ad, Bd, Q_ROBOT, R_ROBOT


def random_dare(rng, nx, nu, radius=1.2):
    """A well-conditioned DARE: open-loop spectral radius `radius`, Q and R positive definite."""
    A = rng.standard_normal((nx, nx))
    A *= radius / spectral_radius(A)
    B = rng.standard_normal((nx, nu))
    C = rng.standard_normal((nx, nx))
    Q = C.T @ C / nx + 0.1 * np.eye(nx)
    D = rng.standard_normal((nu, nu))
    R = D @ D.T / nu + np.eye(nu)
    return A, B, Q, R


def scipy_gain(Ad, Bd, R, X):
    return np.linalg.solve(R + Bd.T @ X @ Bd, Bd.T @ X @ Ad)


def symmetric_perturbation(X, eps, rng):
    """X^(1/2) (I + eps E) X^(1/2), ||E||_2 = 1: a relative perturbation in every direction.

    E depends only on `rng`, so one seed and several eps perturb along one ray.
    """
    w, V = np.linalg.eigh(X)
    S = (V * np.sqrt(w)) @ V.T
    E = rng.standard_normal(X.shape)
    E = (E + E.T) / 2
    E /= np.linalg.norm(E, 2)
    return X + eps * S @ E @ S


# ---------------------------------------------------------------------------
# linalg addition
# ---------------------------------------------------------------------------


def test_lu_solve_many_matches_numpy():
    rng = np.random.default_rng(0)
    for n, m in [(1, 1), (5, 3), (20, 20), (20, 7)]:
        A = rng.standard_normal((n, n))
        B = rng.standard_normal((n, m))
        LU, piv = np.zeros((n, n)), np.zeros(n, dtype=np.int64)
        assert lu_factor(A, LU, piv)
        X = np.zeros((n, m))
        lu_solve_many(LU, piv, B, X)
        assert np.allclose(X, np.linalg.solve(A, B), rtol=1e-11, atol=1e-12)
        lu_solve_many(LU, piv, B, B)  # in place
        assert np.array_equal(B, X)


# ---------------------------------------------------------------------------
# expm
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("n", [5, 20, 30])
@pytest.mark.parametrize("norm", [0.01, 0.1, 1.0, 10.0, 20.0, 50.0, 100.0])
def test_expm_matches_scipy_on_random_matrices(n, norm):
    """Relative 1e-13, and the number of squarings of Higham's rule.

    The norms cover s = 0 (no squaring), odd and even s (the result ends in
    either buffer of the squaring loop).
    """
    rng = np.random.default_rng(int(norm * 100) + n)
    A = rng.standard_normal((n, n))
    A *= norm / np.linalg.norm(A, 1)
    out = np.zeros((n, n))
    s = expm(A, out, ExpmWorkspace.allocate(n))
    assert s == max(0, math.ceil(math.log2(norm / THETA_13)))
    assert rel(out, scipy.linalg.expm(A)) < 1e-13


@pytest.mark.parametrize("period", [1e-4, 1e-3])
def test_expm_matches_scipy_on_the_robot(robot, period):
    """A T of the undamped robot: ||A T||_1 = 1.4e3 at 1 ms (Me^-1 Ke), 9 squarings.

    The eigenvalues are only up to 246 rad/s; the norm is large because A is
    far from normal. Measured difference from scipy: 6.5e-14 at 1 ms.
    """
    A, _ = robot_continuous(robot)
    out = np.zeros((NX, NX))
    s = expm(A * period, out, ExpmWorkspace.allocate(NX))
    assert s == math.ceil(math.log2(np.linalg.norm(A * period, 1) / THETA_13))
    assert rel(out, scipy.linalg.expm(A * period)) < 2e-13


def test_expm_exact_cases():
    """e^0 = I exactly, a diagonal, a nilpotent block, and e^A e^-A = I."""
    work = ExpmWorkspace.allocate(3)
    out = np.zeros((3, 3))
    expm(np.zeros((3, 3)), out, work)
    assert np.array_equal(out, np.eye(3))
    d = np.array([-30.0, 0.5, 12.0])
    expm(np.diag(d), out, work)
    assert np.allclose(out, np.diag(np.exp(d)), rtol=1e-14, atol=0.0)
    N = np.array([[0.0, 7.0, 0.0], [0.0, 0.0, 7.0], [0.0, 0.0, 0.0]])
    expm(N, out, work)
    assert np.allclose(out, np.eye(3) + N + N @ N / 2, rtol=1e-14, atol=1e-14)
    rng = np.random.default_rng(3)
    A = 3.0 * rng.standard_normal((3, 3))
    inv = np.zeros((3, 3))
    expm(-A, inv, work)
    expm(A, out, work)
    scale = np.linalg.norm(out, 1) * np.linalg.norm(inv, 1)
    assert np.linalg.norm(out @ inv - np.eye(3), 1) < 1e-14 * scale


# ---------------------------------------------------------------------------
# discretize (Eq. 4.45)
# ---------------------------------------------------------------------------


def _augmented_reference(A, B, T):
    nx, nu = B.shape
    Z = np.zeros((nx + nu, nx + nu))
    Z[:nx, :nx], Z[:nx, nx:] = A * T, B * T
    E = scipy.linalg.expm(Z)
    return E[:nx, :nx], E[:nx, nx:]


def _discretize(A, B, T):
    nx, nu = B.shape
    Ad, Bd = np.zeros((nx, nx)), np.zeros((nx, nu))
    discretize(A, B, T, Ad, Bd, DiscretizeWorkspace.allocate(nx, nu))
    return Ad, Bd


def test_discretize_robot_matches_scipy_and_eq_4_45b(robot):
    """Against scipy's expm of the augmented matrix and Bd = (e^{A T} - I) A^-1 B (4.45b).

    Undamped, A is invertible (Ke is positive definite). Measured: 6.4e-14 (Ad),
    4.4e-14 (Bd) from scipy, 4.3e-14 from the A^-1 formula.
    """
    A, B = robot_continuous(robot)
    Ad, Bd = _discretize(A, B, T)
    Ad_ref, Bd_ref = _augmented_reference(A, B, T)
    assert rel(Ad, Ad_ref) < 2e-13
    assert rel(Bd, Bd_ref) < 2e-13
    Bd_formula = (scipy.linalg.expm(A * T) - np.eye(NX)) @ np.linalg.solve(A, B)
    assert rel(Bd, Bd_formula) < 2e-13


def test_balance_is_an_exact_diagonal_similarity():
    """D^-1 A D in powers of 2 (so exact), same eigenvalues, a far smaller norm."""
    rng = np.random.default_rng(7)
    n = 8
    s = 2.0 ** rng.integers(-12, 12, n)
    A0 = rng.standard_normal((n, n))
    A = A0 * s[:, None] / s[None, :]  # badly scaled on purpose
    Ab, d = A.copy(), np.zeros(n)
    sweeps = balance(Ab, d)
    assert 1 <= sweeps < 32
    assert np.all(np.log2(d) == np.round(np.log2(d)))
    assert np.array_equal(Ab, A / d[:, None] * d[None, :])  # exact: powers of 2
    assert np.linalg.norm(Ab, 1) < 1e-3 * np.linalg.norm(A, 1)
    ev, evb = np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.linalg.eigvals(Ab))
    assert np.allclose(ev, evb, rtol=1e-9, atol=1e-9 * abs(ev).max())


def test_balance_leaves_zero_rows_alone():
    """A row that is zero off the diagonal (the augmented matrix's input rows) keeps d = 1."""
    A = np.array([[1.0, 1e6, 3.0], [1e-6, 2.0, 0.5], [0.0, 0.0, 0.0]])
    d = np.zeros(3)
    balance(A, d)
    assert d[2] == 1.0 and d[0] != 1.0


def test_discretize_badly_scaled_matches_mpmath(robot):
    """The robot's elastic A at N = 5 is badly scaled (||A T||_1 >> rho(A T)): balanced,
    the exponential needs no squarings and still agrees with a 40-digit reference."""
    mpmath = pytest.importorskip("mpmath")
    A, B = robot_continuous(robot)
    assert np.linalg.norm(A * T, 1) > 50 * spectral_radius(A * T)
    Z = np.zeros((NX + NU, NX + NU))
    Z[:NX, :NX], Z[:NX, NX:] = A * T, B * T
    Ad, Bd = np.zeros((NX, NX)), np.zeros((NX, NU))
    work = DiscretizeWorkspace.allocate(NX, NU)
    squarings = discretize(A, B, T, Ad, Bd, work)
    assert squarings < int(np.ceil(np.log2(np.linalg.norm(Z, 1) / THETA_13)))
    with mpmath.workdps(40):
        E = np.array(mpmath.expm(mpmath.matrix(Z.tolist())).tolist(), dtype=float)
    assert rel(Ad, E[:NX, :NX]) < 1e-14
    assert rel(Bd, E[:NX, NX:]) < 1e-14


@pytest.mark.parametrize("seed", range(4))
def test_discretize_random_matches_eq_4_45b(seed):
    rng = np.random.default_rng(seed)
    nx, nu = 6, 2
    A = rng.standard_normal((nx, nx)) - 2.0 * np.eye(nx)
    B = rng.standard_normal((nx, nu))
    Ad, Bd = _discretize(A, B, 0.3)
    Ad_ref, Bd_ref = _augmented_reference(A, B, 0.3)
    assert rel(Ad, Ad_ref) < 1e-13
    assert rel(Bd, Bd_ref) < 1e-13
    Bd_formula = (scipy.linalg.expm(A * 0.3) - np.eye(nx)) @ np.linalg.solve(A, B)
    assert rel(Bd, Bd_formula) < 1e-12


def test_discretize_singular_A():
    """A double integrator (A singular, no A^-1): Bd = [T^2/2; T] exactly."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Ad, Bd = _discretize(A, B, 0.1)
    assert np.allclose(Ad, [[1.0, 0.1], [0.0, 1.0]], rtol=1e-15, atol=1e-16)
    assert np.allclose(Bd, [[0.005], [0.1]], rtol=1e-14, atol=0.0)


# ---------------------------------------------------------------------------
# DARE (Eq. 4.47) and gain (Eq. 4.48)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("nx, nu", [(2, 1), (4, 2), (8, 3), (20, 10), (20, 2)])
@pytest.mark.parametrize("seed", range(5))
def test_sda_matches_scipy_on_random_problems(nx, nu, seed):
    """Pure SDA (no refinement) to 1e-9 of scipy, within the doubling budget.

    Measured: at most 2.4e-12 from scipy over 100 such problems, and never more
    doublings than ``doubling_budget(rho)`` (6 to 8 here).
    """
    A, B, Q, R = random_dare(np.random.default_rng(seed), nx, nu)
    X, K, info = dare(A, B, Q, R, refine=0)
    X_ref = scipy.linalg.solve_discrete_are(A, B, Q, R)
    assert rel(X, X_ref) < 1e-9
    assert rel(K, scipy_gain(A, B, R, X_ref)) < 1e-9
    assert np.array_equal(X, X.T)
    assert info["residual"] < 1e-12
    rho = spectral_radius(A - B @ K)
    assert rho < 1.0
    assert info["iterations"] <= doubling_budget(rho)


def test_gain_and_residual_match_their_formulas():
    A, B, Q, R = random_dare(np.random.default_rng(7), 6, 2)
    X = scipy.linalg.solve_discrete_are(A, B, Q, R)
    work = RiccatiWorkspace.allocate(6, 2)
    K = np.zeros((2, 6))
    assert dare_gain(A, B, R, X, K, work)
    assert np.allclose(K, scipy_gain(A, B, R, X), rtol=1e-12, atol=1e-14)
    assert dare_residual(A, B, Q, R, X, work) < 1e-13
    Y = 1.001 * X  # residual of Y = 1.001 X, written out
    r = Y - (A.T @ Y @ A - A.T @ Y @ B @ scipy_gain(A, B, R, Y) + Q)
    expected = np.linalg.norm(r, 1) / np.linalg.norm(Y, 1)
    assert dare_residual(A, B, Q, R, Y, work) == pytest.approx(expected, rel=1e-8)
    assert expected > 1e-4


def test_dare_robot_matches_scipy(robot_problem):
    """The robot at T = 1 ms, undamped: SDA, SDA + one Newton step, scipy.

    scipy 1.17's solve_discrete_are succeeds here with its default balancing
    (1.4 ms single-threaded), but fails with ``balanced=False``: "Reordering of
    (A, B) failed because the transformed matrix pair (A, B) would be too far
    from generalized Schur form; the problem is very ill-conditioned". The
    comparison with scipy is skipped if it fails (other versions, other
    configurations); the residual and the closed-loop stability are checked
    either way.

    Measured against the 40-digit reference of the next test: SDA 7e-7 (X),
    3e-6 (K); scipy 1.2e-8 (X), 4.5e-8 (K); SDA + one Newton step 4e-12 (X),
    2e-11 (K). SDA's residual is 8e-10, the refined one's 1.5e-13. The
    problem itself is not that sensitive: a relative change of 1e-16 in Ad
    and Bd moves the exact X by 1e-12 and K by 3e-11.
    """
    Ad, Bd, Q, R = robot_problem
    X_sda, K_sda, info_sda = dare(Ad, Bd, Q, R, refine=0)
    X, K, info = dare(Ad, Bd, Q, R)
    assert info_sda["residual"] < 1e-8
    assert info["residual"] < 1e-12
    for gain in (K_sda, K):
        assert spectral_radius(Ad - Bd @ gain) < 1.0
    try:
        X_ref = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)
    except (ValueError, np.linalg.LinAlgError) as exc:
        pytest.skip(f"scipy.linalg.solve_discrete_are failed on the robot problem: {exc}")
    assert rel(X_sda, X_ref) < 2e-6
    assert rel(X, X_ref) < 1e-7
    assert rel(K, scipy_gain(Ad, Bd, R, X_ref)) < 2e-7


@pytest.mark.slow
def test_dare_robot_against_extended_precision(robot_problem):
    """Two Newton-Hewer steps in 40-digit arithmetic (mpmath) as the exact solution.

    The reference starts from the refined double solution; each step solves
    the Stein equation by 24 doublings (rho^(2^25) << 1e-40). Measured: the
    refined solution is within 4e-12 (X) and 2e-11 (K), pure SDA within
    7e-7 and 3e-6.
    """
    mp = pytest.importorskip("mpmath")
    Ad, Bd, Q, R = robot_problem
    X_sda, K_sda, _ = dare(Ad, Bd, Q, R, refine=0)
    X, K, _ = dare(Ad, Bd, Q, R)
    with mp.workdps(40):
        mAd, mBd, mQ, mR = (mp.matrix(a.tolist()) for a in (Ad, Bd, Q, R))
        mX = mp.matrix(X.tolist())
        for _ in range(2):
            mK = mp.inverse(mR + mBd.T * mX * mBd) * (mBd.T * mX * mAd)
            Ac = mAd - mBd * mK
            S = mQ + mK.T * mR * mK
            for _ in range(24):
                S = S + Ac.T * S * Ac
                Ac = Ac * Ac
            mX = S
        X_exact = np.array(mX.tolist(), dtype=float)
    K_exact = scipy_gain(Ad, Bd, R, X_exact)
    assert rel(X, X_exact) < 1e-10
    assert rel(K, K_exact) < 1e-10
    assert rel(X_sda, X_exact) < 2e-6
    assert rel(K_sda, K_exact) < 1e-5


@pytest.mark.parametrize("damping", [0.0, 1e-3])
def test_sda_iteration_budget_on_the_robot(robot, damping):
    """SDA doublings within ``doubling_budget(rho)``: measured 17 (undamped).

    rho(Ad - Bd Kd) = 0.99977 at 1 ms (the slowest mode, 0.46 rad/s, barely
    damped by the LQR) gives ceil(log2(ln eps / ln rho)) = 18. Also no more
    than 18 outright, so a change of the problem that slows the SDA shows.
    """
    Ad, Bd = robot_discrete(robot, damping=damping)
    X = np.zeros((NX, NX))
    work = RiccatiWorkspace.allocate(NX, NU)
    converged, iterations, change = sda(
        Ad, Bd, Q_ROBOT, R_ROBOT, X, work, riccati.SDA_TOL, riccati.SDA_MAX_ITER
    )
    assert converged and change <= riccati.SDA_TOL
    assert np.array_equal(X, X.T) and np.array_equal(work.Gk, work.Gk.T)  # symmetrised
    K = np.zeros((NU, NX))
    dare_gain(Ad, Bd, R_ROBOT, X, K, work)
    rho = spectral_radius(Ad - Bd @ K)
    assert 0.999 < rho < 1.0
    assert iterations <= doubling_budget(rho)
    assert iterations <= 18


# ---------------------------------------------------------------------------
# Stein doubling and the Newton-Hewer step
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("rho", [0.3, 0.9, 0.999])
def test_stein_doubling_matches_scipy(rho):
    """X = Ac' X Ac + S0 against scipy's discrete Lyapunov solver, within the budget."""
    rng = np.random.default_rng(11)
    n = 8
    Ac = rng.standard_normal((n, n))
    Ac *= rho / spectral_radius(Ac)
    C = rng.standard_normal((n, n))
    S0 = C.T @ C + np.eye(n)
    S = S0.copy()
    converged, iterations, _ = stein_doubling(
        Ac, S, RiccatiWorkspace.allocate(n, 1), riccati.STEIN_TOL, riccati.STEIN_MAX_ITER
    )
    assert converged
    assert iterations <= doubling_budget(rho)
    X_ref = scipy.linalg.solve_discrete_lyapunov(Ac.T, S0)
    assert rel(S, X_ref) < 1e-10 if rho > 0.99 else rel(S, X_ref) < 1e-12
    assert np.array_equal(S, S.T)


def test_stein_doubling_reports_an_unstable_matrix():
    Ac = np.diag([1.5, 0.5])
    S = np.eye(2)
    converged, iterations, change = stein_doubling(
        Ac, S, RiccatiWorkspace.allocate(2, 1), 1e-12, 40
    )
    assert not converged
    assert iterations < 40 or not math.isfinite(change)


def _quadratic_ratios(Ad, Bd, Q, R, X_star, epsilons, seed):
    """e1 / e0^2 for one Newton step from X* perturbed by each eps along one direction."""
    nx, nu = Bd.shape
    work = RiccatiWorkspace.allocate(nx, nu)
    ratios = []
    for eps in epsilons:
        X0 = symmetric_perturbation(X_star, eps, np.random.default_rng(seed))
        X1 = np.zeros_like(X0)
        converged, iterations, _ = newton_step(
            Ad, Bd, Q, R, X0, X1, work, riccati.STEIN_TOL, riccati.STEIN_MAX_ITER
        )
        assert converged
        e0, e1 = rel(X0, X_star), rel(X1, X_star)
        assert e1 < e0
        ratios.append(e1 / e0**2)
    return np.array(ratios)


def test_newton_step_converges_quadratically_on_random_problems():
    """One step maps an error e0 to c e0^2: c constant over three decades of e0.

    Measured c = 0.279 on this problem, constant to 0.5 % (e0 = 4e-3 .. 4e-6).
    """
    A, B, Q, R = random_dare(np.random.default_rng(1), 8, 3, radius=1.1)
    X_star = scipy.linalg.solve_discrete_are(A, B, Q, R)
    ratios = _quadratic_ratios(A, B, Q, R, X_star, [1e-2, 1e-3, 1e-4, 1e-5], seed=2)
    assert ratios.max() / ratios.min() < 1.2
    assert ratios.max() < 10.0


def test_newton_step_converges_quadratically_on_the_robot(robot_problem):
    """The same on the robot: measured c = 148 to 150 over e0 = 4e-3 .. 4e-6.

    The reference is SDA + two Newton steps (within 1e-12 of the exact
    solution, see the extended-precision test); the smallest e0 keeps
    c e0^2 = 3e-9 well above that. With c = 150, one step contracts only
    from errors below about 1/c = 0.7 %.
    """
    Ad, Bd, Q, R = robot_problem
    X_star, _, _ = dare(Ad, Bd, Q, R, refine=2)
    ratios = _quadratic_ratios(Ad, Bd, Q, R, X_star, [1e-2, 1e-3, 1e-4, 1e-5], seed=4)
    assert ratios.max() / ratios.min() < 1.2
    assert ratios.max() < 1e3


def test_newton_warm_start_on_a_slowly_varying_robot(robot):
    """One Newton step per sample from the previous sample's X tracks the gain to 1e-6.

    Twenty 1 ms samples with the joint angles moving at 0.2 rad/s (th1 and th3
    up, th2 down: Me depends on the relative angles only), which changes X by
    1.5e-5 relative per sample. Sample 0 is solved by SDA + refinement; every
    later sample takes exactly one Newton-Hewer step from the previous
    sample's result. Its gain is compared with the fully converged solution of
    that sample (SDA + two Newton steps, ~1e-11 accurate): within 1e-6
    (measured 1.6e-7 to 1.9e-7; at 0.1 rad/s 4e-8, at 0.5 rad/s 1.0e-6 to
    1.6e-6, as c dX^2 predicts). The unrefined SDA gain, itself only 4e-7 to
    8e-6 accurate over these samples, cannot serve as that yardstick; it is
    checked to 2e-5. The Stein doublings per step (17) stay within the budget
    of rho(Ac) (18).
    """
    rate = np.array([0.2, -0.2, 0.2])
    Ad, Bd = robot_discrete(robot)
    X, _, _ = dare(Ad, Bd, Q_ROBOT, R_ROBOT)
    work = RiccatiWorkspace.allocate(NX, NU)
    X_next = np.zeros((NX, NX))
    K = np.zeros((NU, NX))
    for k in range(1, 21):
        Ad, Bd = robot_discrete(robot, np.array(ANGLES) + rate * k * T)
        converged, iterations, _ = newton_step(
            Ad, Bd, Q_ROBOT, R_ROBOT, X, X_next, work, riccati.STEIN_TOL, riccati.STEIN_MAX_ITER
        )
        assert converged
        assert iterations <= doubling_budget(spectral_radius(work.Ac))
        X[...] = X_next
        assert dare_gain(Ad, Bd, R_ROBOT, X, K, work)
        _, K_ref, _ = dare(Ad, Bd, Q_ROBOT, R_ROBOT, refine=2)
        _, K_sda, _ = dare(Ad, Bd, Q_ROBOT, R_ROBOT, refine=0)
        assert rel(K, K_ref) < 1e-6
        assert rel(K, K_sda) < 2e-5


def test_dare_newton_from_the_previous_sample(robot, robot_problem):
    """``dare(method="newton")`` from the previous sample's X: three steps to NEWTON_TOL.

    One sample's change of the relative angles (2e-4 rad) moves X by 1.5e-5;
    the steps then change X by about that, then c (1.5e-5)^2 = 3e-8, then
    roundoff (1e-12 < NEWTON_TOL), 17 Stein doublings each.
    """
    X_prev, _, _ = dare(*robot_problem)
    Ad, Bd = robot_discrete(robot, np.array(ANGLES) + np.array([2e-4, -2e-4, 2e-4]))
    X, K, info = dare(Ad, Bd, Q_ROBOT, R_ROBOT, method="newton", X0=X_prev)
    assert info["iterations"] <= 3
    assert info["stein_iterations"] <= 3 * 18
    assert info["change"] <= riccati.NEWTON_TOL
    assert info["residual"] < 1e-12
    X_ref, K_ref, _ = dare(Ad, Bd, Q_ROBOT, R_ROBOT, refine=2)
    assert rel(X, X_ref) < 1e-10
    assert rel(K, K_ref) < 1e-9


# ---------------------------------------------------------------------------
# the convenience: failures and bad input
# ---------------------------------------------------------------------------


def test_dare_raises_when_not_stabilisable():
    """An unstable mode no input reaches: no stabilising solution, SolverError."""
    Ad = np.diag([2.0, 0.5])
    Bd = np.array([[0.0], [1.0]])
    with pytest.raises(SolverError, match=r"method='sda'.*iterations.*last relative change"):
        dare(Ad, Bd, np.eye(2), np.eye(1))


def test_dare_raises_at_the_iteration_cap(robot_problem):
    with pytest.raises(
        SolverError,
        match=r"dare\(method='sda'\) did not converge after 3 "
        r"iterations: last relative change \d",
    ):
        dare(*robot_problem, max_iter=3)
    Ad, Bd, Q, R = robot_problem
    X0 = symmetric_perturbation(dare(Ad, Bd, Q, R)[0], 1e-3, np.random.default_rng(0))
    with pytest.raises(SolverError, match=r"method='newton'.* 1 iterations"):
        dare(Ad, Bd, Q, R, method="newton", X0=X0, max_iter=1)


def test_dare_checks_its_input():
    A, B, Q, R = random_dare(np.random.default_rng(0), 3, 2)
    with pytest.raises(ValueError, match="method = 'schur'"):
        dare(A, B, Q, R, method="schur")
    with pytest.raises(ValueError, match="X0"):
        dare(A, B, Q, R, method="newton")
    with pytest.raises(DimensionError, match=r"Q: expected shape \(3, 3\), got \(2, 2\)"):
        dare(A, B, Q[:2, :2], R)
    with pytest.raises(DimensionError, match=r"R: expected shape \(2, 2\)"):
        dare(A, B, Q, np.eye(3))
    with pytest.raises(DimensionError, match="Bd"):
        dare(A, B[:2], Q, R)
    Q_bad = Q.copy()
    Q_bad[0, 1] += 1.0
    with pytest.raises(ParameterError, match="Q: expected a symmetric matrix"):
        dare(A, B, Q_bad, R)
    with pytest.raises(ValueError, match="refine"):
        dare(A, B, Q, R, refine=-1)


# ---------------------------------------------------------------------------
# allocation-free
# ---------------------------------------------------------------------------

ALLOCATIONS = textwrap.dedent("""
    import numpy as np
    from numba import njit
    from numba.core.runtime import rtsys
    from spacerobot.control import riccati as rc
    from spacerobot.control import zoh

    nx, nu = 6, 2
    rng = np.random.default_rng(0)
    A = rng.standard_normal((nx, nx)) - 2.0 * np.eye(nx)
    B = rng.standard_normal((nx, nu))
    Q, R = np.eye(nx), np.eye(nu)
    Ad, Bd = np.zeros((nx, nx)), np.zeros((nx, nu))
    X, Xn, K = np.zeros((nx, nx)), np.zeros((nx, nx)), np.zeros((nu, nx))
    E = np.zeros((nx, nx))
    ew = zoh.ExpmWorkspace.allocate(nx)
    dw = zoh.DiscretizeWorkspace.allocate(nx, nu)
    rw = rc.RiccatiWorkspace.allocate(nx, nu)

    @njit
    def run(m, A, B, Q, R, Ad, Bd, X, Xn, K, E, ew, dw, rw):
        total = 0.0
        for _ in range(m):
            zoh.expm(A, E, ew)
            zoh.discretize(A, B, 0.1, Ad, Bd, dw)
            rc.sda(Ad, Bd, Q, R, X, rw, 1e-12, 40)
            rc.dare_gain(Ad, Bd, R, X, K, rw)
            total += rc.dare_residual(Ad, Bd, Q, R, X, rw)
            rc.newton_step(Ad, Bd, Q, R, X, Xn, rw, 1e-12, 40)
            rc.stein_doubling(rw.Ac, Xn, rw, 1e-12, 40)
            rc.newton_dare(Ad, Bd, Q, R, X, rw, 1e-10, 5, 1e-12, 40)
        return total

    args = (A, B, Q, R, Ad, Bd, X, Xn, K, E, ew, dw, rw)
    run(1, *args)
    counts = []
    for m in (1, 50):
        before = rtsys.get_allocation_stats().alloc
        run(m, *args)
        counts.append(rtsys.get_allocation_stats().alloc - before)
    print(counts[0], counts[1])
""")


def test_compiled_functions_allocate_nothing(tmp_path):
    """Numba's allocation counter (NUMBA_NRT_STATS) over 1 and 50 calls is the same.

    Only the call from Python (unboxing) allocates; 50 passes through every
    compiled function of the module add nothing. Run in a subprocess because
    the counter must be switched on before Numba starts.
    """
    script = tmp_path / "allocations.py"
    script.write_text(ALLOCATIONS)
    env = {**os.environ, "NUMBA_NRT_STATS": "1"}
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600
    )
    assert done.returncode == 0, done.stderr
    once, fifty = (int(v) for v in done.stdout.split())
    assert fifty == once
