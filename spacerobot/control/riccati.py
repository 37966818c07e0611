"""Discrete LQR of the vibration controller: DARE and gain, compiled (Eqs. 4.47, 4.48).

At every sample T the vibration controller (Sec. 4.2.2) solves the
discrete-time algebraic Riccati equation (Eq. 4.47) of the held elastic
system (``spacerobot.control.zoh``)::

    X = Ad' X Ad - Ad' X Bd (R + Bd' X Bd)^-1 Bd' X Ad + Q

and applies ``u = -Kd x`` with the gain of Eq. (4.48)::

    Kd = (R + Bd' X Bd)^-1 Bd' X Ad

(the dissertation calls the Riccati solution K(k); here it is X, and K is the
gain). The compiled functions work on the buffers of a
:class:`RiccatiWorkspace` the caller owns and allocate nothing, so they can
run inside the 1 ms loop:

``sda``
    X of Eq. (4.47) by the structure-preserving doubling algorithm (Chu, Fan,
    Lin and Wang 2004).
``dare_gain``, ``dare_residual``
    Kd of Eq. (4.48) and the relative residual of Eq. (4.47).
``stein_doubling``, ``newton_step``, ``newton_dare``
    Newton-Hewer (Kleinman) refinement of a nearby X, e.g. the previous
    sample's, with the Stein equation solved by Smith's doubling.

:func:`dare` is the checked convenience for people and tests: it allocates its
own workspace and raises :class:`~spacerobot.errors.SolverError` when the
iteration does not converge.

Norms are 1-norms (maximum absolute column sum) throughout; for the
symmetric iterates they equal the infinity norm.

References
----------
E. K.-W. Chu, H.-Y. Fan, W.-W. Lin and C.-S. Wang, "Structure-preserving
algorithms for periodic discrete-time algebraic Riccati equations", Int. J.
Control 77(8), 767-788, 2004.

G. A. Hewer, "An iterative technique for the computation of the steady state
gains for the discrete optimal regulator", IEEE Trans. Autom. Control 16(4),
382-384, 1971.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from spacerobot.cache import njit
from spacerobot.errors import ParameterError, SolverError, check_matrix
from spacerobot.model.linalg import (
    COUNTS,
    NO,
    add_into,
    copy_into,
    lu_factor,
    lu_solve_many,
    norm1,
    symmetrize,
)

__all__ = [
    "RiccatiWorkspace",
    "sda",
    "dare_gain",
    "dare_residual",
    "stein_doubling",
    "newton_step",
    "newton_dare",
    "dare",
    "SDA_TOL",
    "SDA_MAX_ITER",
    "STEIN_TOL",
    "STEIN_MAX_ITER",
    "NEWTON_TOL",
    "NEWTON_MAX_STEPS",
]

#: Default relative change ||H_{k+1} - H_k||_1 / ||H_{k+1}||_1 at which SDA stops. The
#: iteration converges quadratically, so the iterate returned is far more accurate than this.
SDA_TOL = 1e-12
#: Default cap on SDA doublings. Each doubling squares the error factor rho(Ad - Bd Kd): 40
#: doublings reach unit roundoff for any spectral radius below 1 - 1e-10.
SDA_MAX_ITER = 40
#: Default relative change at which Smith's doubling for the Stein equation stops.
STEIN_TOL = 1e-12
#: Default cap on Smith doublings (the same argument as SDA_MAX_ITER).
STEIN_MAX_ITER = 40
#: Default relative change between Newton iterates at which ``newton_dare`` stops.
NEWTON_TOL = 1e-10
#: Default cap on Newton steps in ``newton_dare``.
NEWTON_MAX_STEPS = 20


# ---------------------------------------------------------------------------
# workspaces
# ---------------------------------------------------------------------------


class RiccatiWorkspace(NamedTuple):
    """Buffers of the DARE solvers, the gain and the residual for nx states, nu inputs.

    Build it with ``RiccatiWorkspace.allocate(nx, nu)``. Which function uses
    which buffer is listed below; a function may overwrite every buffer it uses,
    so do not keep results in the workspace across calls.

    Attributes
    ----------
    Ak, Gk : (nx, nx)
        SDA iterates A_k and G_k; Smith's iterate Ac^(2^k) uses Ak too.
    Wk : (nx, nx)
        I + G_k H_k (SDA).
    LU : (nx, nx)
        Its LU factors; piv (nx,) int64 its pivots.
    Y1, Y2 : (nx, nx)
        (I + G_k H_k)^-1 A_k and (I + G_k H_k)^-1 G_k (SDA).
    T1, T2 : (nx, nx)
        Scratch products (every function).
    Ac : (nx, nx)
        Closed loop Ad - Bd K (Newton step).
    Xn : (nx, nx)
        Next Newton iterate (``newton_dare``).
    K : (nu, nx)
        Gain of the current X (Newton step, residual).
    F : (nu, nx)
        Bd' X Ad (gain).
    RBt : (nu, nx)
        R^-1 Bd' (SDA) or R K (Newton step).
    XB : (nx, nu)
        X Bd (gain).
    S : (nu, nu)
        R + Bd' X Bd (gain) or R (SDA).
    LUu : (nu, nu)
        LU factors of S; pivu (nu,) int64 its pivots.
    """

    Ak: np.ndarray
    Gk: np.ndarray
    Wk: np.ndarray
    LU: np.ndarray
    Y1: np.ndarray
    Y2: np.ndarray
    T1: np.ndarray
    T2: np.ndarray
    Ac: np.ndarray
    Xn: np.ndarray
    K: np.ndarray
    F: np.ndarray
    RBt: np.ndarray
    XB: np.ndarray
    S: np.ndarray
    LUu: np.ndarray
    piv: np.ndarray
    pivu: np.ndarray

    @classmethod
    def allocate(cls, nx, nu):
        """Zeroed buffers for nx states and nu inputs."""
        square = [np.zeros((nx, nx)) for _ in range(10)]
        wide = [np.zeros((nu, nx)) for _ in range(3)]
        return cls(
            *square,
            *wide,
            np.zeros((nx, nu)),
            np.zeros((nu, nu)),
            np.zeros((nu, nu)),
            np.zeros(nx, dtype=np.int64),
            np.zeros(nu, dtype=np.int64),
        )


# ---------------------------------------------------------------------------
# DARE (Eq. 4.47), gain (Eq. 4.48), residual
# ---------------------------------------------------------------------------


@njit(cache=True)
def _distance(A, B):
    """sum |A - B| over the entries."""
    s = 0.0
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            s += abs(A[i, j] - B[i, j])
    return s


@njit(cache=True)
def prefers_older(have_older, Ad, Ad_of_X, Ad_of_X_older):
    """True if the warm start for the DARE of Ad is the solution before the last (X_older)
    rather than the last (X): it exists (`have_older` == 1) and solved the DARE whose Ad is
    nearer (sum of |differences|). Once a sliding-mode law chatters, the problem alternates
    between two branches from sample to sample, and the one before's solution is the
    nearer (the closed loops' ``solve_riccati``)."""
    return have_older == 1 and _distance(Ad, Ad_of_X_older) < _distance(Ad, Ad_of_X)


@njit(cache=True)
def swap_solutions(X, X_older, Ad_of_X, Ad_of_X_older, swap):
    """Swap X and X_older, and their Ad, through the scratch `swap` (all (nx, nx))."""
    copy_into(X, swap)
    copy_into(X_older, X)
    copy_into(swap, X_older)
    copy_into(Ad_of_X, swap)
    copy_into(Ad_of_X_older, Ad_of_X)
    copy_into(swap, Ad_of_X_older)


# inline="always": one call site in each library that uses it (the planar and the spatial
# gain updates), so it is inlined at Numba's level rather than compiled as a library of its
# own, which every caller's library would link and optimise again (docs/performance.md)
@njit(cache=True, inline="always")
def warm_dare(
    Ad, Bd, Q, R, X, X_older, Ad_of_X, Ad_of_X_older, swap, have_X, have_X_older,
    cold_start, iterations, work, warm_start, newton_tol, newton_steps, tol, max_iter,
    residual_tol,
):  # fmt: skip
    """The DARE of one sample of a closed loop into X, warm-started; False if it failed.

    Warm start (`warm_start` and a solution kept, ``have_X[0] == 1``): Newton-Hewer steps,
    each a Stein equation solved by doubling, until X changes by less than `newton_tol`
    (or the residual is below `residual_tol`), at most `newton_steps`, from the last
    sample's solution or the one before's, whichever solved the DARE whose Ad is nearer
    this one's (:func:`prefers_older`). Cold start (none kept, or the warm start failed):
    :func:`sda`, which alone is accurate to about 1e-6 on the robots' ill-conditioned
    systems, then one Newton step (about 1e-11). On return X_older holds the last sample's
    solution and Ad_of_X this Ad; `iterations[0]` counts the Stein doublings or SDA
    iterations, `cold_start[0]` is 1 after a cold start. ``have_X[0]`` is 1 after a
    success; after a failure the caller may still solve otherwise and set it.
    """
    warm = warm_start and have_X[0] == 1
    older = warm and prefers_older(have_X_older[0], Ad, Ad_of_X, Ad_of_X_older)
    # X_older <- the last sample's X; the warm start (the nearer of the two) in X
    swap_solutions(X, X_older, Ad_of_X, Ad_of_X_older, swap)
    have_X_older[0] = have_X[0]
    if not older:
        copy_into(X_older, X)
    copy_into(Ad, Ad_of_X)
    if warm:
        ok, _, stein, _ = newton_dare(
            Ad, Bd, Q, R, X, work, newton_tol, newton_steps, tol, max_iter, residual_tol
        )
        iterations[0] = stein
        if ok:
            return True
    ok, iters, _ = sda(Ad, Bd, Q, R, X, work, tol, max_iter)
    iterations[0] = iters
    have_X[0] = 0
    cold_start[0] = 1
    if ok:
        # every argument given, as in the other call: one compiled specialisation
        _, _, stein, change = newton_dare(Ad, Bd, Q, R, X, work, tol, COUNTS[1], tol, max_iter, 0.0)
        iterations[0] += stein
        ok = math.isfinite(change)
    if ok:
        have_X[0] = 1
    return ok


@njit(cache=True)
def gain_error(Ad, Bd, Q, R, X_ref, K, K_ref, work, tol, max_iter):
    """max |K - K_ref| / max |K_ref|: the gain K applied against K_ref of a fully converged
    solution X_ref (SDA, then two Newton steps); inf if SDA failed. The closed loops' gain
    contract (within 1e-6) is tested with it."""
    ok, _, _ = sda(Ad, Bd, Q, R, X_ref, work, tol, max_iter)
    newton_dare(Ad, Bd, Q, R, X_ref, work, 0.0, COUNTS[2], tol, max_iter, 0.0)
    dare_gain(Ad, Bd, R, X_ref, K_ref, work)
    big, diff = 0.0, 0.0
    for i in range(K.shape[0]):
        for j in range(K.shape[1]):
            big = max(big, abs(K_ref[i, j]))
            diff = max(diff, abs(K[i, j] - K_ref[i, j]))
    return diff / big if ok and big > 0.0 else np.inf


@njit(cache=True)
def dare_gain(Ad, Bd, R, X, K, work):
    """Gain Kd = (R + Bd' X Bd)^-1 Bd' X Ad of Eq. (4.48), u = -Kd x.

    Parameters
    ----------
    Ad : (nx, nx), Bd : (nx, nu), R : (nu, nu) float64
        Discrete system and input weight.
    X : (nx, nx) float64
        A (symmetric) solution or approximation of Eq. (4.47).
    K : (nu, nx) float64
        Output gain; must not be ``work.K`` unless the caller means it.
    work : RiccatiWorkspace
        Uses XB, S, LUu, pivu, T1, and leaves F = Bd' X Ad.

    Returns
    -------
    bool
        False if R + Bd' X Bd is singular (K undefined).
    """
    nu = R.shape[0]
    np.dot(X, Bd, work.XB)
    np.dot(Bd.T, work.XB, work.S)
    for i in range(nu):
        for j in range(nu):
            work.S[i, j] += R[i, j]
    np.dot(X, Ad, work.T1)
    np.dot(Bd.T, work.T1, work.F)
    # LU rather than Cholesky: one multiple-right-hand-side solver serves every use here
    if not lu_factor(work.S, work.LUu, work.pivu):
        return False
    lu_solve_many(work.LUu, work.pivu, work.F, K)
    return True


@njit(cache=True)
def dare_residual(Ad, Bd, Q, R, X, work):
    """Relative residual of the DARE, Eq. (4.47)::

        ||X - (Ad' X Ad - Ad' X Bd (R + Bd' X Bd)^-1 Bd' X Ad + Q)||_1 / ||X||_1

    Parameters
    ----------
    Ad, Bd, Q, R : float64 arrays
        The problem, shapes (nx, nx), (nx, nu), (nx, nx), (nu, nu).
    X : (nx, nx) float64
        Candidate solution.
    work : RiccatiWorkspace
        Uses K, F, XB, S, LUu, pivu, T1, T2.

    Returns
    -------
    float
        The relative residual (inf if R + Bd' X Bd is singular or X = 0).
    """
    n = X.shape[0]
    if not dare_gain(Ad, Bd, R, X, work.K, work):
        return np.inf
    # Ad' X Bd (R + Bd' X Bd)^-1 Bd' X Ad = F' K with F = Bd' X Ad
    np.dot(Ad.T, work.T1, work.T2)  # T1 = X Ad from dare_gain
    np.dot(work.F.T, work.K, work.T1)
    for i in range(n):
        for j in range(n):
            work.T2[i, j] = X[i, j] - (work.T2[i, j] - work.T1[i, j] + Q[i, j])
    size = norm1(X)
    return norm1(work.T2) / size if size > 0.0 else np.inf


@njit(cache=True)
def sda(Ad, Bd, Q, R, X, work, tol, max_iter):
    """Solve the DARE of Eq. (4.47) by the structure-preserving doubling algorithm.

    Chu, Fan, Lin and Wang (2004), with W_k = I + G_k H_k::

        A_{k+1} = A_k W_k^-1 A_k
        G_{k+1} = G_k + A_k W_k^-1 G_k A_k'
        H_{k+1} = H_k + A_k' H_k W_k^-1 A_k

    from A_0 = Ad, G_0 = Bd R^-1 Bd', H_0 = Q; H_k -> X quadratically, the
    error factor after k doublings being about rho(Ad - Bd Kd)^(2^(k+1)). The
    updates use W_k^-1 A_k and W_k^-1 G_k from one LU factorisation; G_k and
    H_k are symmetrised after every step.

    On the robot's problem at T = 1 ms the result is accurate only to about
    1e-6 (X) and 1e-5 (K): rounding errors of the early doublings, while
    ||A_k||_1 is still ~1e3, are never corrected. One :func:`newton_step`
    afterwards brings both to ~1e-11 (see :func:`dare`).

    Parameters
    ----------
    Ad : (nx, nx), Bd : (nx, nu), Q : (nx, nx), R : (nu, nu) float64
        (Ad, Bd) stabilisable, Q symmetric positive semidefinite with (Q, Ad)
        detectable, R symmetric positive definite.
    X : (nx, nx) float64
        Output, the stabilising solution (H_k on return).
    work : RiccatiWorkspace
        Uses Ak, Gk, Wk, LU, piv, Y1, Y2, T1, T2, RBt, S, LUu, pivu.
    tol : float
        Stop when ||H_{k+1} - H_k||_1 / ||H_{k+1}||_1 <= tol.
    max_iter : int
        Cap on doublings.

    Returns
    -------
    converged : bool
        False if the cap was reached, a solve was singular or the change is
        not finite.
    iterations : int
        Doublings performed.
    change : float
        The last relative change of H_k.
    """
    n = Ad.shape[0]
    nu = R.shape[0]
    Ak, Gk, Wk, Y1, Y2, T1, T2 = work.Ak, work.Gk, work.Wk, work.Y1, work.Y2, work.T1, work.T2

    # A_0 = Ad, H_0 = Q, G_0 = Bd R^-1 Bd'
    copy_into(Ad, Ak)
    copy_into(Q, X)
    copy_into(R, work.S)
    if not lu_factor(work.S, work.LUu, work.pivu):
        return False, 0, np.inf
    for i in range(nu):
        for j in range(n):
            work.RBt[i, j] = Bd[j, i]
    lu_solve_many(work.LUu, work.pivu, work.RBt, work.RBt)
    np.dot(Bd, work.RBt, Gk)
    symmetrize(Gk)

    change = np.inf
    for k in range(1, max_iter + 1):
        # W = I + G H, Y1 = W^-1 A, Y2 = W^-1 G
        np.dot(Gk, X, Wk)
        for i in range(n):
            Wk[i, i] += 1.0
        if not lu_factor(Wk, work.LU, work.piv):
            return False, k, change
        lu_solve_many(work.LU, work.piv, Ak, Y1)
        lu_solve_many(work.LU, work.piv, Gk, Y2)

        # H += A' H W^-1 A (with the old A)
        np.dot(X, Y1, T1)
        np.dot(Ak.T, T1, T2)
        change = add_into(X, T2)
        symmetrize(X)

        # G += A W^-1 G A'
        np.dot(Ak, Y2, T1)
        np.dot(T1, Ak.T, T2)
        add_into(Gk, T2)
        symmetrize(Gk)

        # A = A W^-1 A
        np.dot(Ak, Y1, T1)
        copy_into(T1, Ak)

        if not math.isfinite(change):
            return False, k, change
        if change <= tol:
            return True, k, change
    return False, max_iter, change


# ---------------------------------------------------------------------------
# Newton-Hewer refinement (warm start)
# ---------------------------------------------------------------------------


@njit(cache=True)
def stein_doubling(Ac, S, work, tol, max_iter):
    """Solve the Stein equation X = Ac' X Ac + S0 in place by Smith's doubling.

    With S_0 = S0 and Ac_0 = Ac::

        S_{k+1} = S_k + Ac_k' S_k Ac_k,    Ac_{k+1} = Ac_k^2

    so S_k = sum_{j < 2^k} (Ac')^j S0 Ac^j, converging for rho(Ac) < 1 with the
    error factor rho(Ac)^(2^(k+1)).

    Parameters
    ----------
    Ac : (nx, nx) float64
        Stable matrix; not modified (must not be ``work.Ak``).
    S : (nx, nx) float64
        On entry the symmetric S0; on return the solution.
    work : RiccatiWorkspace
        Uses Ak, T1, T2.
    tol : float
        Stop when ||S_{k+1} - S_k||_1 / ||S_{k+1}||_1 <= tol.
    max_iter : int
        Cap on doublings.

    Returns
    -------
    converged : bool
    iterations : int
        Doublings performed.
    change : float
        The last relative change.
    """
    Ak, T1, T2 = work.Ak, work.T1, work.T2
    copy_into(Ac, Ak)
    change = np.inf
    for k in range(1, max_iter + 1):
        np.dot(S, Ak, T1)
        np.dot(Ak.T, T1, T2)
        change = add_into(S, T2)
        symmetrize(S)
        np.dot(Ak, Ak, T1)
        copy_into(T1, Ak)
        if not math.isfinite(change):
            return False, k, change
        if change <= tol:
            return True, k, change
    return False, max_iter, change


@njit(cache=True)
def newton_step(Ad, Bd, Q, R, X, Xnext, work, tol, max_iter, gain_ready=False):
    """One Newton-Hewer (Kleinman) step for the DARE of Eq. (4.47).

    From an approximation X: K = (R + Bd' X Bd)^-1 Bd' X Ad (Eq. 4.48),
    Ac = Ad - Bd K, and Xnext solves the Stein equation::

        Xnext = Ac' Xnext Ac + Q + K' R K

    (by :func:`stein_doubling`). If K is stabilising, Xnext >= X* and the error
    is squared: ||Xnext - X*|| = O(||X - X*||^2).

    Parameters
    ----------
    Ad, Bd, Q, R : float64 arrays
        The problem, shapes (nx, nx), (nx, nu), (nx, nx), (nu, nu).
    X : (nx, nx) float64
        Current approximation, e.g. the previous sample's solution; not modified.
    Xnext : (nx, nx) float64
        Output; must not alias X.
    work : RiccatiWorkspace
        Uses K (the gain of X on return), Ac, RBt, F, XB, S, LUu, pivu, Ak,
        T1, T2.
    tol, max_iter : float, int
        Convergence test and cap of the Stein doubling.
    gain_ready : bool, optional
        work.K already holds the gain of X (e.g. from :func:`dare_residual`
        on this X): it is not computed again.

    Returns
    -------
    converged : bool
        False if the Stein doubling did not converge (K not stabilising) or
        R + Bd' X Bd is singular.
    iterations : int
        Stein doublings performed.
    change : float
        Their last relative change.
    """
    n = Ad.shape[0]
    K, Ac = work.K, work.Ac
    if not gain_ready and not dare_gain(Ad, Bd, R, X, K, work):
        return False, 0, np.inf
    # Ac = Ad - Bd K
    np.dot(Bd, K, Ac)
    for i in range(n):
        for j in range(n):
            Ac[i, j] = Ad[i, j] - Ac[i, j]
    # S0 = Q + K' R K, into Xnext
    np.dot(R, K, work.RBt)
    np.dot(K.T, work.RBt, work.T1)
    for i in range(n):
        for j in range(n):
            Xnext[i, j] = Q[i, j] + work.T1[i, j]
    symmetrize(Xnext)
    return stein_doubling(Ac, Xnext, work, tol, max_iter)


@njit(cache=True)
def newton_dare(Ad, Bd, Q, R, X, work, tol, max_steps, stein_tol, stein_max_iter, residual_tol=0.0):
    """Refine an approximate DARE solution X in place by Newton-Hewer steps (warm start).

    Repeats :func:`newton_step` until ||X_{j+1} - X_j||_1 / ||X_{j+1}||_1 <= tol
    or, with ``residual_tol > 0``, until the relative residual of X_{j+1}
    (:func:`dare_residual`) is at most residual_tol. The change test needs
    one step more than the accuracy asks for (its last step only confirms
    that X_j was already converged); the residual test stops at X_j itself,
    for about three matrix products a step instead of a Stein solve. From
    the previous sample's solution of a slowly varying problem one or two
    steps suffice.

    Parameters
    ----------
    Ad, Bd, Q, R : float64 arrays
        The problem, shapes (nx, nx), (nx, nu), (nx, nx), (nu, nu).
    X : (nx, nx) float64
        On entry the starting guess (its gain must be stabilising); on return
        the last Newton iterate.
    work : RiccatiWorkspace
        Uses Xn and everything :func:`newton_step` uses.
    tol : float
        Relative change between Newton iterates at which to stop.
    max_steps : int
        Cap on Newton steps.
    stein_tol, stein_max_iter : float, int
        Passed to :func:`stein_doubling`.
    residual_tol : float, optional
        Relative DARE residual at which to stop; 0 (the default) tests the
        change only.

    Returns
    -------
    converged : bool
    steps : int
        Newton steps performed.
    stein_iterations : int
        Stein doublings summed over the steps.
    change : float
        The last relative change between Newton iterates.
    """
    n = X.shape[0]
    Xn = work.Xn
    total = 0
    change = np.inf
    gain_ready = NO[0]  # work.K is the gain of X (left by a residual test); linalg.NO
    for step in range(1, max_steps + 1):
        ok, iterations, _ = newton_step(
            Ad, Bd, Q, R, X, Xn, work, stein_tol, stein_max_iter, gain_ready
        )
        total += iterations
        if not ok:
            return False, step, total, change
        # change = ||Xn - X|| / ||Xn||, then X = Xn
        for i in range(n):
            for j in range(n):
                work.T1[i, j] = Xn[i, j] - X[i, j]
        size = norm1(Xn)
        change = norm1(work.T1) / size if size > 0.0 else np.inf
        copy_into(Xn, X)
        if not math.isfinite(change):
            return False, step, total, change
        if change <= tol:
            return True, step, total, change
        if residual_tol > 0.0:
            residual = dare_residual(Ad, Bd, Q, R, X, work)
            if residual <= residual_tol:
                return True, step, total, change
            gain_ready = math.isfinite(residual)
    return False, max_steps, total, change


# ---------------------------------------------------------------------------
# convenience for people and tests
# ---------------------------------------------------------------------------

_METHODS = ("sda", "newton")


def dare(Ad, Bd, Q, R, method="sda", *, X0=None, tol=None, max_iter=None, refine=1, S=None):
    """Solve the DARE of Eq. (4.47) and return the gain of Eq. (4.48), checked.

    ``X, K, info = dare(Ad, Bd, Q, R, method="sda")``

    With a cross term ``S`` it solves
    ``X = Ad' X Ad - (Ad' X Bd + S)(R + Bd' X Bd)^-1 (Bd' X Ad + S') + Q``.

    Allocates its own :class:`RiccatiWorkspace`; compiled loops call
    :func:`sda` or :func:`newton_dare` on theirs instead.

    A cross term is removed before the compiled solvers run: with
    Ad <- Ad - Bd R^-1 S' and Q <- Q - S R^-1 S' the equation is the one of
    Eq. (4.47), with the same solution X; the gain returned is that of the
    original problem, K = (R + Bd' X Bd)^-1 (Bd' X Ad + S').

    Both methods need R invertible (SDA starts from G_0 = Bd R^-1 Bd'). For an
    R singular to working precision the DARE may still have a stabilising
    solution: ``dare`` then solves it by the generalised eigenvalues of the
    symplectic pencil, ``scipy.linalg.solve_discrete_are`` (QZ, with S), and
    says so in ``info["method"] = "qz"``. The compiled loop never takes this
    path (its R is the identity).

    SDA alone is accurate only to about 1e-6 (X) and 1e-5 (K) relative on the
    robot's problem at T = 1 ms (undamped modes, rho(Ad - Bd Kd) = 0.99977,
    Ad far from normal), although the problem would allow about 1e-12. By
    default one Newton-Hewer step follows it (``refine=1``), which is
    self-correcting and brings both to about 1e-11 for a fifth of the cost of
    the SDA.

    Parameters
    ----------
    Ad : (nx, nx) array_like
    Bd : (nx, nu) array_like
    Q : (nx, nx) array_like
        Symmetric state weight.
    R : (nu, nu) array_like
        Symmetric input weight.
    method : {"sda", "newton"}
        Structure-preserving doubling (:func:`sda`) or Newton-Hewer steps from
        `X0` (:func:`newton_dare`).
    X0 : (nx, nx) array_like, optional
        Starting guess, required for ``method="newton"``.
    tol : float, optional
        Relative change at which to stop; ``SDA_TOL`` or ``NEWTON_TOL``.
    max_iter : int, optional
        Cap on doublings (sda) or Newton steps (newton); ``SDA_MAX_ITER`` or
        ``NEWTON_MAX_STEPS``.
    refine : int, optional
        Newton-Hewer steps after the SDA (method "sda" only); 0 returns the
        SDA iterate itself.
    S : (nx, nu) array_like, optional
        Cross weight of the cost sum x' Q x + 2 x' S u + u' R u; None (the
        default) is S = 0.

    Returns
    -------
    X : (nx, nx) ndarray
        Stabilising solution.
    K : (nu, nx) ndarray
        Gain, u = -K x: (R + Bd' X Bd)^-1 (Bd' X Ad + S').
    info : dict
        ``method``, ``iterations`` (SDA doublings or Newton steps),
        ``change`` (their last relative change), ``refine`` (Newton steps
        after the SDA), ``stein_iterations`` (Stein doublings summed over
        every Newton step) and ``residual`` (:func:`dare_residual`; with a
        cross term, of the equivalent equation without it).

    Raises
    ------
    DimensionError, NonFiniteError
        If an input has the wrong shape or holds NaN or inf.
    ParameterError
        If Q or R is not symmetric: ||M - M'||_1 > 1e-12 ||M||_1 (a test
        relative to the norm, so that rounding errors in entries that should
        be zero pass).
    ValueError
        If `method` is unknown or ``method="newton"`` lacks `X0`.
    SolverError
        If the iteration does not converge (the message names the method, the
        iterations and the last relative change), or if the pencil method
        fails for a singular R.
    """
    if method not in _METHODS:
        raise ValueError(f"method = {method!r}: expected one of {_METHODS}")
    Ad = check_matrix(Ad, (None, None), "Ad")
    nx = Ad.shape[0]
    Ad = check_matrix(Ad, (nx, nx), "Ad")
    Bd = check_matrix(Bd, (nx, None), "Bd")
    nu = Bd.shape[1]
    Q = _symmetric(check_matrix(Q, (nx, nx), "Q"), "Q")
    R = _symmetric(check_matrix(R, (nu, nu), "R"), "R")
    if S is not None:
        S = check_matrix(S, (nx, nu), "S")
    refine = int(refine)
    if refine < 0:
        raise ValueError(f"refine = {refine}: expected a number of Newton steps >= 0")
    rcond = _reciprocal_condition(R)
    if not rcond > nu * _EPS:
        return _dare_pencil(Ad, Bd, Q, R, S, rcond)
    if S is not None:
        Ad_orig = Ad
        RiSt = np.linalg.solve(R, S.T)  # R^-1 S'
        Ad = np.ascontiguousarray(Ad - Bd @ RiSt)
        Q = Q - S @ RiSt
        Q = np.ascontiguousarray(0.5 * (Q + Q.T))

    work = RiccatiWorkspace.allocate(nx, nu)
    info = {"method": method, "refine": 0, "stein_iterations": 0}
    if method == "sda":
        tol = SDA_TOL if tol is None else float(tol)
        max_iter = SDA_MAX_ITER if max_iter is None else int(max_iter)
        X = np.zeros((nx, nx))
        ok, iterations, change = sda(Ad, Bd, Q, R, X, work, tol, max_iter)
    else:
        if X0 is None:
            raise ValueError('method = "newton": expected a starting guess X0')
        X = check_matrix(X0, (nx, nx), "X0").copy()
        tol = NEWTON_TOL if tol is None else float(tol)
        max_iter = NEWTON_MAX_STEPS if max_iter is None else int(max_iter)
        ok, iterations, stein, change = newton_dare(
            Ad, Bd, Q, R, X, work, tol, max_iter, STEIN_TOL, STEIN_MAX_ITER
        )
        info["stein_iterations"] = stein
    info.update(iterations=iterations, change=change)
    if not ok:
        raise SolverError(
            f"dare(method={method!r}) did not converge after {iterations} iterations: "
            f"last relative change {change:.3e} (tolerance {tol:.1e})"
        )
    if method == "sda":
        for step in range(1, refine + 1):
            ok, stein, _ = newton_step(Ad, Bd, Q, R, X, work.Xn, work, STEIN_TOL, STEIN_MAX_ITER)
            if not ok:
                raise SolverError(
                    f"dare(method={method!r}): Newton refinement step {step} failed after "
                    f"{stein} Stein doublings (is the SDA gain stabilising?)"
                )
            X[...] = work.Xn
            info["refine"] = step
            info["stein_iterations"] += stein
    K = np.zeros((nu, nx))
    if not dare_gain(Ad, Bd, R, X, K, work):
        raise SolverError(f"dare(method={method!r}): R + Bd' X Bd is singular")
    info["residual"] = dare_residual(Ad, Bd, Q, R, X, work)
    if S is not None:
        # the gain of the original problem, (R + Bd' X Bd)^-1 (Bd' X Ad + S')
        XB = X @ Bd
        K = np.linalg.solve(R + Bd.T @ XB, XB.T @ Ad_orig + S.T)
    return X, K, info


def _dare_pencil(Ad, Bd, Q, R, S, rcond):
    """X, K, info by scipy's QZ method on the symplectic pencil (R singular: no R^-1)."""
    import scipy.linalg

    nx, nu = Bd.shape
    try:
        X = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R, s=S)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise SolverError(
            f"dare: R is singular to working precision (reciprocal condition number "
            f"{rcond:.1e}) and the pencil (QZ) method failed: {exc}"
        ) from None
    X = 0.5 * (X + X.T)
    XB = X @ Bd
    cross = XB.T @ Ad if S is None else XB.T @ Ad + S.T
    K = np.linalg.solve(R + Bd.T @ XB, cross)
    work = RiccatiWorkspace.allocate(nx, nu)
    A0, Q0 = Ad, Q
    if S is not None:  # the residual of the equation without the cross term, as for SDA
        RiSt = np.linalg.lstsq(R, S.T, rcond=None)[0]
        A0, Q0 = np.ascontiguousarray(Ad - Bd @ RiSt), Q - S @ RiSt
    info = {
        "method": "qz",
        "refine": 0,
        "stein_iterations": 0,
        "iterations": 0,
        "change": 0.0,
        "reciprocal_condition_R": rcond,
        "residual": dare_residual(A0, Bd, np.ascontiguousarray(Q0), R, X, work),
    }
    return X, K, info


#: Machine epsilon of float64, 2^-52.
_EPS = 2.0**-52


def _symmetric(M, name):
    """M symmetrised, after checking ||M - M'||_1 <= 1e-12 ||M||_1 (ParameterError if not)."""
    if np.linalg.norm(M - M.T, 1) > 1e-12 * np.linalg.norm(M, 1):
        raise ParameterError(f"{name}: expected a symmetric matrix")
    return np.ascontiguousarray(0.5 * (M + M.T))


def _reciprocal_condition(R):
    """sigma_min(R) / sigma_max(R) (0 for R = 0)."""
    sigma = np.linalg.svd(R, compute_uv=False)
    return sigma[-1] / sigma[0] if sigma[0] > 0.0 else 0.0
