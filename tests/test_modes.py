"""Tests of spacerobot.model.modes: shape functions of Eq. (2.11) and modal integrals.

The checks are closed forms of beam theory, each of which fails if the
functions, their derivatives or the quadrature are wrong:

- int_0^L phi_k^2 dx = L (both families, as (2.11) is normalised);
- orthogonality within each family (clamped-free, clamped-clamped);
- int phi_k''^2 dx = (lambda_k / L)^4 L and phi'''' = (lambda / L)^4 phi;
- the boundary conditions of each family, tip values +-2;
- int phi dx and int x phi dx from phi''' and phi'' at the ends;
- a 50-digit evaluation of (2.11) as written.
"""

import math

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss

from spacerobot.errors import NonFiniteError, ParameterError
from spacerobot.model.modes import (
    QUADRATURE_NODES,
    arm_integrals,
    frequency_parameter,
    modal_integrals,
    shape,
    shape_functions,
    sigma,
)
from spacerobot.model.parameters import Parameters

ODD_LAMBDAS = [1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349]  # cos l cosh l = -1
EVEN_LAMBDAS = [4.7300407449, 7.8532046241, 10.9956078380, 14.1371654913]  # cos l cosh l = 1
ODD_K = [1, 3, 5, 7]
EVEN_K = [2, 4, 6, 8]
ALL_K = list(range(1, 9))
LENGTHS = [10.0, 3.7]


def integrate(values, length, nodes=96):
    """Integral over [0, length] of values sampled at `nodes_on(length, nodes)`."""
    _, w = leggauss(nodes)
    return values @ (0.5 * length * w)


def nodes_on(length, nodes=96):
    """Gauss-Legendre nodes mapped to [0, length]."""
    t, _ = leggauss(nodes)
    return 0.5 * length * (t + 1.0)


def scale(k, L, d):
    """Size of phi_k^(d): 2 (lambda_k / L)^d."""
    return 2.0 * (frequency_parameter(k) / L) ** d


# ------------------------------------------------------ frequency parameters


@pytest.mark.parametrize("j, expected", list(enumerate(ODD_LAMBDAS, start=1)))
def test_clamped_free_frequency_parameters(j, expected):
    assert frequency_parameter(2 * j - 1) == pytest.approx(expected, abs=6e-11)


@pytest.mark.parametrize("j, expected", list(enumerate(EVEN_LAMBDAS, start=1)))
def test_clamped_clamped_frequency_parameters(j, expected):
    assert frequency_parameter(2 * j) == pytest.approx(expected, abs=6e-11)


@pytest.mark.parametrize("k", range(1, 17))
def test_frequency_parameters_solve_the_characteristic_equation(k):
    lam = frequency_parameter(k)
    s = 1.0 if k % 2 == 1 else -1.0
    # cos l + s / cosh l has slope about +-1, so a residual below one unit in
    # the last place of l means l is the root to within about one ulp.
    assert abs(math.cos(lam) + s / math.cosh(lam)) < np.spacing(lam)


def test_frequency_parameters_increase_and_interleave():
    lams = [frequency_parameter(k) for k in range(1, 13)]
    odd, even = lams[0::2], lams[1::2]
    assert all(a < b for a, b in zip(odd, odd[1:]))
    assert all(a < b for a, b in zip(even, even[1:]))


@pytest.mark.parametrize("k", [0, -1, 1.0, True, "1"])
def test_frequency_parameter_rejects_bad_index(k):
    with pytest.raises(ParameterError, match="k = "):
        frequency_parameter(k)


@pytest.mark.parametrize("k", ALL_K)
def test_sigma_matches_its_definition(k):
    lam = frequency_parameter(k)
    if k % 2 == 1:
        expected = (math.sinh(lam) - math.sin(lam)) / (math.cosh(lam) + math.cos(lam))
    else:
        expected = (math.cosh(lam) - math.cos(lam)) / (math.sinh(lam) - math.sin(lam))
    assert sigma(k) == pytest.approx(expected, rel=1e-15)


# ---------------------------------------------------------- shape functions


@pytest.mark.parametrize("L", LENGTHS)
@pytest.mark.parametrize("k", ALL_K)
def test_norm_is_length(k, L):
    x = nodes_on(L)
    assert integrate(shape(k, x, L) ** 2, L) == pytest.approx(L, rel=1e-12)


@pytest.mark.parametrize("L", LENGTHS)
@pytest.mark.parametrize("family", [ODD_K, EVEN_K], ids=["clamped-free", "clamped-clamped"])
def test_orthogonal_within_a_family(family, L):
    x = nodes_on(L)
    for i in family:
        for j in family:
            if i < j:
                assert abs(integrate(shape(i, x, L) * shape(j, x, L), L)) / L < 1e-12, (i, j)


def test_families_are_not_orthogonal_to_each_other():
    # The two families together are nearly dependent (docs/model.md §2):
    # phi_1 and phi_2 overlap strongly.
    L = 10.0
    x = nodes_on(L)
    assert abs(integrate(shape(1, x, L) * shape(2, x, L), L)) / L > 0.1


@pytest.mark.parametrize("L", LENGTHS)
@pytest.mark.parametrize("k", ALL_K)
def test_bending_integral(k, L):
    x = nodes_on(L)
    expected = (frequency_parameter(k) / L) ** 4 * L
    assert integrate(shape(k, x, L, 2) ** 2, L) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("k", ALL_K)
def test_fourth_derivative_is_lambda_to_the_fourth_times_phi(k):
    L = 10.0
    x = np.linspace(0.0, L, 201)
    factor = (frequency_parameter(k) / L) ** 4
    error = np.max(np.abs(shape(k, x, L, 4) - factor * shape(k, x, L)))
    assert error / scale(k, L, 4) < 1e-13


@pytest.mark.parametrize("k", ALL_K)
def test_clamped_root(k):
    L = 10.0
    assert abs(shape(k, 0.0, L, 0)) / scale(k, L, 0) < 1e-10
    assert abs(shape(k, 0.0, L, 1)) / scale(k, L, 1) < 1e-10


@pytest.mark.parametrize("k", ODD_K)
def test_clamped_free_tip_has_no_moment_and_no_shear(k):
    L = 10.0
    assert abs(shape(k, L, L, 2)) / scale(k, L, 2) < 1e-10
    assert abs(shape(k, L, L, 3)) / scale(k, L, 3) < 1e-10


@pytest.mark.parametrize("k", EVEN_K)
def test_clamped_clamped_tip_is_clamped(k):
    L = 10.0
    assert abs(shape(k, L, L, 0)) / scale(k, L, 0) < 1e-10
    assert abs(shape(k, L, L, 1)) / scale(k, L, 1) < 1e-10


@pytest.mark.parametrize("k", ODD_K)
def test_clamped_free_tip_value_is_plus_or_minus_two(k):
    expected = 2.0 if k % 4 == 1 else -2.0
    assert shape(k, 10.0, 10.0) == pytest.approx(expected, abs=1e-13)


def phi_high_precision(mp, k, x, L, d):
    """phi_k^(d)(x) evaluated literally from Eq. (2.11) in mpmath arithmetic."""
    s = 1 if k % 2 == 1 else -1
    lam = mp.findroot(lambda t: mp.cos(t) + s / mp.cosh(t), mp.mpf(frequency_parameter(k)))
    if k % 2 == 1:
        sig = (mp.sinh(lam) - mp.sin(lam)) / (mp.cosh(lam) + mp.cos(lam))
    else:
        sig = (mp.cosh(lam) - mp.cos(lam)) / (mp.sinh(lam) - mp.sin(lam))
    # d-th derivatives of cosh, sinh, cos and sin
    cosh_d = [mp.cosh, mp.sinh][d % 2]
    sinh_d = [mp.sinh, mp.cosh][d % 2]
    cos_d = [mp.cos, lambda z: -mp.sin(z), lambda z: -mp.cos(z), mp.sin][d % 4]
    sin_d = [mp.sin, mp.cos, lambda z: -mp.sin(z), lambda z: -mp.cos(z)][d % 4]
    z = lam * mp.mpf(float(x)) / L
    return (lam / L) ** d * (cosh_d(z) - cos_d(z) - sig * (sinh_d(z) - sin_d(z)))


def test_agrees_with_50_digit_evaluation_of_eq_2_11():
    mp = pytest.importorskip("mpmath")
    L = 10.0
    x = np.linspace(0.0, L, 41)
    with mp.workdps(50):
        for k in range(1, 9):
            for d in range(5):
                ours = shape(k, x, L, d)
                exact = np.array([float(phi_high_precision(mp, k, xi, L, d)) for xi in x])
                error = np.max(np.abs(ours - exact)) / scale(k, L, d)
                assert error < 1e-13, (k, d, error)


def test_shape_is_vectorised():
    L = 10.0
    x = np.linspace(0.0, L, 12).reshape(3, 4)
    values = shape(3, x, L)
    assert values.shape == (3, 4)
    assert values[1, 2] == shape(3, x[1, 2], L)
    assert np.ndim(shape(3, 2.5, L)) == 0


def test_shape_functions_stack_the_modes():
    L = 10.0
    x = np.linspace(0.0, L, 7)
    phi = shape_functions(5, x, L, derivative=2)
    assert phi.shape == (5, 7)
    for k in range(1, 6):
        np.testing.assert_array_equal(phi[k - 1], shape(k, x, L, 2))
    assert shape_functions(4, L, L).shape == (4, 1)


def test_shape_rejects_bad_input():
    with pytest.raises(ParameterError, match="derivative = 5"):
        shape(1, 1.0, 10.0, derivative=5)
    with pytest.raises(ParameterError, match="L = -1.0"):
        shape(1, 1.0, -1.0)
    with pytest.raises(NonFiniteError, match="x: entry 1"):
        shape(1, [1.0, np.nan], 10.0)
    with pytest.raises(ParameterError, match="n_modes = 0"):
        shape_functions(0, [1.0], 10.0)


# ----------------------------------------------------------- modal integrals


def default_integrals(n_modes, mass=100.0, length=10.0, EI=1.0e4, nodes=QUADRATURE_NODES):
    actuators = np.arange(1, n_modes + 1) * length / n_modes
    return modal_integrals(mass, length, EI, n_modes, actuators, nodes=nodes)


FIELDS = ["mass", "first_moment", "mass_matrix", "stiffness"]


@pytest.mark.parametrize("field", FIELDS)
def test_quadrature_has_converged(field):
    at_64 = getattr(default_integrals(8, nodes=64), field)
    at_96 = getattr(default_integrals(8, nodes=96), field)
    assert np.max(np.abs(at_64 - at_96)) / np.max(np.abs(at_96)) < 1e-13


def test_default_node_count():
    assert QUADRATURE_NODES == 64


def test_mass_and_first_moment_from_the_end_values():
    # phi = (L / lambda)^4 phi'''', so int phi = (L/lambda)^4 [phi''']_0^L and
    # int x phi = (L/lambda)^4 (L phi'''(L) - phi''(L) + phi''(0)).
    m, L, N = 100.0, 10.0, 8
    rho = m / L
    mi = default_integrals(N, mass=m, length=L)
    for k in range(1, N + 1):
        c = (L / frequency_parameter(k)) ** 4
        d2 = shape(k, np.array([0.0, L]), L, 2)
        d3 = shape(k, np.array([0.0, L]), L, 3)
        assert mi.mass[k - 1] == pytest.approx(rho * c * (d3[1] - d3[0]), rel=1e-12, abs=1e-12 * m)
        expected = rho * c * (L * d3[1] - d2[1] + d2[0])
        assert mi.first_moment[k - 1] == pytest.approx(expected, rel=1e-12, abs=1e-12 * m * L)


def test_clamped_free_mass_closed_form():
    # For k odd, int_0^L phi_k dx = 2 sigma_k L / lambda_k.
    m, L = 100.0, 10.0
    mi = default_integrals(7, mass=m, length=L)
    for k in ODD_K:
        expected = m / L * 2.0 * sigma(k) * L / frequency_parameter(k)
        assert mi.mass[k - 1] == pytest.approx(expected, rel=1e-12)


def test_mass_matrix_diagonal_and_family_orthogonality():
    m, N = 100.0, 8
    E = default_integrals(N, mass=m).mass_matrix
    np.testing.assert_allclose(np.diag(E), m, rtol=1e-12)
    for family in (ODD_K, EVEN_K):
        for i in family:
            for j in family:
                if i != j:
                    assert abs(E[i - 1, j - 1]) < 1e-12 * m
    np.testing.assert_array_equal(E, E.T)


def test_stiffness_diagonal_and_family_orthogonality():
    EI, L, N = 1.0e4, 10.0, 8
    K = default_integrals(N, EI=EI, length=L).stiffness
    expected = [EI * (frequency_parameter(k) / L) ** 4 * L for k in range(1, N + 1)]
    np.testing.assert_allclose(np.diag(K), expected, rtol=1e-12)
    for family in (ODD_K, EVEN_K):
        for i in family:
            for j in family:
                if i != j:
                    assert abs(K[i - 1, j - 1]) < 1e-12 * np.max(expected)
    np.testing.assert_array_equal(K, K.T)


def test_five_mode_mass_matrix_is_positive_definite():
    E = default_integrals(5).mass_matrix
    np.linalg.cholesky(E)  # raises LinAlgError if not positive definite
    assert np.min(np.linalg.eigvalsh(E)) > 0.0


def test_end_values_and_actuator_slopes():
    L, N = 10.0, 5
    actuators = np.array([1.0, 3.0, 4.5, 7.0, 10.0])
    mi = modal_integrals(100.0, L, 1.0e4, N, actuators)
    np.testing.assert_array_equal(mi.tip, shape_functions(N, [L], L)[:, 0])
    np.testing.assert_array_equal(mi.tip_slope, shape_functions(N, [L], L, 1)[:, 0])
    assert mi.actuator_slopes.shape == (N, 5)
    for j, xj in enumerate(actuators):
        for k in range(1, N + 1):
            assert mi.actuator_slopes[k - 1, j] == shape(k, xj, L, 1)
    np.testing.assert_allclose(mi.tip[0::2], [2.0, -2.0, 2.0], atol=1e-13)


def test_default_actuators_give_well_conditioned_G():
    # docs/model.md §4: with x_ij = j L_i / m, G1 is well conditioned (about 3e2).
    G1 = arm_integrals(Parameters(), 1).actuator_slopes
    assert np.linalg.cond(G1) < 1e3


def test_arm_integrals_use_the_arm_parameters():
    p = Parameters(m2=50.0, L2=5.0, EI2=2.0e3, n_modes=3)
    mi = arm_integrals(p, 2)
    assert mi.n_modes == 3
    np.testing.assert_allclose(np.diag(mi.mass_matrix), 50.0, rtol=1e-12)
    assert mi.stiffness[0, 0] == pytest.approx(2.0e3 * (frequency_parameter(1) / 5.0) ** 4 * 5.0)
    np.testing.assert_array_equal(
        mi.actuator_slopes, shape_functions(3, p.actuator_positions(2), 5.0, 1)
    )
    with pytest.raises(ParameterError, match="arm = 3"):
        arm_integrals(p, 3)


def test_modal_integrals_are_read_only():
    mi = default_integrals(3)
    with pytest.raises(ValueError):
        mi.mass_matrix[0, 0] = 1.0


@pytest.mark.parametrize("position", [0.0, -1.0, 10.5])
def test_modal_integrals_reject_actuators_off_the_arm(position):
    with pytest.raises(ParameterError, match="actuators"):
        modal_integrals(100.0, 10.0, 1.0e4, 2, [5.0, position])
