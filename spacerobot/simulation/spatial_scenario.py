"""Spatial Chapter 4 scenarios: a spatial robot tracking and docking with a moving target,
read from TOML (docs/spatial_control.md, "Spatial scenarios").

A spatial scenario file is a planar one's sibling: it is recognised by its robot, a spatial
description (``[robot] description = "spatial-dissertation"`` or a file with
``spatial = true``), and has the tables ``[simulation]``, ``[initial]`` (coordinates and
speeds by name), ``[target]`` (:class:`spacerobot.control.pose.SpatialTarget`),
``[tracking]`` and ``[vibration]`` (:class:`spacerobot.control.pose.PoseSettings`, under
the planar scenario's key names) and ``[docking]`` (the tolerances a run is judged by).
Keys left out keep the defaults of ``PoseSettings`` and ``SpatialTarget``. Reading and
checking a file loads no compiled code (``python -m spacerobot.sim`` refuses bad input at
once). Every value is
checked as a planar scenario's (``spacerobot.simulation.scenario``): bad input raises one
``ScenarioError`` line naming the file, the key, the value and what was expected.

:func:`run` simulates one (``spacerobot.simulation.spatial``, the compiled Chapter 4 loop)
and :func:`docking_summary` judges its logs against ``[docking]``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.spatial.description import (
    SHIPPED_SPATIAL,
    SpatialDescription,
    is_spatial_document,
)
from spacerobot.simulation.metrics import Docking as _PlanarDocking
from spacerobot.simulation.scenario import (
    COUNT_WORDS,
    Document,
    Faults,
    Noise,
    Section,
    Simulation,
    Tracking,
    Vibration,
    boolean,
    check_prescribed_names,
    check_table,
    choice,
    document_values,
    finite,
    nonnegative,
    positive,
    read_document,
    section_field,
    toml_value,
    vector,
)

__all__ = [
    "SpatialScenario",
    "SpatialSimulation",
    "SpatialInitial",
    "SpatialTargetSection",
    "SpatialTracking",
    "SpatialVibration",
    "SpatialNoise",
    "SpatialFaults",
    "DockingTolerances",
    "is_spatial_scenario",
    "is_spatial_source",
    "load_spatial_scenario",
    "run",
    "docking_summary",
    "input_groups",
]

PI = math.pi


#: The defaults of PoseSettings (spacerobot.control.pose) that differ from the planar
#: sections': here, so that reading and checking a scenario loads no compiled code
#: (tests/test_spatial_scenario.py checks they are PoseSettings').
POSE_DEFAULTS = {"delta": (20.0,) * 6, "bang_bang_time": 5.0, "period": 1e-3}


def _pose_default(name):
    """The default of a PoseSettings field."""
    return POSE_DEFAULTS[name]


def _like(section, name, **changes):
    """A field of a planar section (its default, check and words), with `changes`."""
    f = {f.name: f for f in dataclasses.fields(section)}[name]
    return section_field(
        changes.get("default", f.default),
        changes.get("check", f.metadata["check"]),
        changes.get("doc", f.metadata["doc"]),
    )


# --- checks of the spatial values -----------------------------------------------------


def unit_quaternion(value, where):
    """A check: a unit quaternion [w, x, y, z] (|norm - 1| <= 1e-9)."""
    q = vector(4)(value, where)
    norm = math.sqrt(sum(x * x for x in q))
    if abs(norm - 1.0) > 1e-9:
        raise ScenarioError(
            f"{where} = {list(value)!r}: expected a unit quaternion [w, x, y, z] "
            f"(its norm is {norm!r})"
        )
    return q


def nonzero_vector3(value, where):
    """A check: a nonzero 3-vector, normalised."""
    v = vector(3)(value, where)
    norm = math.sqrt(sum(x * x for x in v))
    if norm == 0.0:
        raise ScenarioError(f"{where} = {list(value)!r}: expected a nonzero axis")
    return tuple(x / norm for x in v)


def number_table(value, where):
    """A check: a table of finite numbers by name, kept as a tuple of (name, value) pairs
    (which names: SpatialScenario.check, with the robot)."""
    if not isinstance(value, dict):
        raise ScenarioError(
            f"{where} = {value!r}: expected a table of numbers by name, e.g. {{ th1 = 0.5 }}"
        )
    return tuple((str(k), finite(v, f"{where}.{k}")) for k, v in value.items())


def number_or_table(value, where):
    """A check: one finite number, or a table of them by name (`number_table`)."""
    if isinstance(value, dict):
        return number_table(value, where)
    return finite(value, where)


class _TableSection(Section):
    """A section whose tables of numbers by name are kept as tuples of (name, value) pairs,
    and whose None values mean the robot's default (left out of its dict)."""

    def to_dict(self):
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            tables = f.metadata["check"] in (number_table, number_or_table)
            out[f.name] = dict(value) if tables and isinstance(value, tuple) else value
        return out


# --- sections -----------------------------------------------------------------------


@dataclass(frozen=True)
class SpatialSimulation(_TableSection):
    """Time discretisation of a spatial run (the planar [simulation]'s first keys)."""

    duration: float = _like(Simulation, "duration")
    period: float = _like(Simulation, "period", default=_pose_default("period"))
    substeps: int = _like(Simulation, "substeps")


@dataclass(frozen=True)
class SpatialInitial(_TableSection):
    """The initial state: the robot's zero configuration at rest but for what is named."""

    q: tuple = section_field(
        (),
        number_table,
        "coordinates by name (Robot.coordinate_names() but the quaternion) [m, rad]",
    )
    attitude: tuple = section_field(
        (1.0, 0.0, 0.0, 0.0), unit_quaternion, "the base's unit quaternion [w, x, y, z]"
    )
    xi: float = section_field(
        0.0,
        number_or_table,
        "every bending coordinate (both planes, every mode), or a table by elastic coordinate",
    )
    v: tuple = section_field((), number_table, "speeds by name (Robot.speed_names())")


@dataclass(frozen=True)
class SpatialTargetSection(_TableSection):
    """The target (SpatialTarget): per axis Eq. (4.57), an attitude tumbling about an axis."""

    offset: tuple = section_field((0.0,) * 3, vector(3), "[m], inertial axes")
    amplitude: tuple = section_field((0.0,) * 3, vector(3), "[m]")
    frequency: tuple = section_field((0.0,) * 3, vector(3), "[rad/s]")
    phase: tuple = section_field((0.0,) * 3, vector(3), "[rad]")
    rate: tuple = section_field((0.0,) * 3, vector(3), "[m/s]")
    attitude: tuple = section_field(
        (1.0, 0.0, 0.0, 0.0), unit_quaternion, "unit quaternion [w, x, y, z] at t = 0"
    )
    axis: tuple = section_field(
        (0.0, 0.0, 1.0), nonzero_vector3, "tumbling axis, inertial (normalised)"
    )
    spin: float = section_field(0.0, finite, "tumbling rate [rad/s]")
    relative: bool = section_field(
        False,
        boolean,
        "offset from the end-effector's initial point and attitude composed with its initial "
        "attitude (Q_t0 = Q_e0 attitude)",
    )

    def target(self, robot=None, q0=None):
        """The SpatialTarget; with `relative`, from the output frame of `robot` at `q0`."""
        from spacerobot.control.pose import SpatialTarget

        offset, attitude = self.offset, self.attitude
        if self.relative:
            from scipy.spatial.transform import Rotation

            frame = robot.output_frame(np.asarray(q0, dtype=float))
            offset = tuple(float(x) for x in frame[:3, 3] + np.array(self.offset))
            x, y, z, w = (Rotation.from_matrix(frame[:3, :3]) * _rotation(self.attitude)).as_quat()
            attitude = (w, x, y, z) if w >= 0 else (-w, -x, -y, -z)
            attitude = tuple(float(a) for a in attitude)
        return SpatialTarget(
            offset=offset, amplitude=self.amplitude, frequency=self.frequency,
            phase=self.phase, rate=self.rate, attitude=attitude, axis=self.axis, spin=self.spin,
        )  # fmt: skip


def _rotation(q):
    from scipy.spatial.transform import Rotation

    w, x, y, z = q
    return Rotation.from_quat([x, y, z, w])


@dataclass(frozen=True)
class SpatialTracking(_TableSection, Tracking):
    """The planar [tracking] keys with six outputs (PoseSettings' tracking fields)."""

    law: str = _like(
        Tracking,
        "law",
        check=choice("original", "modified"),
        doc="original: Eqs. (4.4), (4.9), (4.10); modified: Eqs. (4.17), (4.22)-(4.34) "
        "(the bounded law is planar only)",
    )
    delta: tuple = _like(
        Tracking,
        "delta",
        default=_pose_default("delta"),
        check=vector(6, nonnegative),
        doc="bounds delta_i of Eq. (4.24), one per pose error [position (3), attitude (3)]",
    )
    prescribed: tuple = _like(
        Tracking,
        "prescribed",
        default=None,
        doc="the n_r - 6 prescribed rigid speeds (Robot.speed_names()), e.g. "
        '["wz", "th1d", "th2d"]; left out: the base\'s angular speeds, then the first joints',
    )
    bang_bang_time: float = _like(
        Tracking, "bang_bang_time", default=_pose_default("bang_bang_time")
    )
    bang_bang_change: tuple = _like(
        Tracking,
        "bang_bang_change",
        default=None,
        doc="total changes D of the prescribed speeds' coordinates (n_r - 6; left out: 0)",
    )


@dataclass(frozen=True)
class SpatialVibration(_TableSection):
    """The planar [vibration] keys the spatial scheme has (PoseSettings' vibration fields)."""

    law: str = _like(Vibration, "law")
    modification: str = _like(Vibration, "modification")
    q_weight: tuple = _like(
        Vibration,
        "q_weight",
        default=None,
        doc="LQR Q per flexible link on its bending coordinates, then on their rates "
        "(2 per flexible link; left out: 2e4 and 1e4, Sec. 4.3)",
    )
    r_weight: float = _like(Vibration, "r_weight")
    riccati: str = _like(Vibration, "riccati")
    riccati_tol: float = _like(Vibration, "riccati_tol")
    newton_tol: float = _like(Vibration, "newton_tol")
    residual_tol: float = _like(Vibration, "residual_tol")
    riccati_max_iter: int = _like(Vibration, "riccati_max_iter")
    check_gain: bool = section_field(
        False, boolean, "compare the gain with a converged DARE's at every sample (gain_error)"
    )


@dataclass(frozen=True)
class DockingTolerances(_TableSection):
    """What docked means: the pose errors within these from some time to the end of the run
    (the planar ``metrics.Docking``'s values: 1 cm, 0.01 rad, 0.05)."""

    position: float = section_field(
        _PlanarDocking.position, positive, "on |e_p|, the position error's norm [m]"
    )
    attitude: float = section_field(
        _PlanarDocking.angle, positive, "on |e_att|, the rotation vector's norm [rad]"
    )
    rate: float = section_field(
        _PlanarDocking.rate, positive, "on every component of ed [m/s, rad/s]"
    )


@dataclass(frozen=True)
class SpatialNoise(Noise):
    """The planar [noise] on a spatial robot's measurements (``spatial_faults``): laid out in
    the tangent space of the state, the base's attitude turned rather than its quaternion
    changed, the measured accelerations the elastic ones."""

    q_r: float = _like(
        Noise,
        "q_r",
        doc="on the rigid coordinates: the base's position [m], a turn of the base about each "
        "of its axes [rad], the joint angles [rad]",
    )
    tip_acceleration: float = _like(
        Noise,
        "tip_acceleration",
        doc="on the measured elastic accelerations [m/s^2] (tracking.tip_acceleration = "
        '"measured")',
    )

    @staticmethod
    def layout(robot):
        """(n_r, n_e, n_e): the rigid and elastic coordinates, then the n_e measured elastic
        accelerations, of a spatial description or Robot."""
        ne = robot.nv - robot.n_rigid
        return robot.n_rigid, ne, ne


@dataclass(frozen=True)
class SpatialFaults(Faults):
    """The planar [faults] on a spatial robot (``spatial_faults``): its inputs u are the real
    forces (base force and torque, joint torques, piezo moments)."""

    force_limit: tuple = _like(Faults, "force_limit", doc="|Fx|, |Fy|, |Fz| [N]: one or three")
    torque_limit: tuple = _like(
        Faults,
        "torque_limit",
        doc="|Mx|, |My|, |Mz| of the base, then |M1|..|M_L| of the joints [N m]: one or 3 + L",
    )
    actuator_limit: tuple = _like(
        Faults, "actuator_limit", doc="each piezo moment [N m]: one or one per bending mode"
    )
    failed_actuator: str = _like(
        Faults, "failed_actuator", doc="the failing input (Robot.input_names()) or none"
    )

    layout = staticmethod(SpatialNoise.layout)

    @staticmethod
    def channels(robot):
        """(3 forces, 3 + L torques, the piezo moments) of a spatial description or Robot."""
        return 3, robot.n_rigid - 3, robot.nu - robot.n_rigid


SECTIONS = {
    "simulation": SpatialSimulation,
    "initial": SpatialInitial,
    "target": SpatialTargetSection,
    "tracking": SpatialTracking,
    "vibration": SpatialVibration,
    "noise": SpatialNoise,
    "faults": SpatialFaults,
    "docking": DockingTolerances,
}

#: PoseSettings' fields that [vibration] names otherwise.
_VIBRATION_KEYS = {"law": "vibration"}


def _spatial_robot(table, source):
    """The SpatialDescription of a ``[robot]`` table (``description = "<name or file>"``, a
    relative path from the scenario file's folder)."""
    check_table(table, source, "robot", ["description"])
    name = table.get("description")
    if not isinstance(name, str):
        raise ScenarioError(
            f"{source}: robot.description = {name!r}: expected the name of a shipped spatial "
            f"description ({', '.join(SHIPPED_SPATIAL)}) or a file path"
        )
    from spacerobot.model.kinds import load_description

    try:
        d = load_description(_description_path(name, source))
    except (ParameterError, ScenarioError) as exc:
        raise ScenarioError(f"{source}: robot.description = {name!r}: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"{source}: robot.description = {name!r}: {exc.strerror}") from None
    if not isinstance(d, SpatialDescription):
        raise ScenarioError(
            f"{source}: robot.description = {name!r}: a planar robot: expected a spatial "
            f"description ({', '.join(SHIPPED_SPATIAL)}, or a file with spatial = true)"
        )
    return d


def _description_path(name, source):
    """`name` as load_description takes it: a shipped name, or a path from the scenario's
    folder (else as given)."""
    path = Path(name)
    if name in SHIPPED_SPATIAL or path.is_absolute():
        return name
    folder = Path(source).parent if Path(source).is_file() else Path.cwd()
    return str((folder / path).resolve()) if (folder / path).is_file() else name


def is_spatial_scenario(document, source=""):
    """Whether a parsed scenario document is a spatial one: its ``[robot] description``
    names a spatial description (a shipped one or a file with ``spatial = true``)."""
    robot = document.get("robot") if isinstance(document, dict) else None
    name = robot.get("description") if isinstance(robot, dict) else None
    if not isinstance(name, str):
        return False
    if name in SHIPPED_SPATIAL:
        return True
    path = Path(_description_path(name, source))
    if not path.is_file():
        return False
    from spacerobot.model.tables import read_description_toml

    try:
        return is_spatial_document(read_description_toml(path))
    except (ScenarioError, ParameterError, OSError):
        return False


def is_spatial_source(source):
    """Whether the scenario `source` (a shipped name or a file) is a spatial one: its
    document read (``scenario.read_document``, which names a source it cannot find), not
    loaded."""
    return is_spatial_scenario(read_document(source), str(source))


@dataclass(frozen=True)
class SpatialScenario(Document):
    """A complete, validated spatial Chapter 4 run (module docstring)."""

    SECTIONS = SECTIONS

    name: str = "custom"
    description: str = ""
    robot: SpatialDescription = None
    simulation: SpatialSimulation = field(default_factory=SpatialSimulation)
    initial: SpatialInitial = field(default_factory=SpatialInitial)
    target: SpatialTargetSection = field(default_factory=SpatialTargetSection)
    tracking: SpatialTracking = field(default_factory=SpatialTracking)
    vibration: SpatialVibration = field(default_factory=SpatialVibration)
    noise: SpatialNoise = field(default_factory=SpatialNoise)
    faults: SpatialFaults = field(default_factory=SpatialFaults)
    docking: DockingTolerances = field(default_factory=DockingTolerances)

    def __post_init__(self):
        if not isinstance(self.robot, SpatialDescription):
            raise ScenarioError(
                f"robot = {self.robot!r}: expected a SpatialDescription "
                "(spacerobot.model.kinds.load_description)"
            )

    def __eq__(self, other):
        # descriptions compare by identity: equal ones are the same numbers (digest)
        if not isinstance(other, SpatialScenario):
            return NotImplemented
        return self.robot.digest() == other.robot.digest() and self.to_dict() == other.to_dict()

    def __hash__(self):
        return hash(self.to_toml())

    @classmethod
    def from_dict(cls, document, source="<dict>"):
        """Build a spatial scenario from a parsed TOML document (unknown tables rejected)."""
        if not isinstance(document.get("robot"), dict) or "description" not in document["robot"]:
            raise ScenarioError(
                f"{source}: [robot] description is missing: a spatial scenario names its "
                f"robot, expected description = one of {', '.join(SHIPPED_SPATIAL)} or a file"
            )
        robot = _spatial_robot(document["robot"], source)
        rest = {k: v for k, v in document.items() if k != "robot"}
        values = document_values(rest, source, SECTIONS)
        scenario = cls(robot=robot, **values)
        scenario.check(source)
        return scenario

    def override(self, key, value, source="--set"):
        """A copy with one dotted key set to value (as a planar Scenario's), and one entry of a
        table of [initial] by ``initial.q.th3`` (``initial.xi.eta1y_1``, ``initial.v.wz``)."""
        section, _, rest = key.partition(".")
        name, dot, entry = rest.partition(".")
        known = self.SECTIONS.get(section)
        kind = {f.name: f for f in dataclasses.fields(known)} if known else {}
        if dot and name in kind and kind[name].metadata["check"] in (number_table, number_or_table):
            table = getattr(self, section).to_dict().get(name)
            table = dict(table) if isinstance(table, dict) else {}
            table[entry] = value
            key, value = f"{section}.{name}", table
        return super().override(key, value, source)

    def to_dict(self):
        d = {"name": self.name, "description": self.description}
        d["robot"] = {"description": self.robot.source or self.robot.name}
        for key in self.SECTIONS:
            d[key] = getattr(self, key).to_dict()
        return d

    def to_toml(self):
        """TOML text that reads back to an equal scenario."""
        d = self.to_dict()
        lines = [f"{k} = {_value(d[k])}" for k in ("name", "description")]
        for key in ("robot", *self.SECTIONS):
            lines += ["", f"[{key}]"]
            lines += [f"{k} = {_value(v)}" for k, v in d[key].items()]
        return "\n".join(lines) + "\n"

    # --- checks with the robot -----------------------------------------------------

    def _words(self):
        return f"robot.description = {self.robot.source or self.robot.name!r}"

    def check(self, source=None):
        """Cross-field checks against the robot (raise ScenarioError, naming `source`)."""
        at = "" if source is None else f"{source}: "
        s, d = self.simulation, self.robot
        if s.period > s.duration:
            raise ScenarioError(
                f"{at}simulation.period = {s.period!r}: expected at most "
                f"simulation.duration = {s.duration!r}"
            )
        coordinates = d.coordinate_names()
        quaternion = coordinates[3:7]
        plain = [c for c in coordinates if c not in quaternion]
        for k, value in self.initial.q:
            if k in quaternion:
                raise ScenarioError(
                    f"{at}initial.q.{k} = {value!r}: the base's quaternion is "
                    "initial.attitude = [w, x, y, z], expected a coordinate of "
                    f"{', '.join(plain)}"
                )
            if k not in coordinates:
                raise ScenarioError(
                    f"{at}initial.q.{k} = {value!r}: the robot has no coordinate {k!r}: expected "
                    f"one of {', '.join(plain)} ({self._words()})"
                )
        elastic = coordinates[7 + d.n_links :]
        if isinstance(self.initial.xi, tuple):
            for k, value in self.initial.xi:
                if k not in elastic:
                    raise ScenarioError(
                        f"{at}initial.xi.{k} = {value!r}: the robot has no elastic coordinate "
                        f"{k!r}: expected one of {', '.join(elastic)} ({self._words()})"
                    )
        speeds = d.speed_names()
        for k, value in self.initial.v:
            if k not in speeds:
                raise ScenarioError(
                    f"{at}initial.v.{k} = {value!r}: the robot has no speed {k!r}: expected "
                    f"one of {', '.join(speeds)} ({self._words()})"
                )
        rigid = speeds[: d.n_rigid]
        n_pre = d.n_rigid - 6
        tr = self.tracking
        if tr.prescribed is not None:
            pre = tr.prescribed
            check_prescribed_names(pre, rigid, at, "the robot has no rigid speed {v!r}: ")
            if len(pre) != n_pre or len(set(pre)) != n_pre:
                what = (
                    "more prescribed coordinates than the redundancy allows"
                    if len(pre) > n_pre
                    else "fewer prescribed coordinates than the redundancy needs"
                    if len(pre) < n_pre
                    else "a speed named twice"
                )
                raise ScenarioError(
                    f"{at}tracking.prescribed = {list(pre)!r}: {what}: expected "
                    f"{COUNT_WORDS.get(n_pre, n_pre)} different rigid speeds (n_r - 6 = "
                    f"{d.n_rigid} - 6, {self._words()})"
                )
        change = tr.bang_bang_change
        if tr.redundancy == "bang-bang" and change is not None and len(change) != n_pre:
            raise ScenarioError(
                f"{at}tracking.bang_bang_change = {list(change)!r}: expected a list of {n_pre} "
                f"numbers, one per prescribed speed ({self._words()})"
            )
        self.faults.check(d, False, at, self._words())
        measured = tr.tip_acceleration == "measured" and tr.law == "modified"
        if not (measured or self.vibration.law == "naive"):
            for key in ("noise.tip_acceleration", "faults.bias_tip_acceleration"):
                section, _, name = key.partition(".")
                value = getattr(getattr(self, section), name)
                if value != 0.0:
                    raise ScenarioError(
                        f"{at}{key} = {value!r}: the controller measures no accelerations "
                        f"(tracking.law = {tr.law!r}, tracking.tip_acceleration = "
                        f"{tr.tip_acceleration!r}): expected 0"
                    )
        bending = any(p for lk in d.links for p in (lk.bending_y, lk.bending_z))
        if self.vibration.law != "none" and not bending:
            raise ScenarioError(
                f"{at}vibration.law = {self.vibration.law!r}: the robot's flexible links "
                "bend in no plane, and torsion has no actuator (docs/spatial_control.md §5), "
                f'so there is no mode to control: expected vibration.law = "none" '
                f"({self._words()})"
            )
        flexible = sum(1 for lk in d.links if lk.flexible)
        qw = self.vibration.q_weight
        if qw is not None and len(qw) != 2 * flexible:
            raise ScenarioError(
                f"{at}vibration.q_weight = {list(qw)!r}: expected a list of {2 * flexible} "
                f"numbers, one per flexible link on its coordinates, then on their rates "
                f"({flexible} flexible links, {self._words()})"
            )

    # --- what a run needs ----------------------------------------------------------

    def settings(self):
        """The PoseSettings of [tracking], [vibration] and simulation.period."""
        from spacerobot.control.pose import PoseSettings

        values = {k: v for k, v in self.tracking.to_dict().items()}
        for k, v in self.vibration.to_dict().items():
            values[_VIBRATION_KEYS.get(k, k)] = v
        values["period"] = self.simulation.period
        return PoseSettings(**values)

    def initial_state(self, robot):
        """(q0, v0) of [initial] on `robot` (a spatial Robot of this scenario's description):
        the zero configuration, then xi, then the coordinates named in q (which win), the
        base's attitude; the speeds named in v, the others 0."""
        q = np.array(robot.zero_configuration(), dtype=float)
        names_q = list(robot.coordinate_names())
        first = 7 + robot.description.n_links
        xi = self.initial.xi
        if isinstance(xi, tuple):
            for k, value in xi:
                q[names_q.index(k)] = value
        else:
            for j, k in enumerate(names_q[first:]):
                if _bending(k):
                    q[first + j] = xi
        for k, value in self.initial.q:
            q[names_q.index(k)] = value
        q[3:7] = self.initial.attitude
        v = np.zeros(robot.nv)
        names_v = list(robot.speed_names())
        for k, value in self.initial.v:
            v[names_v.index(k)] = value
        return q, v

    def setup(self, robot=None):
        """(robot, controller, q0, v0) of a run: the Robot (built once per description),
        the PoseController and the initial state."""
        from spacerobot.control.pose import PoseController
        from spacerobot.model.robot import Robot

        robot = robot if robot is not None else Robot(description=self.robot)
        q0, v0 = self.initial_state(robot)
        target = self.target.target(robot, q0)
        return robot, PoseController(robot, self.settings(), target), q0, v0


def _bending(name):
    """Whether an elastic coordinate's name (eta{i}{y|z|t}_{k}) is a bending one."""
    return name.rstrip("0123456789").endswith(("y_", "z_"))


def _value(v):
    """A TOML value, tables inline."""
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }" if v else "{}"
    return toml_value(v)


def load_spatial_scenario(name_or_path):
    """A shipped spatial scenario by name, or a spatial scenario file by path."""
    return SpatialScenario.from_dict(read_document(name_or_path), source=str(name_or_path))


def load_either(name_or_path):
    """A scenario of either kind by name or path: a SpatialScenario when its robot is a
    spatial description, else the planar ``Scenario`` (``scenario.load_scenario``)."""
    from spacerobot.simulation.scenario import load_scenario

    document = read_document(name_or_path)
    if is_spatial_scenario(document, str(name_or_path)):
        return SpatialScenario.from_dict(document, source=str(name_or_path))
    return load_scenario(name_or_path)


# --- a run and its judgement ---------------------------------------------------------


def input_groups(robot):
    """{group: slice of u}: base force, base torque, joint torques, piezo moments."""
    L = robot.description.n_links
    return {
        "base_force": slice(0, 3),
        "base_torque": slice(3, 6),
        "joint_torques": slice(6, 6 + L),
        "piezo_moments": slice(6 + L, robot.nu),
    }


def run(scenario, progress=None, limits=None, robot=None):
    """Simulate a spatial scenario to its end (or its failure): (robot, SpatialResult)."""
    from spacerobot.simulation.spatial import simulate

    robot, controller, q0, v0 = scenario.setup(robot)
    s = scenario.simulation
    # one sample of a controller of its own first: the compiled loop is compiled (or loaded
    # from the cache) outside the run's wall time
    simulate(robot, scenario.setup(robot)[1], s.period, q0=q0, v0=v0, dt=s.period)
    result = simulate(
        robot, controller, s.duration, q0=q0, v0=v0, dt=s.period, substeps=s.substeps,
        progress=progress, limits=limits, noise=scenario.noise, faults=scenario.faults,
    )  # fmt: skip
    return robot, result


def true_final_errors(result, robot):
    """(|e_p|, |e_att|) at the last logged sample from the plant's true state, torsion
    included, against the logged target: the logged errors are those the controller saw,
    with the hidden (torsion) coordinates taken as zero."""
    from spacerobot.control import attitude

    k = len(result.logs["e"]) - 1
    T = robot.output_frame(result.q[k])
    Q_e, dQ, e_att = np.empty(4), np.empty(4), np.empty(3)
    attitude.quaternion_of(np.ascontiguousarray(T[:3, :3]), Q_e)
    attitude.attitude_error(result.logs["Q_t"][k], Q_e, dQ, e_att)
    e_p = result.logs["p_t"][k] - T[:3, 3]
    return float(np.linalg.norm(e_p)), float(np.linalg.norm(e_att))


def docking_summary(result, tolerances, robot):
    """What summary.json says of a spatial run beyond its status: the docking judgement
    against `tolerances` (DockingTolerances) and the peak inputs per group.

    The errors are the logged ones, at the sample times t[:-1]: docked when the run finished
    and from some sample on every error stays within its tolerance to the last sample (the
    docking time is that sample's)."""
    e, ed = result.logs.get("e"), result.logs.get("ed")
    k = 0 if e is None else len(e)
    out = {
        "samples": int(k),
        "per_sample_ms": 1e3 * result.wall_time / k if k else None,
        "tolerances": tolerances.to_dict(),
    }
    if k == 0:
        return {**out, "docked": False, "docking_time": None}
    ep = np.linalg.norm(e[:, :3], axis=1)
    ea = np.linalg.norm(e[:, 3:], axis=1)
    rate_out = np.abs(ed).max(axis=1) > tolerances.rate
    inside = (ep <= tolerances.position) & (ea <= tolerances.attitude) & ~rate_out
    outside = np.flatnonzero(~inside)
    first = 0 if outside.size == 0 else int(outside[-1]) + 1
    docked = bool(result.success and first < k)
    peaks = {
        name: float(np.abs(result.u[:, part]).max()) if result.u[:, part].size else 0.0
        for name, part in input_groups(robot).items()
    }
    true_p, true_a = true_final_errors(result, robot)
    return {
        **out,
        "docked": docked,
        "docking_time": float(result.t[first]) if docked else None,
        "final_position_error": float(ep[-1]),
        "final_attitude_error": float(ea[-1]),
        # the same from the true state: the controller does not see torsion (pose §5)
        "final_true_position_error": true_p,
        "final_true_attitude_error": true_a,
        "final_time": float(result.t[k - 1]),
        "max_rate_error": float(np.abs(ed).max()),
        "peak_inputs": peaks,
        "rate_error_share": float(rate_out.mean()),
    }
