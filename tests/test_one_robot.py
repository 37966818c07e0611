"""One protocol and one facade for both kinds of robot (spacerobot.model.kinds, model.robot).

Descriptions and models of both kinds answer the same sizes and names; the loader reads a
file's kind from its content; a model is built once per description; one ``Robot`` with one
vocabulary; momentum and the centre of mass on both, checked against each other through the
planar robot's spatial form and against ``m dc/dt = P``; the old names warn.
"""

import inspect

import numpy as np
import pytest

import spacerobot
from spacerobot.errors import DimensionError, ParameterError, ScenarioError
from spacerobot.model import kinds
from spacerobot.model.description import SHIPPED, Description, load_planar
from spacerobot.model.robot import Robot
from spacerobot.model.spatial.description import SHIPPED_SPATIAL, SpatialDescription
from spacerobot.model.spatial.embedding import PlanarEmbedding

DEPRECATED = {"end_effector", "jacobian", "jacobian_bias", "joint_positions", "from_toml"}
PROTOCOL_SIZES = ("nq", "nv", "nu", "n_rigid", "key")
PROTOCOL_NAMES = ("coordinate_names", "speed_names", "input_names", "tip_names")

#: one small robot of each kind (N = 2 keeps the planar kernels cheap)
PLANAR = ("three-link", 2)
SPATIAL = "spatial-dissertation"


@pytest.fixture(scope="module")
def robots():
    planar = Robot(description=load_planar(PLANAR[0]).with_modes(PLANAR[1]))
    return {"planar": planar, "spatial": Robot(description=SPATIAL)}


def test_shipped_names_of_the_two_kinds_are_distinct():
    assert not set(SHIPPED) & set(SHIPPED_SPATIAL)
    assert kinds.SHIPPED_NAMES == SHIPPED + SHIPPED_SPATIAL


@pytest.mark.parametrize("name", kinds.SHIPPED_NAMES)
def test_every_shipped_description_answers_the_protocol(name):
    d = kinds.load_description(name)
    assert isinstance(d, SpatialDescription if name in SHIPPED_SPATIAL else Description)
    assert d.source == name
    assert len(d.coordinate_names()) == d.nq
    assert len(d.speed_names()) == d.nv
    assert len(d.input_names()) == d.nu
    assert d.n_rigid < d.nv
    assert len(set(d.coordinate_names() + d.speed_names() + d.input_names())) == (
        d.nq + d.nv + d.nu
    )
    if isinstance(d, Description):
        assert d.nq == d.nv == d.nu == d.n
        assert d.key == d.chain.key and d.chain is d.chain  # built once
    else:
        assert d.nq == d.nv + 1
        assert len(d.tip_names()) == 2 * sum(lk.flexible for lk in d.links)


@pytest.mark.parametrize("kind", ["planar", "spatial"])
def test_models_and_robots_answer_what_their_description_does(robots, kind):
    robot = robots[kind]
    for owner in (robot.model, robot):
        for size in PROTOCOL_SIZES:
            assert getattr(owner, size) == getattr(robot.description, size), size
        for names in PROTOCOL_NAMES:
            assert getattr(owner, names)() == getattr(robot.description, names)(), names
    assert robot.zero_configuration().shape == (robot.nq,)
    assert len(robot.tip_deflections(robot.zero_configuration())) == len(robot.tip_names())


def test_the_loader_reads_the_kind_from_the_content(tmp_path):
    shipped = kinds.Path(spacerobot.__file__).parent / "robots" / "three-link.toml"
    (tmp_path / "arm.description").write_text(shipped.read_text())
    assert isinstance(kinds.load_description(tmp_path / "arm.description"), Description)
    with pytest.raises(ScenarioError, match=r"robot 'nowhere': expected a description file"):
        kinds.load_description("nowhere")
    (tmp_path / "latin1.toml").write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError, match=r"latin1\.toml: byte .* on line 1 is not UTF-8"):
        kinds.load_description(tmp_path / "latin1.toml")


def test_a_model_is_built_once_per_description():
    d = load_planar(PLANAR[0]).with_modes(PLANAR[1])
    model = kinds.build_model(d)
    assert kinds.build_model(d) is model
    assert kinds.build_model(load_planar(PLANAR[0]).with_modes(PLANAR[1])) is model  # equal
    assert Robot(description=d).model is model
    a, b = Robot(description=d), Robot(description=d)
    assert a.model is b.model and a.data is not b.data  # shared constants, own buffers
    spatial = kinds.build_model(SPATIAL)
    assert kinds.build_model(spatial.description) is spatial
    assert kinds.build_model(None).key == "F5-F5-R"


def test_the_facade_is_one_type_with_one_vocabulary():
    booms = spacerobot.Robot(description="seven-joint-booms")
    assert type(booms) is spacerobot.Robot
    # one method per name for both kinds, whose arguments are the one vocabulary (the old
    # names only as deprecated keywords; vdot the accelerations forward_dynamics returns)
    vocabulary = {"self", "q", "v", "vdot", "u", "Q", "points", "locked"}
    for name, member in inspect.getmembers(Robot, inspect.isfunction):
        if name.startswith("_") or name in DEPRECATED:
            continue
        params = inspect.signature(member).parameters.values()
        positional = {p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD}
        assert positional <= vocabulary, (name, positional - vocabulary)


def test_the_kinds_outputs_are_named_apart(robots):
    planar, spatial = robots["planar"], robots["spatial"]
    q = planar.zero_configuration()
    q[2:6] = [0.3, -0.2, 0.5, 0.1]
    q[6:] = 0.01
    T = planar.frames(q)
    assert T.shape == (len(planar.description.links) + 2, 4, 4)
    assert np.allclose(planar.output_frame(q)[:2, 3], planar.output(q)[:2], atol=1e-14)
    assert np.isclose(np.arctan2(T[-1, 1, 0], T[-1, 0, 0]), planar.output(q)[2])
    J6 = planar.frame_jacobian(q)
    assert np.array_equal(J6[[0, 1, 5]], planar.output_jacobian(q))
    assert not J6[2:5].any()
    assert spatial.output_frame(spatial.zero_configuration()).shape == (4, 4)
    with pytest.raises(ParameterError, match="planar robot's"):
        spatial.output(spatial.zero_configuration())
    with pytest.raises(ParameterError, match="spatial robot's"):
        planar.frame_jacobian_bias(q, np.zeros(planar.nv))


def test_the_old_names_warn_and_still_answer(robots):
    planar, spatial = robots["planar"], robots["spatial"]
    q, v = planar.zero_configuration() + 0.01, np.full(planar.nv, 0.1)
    with pytest.warns(FutureWarning, match=r"velocity_term\(qd=...\) is deprecated"):
        h = planar.velocity_term(q, qd=v)
    assert np.array_equal(h, planar.velocity_term(q, v))
    with pytest.warns(FutureWarning, match="use output"):
        assert np.array_equal(planar.end_effector(q), planar.output(q))
    with pytest.warns(FutureWarning, match="use output_jacobian"):
        assert np.array_equal(planar.jacobian(q), planar.output_jacobian(q))
    with pytest.warns(FutureWarning, match=r"generalized_forces\(F=...\)"):
        planar.generalized_forces(F=np.ones(planar.nu))
    with pytest.warns(FutureWarning, match="use nu"):
        assert spatial.n_inputs == spatial.nu
    qs = spatial.zero_configuration()
    with pytest.warns(FutureWarning, match="use output_frame"):
        assert np.array_equal(spatial.end_effector(qs), spatial.output_frame(qs))
    with pytest.warns(FutureWarning, match="SpatialRobot is deprecated"):
        from spacerobot.model.spatial.robot import SpatialRobot

        assert type(SpatialRobot(SPATIAL)) is Robot
    with pytest.raises(ParameterError, match="v and qd given"):
        planar.velocity_term(q, v, qd=v)


def _random_state(robot, rng, scale=0.3):
    q = robot.zero_configuration()
    if robot.spatial:
        q[:3] = rng.normal(size=3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.normal(size=robot.nq - 7) * scale * 0.1
    else:
        q[:] = rng.normal(size=robot.nq) * scale
        q[robot.n_rigid :] *= 0.1
    return q, rng.normal(size=robot.nv) * scale


@pytest.mark.parametrize(
    "description",
    [
        load_planar("three-link").with_modes(2),
        load_planar("dissertation").with_modes(2),
        load_planar("heavy-payload").with_modes(1).with_stiffening(),
        SPATIAL,
        "seven-joint-booms",
    ],
    ids=["three-link", "dissertation", "heavy-payload-GS", "spatial-dissertation", "booms"],
)
def test_the_centre_of_mass_moves_with_the_linear_momentum(description):
    """m dc/dt = P: the centre of mass differentiated along the motion (central
    differences) against the momentum from M (planar) or the recursion (spatial)."""
    robot = Robot(description=description)
    rng = np.random.default_rng(11)
    d = robot.description
    m = sum(b.mass for b in (d.base, *d.links)) + (d.payload.mass if d.payload else 0.0)
    for _ in range(3):
        q, v = _random_state(robot, rng)
        qdot = robot.configuration_rate(q, v)
        h = 1e-6
        cdot = (robot.centre_of_mass(q + h * qdot) - robot.centre_of_mass(q - h * qdot)) / (2 * h)
        P, _ = robot.momentum(q, v)
        assert np.abs(m * cdot - P).max() < 1e-6 * max(1.0, np.abs(P).max())


@pytest.mark.parametrize("name, out_of_plane", [("three-link", 2), ("dissertation", None)])
def test_planar_momentum_equals_its_spatial_form(name, out_of_plane):
    """P, H and the centre of mass of a planar robot equal the spatial model's (an
    independent recursion) for its spatial form, through the library's PlanarEmbedding."""
    planar = Robot(description=load_planar(name).with_modes(2))
    sd = SpatialDescription.from_planar(planar.description, out_of_plane=out_of_plane)
    spatial = Robot(description=sd)
    embed = PlanarEmbedding(planar.description, sd)
    rng = np.random.default_rng(3)
    for _ in range(3):
        p, pdot = _random_state(planar, rng)
        q, v = embed.configuration(p), embed.speeds(pdot)
        for a, b in zip(planar.momentum(p, pdot), spatial.momentum(q, v)):
            assert np.abs(a - b).max() < 1e-11 * max(1.0, np.abs(b).max())
        assert np.abs(planar.centre_of_mass(p) - spatial.centre_of_mass(q)).max() < 1e-12
        assert np.allclose(
            planar.tip_deflections(p), spatial.tip_deflections(q).reshape(-1, 2)[:, 0]
        )


def test_the_spatial_output_point_is_set_in_the_description(tmp_path):
    """[output] position places the output point in the last link's axes: the output frame
    sits there, its Jacobian follows it (central differences along a motion), and a flexible
    last link or a bad value is refused naming the key."""
    import dataclasses

    base = kinds.load_description("seven-joint-booms")
    offset = (0.3, -0.2, 0.1)
    moved = Robot(description=dataclasses.replace(base, output=offset))
    plain = Robot(description=base)
    rng = np.random.default_rng(2)
    q, v = _random_state(moved, rng)
    T, T0 = moved.frames(q), plain.frames(q)
    assert np.allclose(T[:-1], T0[:-1], rtol=0, atol=1e-14)  # only the output frame moves
    last = T0[-2]
    assert np.allclose(T[-1, :3, 3], last[:3, 3] + last[:3, :3] @ offset, atol=1e-12)
    h = 1e-6
    qdot = moved.configuration_rate(q, v)
    rate = moved.output_frame(q + h * qdot)[:3, 3] - moved.output_frame(q - h * qdot)[:3, 3]
    assert np.abs(rate / (2 * h) - (moved.frame_jacobian(q) @ v)[:3]).max() < 1e-6
    text = kinds.Path(spacerobot.__file__).parent / "robots/spatial/seven-joint-booms.toml"
    (tmp_path / "arm.toml").write_text(text.read_text() + "\n[output]\nposition = [0, 0, 1]\n")
    assert kinds.load_description(tmp_path / "arm.toml").output == (0.0, 0.0, 1.0)
    (tmp_path / "bad.toml").write_text(text.read_text() + "\n[output]\nposition = [0, 1]\n")
    with pytest.raises(ParameterError, match=r"output.position = \[0, 1\]: expected three"):
        kinds.load_description(tmp_path / "bad.toml")
    arms = kinds.load_description(SPATIAL)  # flexible, flexible, rigid
    with pytest.raises(ParameterError, match=r"output.position = .* is flexible"):
        dataclasses.replace(arms, links=arms.links[:-1], output=offset)


def test_the_model_summary_answers_for_a_spatial_robot(capsys):
    """python -m spacerobot --robot on a spatial description prints its summary (it raised
    AttributeError: a spatial model has no generated kernels)."""
    from spacerobot.cli import summary

    assert summary.main(["--robot", SPATIAL]) == 0
    out = capsys.readouterr().out
    assert "spatial chain S-F4.4-F4.4-R, nq = 26, nv = 25" in out
    assert "natural frequencies, free [rad/s]" in out
    assert summary.main(["--robot", SPATIAL, "--modes", "2"]) == 2  # a spatial robot's own


@pytest.mark.parametrize("kind", ["planar", "spatial"])
def test_inverse_dynamics_inverts_forward_dynamics(robots, kind):
    """Q = M vdot + h + K q at vdot = forward_dynamics(q, v, u) is G u, in a state with
    every rate, deflection and input nonzero; a wrong vdot is named."""
    robot = robots[kind]
    rng = np.random.default_rng(3)
    q = robot.zero_configuration() + 0.05 * rng.normal(size=robot.nq)
    if robot.spatial:
        q[3:7] /= np.linalg.norm(q[3:7])
    v, u = 0.5 * rng.normal(size=robot.nv), 3.0 * rng.normal(size=robot.nu)
    Q = robot.input_matrix() @ u
    vdot = robot.forward_dynamics(q, v, u)
    # the residual of a backward-stable solve is rounding of M's entries times vdot's
    scale = (np.abs(robot.mass_matrix(q)) @ np.abs(vdot)).max()
    error = np.abs(robot.inverse_dynamics(q, v, vdot) - Q).max() / scale
    print(kind, error)
    assert error < 1e-13
    assert np.abs(robot.inverse_dynamics(q, 0 * v, vdot) - Q).max() > 1e-3 * np.abs(Q).max()
    with pytest.raises(DimensionError, match="vdot"):
        robot.inverse_dynamics(q, v, vdot[:-1])
