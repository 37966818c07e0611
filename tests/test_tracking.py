"""The tracking laws of Sec. 4.1 on a rigid robot, where q_r'' = u_r holds exactly.

With Q_r = M_r u_r + C_r qd_r on the rigid model (Eq. 4.1, 4.19 with d_r = 0)
the closed loop is q_r'' = u_r, so the laws' Liapunov claims can be checked
kinematically: V' = -alpha V for the original law (Eq. 4.11) and
V_i' <= -alpha_i V_i for the decoupled one (Eq. 4.27).
"""

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.control.tracking import (
    TrackingWorkspace,
    index_arrays,
    modified_law,
    original_law,
    prescribed_acceleration,
    tracking_errors,
)
from spacerobot.model.description import Description
from spacerobot.simulation.scenario import Target

RIGID_NAMES = Description.dissertation().rigid_names()  # x0, y0, th0, th1, th2, th3

BETA = 20.0


@pytest.fixture(scope="module")
def robot():
    return Robot(n_modes=1)


def _buffers(**values):
    """The tracking law's data for the dissertation's robot (n_r = 6, f = 2) with these fields."""
    tr = TrackingWorkspace.allocate(6, 2)
    for name, value in values.items():
        getattr(tr, name)[...] = value
    return tr


def _kinematics(robot, qr, qdr):
    k, p = robot.model.kernels, robot.model.p
    y, Jr, Ju, Jd = np.zeros(3), np.zeros((3, 6)), np.zeros((3, 2)), np.zeros(3)
    k.tracking_kinematics(qr, qdr, np.zeros(2), np.zeros(2), p, y, Jr, Ju, Jd)
    return y, Jr, Ju, Jd


def _rigid_run(robot, law, duration=1.0, dt=1e-4, redundancy=0):
    """Integrate q_r'' = u_r (semi-implicit Euler at dt) under one law; returns t, V."""
    target = Target()
    qr = np.array([0.0, -15.0, 0.0, 0.5 * np.pi, 0.4775 * np.pi, 0.25 * np.pi])
    qdr = np.zeros(6)
    pre, free = index_arrays(("th0", "th1", "th2"), RIGID_NAMES)
    e, ed, z, u_r = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(6)
    u_pre = np.zeros(3)
    out_t, out_V = [], []
    alpha = None
    for k in range(int(duration / dt)):
        t = k * dt
        y_t, yd_t, ydd_t = target.evaluate(t)
        y, Jr, Ju, Jd = _kinematics(robot, qr, qdr)
        tracking_errors(y_t, yd_t, y, Jr, Ju, qdr, np.zeros(2), BETA, e, ed, z)
        if alpha is None:
            V0 = 0.5 * z * z
            alpha = np.log(V0 / 1e-6) / 2.5 if law == "modified" else np.log(V0.sum() / 1e-6) / 2.5
        if law == "original":
            Vt = original_law(z, ed, ydd_t, Jd, Jr, BETA, float(alpha), u_r)
            out_V.append(Vt)
        else:
            prescribed_acceleration(
                t, redundancy, 4.0, np.array([np.pi / 6, np.pi / 4, -np.pi / 4]), u_pre
            )
            tr = _buffers(z=z, ed=ed, ydd_t=ydd_t, Jdot_qd=Jd, J_r=Jr, J_u=Ju, u_pre=u_pre)
            assert modified_law(tr, np.sign(z), np.zeros(2), BETA, alpha, np.zeros(3), pre, free)
            u_r[:] = tr.u_r
            V = tr.V
            out_V.append(V.copy())
        out_t.append(t)
        qdr = qdr + dt * u_r
        qr = qr + dt * qdr
    return np.array(out_t), np.array(out_V), alpha


def test_original_law_gives_exponential_decay(robot):
    """Eq. (4.11): V(t) = V0 exp(-alpha t) on the rigid robot (first-order in dt)."""
    t, V, alpha = _rigid_run(robot, "original", duration=0.5)
    want = V[0] * np.exp(-alpha * t)
    rel = np.abs(V - want) / want
    assert rel.max() < 0.02, rel.max()  # semi-implicit Euler at 1e-4 s: O(alpha dt t) drift


@pytest.mark.parametrize("redundancy", [0, 1])
def test_modified_law_decouples_the_outputs(robot, redundancy):
    """Eq. (4.27) with delta = 0: each V_i decays as exp(-alpha_i t) on its own."""
    t, V, alpha = _rigid_run(robot, "modified", duration=0.5, redundancy=redundancy)
    for i in range(3):
        want = V[0, i] * np.exp(-alpha[i] * t)
        rel = np.abs(V[:, i] - want) / want
        assert rel.max() < 0.02, (i, rel.max())


def test_prescribed_components_are_imposed(robot):
    """The three prescribed components of u_r take the bang-bang values of Eq. (4.59)."""
    out = np.zeros(3)
    D = np.array([np.pi / 6, np.pi / 4, -np.pi / 4])
    prescribed_acceleration(1.0, 1, 4.0, D, out)
    np.testing.assert_allclose(out, 4 * D / 16)
    prescribed_acceleration(3.0, 1, 4.0, D, out)
    np.testing.assert_allclose(out, -4 * D / 16)
    prescribed_acceleration(4.5, 1, 4.0, D, out)
    np.testing.assert_allclose(out, 0.0)
    prescribed_acceleration(1.0, 0, 4.0, D, out)
    np.testing.assert_allclose(out, 0.0)


def test_general_solve_matches_eq_4_34(robot):
    """With u_r3 = u_r4 = u_r5 = 0 the general solve of Eq. (4.32) gives Eq. (4.34)."""
    rng = np.random.default_rng(4)
    qr = rng.uniform(-1, 1, 6)
    y, Jr, Ju, Jd = _kinematics(robot, qr, np.zeros(6))
    z, ed, ydd = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    pre, free = index_arrays(("th0", "th1", "th2"), RIGID_NAMES)
    tr = _buffers(z=z, ed=ed, ydd_t=ydd, Jdot_qd=Jd, J_r=Jr, J_u=Ju, u_pre=np.zeros(3))
    assert modified_law(tr, np.sign(z), np.zeros(2), BETA, np.ones(3), np.full(3, 20.0), pre, free)
    s, u_r = tr.s3, tr.u_r
    L3, th3 = robot.description.links[-1].length, qr[5]
    np.testing.assert_allclose(u_r[5], s[2])
    np.testing.assert_allclose(u_r[0], s[0] + L3 * np.sin(th3) * u_r[5])
    np.testing.assert_allclose(u_r[1], s[1] - L3 * np.cos(th3) * u_r[5])
    np.testing.assert_allclose(u_r[2:5], 0.0)
    np.testing.assert_allclose(Jr @ u_r, s, atol=1e-12)
    # another choice of redundancy: the solve still satisfies J_r u_r = s
    pre, free = index_arrays(("x0", "th1", "th2"), RIGID_NAMES)
    tr = tr._replace(u_pre=np.array([0.3, -0.2, 0.1]))
    assert modified_law(tr, np.sign(z), np.zeros(2), BETA, np.ones(3), np.full(3, 20.0), pre, free)
    s, u_r = tr.s3, tr.u_r
    np.testing.assert_allclose(Jr @ u_r, s, atol=1e-12)
    np.testing.assert_allclose(u_r[[0, 3, 4]], [0.3, -0.2, 0.1])
