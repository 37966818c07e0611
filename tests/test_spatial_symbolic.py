"""The recursion against the whole chain's equations derived by brute force (docs/spatial.md §4).

`derive.spatial.full.full_chain` writes the kinetic energy of a small chain in the
coordinates p = [r, Z-Y-X Euler angles, joint angles, eta] from its closed-form
kinematics and differentiates it (Lagrange's equations); no Jacobian, bias acceleration or
tip-rate map of the recursion is used. With ``nu = B(p) pdot`` the two must agree exactly:

    M_p = B^T M B ,        h_p = B^T (M Bdot pdot + h) .

The chains: a base, a flexible link (one bending mode in each plane and one torsion mode)
and a rigid link at its tip; and the same with a rigid link between the base and the
flexible one. Joint axes and frames are arbitrary, the states have deflections of about
0.05 and every rate nonzero, so that the tip's rotation and its rates enter every term.
"""

import numpy as np
import pytest
from spatial_refs import random_inertia, random_joint

from derive.spatial.full import euler_matrix, full_chain
from spacerobot.model.robot import Robot
from spacerobot.model.spatial.description import (
    Bending,
    SpatialBase,
    SpatialDescription,
    SpatialLink,
    Torsion,
)
from spacerobot.model.spatial.dynamics import quaternion_matrix

#: Largest relative disagreement: max |difference| / max |entry|.
TOL = 1e-12
STATES = 3


def boom_chain(rng, shoulder):
    """[rigid shoulder,] flexible boom (bending_y 1, bending_z 1, torsion 1), rigid hand."""
    base = SpatialBase(mass=40.0, centre=tuple(rng.normal(size=3) * 0.2),
                       inertia=random_inertia(rng, 30.0))  # fmt: skip
    links = []
    if shoulder:
        links.append(SpatialLink(False, 3.0, 1.0, random_joint(rng, False),
                                 centre=(0.4, 0.1, -0.1), inertia=random_inertia(rng, 0.5),
                                 name="shoulder"))  # fmt: skip
    links.append(SpatialLink(True, 20.0, 5.0, random_joint(rng, False),
                             bending_y=Bending(EI=3e3, modes=1),
                             bending_z=Bending(EI=5e3, modes=1),
                             torsion=Torsion(GJ=2e3, inertia=0.3, modes=1),
                             name="boom"))  # fmt: skip
    links.append(SpatialLink(False, 4.0, 1.0, random_joint(rng, True), centre=(0.5, 0.0, 0.1),
                             inertia=random_inertia(rng, 0.6), name="hand"))  # fmt: skip
    return SpatialDescription(base=base, links=tuple(links), name="boom chain")


@pytest.fixture(scope="module", params=["S-F1.1.1-R", "S-R-F1.1.1-R"])
def case(request):
    """(robot, full chain, states [(p, pdot)]) of one chain, derived once."""
    shoulder = request.param.startswith("S-R-")
    rng = np.random.default_rng(20 + shoulder)
    d = boom_chain(rng, shoulder)
    chain = full_chain(d)
    robot = Robot(description=d)
    assert chain.n == robot.nv and d.key == request.param
    states = []
    L = d.n_links
    for _ in range(STATES):
        p = np.concatenate([
            rng.normal(size=3),
            [rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)],
            rng.uniform(-np.pi, np.pi, L),
            rng.normal(size=d.n_elastic) * 0.05,
        ])  # fmt: skip
        states.append((p, rng.normal(size=chain.n)))
    return robot, chain, states


def relative(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_configuration_of_euler_angles(case):
    """q's quaternion turns the base as R0 = Rz(psi) Ry(theta) Rx(phi) does."""
    _, chain, states = case
    for p, _ in states:
        q = chain.configuration(p)
        R = np.empty((3, 3))
        quaternion_matrix(np.ascontiguousarray(q[3:7]), R)
        assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-15
        assert np.abs(R - euler_matrix(*p[3:6])).max() < 1e-14


def test_energy(case):
    """T of the closed-form kinematics is 1/2 nu^T M nu of the recursion's M."""
    robot, chain, states = case
    for p, pdot in states:
        nu = chain.speeds(p, pdot)
        T = chain.energy(p, pdot)
        err = abs(robot.kinetic_energy(chain.configuration(p), nu) - T) / T
        assert err < TOL, f"T: relative difference {err:.2e}"


def test_mass_matrix(case):
    """M_p = B^T M B."""
    robot, chain, states = case
    for p, _ in states:
        B = chain.rate_map(p)
        M = robot.mass_matrix(chain.configuration(p))
        err = relative(B.T @ M @ B, chain.mass(p))
        assert err < TOL, f"M: relative difference {err:.2e}"


def test_velocity_term(case):
    """h_p = B^T (M Bdot pdot + h): the Coriolis, centrifugal and gyroscopic forces, the tip's
    rotation rates among them."""
    robot, chain, states = case
    for p, pdot in states:
        q, B = chain.configuration(p), chain.rate_map(p)
        nu = B @ pdot
        M, h = robot.mass_matrix(q), robot.velocity_term(q, nu)
        hp = chain.bias(p, pdot)
        assert np.abs(hp).max() > 1.0  # the rates are not negligible
        err = relative(B.T @ (M @ chain.rate_map_bias(p, pdot) + h), hp)
        assert err < TOL, f"h: relative difference {err:.2e}"


def test_check_sees_the_tip(case):
    """The comparison fails when the recursion's tip frame is off: a tip rotation per unit
    eta 1e-6 larger (relative) than the symbolic chain's moves M and h far above TOL."""
    robot, chain, states = case
    A = robot.model.arrays
    tip = A.tip_rotation * (1 + 1e-6)
    tip.flags.writeable = False  # as the model's: the compiled recursion's types, no compiling
    wrong = Robot(description=robot.description)
    wrong.model.arrays = A._replace(tip_rotation=tip)
    p, pdot = states[0]
    q, B = chain.configuration(p), chain.rate_map(p)
    nu = B @ pdot
    M, h = wrong.mass_matrix(q), wrong.velocity_term(q, nu)
    assert relative(B.T @ M @ B, chain.mass(p)) > 1e3 * TOL
    assert relative(B.T @ (M @ chain.rate_map_bias(p, pdot) + h), chain.bias(p, pdot)) > 1e3 * TOL
