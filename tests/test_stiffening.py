"""The stiffening option (docs/model.md §11): foreshortening and geometric stiffening.

Checked from first principles on chains with it on: the kinetic energy against a
direct sum over the bodies with the foreshortened kinematics (equal to rounding, where
the linear model misses it at second order in the deflection), M SPD, Mdot - 2C skew,
energy conserved at RK4's order, the rigid limit; and on the spin-up benchmark against
the independent ANCF reference (``spacerobot.studies.spinup``).
"""

import dataclasses
import math

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss
from test_physics import assert_energy_drift_order_4, rigid_points, robot_state

import spacerobot
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.chain import Chain, Link
from spacerobot.model.description import SHIPPED, Description, load_planar
from spacerobot.model.modes import shape_functions
from spacerobot.simulation.scenario import Scenario, load_scenario
from spacerobot.studies import spinup

N_MODES = 3


@pytest.fixture(scope="module", params=("dissertation", "three-link"))
def pair(request, asymmetric):
    """(stiffened, linear) robots of one description, N = 3 (the asymmetric dissertation
    robot, and a chain of three links with a flexible middle)."""
    if request.param == "dissertation":
        d = Description.dissertation(n_modes=N_MODES, **asymmetric)
    else:
        d = load_planar(request.param).with_modes(N_MODES)
    return (
        spacerobot.Robot(description=d.with_stiffening()),
        spacerobot.Robot(description=d),
    )


def test_the_key_names_the_stiffening():
    chain = Chain((Link(5), Link(5), Link(0)), stiffening=True)
    assert chain.key == "F5-F5-R-GS" and Chain.from_key(chain.key) == chain
    assert Chain.from_key("F5-F5-R").stiffening is False
    assert Description.dissertation().chain.key == "F5-F5-R"
    with pytest.raises(ValueError, match="stiffening = 1"):
        Chain((Link(1),), stiffening=1)


def test_the_option_is_read_from_a_description_and_a_scenario(tmp_path):
    beam = {"type": "flexible", "mass": 1, "length": 1, "EI": 1, "modes": 1}
    d = Description.from_dict({"base": {}, "link": [beam], "stiffening": True})
    assert d.stiffening and d.chain.key == "F1-GS"
    with pytest.raises(ParameterError, match="stiffening = 'yes': expected true or false"):
        Description.from_dict({"base": {}, "link": [beam], "stiffening": "yes"})
    s = load_scenario("unknown-case2").override("robot.stiffening", True)
    assert s.robot.stiffening and s.robot.preset and s.robot.chain.key == "F5-F5-R-GS"
    assert s.to_dict()["robot"]["stiffening"] is True
    assert Scenario.from_dict(s.to_dict()).robot == s.robot
    with pytest.raises(ScenarioError, match="robot.stiffening = 2: expected true or false"):
        load_scenario("unknown-case2").override("robot.stiffening", 2)


def test_the_constants_extend_the_linear_ones(pair):
    stiff, lin = pair
    a, b = stiff.model.kernels.constants, lin.model.kernels.constants
    assert set(b) < set(a)
    value = dict(zip(a, stiff.model.p))
    assert np.array_equal([value[k] for k in b], lin.model.p)


# ------------------------------------------------------------- kinematics by hand


def foreshortened_energy(robot, q, qd, nodes=60):
    """1/2 sum m |V|^2 over the bodies, each flexible link's points at
    root + C [x - 1/2 xi^T H(x) xi, w(x)] with H(x) = int_0^x Phi' Phi'^T ds (by a
    Gauss rule on [0, x] for each node): the exact energy of the foreshortened
    kinematics, to every order in xi."""
    d = robot.description
    nr = robot.n_rigid
    th, thd = q[2:nr], qd[2:nr]
    rot = lambda a: np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])  # noqa: E731
    SKEW = np.array([[0.0, -1.0], [1.0, 0.0]])
    C = [rot(a) for a in th]
    slices = robot.chain.elastic_slices()
    T = 0.0

    def rigid(m, S, I, refd, k):
        mk, rk = rigid_points(m, S, I)
        return sum(
            0.5 * mm * np.sum((refd + thd[k] * SKEW @ C[k] @ r) ** 2) for mm, r in zip(mk, rk)
        )

    b = d.base
    T += rigid(b.mass, list(b.first_moment), b.inertia, qd[0:2], 0)
    rootd = qd[0:2] + thd[0] * SKEW @ C[0] @ np.array([0.0, b.mount])
    t, w = leggauss(nodes)
    ts, ws = leggauss(40)
    for k, link in enumerate(d.links, start=1):
        L = link.length
        if not link.flexible:
            T += rigid(link.mass, [link.first_moment, 0.0], link.inertia, rootd, k)
            if k == len(d.links) and d.payload is not None:
                p = d.payload
                T += rigid(p.mass, [p.mass * L, 0.0], p.inertia + p.mass * L * L, rootd, k)
            rootd = rootd + thd[k] * SKEW @ C[k] @ np.array([L, 0.0])
            continue
        N, shapes = link.n_modes, link.shapes
        xi, xid = q[slices[k]], qd[slices[k]]

        def H(x, N=N, L=L, shapes=shapes):
            s = 0.5 * x * (ts + 1.0)
            dphi = shape_functions(N, s, L, derivative=1, family=shapes)
            return (dphi * (0.5 * x * ws)) @ dphi.T

        x = np.append(0.5 * L * (t + 1.0), L)
        weights = np.append(0.5 * L * w * (link.mass / L), 0.0)
        phi = shape_functions(N, x, L, family=shapes)
        for j in range(len(x)):
            Hx = H(x[j])
            r = np.array([x[j] - 0.5 * xi @ Hx @ xi, xi @ phi[:, j]])
            rd = np.array([-xi @ Hx @ xid, xid @ phi[:, j]])
            v = rootd + thd[k] * SKEW @ C[k] @ r + C[k] @ rd
            T += 0.5 * weights[j] * (v @ v)
        rootd = v  # the last node is the tip (weight 0)
    return T


def test_kinetic_energy_is_the_foreshortened_kinematics_one(pair):
    """T = 1/2 qd^T M qd equals the direct sum to rounding at deflections of 1-10 % of the
    links; the linear model misses it by O(e^2) when the deflections scale by e."""
    stiff, lin = pair
    rng = np.random.default_rng(11)
    nr = stiff.n_rigid
    for _ in range(3):
        q, qd = robot_state(rng, stiff, xi_scale=0.1, rate_scale=0.5)
        exact = foreshortened_energy(stiff, q, qd)
        assert abs(stiff.kinetic_energy(q, qd) - exact) <= 1e-11 * exact
    errors = []
    for e in (0.02, 0.01, 0.005):
        qe, qde = q.copy(), qd.copy()
        qe[nr:] *= e
        qde[nr:] *= e
        errors.append(abs(lin.kinetic_energy(qe, qde) - foreshortened_energy(stiff, qe, qde)))
    assert all(3.0 < errors[i] / errors[i + 1] < 5.0 for i in range(2)), errors


def test_mass_matrix_spd_and_mdot_minus_2c_skew(pair):
    stiff, _ = pair
    rng = np.random.default_rng(12)
    h = 1e-4
    for _ in range(5):
        q, qd = robot_state(rng, stiff, xi_scale=0.2, rate_scale=1.0)
        M = stiff.mass_matrix(q)
        assert np.abs(M - M.T).max() <= 1e-14 * np.abs(M).max()
        lam = np.linalg.eigvalsh(M)
        assert lam.min() > 1e-10 * lam.max(), lam
        Mdot = (stiff.mass_matrix(q + h * qd) - stiff.mass_matrix(q - h * qd)) / (2 * h)
        S = Mdot - 2 * stiff.coriolis_matrix(q, qd)
        assert np.abs(S + S.T).max() < 1e-6 * np.abs(Mdot).max()


def test_the_rigid_limit_is_the_linear_model(pair):
    """With no deflection the stiffening's terms (quadratic in xi) vanish from M, and with
    no elastic motion from h: both models agree there, to rounding."""
    stiff, lin = pair
    rng = np.random.default_rng(13)
    nr = stiff.n_rigid
    for _ in range(3):
        q, qd = robot_state(rng, stiff)
        q[nr:] = 0.0
        qd[nr:] = 0.0
        M = lin.mass_matrix(q)
        assert np.abs(stiff.mass_matrix(q) - M).max() <= 1e-13 * np.abs(M).max()
        h = lin.velocity_term(q, qd)
        assert np.abs(stiff.velocity_term(q, qd) - h).max() <= 1e-12 * np.abs(h).max()
    assert np.array_equal(stiff.model.K, lin.model.K)


def test_energy_conservation_rk4_order(pair):
    assert_energy_drift_order_4(pair[0])


def test_the_loops_over_p_and_q_are_the_symbolic_terms(pair):
    """The kernels add the cubic and quartic inertia terms by loops over P and Q
    (spacerobot.model.shortening); SymPy's Lagrange equations of the whole energy, those
    terms written out, give the same M, h and C to rounding, on both chains of `pair`."""
    sp = pytest.importorskip("sympy")
    from derive.lagrange import Lagrange
    from derive.symbols import Symbols

    stiff, _ = pair
    s = Symbols(stiff.chain)
    lag = Lagrange(s, quartic=True)
    full = sp.lambdify(
        list(s.q) + list(s.qd) + s.constants(),
        [lag.mass_matrix, lag.velocity_term, lag.coriolis_matrix],
        "numpy",
        cse=True,
    )
    rng = np.random.default_rng(14)
    for _ in range(3):
        q, qd = robot_state(rng, stiff, xi_scale=0.3, rate_scale=1.0)
        M, h, C = (np.array(x, dtype=float) for x in full(*q, *qd, *stiff.model.p))
        for kernel, exact in ((stiff.mass_matrix(q), M), (stiff.coriolis_matrix(q, qd), C)):
            assert np.abs(kernel - exact).max() <= 1e-14 * np.abs(exact).max()
        h = h.reshape(-1)
        assert np.abs(stiff.velocity_term(q, qd) - h).max() <= 1e-14 * np.abs(h).max()


# ------------------------------------------------------------------- the spin-up


def test_spin_up_stiffened_follows_the_reference_and_linear_diverges():
    """8 s of the spin-up (the tip's largest deflection is at about 7 s): the stiffened
    model within 1 % of the reference's peak, the linear one several times beyond it."""
    ref = spinup.ancf_response(8.0, elements=6, every=4000)
    stiff = spinup.model_response(spinup.hub_beam(n_modes=4), ref.t)
    lin = spinup.model_response(spinup.hub_beam(n_modes=4, stiffening=False), ref.t)
    first = spinup.model_response(spinup.hub_beam(n_modes=4), ref.t, first_order=True)
    peak = np.abs(ref.tip_deflection).max()
    assert 0.4 < peak < 0.8  # the beam bends back by about half a metre
    worst = np.abs(stiff.tip_deflection - ref.tip_deflection).max()
    assert worst < 1e-2 * peak
    # without the inertia terms of third and fourth order it is closer still (docs/spinup.md)
    assert np.abs(first.tip_deflection - ref.tip_deflection).max() < 0.5 * worst
    # the reference also stretches (EA is finite: 1.6e-4 m at 8 s), the model does not
    assert np.abs(stiff.tip_axial - ref.tip_axial).max() < 3e-2 * np.abs(ref.tip_axial).max()
    assert abs(lin.tip_deflection[-1]) > 2.5 * abs(ref.tip_deflection[-1])


def test_spin_up_bad_input_is_named():
    with pytest.raises(ParameterError, match="elements = 0"):
        spinup.ancf_response(1.0, elements=0)
    with pytest.raises(ParameterError, match="increasing sample times"):
        spinup.model_response(spinup.hub_beam(n_modes=1), [1.0, 0.5])
    with pytest.raises(ParameterError, match="expected a hub and one link"):
        spinup.model_response(Description.dissertation(n_modes=1), [0.0, 0.1])
    with pytest.raises(ParameterError, match="first_order = True needs the stiffening"):
        spinup.model_response(
            spinup.hub_beam(n_modes=1, stiffening=False), [0, 1], first_order=True
        )


def test_the_link_layout_is_the_kernels_own(pair):
    """`shortening.link_layout` finds the arguments the generated epilogues pass."""
    import inspect
    import re

    from spacerobot.model import shortening

    stiff, lin = pair
    source = inspect.getsource(stiff.model.kernels.mass_matrix.py_func)
    calls = re.findall(r"add_mass_matrix\(q, p, M, ([\d, ]+)\)", source)
    assert len(calls) == sum(link.flexible for link in stiff.chain.links) > 0
    expected = [tuple(int(x) for x in c.split(",")) for c in calls]
    assert shortening.link_layout(stiff.chain, stiff.model.kernels.constants) == expected
    assert shortening.link_layout(lin.chain, lin.model.kernels.constants) == []


def test_description_helpers_keep_the_option():
    d = Description.dissertation(n_modes=2).with_stiffening()
    assert d.with_modes(3).stiffening and dataclasses.replace(d, name="x").stiffening
    assert d.digest() != d.with_stiffening(False).digest()


def test_the_stiffened_dissertation_robot_ships_at_n_3_and_5(tmp_path, monkeypatch):
    """At N = 3 and 5 the stiffened dissertation robot's kernels are generated/s{N} (no
    derivation on a first use, whatever its numbers); at another N they are derived."""
    from spacerobot import generated
    from spacerobot.model import build

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # an empty cache
    for n in (3, 5):
        d = Description.dissertation(n_modes=n).with_stiffening()
        assert not build.needs_derivation(d.chain) and not build.needs_later(d.chain)
        module = build.chain_module(d.chain)
        assert module.__name__ == f"spacerobot.generated.s{n}" and module.CHAIN == d.chain.key
    four = Description.dissertation(n_modes=4).with_stiffening().chain
    assert build.needs_derivation(four)
    with pytest.raises(ValueError, match=r"n_modes = 4 with the stiffening: .*\(3, 5\)"):
        generated.load(4, stiffening=True)


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_description_with_the_option(name):
    """Every shipped description, N = 1 (small kernels): T to rounding against the
    foreshortened kinematics, at deflections of 10 % of the links, and M SPD."""
    robot = spacerobot.Robot(description=load_planar(name).with_modes(1).with_stiffening())
    assert robot.chain.key.endswith("-GS")
    rng = np.random.default_rng(14)
    for _ in range(3):
        q, qd = robot_state(rng, robot, xi_scale=0.1, rate_scale=0.5)
        exact = foreshortened_energy(robot, q, qd)
        assert abs(robot.kinetic_energy(q, qd) - exact) <= 1e-11 * exact
        assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() > 0.0


def test_the_stiffening_study_gives_the_tables_of_the_docs():
    """What ``python -m spacerobot stiffening`` prints, at N = 3 (the command derives N = 5
    too, minutes on a first use; its docs entry is only parsed): at rest the frequencies
    are the linear model's (the option's terms vanish there); in the free transient the
    end-effectors part as docs/model.md's table says (4.33e-6 m at 0.04 rad/s, 1.76e-4 m at
    0.1 rad/s, over 1.75 m and 4.43 m of travel)."""
    from spacerobot.studies import stiffening

    lin, stiff = stiffening.frequencies(N_MODES)
    np.testing.assert_allclose(stiff, lin, rtol=1e-9)
    rows = stiffening.transient_table((N_MODES,), rates=(0.04, 0.1))
    (_, _, travel1, _, ee1, _, _), (_, _, travel2, _, ee2, _, _) = rows
    assert travel1 == pytest.approx(1.75, abs=5e-3) and travel2 == pytest.approx(4.43, abs=5e-3)
    assert ee1 == pytest.approx(4.33e-6, rel=5e-3) and ee2 == pytest.approx(1.76e-4, rel=5e-3)
    assert "| 3 | 0.04 | 1.75 |" in stiffening.format_tables((lin, stiff), rows)
