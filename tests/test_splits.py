"""The two splits of Eq. (2.19) against the full model (docs/model.md §5).

With ``f(q, qd, qdd) = M(q) qdd + C(q, qd) qd + K q`` computed from the Robot
facade (the full equations of motion):

- perturbation (Eqs. 2.22, 2.23): at a rigid motion (q_e = qd_e = qdd_e = 0),
  M1 = M(q0), C1 = df/dqd, K1 = df/dq by central differences of f, d = f with
  zero rigid rows, M0 and C0 the rigid blocks;
- direct partitioning (Eqs. 2.26, 2.27): rigid and elastic rows, linear in a
  small elastic motion of size eps, add back up to f with an O(eps^2)
  residual.

N = 2 (with explicit actuators, see Parameters) makes the rigid-elastic
blocks 6 x 4, so a transposed coupling block cannot pass by shape; N = 3
is the smallest N with all three shape families' interactions (CF, CC, CF).
"""

import numpy as np
import pytest

import spacerobot

# Every body different from its neighbour (arm 1 != arm 2, nonzero base first
# moment), so that a swapped index or a dropped term shows.
ACTUATORS = {2: dict(actuators1=(3.0, 10.0), actuators2=(2.5, 8.0))}


@pytest.fixture(scope="module", params=[2, 3])
def robot(request, asymmetric):
    N = request.param
    params = spacerobot.Parameters(n_modes=N, **asymmetric, **ACTUATORS.get(N, {}))
    return spacerobot.Robot(params=params)


def residual(robot, q, qd, qdd):
    """f(q, qd, qdd) = M(q) qdd + C(q, qd) qd + K q from the full model."""
    return robot.mass_matrix(q) @ qdd + robot.velocity_term(q, qd) + robot.model.K @ q


def rigid_motions(seed, count=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        qr = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 4)])
        qdr = rng.standard_normal(6)
        qddr = rng.standard_normal(6)
        yield qr, qdr, qddr


def lift(robot, v):
    """[v; 0]: a rigid vector with zero elastic part."""
    return np.concatenate([v, np.zeros(robot.n - 6)])


class Perturbation:
    def __init__(self, robot, qr, qdr, qddr):
        k, p, n = robot.model.kernels, robot.model.p, robot.n
        self.M0, self.M1 = np.zeros((6, 6)), np.zeros((n, n))
        self.C0, self.C1 = np.zeros((6, 6)), np.zeros((n, n))
        self.K1, self.d = np.zeros((n, n)), np.zeros(n)
        k.perturbation_mass(qr, p, self.M0, self.M1)
        k.perturbation_damping(qr, qdr, p, self.C0, self.C1)
        k.perturbation_stiffness(qr, qdr, qddr, p, self.K1)
        k.disturbance(qr, qdr, qddr, p, self.d)


class Partition:
    def __init__(self, robot, qr, qdr, qddr):
        k, p = robot.model.kernels, robot.model.p
        ne = robot.n - 6
        self.M_r, self.C_r = np.zeros((6, 6)), np.zeros((6, 6))
        self.M_re, self.C_re, self.K_re = (np.zeros((6, ne)) for _ in range(3))
        self.M_er, self.C_er = np.zeros((ne, 6)), np.zeros((ne, 6))
        self.M_e, self.C_e, self.K_e = (np.zeros((ne, ne)) for _ in range(3))
        self.d_e = np.zeros(ne)
        k.partition_rigid(qr, qdr, p, self.M_r, self.C_r)
        k.partition_coupling(
            qr, qdr, qddr, p, self.M_re, self.M_er, self.C_re, self.K_re, self.C_er
        )
        k.partition_elastic(qr, qdr, qddr, p, self.M_e, self.C_e, self.K_e)
        k.elastic_disturbance(qr, qdr, qddr, p, self.d_e)


def blocks(A):
    """The rigid-rigid, rigid-elastic, elastic-rigid and elastic-elastic blocks."""
    return {"rr": A[:6, :6], "re": A[:6, 6:], "er": A[6:, :6], "ee": A[6:, 6:]}


def assert_blocks_close(got, expected, rtol, what):
    """Each block to rtol of that block's largest entry of `expected`.

    Blockwise because the scales differ by orders of magnitude (inertia of the
    whole robot ~1e4 kg m^2 in the rigid block, ~1e2 kg in the elastic one,
    stiffness ~1e5 N/m); a block that is zero must come out zero to rtol of
    the largest block.
    """
    big = np.abs(expected).max()
    for name, e in blocks(expected).items():
        g = blocks(got)[name]
        scale = max(np.abs(e).max(), 1e-6 * big)
        err = np.abs(g - e).max() / scale
        assert err < rtol, f"{what}[{name}]: relative error {err:.3e}"


# ------------------------------------------------------------ 8. perturbation


def test_perturbation_mass_and_rigid_blocks(robot):
    """M1 = M(q0), M0 = M1[rigid], and the zero-order equation is f's rigid block.

    Same expressions evaluated by different kernels: agreement to rounding,
    1e-13 relative to the largest entry.
    """
    for qr, qdr, qddr in rigid_motions(10):
        q0, qd0, qdd0 = lift(robot, qr), lift(robot, qdr), lift(robot, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        M = robot.mass_matrix(q0)
        C = robot.coriolis_matrix(q0, qd0)
        assert np.abs(P.M1 - M).max() < 1e-13 * np.abs(M).max()
        assert np.abs(P.M0 - M[:6, :6]).max() < 1e-13 * np.abs(M).max()
        assert np.abs(P.C0 - C[:6, :6]).max() < 1e-13 * np.abs(C).max()
        # Eq. (2.22): M0 qdd0 + C0 qd0 is the rigid part of f at the rigid motion
        f = residual(robot, q0, qd0, qdd0)
        assert np.abs(P.M0 @ qddr + P.C0 @ qdr - f[:6]).max() < 1e-12 * np.abs(f[:6]).max()


def test_perturbation_damping_is_df_dqd(robot):
    """C1 = df/dqd at the rigid motion, by central differences in qd.

    f is quadratic in qd, so the central difference is exact but for
    rounding, ~eps |f| / h = 1e-13 |f| for h = 1e-3: tolerance 1e-10 per block
    (observed ~1e-12).
    """
    n = robot.n
    h = 1e-3
    for qr, qdr, qddr in rigid_motions(11):
        q0, qd0, qdd0 = lift(robot, qr), lift(robot, qdr), lift(robot, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        fd = np.empty((n, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            fd[:, j] = (residual(robot, q0, qd0 + e, qdd0) - residual(robot, q0, qd0 - e, qdd0)) / (
                2 * h
            )
        assert_blocks_close(P.C1, fd, 1e-10, "C1")
        # C1 is not the Christoffel C (it is C + (dC/dqd) qd = 2C for C linear in qd)
        C = robot.coriolis_matrix(q0, qd0)
        assert np.abs(P.C1 - C).max() > 1e-3 * np.abs(C).max()


def test_perturbation_stiffness_is_df_dq(robot):
    """K1 = df/dq at the rigid motion (carrying qdd0), by central differences in q.

    Step h = 1e-5: truncation h^2/6 f''' ~ 2e-11 of f's scale (f is
    trigonometric in the angles, polynomial in xi, rates of order 1),
    rounding eps |f| / h ~ 1e-11. Tolerance 1e-8 per block (observed ~1e-10); K1 - K is
    compared with the difference of f - K q so that the large constant K
    (exact in both) does not hide the inertial terms.
    """
    n = robot.n
    h = 1e-5
    K = robot.model.K

    def g(q, qd, qdd):
        return residual(robot, q, qd, qdd) - K @ q

    for qr, qdr, qddr in rigid_motions(12):
        q0, qd0, qdd0 = lift(robot, qr), lift(robot, qdr), lift(robot, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        fd = np.empty((n, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            fd[:, j] = (g(q0 + e, qd0, qdd0) - g(q0 - e, qd0, qdd0)) / (2 * h)
        assert_blocks_close(P.K1 - K, fd, 1e-8, "K1 - K")
        # translation invariance: f does not depend on x0, y0
        assert np.abs(P.K1[:, :2]).max() < 1e-12 * np.abs(P.K1).max()


def test_disturbance_is_f_on_elastic_rows(robot):
    """d = f(q0, qd0, qdd0) - Q0: zero rigid rows, f's elastic rows (Eq. B.6).

    Rounding tolerance, 1e-12 of the largest entry of f.
    """
    for qr, qdr, qddr in rigid_motions(13):
        q0, qd0, qdd0 = lift(robot, qr), lift(robot, qdr), lift(robot, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        f = residual(robot, q0, qd0, qdd0)
        scale = np.abs(f).max()
        assert np.abs(P.d[:6]).max() < 1e-12 * scale
        assert np.abs(P.d[6:] - f[6:]).max() < 1e-12 * scale
        assert np.abs(f[6:]).max() > 1e-3 * scale  # the maneuver does disturb the arms


def test_first_order_perturbation_residual_is_second_order(robot):
    """f(q0 + eps q1, qd0 + eps qd1, qdd0 + eps qdd1) - [Q0 + d + eps(M1 qdd1 + C1 qd1 + K1 q1)]
    is O(eps^2): the residual falls 4x (3.5 .. 4.5) as eps halves."""
    rng = np.random.default_rng(14)
    n = robot.n
    for qr, qdr, qddr in rigid_motions(15, count=2):
        q0, qd0, qdd0 = lift(robot, qr), lift(robot, qdr), lift(robot, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        Q0 = np.concatenate([P.M0 @ qddr + P.C0 @ qdr, np.zeros(n - 6)])
        q1, qd1, qdd1 = (rng.standard_normal(n) for _ in range(3))
        res = []
        for eps in (1e-2, 5e-3, 2.5e-3):
            f = residual(robot, q0 + eps * q1, qd0 + eps * qd1, qdd0 + eps * qdd1)
            lin = Q0 + P.d + eps * (P.M1 @ qdd1 + P.C1 @ qd1 + P.K1 @ q1)
            res.append(np.abs(f - lin).max())
        ratios = [res[i] / res[i + 1] for i in range(2)]
        assert all(3.5 < r < 4.5 for r in ratios), (res, ratios)


# ------------------------------------------------------------ 9. direct partitioning


def test_partition_blocks_consistent(robot):
    """M_r = M0, C_r = C0, M_er = M_re^T, and the partition blocks are the
    perturbation blocks they are defined from (docs/model.md §5):
    M_re, M_e from M(q0); C_re, C_e, K_re, K_e from C1, K1; C_er the
    Christoffel C's elastic-rigid block; d_e = M_er qdd_r + C_er qd_r = d_e of
    the perturbation split. Rounding tolerance, 1e-12 of each matrix's largest
    entry."""
    for qr, qdr, qddr in rigid_motions(16):
        q0, qd0 = lift(robot, qr), lift(robot, qdr)
        A = Partition(robot, qr, qdr, qddr)
        P = Perturbation(robot, qr, qdr, qddr)
        C = robot.coriolis_matrix(q0, qd0)

        def close(a, b, ref):
            assert a.shape == b.shape
            return np.abs(a - b).max() <= 1e-12 * np.abs(ref).max()

        assert close(A.M_r, P.M0, P.M1) and close(A.C_r, P.C0, P.C1)
        assert close(A.M_er, A.M_re.T, P.M1)
        assert close(A.M_re, P.M1[:6, 6:], P.M1) and close(A.M_e, P.M1[6:, 6:], P.M1)
        assert close(A.C_re, P.C1[:6, 6:], P.C1) and close(A.C_e, P.C1[6:, 6:], P.C1)
        assert close(A.K_re, P.K1[:6, 6:], P.K1) and close(A.K_e, P.K1[6:, 6:], P.K1)
        assert close(A.C_er, C[6:, :6], C)
        assert close(A.d_e, A.M_er @ qddr + A.C_er @ qdr, P.d)
        assert close(A.d_e, P.d[6:], P.d)


def test_partition_adds_up_to_full_model(robot):
    """Rigid rows M_r qdd_r + C_r qd_r + d_r and elastic rows
    M_e qdd_e + C_e qd_e + K_e q_e + d_e equal f to O(eps^2).

    q_r, qd_r, qdd_r are kept exact and the elastic motion (q_e, qd_e, qdd_e)
    is a random direction times eps: any wrong linear coefficient would leave
    an O(eps) residual (ratio 2 per halving).

    Which rows have a second-order remainder follows from the kinematics:
    every point's velocity is linear in (xi, xid) (lateral deflection only,
    absolute angles), so T is at most quadratic in the elastic variables and
    - the elastic rows d/dt dT/dxid - dT/dxi + K xi are exactly linear in
      them: residual at rounding (1e-12 of max|f|) for every eps;
    - the x0, y0 rows (total force = d/dt of the linear momentum, linear in
      the elastic motion), the th0 row (joint 1 moved on a rigid lever,
      dotted with that linear momentum) and the th3 row (body 3 hangs from
      joint 3, whose position is linear in xi) are exactly linear too;
    - the th1 and th2 rows carry r x V with both factors elastic (the arms'
      own angular momentum about their roots, e.g. thd_i int rho w^2). Since
      T has at most two elastic factors per term, their remainder is exactly
      quadratic: eps^2 times a constant, so the ratio per halving is 4 to
      rounding (|ratio - 4| < 1e-6; rounding ~1e-12 on a remainder >= 1e-3).
    """
    rng = np.random.default_rng(17)
    ne = robot.n - 6
    linear_rows = [0, 1, 2, 5]
    quadratic_rows = [3, 4]
    for qr, qdr, qddr in rigid_motions(18, count=2):
        A = Partition(robot, qr, qdr, qddr)
        a, b, c = (rng.standard_normal(ne) for _ in range(3))
        res_quadratic = []
        for eps in (1e-2, 5e-3, 2.5e-3):
            qe, qde, qdde = eps * a, eps * b, eps * c
            f = residual(
                robot,
                np.concatenate([qr, qe]),
                np.concatenate([qdr, qde]),
                np.concatenate([qddr, qdde]),
            )
            d_r = A.M_re @ qdde + A.C_re @ qde + A.K_re @ qe
            rigid = A.M_r @ qddr + A.C_r @ qdr + d_r
            elastic = A.M_e @ qdde + A.C_e @ qde + A.K_e @ qe + A.d_e
            rounding = 1e-12 * np.abs(f).max()
            assert np.abs(elastic - f[6:]).max() < rounding
            assert np.abs(rigid - f[:6])[linear_rows].max() < rounding
            res_quadratic.append(np.abs(rigid - f[:6])[quadratic_rows].max())
            assert res_quadratic[-1] > 1e3 * rounding
        ratios = [res_quadratic[i] / res_quadratic[i + 1] for i in range(2)]
        assert all(abs(r - 4.0) < 1e-6 for r in ratios), (res_quadratic, ratios)
        # and the linear terms matter: dropping d_r would leave an O(eps) error
        assert np.abs(d_r).max() > 10 * res_quadratic[-1]
