"""The modal convergence study (spacerobot.studies.convergence, docs/convergence.md).

1. The numeric assembly at rest (point masses, by hand from the kinematics) with the
   robot's own shape functions reproduces the symbolic kernels' M, K, the joint columns
   of G and the output Jacobian, for every shipped description;
2. its cubic Hermite elements converge at order h^4, from above;
3. for a chain with one flexible link and the rest locked, the finite-element reference
   agrees with the exact clamped beam carrying a tip mass;
4. the orthonormal and quasi-comparison sets (the same span) give the same frequencies;
5. the closed-form linear response agrees with a numerical integration of M x'' + K x = b u;
6. a small run of the study end to end, and its command line.
"""

import json
import math

import numpy as np
import pytest
import scipy.integrate

from spacerobot.errors import ParameterError
from spacerobot.model.description import SHIPPED, load_planar
from spacerobot.model.robot import Robot
from spacerobot.plots.convergence import FIGURES
from spacerobot.studies import convergence as cv

N_MODES = 3


def own_bases(description):
    """{i: modal_basis} of every flexible link: the robot's own shape functions."""
    return {i: cv.modal_basis(lk) for i, lk in enumerate(description.links, 1) if lk.flexible}


def rest_q(robot, angles):
    q = np.zeros(robot.n)
    q[2 : robot.n_rigid] = angles
    return q


# ------------------------------------------------------------- 1. the assembly


@pytest.mark.parametrize("family", ["quasi-comparison", "clamped-free", "orthonormal"])
@pytest.mark.parametrize("name", SHIPPED)
def test_assembly_reproduces_the_kernels(name, family):
    """M(q_rest), K, G's joint columns and d[x_e, y_e]/dq from point masses = the kernels'.

    At rest (q_e = 0) with all angles zero and at random angles, N = 3. M is
    compared entry by entry to the scale ``sqrt(M_ii M_jj)`` of its row and
    column (which bounds |M_ij| for an SPD M). Tolerance 1e-12: both sides are
    sums of positive quadrature terms (a composite 16 x 8 Gauss rule here, the
    64-node rule of the modal integrals there, both converged to ~1e-15 for
    N <= 8, spacerobot.model.modes); measured 7e-15 at N = 3 (2e-12 for the
    orthonormal set at N = 8, whose functions carry the conditioning of their
    QR factor). The joint columns of G are +-1 and -Phi'(L) on both sides:
    equal to 1e-15. The frequencies of the two agree to 1e-10 (measured 4e-14
    locked, 5e-12 free over the shipped robots and families: the eigensolvers
    differ, linear_modes' SVD against Robot's eigh, and the free problem
    carries cond M ~ 1e5).
    """
    d = load_planar(name).with_modes(N_MODES).with_shapes(family)
    robot = Robot(description=d)
    rng = np.random.default_rng(11)
    L = robot.chain.n_links
    for angles in (np.zeros(L + 1), rng.uniform(-2.0, 2.0, L + 1)):
        mine = cv.assemble_rest(d, own_bases(d), angles)
        theirs = cv.robot_rest_model(robot, angles)
        M = theirs.M
        scale = np.sqrt(np.outer(np.diag(M), np.diag(M)))
        assert np.abs(mine.M - M).max() / scale.max() < 1e-12
        assert (np.abs(mine.M - M) / scale).max() < 1e-12
        assert np.abs(mine.K - theirs.K).max() < 1e-12 * np.abs(theirs.K).max()
        assert np.abs(mine.B - theirs.B).max() < 1e-15
        assert np.abs(mine.output - theirs.output).max() < 1e-12
        for i in theirs.tips:
            assert np.abs(mine.tips[i] - theirs.tips[i]).max() < 1e-15
        q = rest_q(robot, angles)
        for locked in (True, False):
            w = robot.natural_frequencies(q, locked=locked)
            np.testing.assert_allclose(cv.linear_modes(mine, locked).omega, w, rtol=1e-10)


def test_assembly_sees_a_wrong_mass():
    """The comparison above can fail: a payload 1 % heavier shows in M far above 1e-12."""
    import dataclasses

    d = load_planar("heavy-payload").with_modes(2)
    heavier = dataclasses.replace(d, payload=dataclasses.replace(d.payload, mass=20.2))
    mine = cv.assemble_rest(heavier, own_bases(heavier))
    M = cv.robot_rest_model(Robot(description=d)).M
    scale = np.sqrt(np.outer(np.diag(M), np.diag(M)))
    assert (np.abs(mine.M - M) / scale).max() > 1e-4


# ------------------------------------------------------ 2. h-convergence


@pytest.mark.parametrize("name", ["dissertation", "one-flexible-arm"])
def test_hermite_elements_converge_at_order_four(name):
    """The first 4 frequencies, locked and free, with E = 10, 20, 40 elements per link.

    Cubic Hermite elements are conforming and the meshes nested, so each
    frequency falls as E grows (Rayleigh-Ritz upper bounds); the error falls
    as h^4, so the differences of successive meshes fall 16x per halving.
    Measured ratios 14.6-16.0 (the h^6 term lowers the coarse ones); asserted
    in (14, 17): order 3 would give 8, order 5 would give 32.
    """
    d = load_planar(name)
    w = {}
    for E in (10, 20, 40):
        rest = cv.reference_model(d, E)
        w[E] = np.concatenate(
            [cv.linear_modes(rest, True).omega[:4], cv.linear_modes(rest, False).omega[:4]]
        )
    d1, d2 = w[10] - w[20], w[20] - w[40]
    assert np.all(d1 > 0) and np.all(d2 > 0), (d1, d2)
    ratio = d1 / d2
    assert np.all((14.0 < ratio) & (ratio < 17.0)), ratio


def test_hermite_basis_is_clamped_and_exact_on_cubics():
    """w(0) = w'(0) = 0 is built in, and a cubic clamped at 0 is represented exactly.

    w = x^2 (3L - x) / L^3 (w(0) = w'(0) = 0, w(L) = 2, w'(L) = 3/L) is in the
    span of one element: its nodal coordinates reproduce it at the Gauss
    points, its curvature 6 (L - x) / L^3, and the tip value and slope read
    by `tip` and `tip_slope`, to rounding.
    """
    link = load_planar("one-flexible-arm").links[0]
    L = link.length
    basis = cv.hermite_basis(link, 7)
    nodes = L * np.arange(1, 8) / 7
    xi = np.empty(14)
    xi[0::2] = nodes**2 * (3 * L - nodes) / L**3
    xi[1::2] = (6 * L * nodes - 3 * nodes**2) / L**3
    x = basis.x
    assert np.abs(xi @ basis.values - x**2 * (3 * L - x) / L**3).max() < 1e-14
    assert np.abs(xi @ basis.curvatures - 6 * (L - x) / L**3).max() < 1e-14
    assert abs(basis.tip @ xi - 2.0) < 1e-15 and abs(basis.tip_slope @ xi - 3.0 / L) < 1e-15
    assert abs(basis.weights.sum() - L) < 1e-13


# ------------------------------------------------ 3. the exact beam with a tip mass


@pytest.mark.parametrize("name", ["one-flexible-arm", "three-link"])
def test_reference_against_the_exact_clamped_beam_with_tip_mass(name):
    """One flexible link, the rest locked: a clamped beam with the later bodies as tip mass.

    Locked, the bodies after the flexible link translate with its tip without
    turning: a point mass (the end-effector's 2 kg). Against the exact roots:
    the 40-element frequencies lie above the exact ones (upper bounds) by
    3e-9 .. 4e-6 (measured), and the reference (Richardson of 80 and 160
    elements) within 1.1e-11 (measured 1.5e-12, 4e-13, 1.5e-12, 1.0e-11):
    asserted 5e-11. A tip mass off by 1 % would move omega_1 by ~1e-4.
    """
    d = load_planar(name)
    i, tip_mass = cv.single_flexible_tip_mass(d)
    assert tip_mass == 2.0
    exact = cv.clamped_tip_mass_frequencies(d.links[i - 1], tip_mass, 4)
    coarse = cv.linear_modes(cv.reference_model(d, 40), True).omega[:4]
    assert np.all(coarse > exact) and np.all(coarse / exact - 1 < 1e-5)
    ref = cv.finite_element_reference(d, 160, manoeuvres=(cv.Manoeuvre(step=0.05),))
    err = np.abs(ref.locked / exact - 1)
    assert err.max() < 5e-11, err


def test_exact_roots_of_the_tip_mass_equation():
    """Without a tip mass the roots are the clamped-free lambda_k of Eq. (2.11).

    1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349: the brentq roots
    to 1e-12 relative (they are refined to a few ulp). With a tip mass the
    frequencies fall.
    """
    link = load_planar("one-flexible-arm").links[0]
    rho, L = link.mass / link.length, link.length
    lam = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
    bare = cv.clamped_tip_mass_frequencies(link, 0.0, 4)
    np.testing.assert_allclose(bare, lam**2 * math.sqrt(link.EI / (rho * L**4)), rtol=1e-10)
    assert np.all(cv.clamped_tip_mass_frequencies(link, 10.0, 4) < bare)


# --------------------------------------------- 4. orthonormal: the same physics


@pytest.mark.parametrize("name", ["dissertation", "one-flexible-arm"])
def test_orthonormal_and_quasi_comparison_give_the_same_frequencies(name):
    """The same span, so the same Ritz frequencies and response; a different conditioning.

    N = 3: every frequency, locked and free, agrees to 1e-12 (measured 1.6e-14
    and 1.6e-13); cond of the arm mass matrix E is 4.0e2 for the
    quasi-comparison set and 1 for the orthonormal one (to 1e-12), and the
    tip responses agree to 1e-10 of their size (measured 5e-12). Clamped-free
    functions at N = 3 span something else: their frequencies differ by more
    than 1e-5 (measured 0.3-0.5: this check can fail).
    """
    d = load_planar(name).with_modes(N_MODES)
    r = {f: Robot(description=d.with_shapes(f)) for f in cv.FAMILIES}
    for locked in (True, False):
        w = {f: robot.natural_frequencies(locked=locked) for f, robot in r.items()}
        np.testing.assert_allclose(w["quasi-comparison"], w["orthonormal"], rtol=1e-12)
        assert np.abs(w["clamped-free"] / w["orthonormal"] - 1).max() > 1e-5
    cond = {
        f: max(np.linalg.cond(a.mass_matrix) for a in robot.model.integrals.values())
        for f, robot in r.items()
    }
    assert 1e2 < cond["quasi-comparison"] < 1e3
    assert abs(cond["orthonormal"] - 1.0) < 1e-12
    man = cv.Manoeuvre(step=1e-2)
    u = {
        f: cv.linear_response(cv.robot_rest_model(r[f]), man)
        for f in ("quasi-comparison", "orthonormal")
    }
    e = cv.response_errors(u["quasi-comparison"], u["orthonormal"])
    assert max(e["tips"].values()) < 1e-10 and e["output"] < 1e-10


# ------------------------------------------------------ 5. the exact response


@pytest.mark.parametrize("ramp", [0.0, 0.2])
def test_linear_response_against_numerical_integration(ramp):
    """The closed form against DOP853 on the full M x'' + K x = b u(t), rigid rows included.

    one-flexible-arm, N = 2, bang-bang of 10 N m on joint 1 (steps, or ramps
    of 0.2 s), 3 s. The integration runs between the switches (u is smooth
    there) at rtol 1e-11, so it is accurate to ~1e-9 of the response; it
    knows nothing of the elimination of the rigid rows or of the modes.
    Measured agreement 1.6e-11 (steps) and 1.1e-11 (ramps) relative to the
    largest tip deflection, 5e-13 and 2e-13 for the output point; asserted 1e-8.
    """
    robot = Robot(description="one-flexible-arm", n_modes=2)
    rest = cv.robot_rest_model(robot)
    man = cv.Manoeuvre(duration=3.0, step=1e-2, ramp=ramp)
    got = cv.linear_response(rest, man)
    n = rest.n
    b = rest.B[:, 0]
    Minv_K = np.linalg.solve(rest.M, rest.K)
    Minv_b = np.linalg.solve(rest.M, b)

    def f(t, y):
        return np.concatenate([y[n:], -Minv_K @ y[:n] + Minv_b * man.torque_at(t)])

    t = man.times()
    breaks = sorted({0.0, 1.0, 2.0, ramp, 1.0 + ramp, 2.0 + ramp, man.duration})
    y, states = np.zeros(2 * n), []
    for a, c in zip(breaks[:-1], breaks[1:]):
        inside = t[(t >= a - 1e-12) & (t < c - 1e-12)]
        sol = scipy.integrate.solve_ivp(
            f, (a, c), y, method="DOP853", rtol=1e-11, atol=1e-14, t_eval=np.append(inside, c)
        )
        states.append(sol.y[:, :-1])
        y = sol.y[:, -1]
    states.append(y[:, None])
    x = np.hstack(states)[:n]
    u = rest.tips[1] @ x
    assert x.shape[1] == t.shape[0]
    scale = np.abs(u).max()
    assert scale > 1e-3  # the manoeuvre does bend the arm
    assert np.abs(got.tips[1] - u).max() < 1e-8 * scale
    p = rest.output @ x
    assert np.abs(got.output - p).max() < 1e-8 * np.abs(p).max()


# ------------------------------------------------------------ 6. end to end


def test_study_end_to_end(tmp_path):
    """A small run (one-flexible-arm, N = 1..3, a 40-element reference) writes its outputs.

    The CSV has one row per family and N and the JSON reads back; the
    quasi-comparison and clamped-free sets coincide at N = 1 (the same
    function, to 1e-12); the locked omega_1 error of the quasi-comparison set
    falls from N = 1 to 3 (measured 4.0e-5, 2.8e-5, 2.9e-6) and is positive
    (an upper bound); the figures are PNG files.
    """
    results = cv.convergence_study(
        robots=("one-flexible-arm",),
        modes=(1, 2, 3),
        elements=40,
        manoeuvres=(cv.Manoeuvre(duration=2.5, step=1e-2), cv.Manoeuvre(step=1e-2, ramp=0.1)),
    )
    paths = cv.write_outputs(results, tmp_path)
    assert {p.name for p in paths} == {cv.TABLE, cv.RESULTS, *FIGURES.values()}
    rows = (tmp_path / cv.TABLE).read_text().splitlines()
    assert len(rows) == 1 + 3 * 3
    back = json.loads((tmp_path / cv.RESULTS).read_text())
    assert back["settings"]["modes"] == [1, 2, 3]
    models = {(m["family"], m["N"]): m for m in back["robots"][0]["models"]}
    a, b = models["quasi-comparison", 1], models["clamped-free", 1]
    assert abs(a["locked_error"][0] - b["locked_error"][0]) < 1e-12
    e = [models["quasi-comparison", N]["locked_error"][0] for N in (1, 2, 3)]
    assert 0 < e[2] < e[1] < e[0], e
    for name in FIGURES.values():
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "quasi-comparison | 3 |" in cv.format_table(results)


def test_command_line(tmp_path, capsys):
    """``python -m spacerobot convergence`` prints the tables and writes the files; bad input
    is one line, exit code 2."""
    from spacerobot.cli.convergence import main

    assert (
        main(
            [
                "--out",
                str(tmp_path),
                "--robots",
                "one-flexible-arm",
                "--modes",
                "1 2",
                "--families",
                "clamped-free",
                "--elements",
                "20",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "| clamped-free | 2 |" in out and (tmp_path / cv.TABLE).exists()
    assert main(["--out", str(tmp_path), "--modes", "9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --modes: N = 9: expected an int in 1..8"]


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda d: cv.hermite_basis(d.links[1], 4), "expected a flexible link"),
        (lambda d: cv.hermite_basis(d.links[0], 0), "elements = 0"),
        (lambda d: cv.modal_basis(d.links[0], 9), "n_modes = 9"),
        (lambda d: cv.assemble_rest(d, {}), "expected one LinkBasis for each flexible link"),
        (lambda d: cv.assemble_rest(d, own_bases(d), [0.0]), "angles"),
        (lambda d: cv.finite_element_reference(d, 10), "elements = 10"),
        (lambda d: cv.Manoeuvre(ramp=2.0), "ramp = 2.0"),
        (lambda d: cv.Manoeuvre(duration=1.0), "duration = 1.0"),
        (lambda d: cv.Manoeuvre(joint=0), "joint = 0"),
        (
            lambda d: cv.linear_response(cv.reference_model(d, 4), cv.Manoeuvre(joint=3)),
            "joint = 3",
        ),
        (lambda d: cv.clamped_tip_mass_frequencies(d.links[0], -1.0), "tip_mass = -1.0"),
        (lambda d: cv.convergence_study(families=("hermite",)), "shapes = 'hermite'"),
        (lambda d: cv.convergence_study(modes=()), "modes = ()"),
    ],
)
def test_bad_input(call, message):
    """Each bad input raises one clear error naming the value and what was expected."""
    d = load_planar("one-flexible-arm")
    with pytest.raises((ParameterError, ValueError), match=None) as exc:
        call(d)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)
