"""The articulated-body forward dynamics (`spacerobot.model.spatial.articulated`) against the
mass matrix's (`dynamics.forward`), docs/spatial.md §4."""

import numpy as np
import pytest
from spatial_refs import random_flexible_chain, random_rigid_chain, random_state

from spacerobot.model.robot import Robot
from spacerobot.model.spatial import articulated, dynamics


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def both(robot, q, nu, u):
    """(dynamics.forward, forward_articulated) at (q, nu, u), each True."""
    A = robot.model.arrays
    a, b = np.empty(robot.nv), np.empty(robot.nv)
    assert dynamics.forward(q, nu, u, A, dynamics.workspace(robot.model), a)
    assert articulated.forward_articulated(q, nu, u, A, articulated.workspace(robot.model), b)
    return a, b


def sampled(rng, robot, size, scale, states):
    """`states` random states (q, nu, x), every rate, deflection and x (`size` normal draws
    times `scale`: inputs or accelerations) nonzero, each with the states that leave out the
    rates, x or the deflections (so that a test can check that each of the three matters)."""
    L = robot.model.n_links
    for _ in range(states):
        q, nu = random_state(rng, robot, rate=0.7, deflection=0.05)
        x = rng.normal(size=size) * scale
        without = [(q, 0.0 * nu, x), (q, nu, 0.0 * x)]
        if robot.model.n_elastic:
            q0 = q.copy()
            q0[7 + L :] = 0.0
            without.append((q0, nu, x))
        yield (q, nu, x), without


def check(robot, rng, tol, states=3):
    """forward_articulated equals forward to `tol` relative at random states with every
    rate, deflection and input nonzero, and each of the three moves nudot far beyond `tol`
    (so that a velocity product, K q or G u dropped or wrong in the recursion shows).
    Returns the worst difference."""
    worst = 0.0
    for state, without in sampled(rng, robot, robot.nu, 5.0, states):
        a, b = both(robot, *state)
        worst = max(worst, rel(b, a))
        for other in without:
            assert rel(both(robot, *other)[1], a) > 1e6 * tol
    assert worst < tol, worst
    return worst


@pytest.mark.parametrize("n_links", [1, 3, 7])
def test_equals_forward_on_random_rigid_chains(n_links):
    rng = np.random.default_rng(40 + n_links)
    robot = Robot(description=random_rigid_chain(rng, n_links))
    print(n_links, "links:", check(robot, rng, 1e-12))


@pytest.mark.parametrize("torsion", [True, False])
def test_equals_forward_on_random_flexible_chains_and_their_rigid_limits(torsion):
    rng = np.random.default_rng(50 + torsion)
    description = random_flexible_chain(rng, torsion)
    print("flexible:", check(Robot(description=description), rng, 1e-12))
    print("rigid limit:", check(Robot(description=description.rigid_limit()), rng, 1e-12))


# light bodies on flexible tips make M ill-conditioned (about 1e6 with the booms' earlier
# clamped-free shapes, where the mass matrix's Cholesky solve was itself 1e-12 to 2.5e-12
# from the exact solution of its own M): the two agree to a few 1e-12 there at worst; so do
# the dissertation's arms at 4 shapes per plane (cond M 2.0e6 at rest, 4.6e5 at 3 shapes)
@pytest.mark.parametrize(
    "name, tol",
    [("spatial-dissertation", 1e-11), ("seven-joint-booms", 1e-11), ("tilted-arms", 1e-11)],
)
def test_equals_forward_on_the_shipped_robots_and_their_rigid_limits(name, tol):
    rng = np.random.default_rng(60)
    robot = Robot(description=name)
    print(name, check(robot, rng, tol))
    print("rigid limit:", check(Robot(description=robot.description.rigid_limit()), rng, 1e-12))


def test_a_state_without_a_positive_pivot_is_refused():
    robot = Robot(description="spatial-dissertation")
    q, nu = random_state(np.random.default_rng(1), robot)
    q[7] = np.nan
    out = np.empty(robot.nv)
    W = articulated.workspace(robot.model)
    assert not articulated.forward_articulated(q, nu, np.zeros(robot.nu), robot.model.arrays, W,
                                               out)  # fmt: skip


def inverse_against_mass_matrix(robot, rng, tol, states=3):
    """newton_euler equals M nudot + h (`dynamics.mass_and_bias`) to `tol` relative at random
    states with every rate, deflection and acceleration nonzero, and leaving out the rates,
    the deflections or the accelerations moves tau far beyond `tol` (a velocity product or a
    tip term dropped in the recursion shows). Returns the worst difference."""
    A = robot.model.arrays
    W, AW = dynamics.workspace(robot.model), articulated.workspace(robot.model)
    tau = np.empty(robot.nv)

    def expected(q, nu, a):
        dynamics.mass_and_bias(q, nu, A, W)
        return W.M @ a + W.h

    worst = 0.0
    for (q, nu, a), without in sampled(rng, robot, robot.nv, 1.0, states):
        ref = expected(q, nu, a)
        articulated.newton_euler(q, nu, a, A, AW, tau)
        worst = max(worst, rel(tau, ref))
        for other in without:
            assert rel(expected(*other), ref) > 1e6 * tol
    assert worst < tol, worst
    return worst


@pytest.mark.parametrize("torsion", [True, False])
def test_newton_euler_is_the_mass_matrix_times_the_accelerations_plus_the_bias(torsion):
    """On random flexible chains and their rigid limits, and on a rigid chain of 7 links."""
    rng = np.random.default_rng(70 + torsion)
    description = random_flexible_chain(rng, torsion)
    print("flexible:", inverse_against_mass_matrix(Robot(description=description), rng, 1e-13))
    rigid = Robot(description=description.rigid_limit())
    print("rigid limit:", inverse_against_mass_matrix(rigid, rng, 1e-13))
    chain = Robot(description=random_rigid_chain(rng, 7))
    print("7 rigid links:", inverse_against_mass_matrix(chain, rng, 1e-13))


@pytest.mark.parametrize("name", ["spatial-dissertation", "seven-joint-booms", "tilted-arms"])
def test_newton_euler_on_the_shipped_robots(name):
    rng = np.random.default_rng(80)
    print(name, inverse_against_mass_matrix(Robot(description=name), rng, 1e-13))
