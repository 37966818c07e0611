"""The spatial output's attitude error and its kinematics (spacerobot.control.attitude)
against closed-form rotations and finite differences."""

import math

import numpy as np
import pytest

from spacerobot.control import attitude

RNG = np.random.default_rng(29)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _turn(angle, axis):
    """exp(angle axis / 2): the quaternion of a turn by `angle` about unit `axis`."""
    return np.r_[math.cos(angle / 2), math.sin(angle / 2) * np.asarray(axis)]


def _product(a, b):
    out = np.empty(4)
    attitude.quaternion_product(a, b, out)
    return out


def _error(Q_t, Q_e):
    dQ, e = np.empty(4), np.empty(3)
    attitude.attitude_error(Q_t, Q_e, dQ, e)
    return dQ, e


def _rotation(Q):
    R = np.empty((3, 3))
    attitude.rotation_matrix(Q, R)
    return R


def test_the_error_is_the_rotation_vector_in_end_effector_axes():
    Q_e = _unit(RNG.normal(size=4))
    for angle in (1e-9, 1e-6, 0.3, 2.0, math.pi - 1e-3):
        n = _unit(RNG.normal(size=3))
        Q_t = _product(Q_e, _turn(angle, n))  # turned about n in the end-effector's axes
        dQ, e = _error(Q_t, Q_e)
        np.testing.assert_allclose(e, angle * n, rtol=1e-12, atol=1e-15)
        assert dQ[0] >= 0 and abs(np.linalg.norm(dQ) - 1) < 1e-14
        # the quaternion's sign does not matter; equal frames have no error
        np.testing.assert_array_equal(_error(-Q_t, Q_e)[1], e)
    assert np.abs(_error(Q_e, Q_e)[1]).max() < 1e-15


def test_in_the_plane_the_error_is_the_angle_difference_and_its_rate_the_rate_difference():
    """Eq. (4.15)'s th_t - th_e, exactly: the spatial scheme reduces to the planar one."""
    for th_t, th_e in ((0.0, 0.25 * math.pi), (1.3, -0.4), (2.0, 2.0 - 1e-7)):
        _, e = _error(_turn(th_t, [0, 0, 1.0]), _turn(th_e, [0, 0, 1.0]))
        assert e[:2].tolist() == [0.0, 0.0] and e[2] == pytest.approx(th_t - th_e, rel=1e-14)
        E = np.empty((3, 3))
        attitude.rate_matrix(e, E)
        np.testing.assert_allclose(E @ [0.0, 0.0, 0.7], [0.0, 0.0, 0.7], rtol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-3, 0.049, 0.051, 1.0, 3.0, math.pi])
def test_the_rate_matrix_is_regular_up_to_half_a_turn(angle):
    """det E = theta^2 / (2 (1 - cos theta)): 1 at 0, pi^2 / 4 at half a turn; g's series
    and closed form meet at SERIES_ANGLE."""
    e = angle * _unit([1.0, 2.0, -0.5])
    E = np.empty((3, 3))
    attitude.rate_matrix(e, E)
    expected = 1.0 if angle == 0 else (angle / (2 * math.sin(angle / 2))) ** 2
    assert np.linalg.det(E) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_the_rotation_and_its_quaternion_round_trip(seed):
    """Shepperd's method on every branch: near the identity and near half turns about x, y, z."""
    rng = np.random.default_rng(seed)
    axis = np.eye(3)[seed % 3] if seed < 3 else _unit(rng.normal(size=3))
    angle = math.pi - 1e-3 if seed < 3 else rng.uniform(0, math.pi)
    Q = _turn(angle, _unit(axis + 1e-3 * rng.normal(size=3)))
    R, back = _rotation(Q), np.empty(4)
    attitude.quaternion_of(R, back)
    np.testing.assert_allclose(back, Q, atol=1e-13)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)


def _motion(t):
    """A closed-form output motion and target: positions cubic in t, each frame turning about
    an axis fixed in inertial space at an accelerating rate (so omega x (omega_t - omega_e)
    and both alphas are nonzero)."""
    n1, n2 = _unit([1.0, -0.4, 0.7]), _unit([-0.2, 1.0, 0.5])
    th, thd, thdd = 0.4 * t + 0.3 * t * t, 0.4 + 0.6 * t, 0.6
    ph, phd, phdd = -0.7 * t + 0.9 * t * t, -0.7 + 1.8 * t, 1.8
    Q_e = _product(_turn(th, n1), _unit([0.9, 0.1, -0.3, 0.2]))
    Q_t = _product(_turn(ph, n2), _unit([0.2, 0.8, 0.1, -0.5]))
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.7])
    p_e, pd_e, pdd_e = a * t**3, 3 * a * t**2, 6 * a * t
    p_t, pd_t, pdd_t = b * t**2, 2 * b * t, 2 * b
    return dict(
        p_e=p_e, R_e=_rotation(Q_e), v=np.r_[pd_e, thd * n1], vdot=np.r_[pdd_e, thdd * n1],
        p_t=p_t, pd_t=pd_t, pdd_t=pdd_t, Q_t=Q_t, w_t=phd * n2, a_t=phdd * n2,
    )  # fmt: skip


def _pose_error(m):
    """pose_error with J = I (the speeds are the output's twist) and Jdot v = 0."""
    e, c, b, J_e, dQ = np.empty(6), np.empty(6), np.empty(6), np.empty((6, 6)), np.empty(4)
    attitude.pose_error(
        m["p_t"], m["pd_t"], m["pdd_t"], m["Q_t"], m["w_t"], m["a_t"], m["p_e"], m["R_e"],
        np.eye(6), np.zeros(6), m["v"], e, c, b, J_e, dQ,
    )  # fmt: skip
    return e, c - J_e @ m["v"], b - J_e @ m["vdot"]


@pytest.mark.parametrize("t", [0.0, 0.37, 1.2])
def test_the_error_rates_are_the_derivatives_of_the_error(t):
    """de/dt = c - J_e v and d2e/dt2 = b - J_e vdot against central differences of e along
    the closed-form motion (h = 1e-4: errors of 1e-8 and 1e-6 from the differences)."""
    h = 1e-4
    e0, ed, edd = _pose_error(_motion(t))
    ep, _, _ = _pose_error(_motion(t + h))
    em, _, _ = _pose_error(_motion(t - h))
    np.testing.assert_allclose(ed, (ep - em) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(edd, (ep - 2 * e0 + em) / h**2, atol=1e-5)
    assert np.abs(edd[3:]).max() > 0.1  # the attitude part is exercised


def test_a_tumbling_target_turns_at_its_rate_about_its_axis():
    Q0, axis, rate = _unit([0.3, -0.2, 0.9, 0.1]), _unit([0.0, 0.6, 0.8]), 0.25
    Q = [np.empty(4) for _ in range(3)]
    h = 1e-5
    for Qk, tk in zip(Q, (2.0 - h, 2.0, 2.0 + h), strict=True):
        attitude.tumbling(Q0, axis, rate, tk, Qk)
    assert abs(np.linalg.norm(Q[1]) - 1) < 1e-15
    Rd = (_rotation(Q[2]) - _rotation(Q[0])) / (2 * h)
    W = Rd @ _rotation(Q[1]).T  # [omega x]
    np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], rate * axis, atol=1e-9)
