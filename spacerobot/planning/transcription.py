"""Direct transcription of the optimal-trajectory problem: an independent check of the planner.

The cost of Sec. 3.1 is discretised on a uniform grid and minimised subject to
the output constraints at the grid points, by eliminating them (least squares
on the arm angles) or keeping them (SLSQP). Its solution agrees with the
planner's within the discretisation error (tests/test_planning.py), and a
coarse one is the planner's default start (:meth:`Planner.guess`). Any chain
of n = L + 2 planning coordinates (the dissertation's n = 5) is transcribed:
the free angles of the least-squares form are th1 .. th_(L-1).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from spacerobot.errors import ParameterError, check_choice, check_count, check_matrix, check_vector
from spacerobot.planning.kinematics import (
    N_OUTPUTS,
    PlanningKinematics,
    check_weight,
    example_output,
    project_onto_output,
)

__all__ = ["Transcription", "transcribe"]


@dataclass
class Transcription:
    """Result of :func:`transcribe`: the discrete minimiser on a grid of K intervals.

    Attributes
    ----------
    t : (K+1,) grid [s]
    q : (K+1, n) configurations (q[0] = c)
    cost : float, ``sum_k (q_k+1 - q_k)^T W (q_k+1 - q_k) / h``
    constraint_error : float, ``max_k ||f(q_k) - y_d(t_k)||_inf``
    success : bool; message : str; nit : int (iterations of the optimiser)
    wall_time : float [s]
    """

    t: np.ndarray
    q: np.ndarray
    cost: float
    constraint_error: float
    success: bool
    message: str
    nit: int
    wall_time: float


def transcribe(
    c,
    desired=None,
    *,
    n_intervals=20,
    W=None,
    kinematics=None,
    project=True,
    method="least_squares",
    guess=None,
    tol=1e-14,
    maxiter=500,
) -> Transcription:
    """Minimise ``sum_k qd_k^T W qd_k h`` subject to ``f(q_k) = y_d(t_k)`` on a uniform grid.

    The direct transcription of the problem of Sec. 3.1, independent of the
    optimality conditions: the unknowns are ``q_1 .. q_K`` (q_0 = c, q_K
    free), the rates are forward differences ``qd_k = (q_k+1 - q_k) / h`` (the
    cost is that of the piecewise-linear motion through the q_k), and the
    output is imposed at every grid point. Its optimality conditions are the
    central-difference Euler equation ``W (q_k+1 - 2 q_k + q_k-1) / h^2 = J_k^T
    lambda_k`` and, at the free end, ``W (q_K - q_K-1) / h`` in the range of
    ``J_K^T``, a second-order approximation of the end condition (``W qdd`` is
    in the range of J^T too), so the q_k approach the optimal motion as h^2.

    Two solvers, both with analytic derivatives and both started from the
    minimum-norm path (each q_k the projection of q_k-1 onto ``f(q) =
    y_d(t_k)``) unless a guess is given:

    - ``"least_squares"`` (default): the constraints are eliminated. Given
      the arm angles th1 .. th_(L-1) ((th1, th2) for the dissertation's
      robot), ``f(q) = y_d`` fixes ``th_L = +-arccos psi_d`` (the sign of
      sin th_L at c; it cannot change without crossing a singularity) and
      then x0, y0; the cost is a sum of squares of ``W^(1/2) (q_k+1 - q_k) /
      sqrt(h)``, minimised over the (n - 3) K arm angles by
      :func:`scipy.optimize.least_squares`.
    - ``"slsqp"``: :func:`scipy.optimize.minimize` (SLSQP) on all n K
      coordinates with the 3K output constraints (slow beyond K = 20).

    Parameters
    ----------
    c : array_like, shape (n,)
    desired : DesiredOutput, optional (default Eq. 3.41)
    n_intervals : int, optional
    W : array_like (n, n), optional (default I)
    kinematics : PlanningKinematics, optional
        The chain (it sets n); default the dissertation's (n = 5).
    project : bool, optional
        Project c onto ``f(q) = y_d(0)`` first, as the planner does.
    method : {"least_squares", "slsqp"}, optional
    guess : array_like (K+1, n), optional
        Start of the optimiser (each row projected onto its output first).
    tol, maxiter : optional
        The optimiser's tolerance (least_squares' ftol, xtol, gtol; SLSQP's
        ftol) and iteration budget.

    Returns
    -------
    Transcription
    """

    start = time.perf_counter()
    kin = PlanningKinematics.from_parameters() if kinematics is None else kinematics
    desired = example_output() if desired is None else desired
    K = check_count(n_intervals, "n_intervals")
    check_choice(method, ("least_squares", "slsqp"), "method")
    n = kin.n
    W, _ = check_weight(W, n)
    c = check_vector(c, n, "c")
    t = np.linspace(0.0, desired.t_f, K + 1)
    Y = desired.sample(t)[0]
    if np.any(np.abs(Y[:, 2]) >= 1.0):
        raise ParameterError(
            f"desired: psi_d = cos th{n - 2} must stay inside (-1, 1) for the transcription"
        )
    if project:
        c, _ = project_onto_output(c, Y[0], kin)
    h = desired.t_f / K
    start_path = None if guess is None else check_matrix(guess, (K + 1, n), "guess")
    guess = np.empty((K, n))
    prev = c
    for k in range(K):
        prev, _ = project_onto_output(
            prev if start_path is None else start_path[k + 1], Y[k + 1], kin
        )
        guess[k] = prev

    if method == "least_squares":
        root_W = np.linalg.cholesky(W).T  # W = R^T R
        sign = 1.0 if math.sin(c[n - 1]) > 0.0 else -1.0
        th_L = sign * np.arccos(Y[1:, 2])
        L0, links = kin.L0, kin.links
        m = n - 3  # free angles th1 .. th_(L-1) per grid point

        def path(x):
            a = x.reshape(K, m)
            q = np.empty((K + 1, n))
            q[0] = c
            q[1:, 2 : n - 1] = a
            q[1:, n - 1] = th_L
            # x0 = ((x_d - L1 cos th1) - L2 cos th2) - ... - L_L cos th_L, and y0 alike
            x0 = Y[1:, 0] - links[0] * np.cos(a[:, 0])
            y0 = Y[1:, 1] - L0 - links[0] * np.sin(a[:, 0])
            for j in range(1, m):
                x0 = x0 - links[j] * np.cos(a[:, j])
                y0 = y0 - links[j] * np.sin(a[:, j])
            q[1:, 0] = x0 - links[-1] * np.cos(th_L)
            q[1:, 1] = y0 - links[-1] * np.sin(th_L)
            return q

        def residuals(x):
            return (np.diff(path(x), axis=0) @ root_W.T).ravel() / math.sqrt(h)

        def jacobian(x):
            a = x.reshape(K, m)
            dq = np.zeros((K, n, m))  # d q_k / d (th1_k, ..., th_(L-1)_k)
            for j in range(m):
                dq[:, 0, j] = links[j] * np.sin(a[:, j])
            for j in range(m):
                dq[:, 1, j] = -links[j] * np.cos(a[:, j])
            for j in range(m):
                dq[:, 2 + j, j] = 1.0
            Rdq = np.einsum("ij,kjl->kil", root_W, dq) / math.sqrt(h)
            out = np.zeros((K * n, m * K))
            for k in range(K):  # residual k = R (q_k+1 - q_k)
                out[n * k : n * k + n, m * k : m * k + m] = Rdq[k]
                if k >= 1:
                    out[n * k : n * k + n, m * k - m : m * k] = -Rdq[k - 1]
            return out

        res = scipy.optimize.least_squares(
            residuals,
            guess[:, 2 : n - 1].ravel(),
            jac=jacobian,
            method="lm",
            ftol=tol,
            xtol=tol,
            gtol=tol,
            max_nfev=maxiter * (m * K + 1),
        )
        q = path(res.x)
        nit = int(res.nfev)
    else:

        def path(x):
            return np.vstack([c, x.reshape(K, n)])

        def cost(x):
            dq = np.diff(path(x), axis=0)
            Wdq = dq @ W
            grad = np.zeros((K + 1, n))
            grad[1:] += 2.0 * Wdq / h
            grad[:-1] -= 2.0 * Wdq / h
            return float(np.sum(Wdq * dq)) / h, grad[1:].ravel()

        def constraint(x):
            return (kin.output(path(x)[1:]) - Y[1:]).ravel()

        def constraint_jac(x):
            J = kin.jacobian(path(x)[1:])
            out = np.zeros((K * N_OUTPUTS, K * n))
            for k in range(K):
                out[3 * k : 3 * k + 3, n * k : n * k + n] = J[k]
            return out

        res = scipy.optimize.minimize(
            cost,
            guess.ravel(),
            jac=True,
            method="SLSQP",
            constraints=[{"type": "eq", "fun": constraint, "jac": constraint_jac}],
            options={"ftol": tol, "maxiter": maxiter},
        )
        q = path(res.x)
        nit = int(res.nit)
    dq = np.diff(q, axis=0)
    return Transcription(
        t=t,
        q=q,
        cost=float(np.sum((dq @ W) * dq)) / h,
        constraint_error=float(np.max(np.abs(kin.output(q) - Y))),
        success=bool(res.success),
        message=str(res.message),
        nit=nit,
        wall_time=time.perf_counter() - start,
    )
