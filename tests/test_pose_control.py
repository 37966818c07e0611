"""The spatial Chapter 4 scheme (spacerobot.control.pose): it reduces to the planar scheme in
the plane, and its DARE keeps the planar loop's residual contract off the plane."""

import math

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.control.pose import (
    PoseController,
    PoseSettings,
    SpatialTarget,
    from_planar_scenario,
)
from spacerobot.model.spatial.embedding import PlanarEmbedding
from spacerobot.simulation import load_scenario
from spacerobot.simulation import simulate as simulate_planar
from spacerobot.simulation.spatial import simulate

#: Short horizons: the claims hold sample by sample, so a tenth of a second shows them
#: (docs/spatial_control.md gives the 5 s figures and their command).
DURATION = 0.2

#: The spatial dissertation robot's modes per bending plane (its file; docs/convergence.md,
#: "Spatial robots"): the planar N whose robot its in-plane motion is.
N = 4


def _case1(law, delta):
    """Sec. 4.3 case 1 at N = 4 per plane, planar and spatial, with the same law."""
    sc = load_scenario("unknown-case1")
    for key, value in (
        ("robot.n_modes", N), ("tracking.law", law), ("tracking.delta", [delta] * 3),
        ("simulation.duration", DURATION),
    ):  # fmt: skip
        sc = sc.override(key, value)
    planar = simulate_planar(sc)
    robot = Robot(description="spatial-dissertation")
    assert robot.description.links[0].bending_y.modes == N
    embed = PlanarEmbedding(sc.robot, robot.description)
    settings, target, q0 = from_planar_scenario(sc, robot)
    spatial = simulate(
        robot, PoseController(robot, settings, target), DURATION, q0=q0,
        substeps=sc.simulation.substeps,
    )  # fmt: skip
    inputs = np.array([embed.inputs(F) for F in planar.F[: len(spatial.u)]])
    return planar, spatial, inputs


@pytest.mark.parametrize("law, delta", [("original", 20.0), ("modified", 0.0)])
def test_in_the_plane_the_spatial_scheme_is_the_planar_one(law, delta):
    """Laws that do not switch (the original; the modified with delta = 0): the in-plane
    errors equal the planar run's to 1e-10 and the inputs to 1e-8 of their peak (the
    partitions' central differences), and the out-of-plane errors and inputs are 0."""
    planar, spatial, inputs = _case1(law, delta)
    assert spatial.success and planar.success
    e = spatial.logs["e"]
    k = len(e)
    assert k == round(DURATION / 1e-3)
    in_plane = np.abs(e[:, [0, 1, 5]] - planar.e[:k]).max()
    print(f"{law}: in-plane errors differ by {in_plane:.2e}")
    assert in_plane < 1e-10
    assert np.all(e[:, [2, 3, 4]] == 0.0)
    peak = np.maximum(np.abs(inputs).max(axis=0), 1e-300)
    relative = np.abs(spatial.u - inputs).max(axis=0) / peak
    print(f"{law}: inputs differ by {relative.max():.2e} of their peaks")
    assert relative.max() < 1e-8
    names = Robot(description="spatial-dissertation").input_names()
    out_of_plane = [2, 3, 4] + [i for i, n in enumerate(names) if "z_" in n]
    assert len(out_of_plane) == 3 + 2 * N
    assert np.all(spatial.u[:, out_of_plane] == 0.0)


def test_off_the_plane_the_gain_is_within_1e_6_of_a_converged_solution_at_every_sample():
    """The spatial dissertation robot tracking a target that moves along z and tumbles about
    a tilted axis: at every sample the gain applied is within 1e-6 (relative) of the gain
    of a fully converged DARE solution (the planar loop's contract)."""
    robot = Robot(description="spatial-dissertation")
    embed = PlanarEmbedding(Robot(N).description, robot.description)
    q0 = embed.configuration(
        np.r_[0.0, -15.0, 0.0, 0.5 * math.pi, 1.5, 0.25 * math.pi, [0.01] * 2 * N]
    )
    target = SpatialTarget(
        offset=(0.0, 10.0, 0.0), amplitude=(10.0, 10.0, 1.0), frequency=(math.pi / 10,) * 3,
        phase=(0.0, 0.0, 0.5 * math.pi),
        axis=(math.sin(0.5), 0.0, math.cos(0.5)), spin=3 * math.pi / 20,
    )  # fmt: skip
    settings = PoseSettings(prescribed=("wz", "th1d", "th2d"), check_gain=True)
    result = simulate(robot, PoseController(robot, settings, target), 0.1, q0=q0, substeps=4)
    assert result.success
    assert np.abs(result.logs["e"][:, 2]).max() > 0.1  # off the plane
    worst = result.logs["gain_error"].max()
    print(f"worst relative gain error over {len(result.u)} samples: {worst:.1e}")
    assert worst < 1e-6


def _vertical(description):
    """The spatial dissertation robot turned into the x-z plane: every joint about y, the
    mount at z = -2.5, so that the in-plane bending is bending_z and the joints take its
    tip slopes (the controller's coordinates of docs/spatial_control.md §2 off the
    trivial case). A planar (x, y) is (x, -z) there, and eta_z = -eta_y."""
    import dataclasses

    from spacerobot.model.spatial.description import Joint

    links = tuple(
        dataclasses.replace(
            lk,
            joint=Joint(
                axis=(0.0, 1.0, 0.0), position=(0.0, 0.0, -2.5) if i == 0 else lk.joint.position
            ),
        )
        for i, lk in enumerate(description.links)
    )
    return dataclasses.replace(description, links=links, name="vertical")


def test_in_a_vertical_plane_the_spatial_scheme_is_the_planar_one_turned():
    """Case 1 (the default sliding law) in the x-z plane: the errors are the planar run's
    turned, to 1e-10, and the out-of-plane ones 0."""
    import dataclasses

    sc = load_scenario("unknown-case1").override("robot.n_modes", N)
    sc = sc.override("simulation.duration", DURATION)
    planar = simulate_planar(sc)
    flat = Robot(description="spatial-dissertation")
    robot = Robot(description=_vertical(flat.description))
    settings, tg, q = from_planar_scenario(sc, flat)
    q0 = q.copy()
    q0[1], q0[2] = 0.0, -q[1]
    th0 = 2 * math.atan2(q[6], q[3])
    q0[3:7] = [math.cos(th0 / 2), 0.0, math.sin(th0 / 2), 0.0]
    names = robot.coordinate_names()
    for i, n in enumerate(names):
        if n.startswith("eta") and "y" in n:
            q0[i], q0[names.index(n.replace("y", "z"))] = 0.0, -q[i]
    target = dataclasses.replace(
        tg, offset=(tg.offset[0], 0.0, -tg.offset[1]),
        amplitude=(tg.amplitude[0], 0.0, -tg.amplitude[1]),
        frequency=(tg.frequency[0], 0.0, tg.frequency[1]), phase=(tg.phase[0], 0.0, tg.phase[1]),
        rate=(tg.rate[0], 0.0, -tg.rate[1]), attitude=(tg.attitude[0], 0.0, tg.attitude[3], 0.0),
        axis=(0.0, 1.0, 0.0),
    )  # fmt: skip
    settings = dataclasses.replace(settings, prescribed=("wy", "th1d", "th2d"))
    result = simulate(robot, PoseController(robot, settings, target), DURATION, q0=q0, substeps=4)
    assert result.success
    e = result.logs["e"]
    turned = np.c_[e[:, 0], -e[:, 2], e[:, 4]]
    difference = np.abs(turned - planar.e[: len(e)]).max()
    print(f"vertical plane: errors differ from the planar run's by {difference:.1e}")
    assert difference < 1e-10
    assert np.all(e[:, [1, 3, 5]] == 0.0)
