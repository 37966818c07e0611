"""A spatial robot from its URDF (SpatialDescription.from_urdf, spacerobot.model.spatial.urdf;
docs/spatial.md, "A robot from its URDF").

1. A URDF the project does not ship, example-robot-data's UR5 (fixed joints at both ends):
   its description's mass matrix and forward dynamics equal Pinocchio's own model of the
   URDF (``buildModelFromUrdf`` with a free-flyer root) to 1e-12, and its output point is
   Pinocchio's tool0 frame.
2. Fixed joints that carry mass, turned inertia frames and a moving joint after a fixed one
   merge as Pinocchio merges them.
3. An overlay making the UR5's forearm flexible builds, has its coordinates, and its rigid
   limit is Pinocchio's UR5 with the forearm's inertia the uniform beam's.
4. Bad input (a prismatic joint, a branch, an overlay naming no link of the URDF, a beam
   whose tip is not the next joint) is refused, naming the joint or link.
5. The shipped seven-joint-booms is the public SSRMS URDF it cites, number for number and frame
   for frame, but for the changes its file names (downloaded at the cited commit, or read from
   SPACEROBOT_SSRMS_URDF; skipped when neither works).
"""

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest
from spatial_refs import random_state, to_pinocchio

from spacerobot.errors import ParameterError
from spacerobot.model.robot import Robot
from spacerobot.model.spatial.description import SpatialDescription, load_spatial
from spacerobot.model.spatial.rotations import matrix_rpy, rpy_matrix

pin = pytest.importorskip("pinocchio")
pytest.importorskip("yourdfpy")

UR5 = "ur_description/urdf/ur5_robot.urdf"


def ur5_path():
    """example-robot-data's UR5 URDF (its wheel installs the robots under cmeel.prefix)."""
    try:
        files = importlib.metadata.distribution("example-robot-data").files or []
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    for f in files:
        if str(f).endswith(UR5):
            return Path(f.locate())
    pytest.skip(f"example-robot-data has no {UR5}")


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


def pinocchio_model(build, *args):
    model = build(*args, pin.JointModelFreeFlyer())
    model.gravity = pin.Motion.Zero()
    return model


def worst_against_pinocchio(robot, model, seed, states=3):
    """The largest relative differences of M and forward dynamics against Pinocchio's crba
    and aba at random states and inputs: Pinocchio's free-flyer speeds have the base's
    velocity in base axes, nu = T nu_p with T = diag(R, I) (tests/test_spatial.py)."""
    rng = np.random.default_rng(seed)
    data = model.createData()
    worst = np.zeros(2)
    for _ in range(states):
        q, nu = random_state(rng, robot, rate=1.5)
        qp, vp, R = to_pinocchio(q, nu)
        T = np.eye(robot.nv)
        T[:3, :3] = R
        Tdot_v = np.zeros(robot.nv)
        Tdot_v[:3] = R @ np.cross(vp[3:6], vp[:3])
        Mp = pin.crba(model, data, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        u = rng.normal(size=robot.nu)
        ap = pin.aba(model, data, qp, vp, T.T @ u)
        nudot = robot.forward_dynamics(q, nu, u)
        errors = (
            rel(T.T @ robot.mass_matrix(q) @ T, Mp),
            rel(np.linalg.solve(T, nudot - Tdot_v), ap),
        )
        worst = np.maximum(worst, errors)
    return worst


# ------------------------------------------------------------------ 1. the UR5


def test_matrix_rpy_inverts_rpy_matrix_near_pitch_90_degrees_too():
    """Joint frames composed through fixed joints are given back as rpy: to rounding, also
    where roll and yaw alone are ill-conditioned (the UR5's pitches are pi/2 - 3.5e-12)."""
    rng = np.random.default_rng(4)
    for pitch in (*rng.uniform(-1.5, 1.5, 5), np.pi / 2 - 3.5e-12, -np.pi / 2, np.pi / 2):
        Q = rpy_matrix(rng.uniform(-3, 3, 3))  # R composed and rounded as frames are
        R = (rpy_matrix((rng.uniform(-3, 3), pitch, rng.uniform(-3, 3))) @ Q) @ Q.T
        assert np.abs(rpy_matrix(matrix_rpy(R)) - R).max() < 1e-15


def test_ur5_equals_pinocchio():
    path = ur5_path()
    description = SpatialDescription.from_urdf(path)
    assert [lk.name for lk in description.links] == [
        "shoulder_link", "upper_arm_link", "forearm_link",
        "wrist_1_link", "wrist_2_link", "wrist_3_link",
    ]  # fmt: skip
    robot = Robot(description=description)
    model = pinocchio_model(pin.buildModelFromUrdf, str(path))
    assert (robot.nv, robot.nq) == (model.nv, model.nq)
    worst = worst_against_pinocchio(robot, model, seed=5)
    print(f"UR5: M, forward dynamics against Pinocchio: {worst}")
    assert np.all(worst < 1e-12), worst
    # the output point: the tool frame fixed to the last link
    data = model.createData()
    q, nu = random_state(np.random.default_rng(6), robot)
    pin.framesForwardKinematics(model, data, to_pinocchio(q, nu)[0])
    tool0 = data.oMf[model.getFrameId("tool0")].translation
    assert np.abs(robot.output_frame(q)[:3, 3] - tool0).max() < 1e-12


# ------------------------------------------------------------------ 2. merging


def _link(name, mass, xyz="0 0 0", rpy="0 0 0", inertia=(0.3, 0.4, 0.5, 0.01, -0.02, 0.03)):
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return f"""
  <link name="{name}">
    <inertial>
      <origin xyz="{xyz}" rpy="{rpy}"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="{ixy}" ixz="{ixz}" iyz="{iyz}"/>
    </inertial>
  </link>"""


def _joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1"):
    limit = '<limit effort="1" velocity="1" lower="-3" upper="3"/>' if kind == "revolute" else ""
    return f"""
  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}
  </joint>"""


def _urdf(*parts):
    return '<?xml version="1.0"?>\n<robot name="test">' + "".join(parts) + "\n</robot>\n"


def test_fixed_joints_merge_as_pinocchio_merges_them(tmp_path):
    """A massive body fixed to the base with a turned frame, a moving joint on it, a link of
    length 0 (its next joint at its own), a massive tool fixed to the last link: M and
    forward dynamics equal Pinocchio's to 1e-12."""
    xml = _urdf(
        _link("hub", 30.0, xyz="0.1 -0.2 0.05", rpy="0.3 -0.2 0.5", inertia=(3, 4, 5, 0.1, 0, 0)),
        _joint("mount_joint", "fixed", "hub", "mount", xyz="0.5 0.1 -0.2", rpy="0.4 1.1 -0.7"),
        _link("mount", 4.0, xyz="0.05 0.02 0.1", rpy="-0.6 0.2 0.9"),
        _joint("shoulder", "revolute", "mount", "arm", "0.2 0 0.1", "0 0.3 0", "0 0.6 0.8"),
        _link("arm", 2.0, xyz="0.4 0 0", rpy="0.1 0.2 0.3"),
        _joint("elbow", "revolute", "arm", "hand", rpy="0.2 -0.1 1.0", axis="1 0 0"),
        _link("hand", 1.0, xyz="0.1 0.1 0", rpy="0 0 0.4"),
        _joint("tool_joint", "fixed", "hand", "tool", xyz="0.3 0 0.05", rpy="1.2 0 0"),
        _link("tool", 0.5, xyz="0 0.05 0", rpy="0.5 0.5 0.5"),
    )
    path = tmp_path / "merged.urdf"
    path.write_text(xml)
    description = SpatialDescription.from_urdf(path)
    assert [lk.name for lk in description.links] == ["arm", "hand"]
    assert description.links[0].length == 0.0
    assert description.base.mass == pytest.approx(34.0)
    assert description.links[-1].mass == pytest.approx(1.5)
    worst = worst_against_pinocchio(
        Robot(description=description), pinocchio_model(pin.buildModelFromXML, xml), seed=7
    )
    assert np.all(worst < 1e-12), worst


# ------------------------------------------------------------------ 3. the overlay

BEAM_LENGTH = 0.39225  # the UR5's forearm: wrist_1_joint sits 0.39225 m along its z
OVERLAY = """
urdf = "{urdf}"

[link.forearm_link]
type = "flexible"
length = 0.39225
beam_rpy = [0, -1.5707963267948966, 0]
bending_y = {{ EI = 2e3, modes = 2 }}
bending_z = {{ EI = 2e3, modes = 2 }}
torsion = {{ GJ = 1e3, inertia = 1e-3, modes = 1 }}
"""


def test_overlay_with_a_flexible_forearm(tmp_path):
    path = ur5_path()
    overlay = tmp_path / "ur5-flexible.toml"
    overlay.write_text(OVERLAY.format(urdf=path.as_posix()))
    robot = Robot(description=str(overlay))
    d = robot.description
    assert d.key == "S-R-R-F2.2.1-R-R-R"
    assert (robot.nq, robot.nv, robot.nu) == (7 + 6 + 5, 6 + 6 + 5, 6 + 6 + 4)
    assert load_spatial(overlay).key == d.key
    # the rigid limit is the UR5 with the forearm a uniform beam along its z
    model = pinocchio_model(pin.buildModelFromUrdf, str(path))
    m, L = d.links[2].mass, BEAM_LENGTH
    assert m == 2.275
    side = m * L * L / 12
    beam = pin.Inertia(m, np.array([0, 0, L / 2]), np.diag([side, side, 1e-3 * L]))
    model.inertias[model.getJointId("elbow_joint")] = beam
    worst = worst_against_pinocchio(Robot(description=d.rigid_limit()), model, seed=8)
    assert np.all(worst < 1e-12), worst


# ------------------------------------------------------------------ 4. bad input

TWO_LINKS = (_link("base", 10.0), _link("arm", 1.0))


@pytest.mark.parametrize(
    "parts, names",
    [
        ((*TWO_LINKS, _joint("slide", "prismatic", "base", "arm")), ("slide", "prismatic")),
        ((*TWO_LINKS, _link("other", 1.0), _joint("j1", "revolute", "base", "arm"),
          _joint("j2", "revolute", "base", "other")), ("'base' branches", "j1", "j2")),
        ((*TWO_LINKS, _link("mount", 1.0), _link("other", 1.0),
          _joint("fix", "fixed", "base", "mount"), _joint("j1", "revolute", "base", "arm"),
          _joint("j2", "revolute", "mount", "other")), ("'base' branches", "j1", "j2")),
        ((_link("base", 0.0), _link("arm", 1.0), _joint("j1", "revolute", "base", "arm")),
         ("root link 'base'", "no mass")),
    ],
    ids=["prismatic", "branch", "branch-through-a-fixed-joint", "massless-base"],
)  # fmt: skip
def test_bad_urdf_is_refused_naming_it(tmp_path, parts, names):
    path = tmp_path / "bad.urdf"
    path.write_text(_urdf(*parts))
    with pytest.raises(ParameterError) as exc:
        SpatialDescription.from_urdf(path)
    message = str(exc.value)
    assert str(path) in message and all(n in message for n in names), message


ARM = _urdf(
    *TWO_LINKS, _link("hand", 1.0),
    _joint("j1", "continuous", "base", "arm"),
    _joint("j2", "revolute", "arm", "hand", xyz="2 0.1 0"),
)  # fmt: skip


@pytest.mark.parametrize(
    "table, names",
    [
        ('[link.nope]\ntype = "flexible"\nlength = 2.0\nbending_y = { EI = 1, modes = 1 }',
         ("[link.nope]", "'nope' is not a link")),
        ('[link.base]\ntype = "flexible"\nlength = 2.0\nbending_y = { EI = 1, modes = 1 }',
         ("[link.base]", "no moving joint")),
        ('[link.arm]\ntype = "flexible"\nlength = 2.0\nbending_y = { EI = 1, modes = 1 }',
         ("'arm' is flexible", "'j2'", "tip")),
        ('[link.arm]\ntype = "flexible"\nmass = 3.0\nlength = 2.0', ("'arm'", "mass = 3.0")),
        ('[link.hand]\ntype = "flexible"\nlength = 2.0\nbending_y = { EI = 1 }',
         ("(hand)", "modes is missing")),
    ],
    ids=["no-such-link", "the-base", "joint-off-the-tip", "mass-given", "bad-plane"],
)  # fmt: skip
def test_bad_overlay_is_refused_naming_the_link(tmp_path, table, names):
    (tmp_path / "arm.urdf").write_text(ARM)
    overlay = tmp_path / "arm.toml"
    overlay.write_text(f'urdf = "arm.urdf"\n\n{table}\n')
    with pytest.raises(ParameterError) as exc:
        load_spatial(overlay)
    message = str(exc.value)
    assert str(overlay) in message and all(n in message for n in names), message


# ------------------------------------------------------------------ 5. seven-joint-booms


#: The public SSRMS URDF that seven-joint-booms transcribes (its file's [NH94]), pinned to the
#: commit the file cites. It is GPL-3.0, so the project does not ship it: the test reads it from
#: SPACEROBOT_SSRMS_URDF or downloads it, and skips if neither works.
SSRMS_URL = (
    "https://raw.githubusercontent.com/vyas-shubham/TraceableRobotModels/"
    "ce00555646cd2e8c600c2c1e0298029b5bc14c37/SSRMS_Canadarm2/SSRMS_Canadarm2.urdf"
)
SSRMS_SHA256 = "1d8b1f95b0d1275283576dfffd9baf90f4a8061a7d63c2c88cc5b149acd51453"
#: The URDF's bodies behind the description's links, in order (B1 is lumped into the base).
SSRMS_BODIES = ["B2", "B3", "B4", "B5", "B6", "B7", "B8"]


@pytest.fixture(scope="module")
def ssrms_urdf(tmp_path_factory):
    import hashlib
    import os
    import urllib.request

    given = os.environ.get("SPACEROBOT_SSRMS_URDF")
    if given:
        text = Path(given).read_bytes()
    else:
        try:
            with urllib.request.urlopen(SSRMS_URL, timeout=20) as response:
                text = response.read()
        except OSError as exc:
            pytest.skip(f"the SSRMS URDF is not reachable ({exc}); set SPACEROBOT_SSRMS_URDF")
    assert hashlib.sha256(text).hexdigest() == SSRMS_SHA256, "not the URDF of the pinned commit"
    path = tmp_path_factory.mktemp("ssrms") / "SSRMS_Canadarm2.urdf"
    path.write_bytes(text)
    return path


def test_seven_joint_booms_transcribes_the_public_ssrms_urdf(ssrms_urdf):
    """The shipped description's numbers are the URDF's, but for what its file says it changes:
    B1 lumped into an estimated 6 t base, the 0.475 m elbow offset dropped, the booms uniform
    beams (their mass and axial moment kept)."""
    import yourdfpy

    urdf = yourdfpy.URDF.load(ssrms_urdf, load_meshes=False, load_collision_meshes=False)
    d = load_spatial("seven-joint-booms")
    links = urdf.link_map
    for lk, body in zip(d.links, SSRMS_BODIES, strict=True):
        inertial = links[body].inertial
        assert lk.mass == inertial.mass, body
        I = inertial.inertia  # noqa: E741
        if lk.flexible:  # a boom: uniform, its axial moment per metre the section's rho I_p
            assert abs(lk.torsion.inertia - I[0, 0] / lk.length) < 5e-4, body
            continue
        assert np.array_equal(lk.centre, inertial.origin[:3, 3]), body
        assert np.array_equal(lk.inertia, I), body
    # the base: an estimated 6000 kg, 3 m cube with B1 on its +x face (the file's comment)
    b1 = links["B1"].inertial
    m = 6000.0 + b1.mass
    c = b1.mass * 1.5 / m
    cube = 6000.0 * 9.0 / 6.0
    inertia = [cube + b1.inertia[0, 0]] + [
        cube + 6000.0 * c**2 + b1.inertia[k, k] + b1.mass * (1.5 - c) ** 2 for k in (1, 2)
    ]
    assert d.base.mass == m and abs(d.base.centre[0] - c) < 1e-5
    assert np.abs(np.diag(d.base.inertia) - inertia).max() < 5e-3
    assert not np.any(d.base.inertia - np.diag(np.diag(d.base.inertia)))
    joint1 = urdf.joint_map["Shoulder_Roll"].origin[:3, 3]
    assert np.abs(np.array(d.links[0].joint.position) - [1.5, 0, 0] - joint1).max() < 1e-12
    # the geometry, with the elbow offset dropped as the file says: every joint frame and the
    # end effector relative to the shoulder roll joint, at random angles, to rounding
    text = ssrms_urdf.read_text()
    assert text.count('xyz="7.11 -0.475 0"') == 1
    no_offset = ssrms_urdf.with_name("no_elbow_offset.urdf")
    no_offset.write_text(text.replace('xyz="7.11 -0.475 0"', 'xyz="7.11 0 0"'))
    urdf = yourdfpy.URDF.load(no_offset, load_meshes=False, load_collision_meshes=False)
    robot = Robot(description=d)
    frames = [*SSRMS_BODIES, "link_ee"]
    rng = np.random.default_rng(11)
    for _ in range(3):
        angles = rng.uniform(-np.pi, np.pi, 7)
        urdf.update_cfg(angles)
        q = np.zeros(robot.nq)
        q[3] = 1.0
        q[7:14] = angles
        T = robot.frames(q)
        ours = np.linalg.inv(T[1]) @ T[1:]
        theirs = np.array([urdf.get_transform(f, "B2") for f in frames])
        assert np.abs(ours - theirs).max() < 1e-12
