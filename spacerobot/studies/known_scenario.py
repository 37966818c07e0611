"""Known-target scenario files (Chapter 3): ``kind = "known-target"`` and their sections.

A file (``spacerobot/scenarios/known-case*.toml``) carries the tables ``[robot]``,
``[plan]``, ``[control]`` and ``[simulation]`` below; :func:`load_any` reads either
kind of scenario by the file's ``kind``. Loading and checking one needs no compiled
code (the study that runs it is ``spacerobot.studies.known_target``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from spacerobot.errors import ScenarioError
from spacerobot.model.description import Description
from spacerobot.planning.kinematics import CASES, PlanningKinematics
from spacerobot.simulation.scenario import (
    Document,
    Section,
    any_vector,
    boolean,
    choice,
    document_values,
    finite,
    integer,
    nonnegative,
    positive,
    section_field,
)

__all__ = [
    "KIND",
    "KnownScenario",
    "PlanSection",
    "ControlSection",
    "NonlinearSection",
    "planning_kinematics",
    "chapter3_problem",
    "load_any",
    "compile_parts_of",
    "compile_parts",
]

KIND = "known-target"


@dataclass(frozen=True)
class PlanSection(Section):
    """The optimal plan of Sec. 3.1 (desired output Eq. 3.41)."""

    c: tuple = section_field(
        tuple(CASES[1]),
        any_vector(),
        "q(0) = [x0, y0, th1, th2, th3] (Sec. 3.4; th0 = 0); [x0, y0, th1, ..., th_L] on a chain",
    )
    method: str = section_field("homotopy", choice("homotopy", "newton"), "solver of Eq. (3.30)")
    formulation: str = section_field("euler", choice("euler", "pontryagin"), "Eq. (3.21) or (3.14)")
    n_steps: int = section_field(1000, integer(10), "RK4 steps of the plan on [0, t_f]")


@dataclass(frozen=True)
class ControlSection(Section):
    """Vibration and perturbation control of Secs. 3.3 and 3.4 (ii)."""

    position_weight: float = section_field(1.0e4, nonnegative, "Q on q1 (Sec. 3.4)")
    velocity_weight: float = section_field(0.0, nonnegative, "Q on qd1 (Sec. 3.4)")
    r_weight: float = section_field(1.0, positive, "R = r I")
    xi: float = section_field(
        0.01, finite, "initial xi of the first-order state (docs/model.md §7)"
    )
    grid: int = section_field(501, integer(3), "design grid points on [0, t_f]")
    riccati_substeps: int = section_field(
        2, integer(1), "exact Hamiltonian steps per grid interval"
    )


@dataclass(frozen=True)
class NonlinearSection(Section):
    """F0 + F1 applied to the full nonlinear model (the Chapter 4 simulator)."""

    enabled: bool = section_field(True, boolean, "run the nonlinear comparison")
    period: float = section_field(0.001, positive, "sampling period of F1's feedback [s]")
    substeps: int = section_field(4, integer(1), "RK4 steps per period")


@dataclass(frozen=True)
class KnownScenario(Document):
    name: str = "known"
    description: str = ""
    robot: Description = field(default_factory=Description.dissertation)
    plan: PlanSection = field(default_factory=PlanSection)
    control: ControlSection = field(default_factory=ControlSection)
    simulation: NonlinearSection = field(default_factory=NonlinearSection)

    SECTIONS = {"plan": PlanSection, "control": ControlSection, "simulation": NonlinearSection}
    KIND = KIND

    @classmethod
    def from_dict(cls, document, source="<dict>"):
        if document.get("kind", KIND) != KIND:
            raise ScenarioError(f"{source}: kind = {document['kind']!r}: expected {KIND!r}")
        values = document_values(document, source, cls.SECTIONS, extra=("kind",))
        robot = values.get("robot") or Description.dissertation()
        if not robot.preset:
            problem = chapter3_problem(robot)
            if problem is not None:
                raise ScenarioError(
                    f"{source}: robot.description = {robot.source or robot.name!r}: the Chapter 3 "
                    f"planner and its first-order system are not available for this robot: "
                    f"{problem}"
                )
        n = planning_kinematics(robot).n
        plan = values.get("plan", PlanSection())
        if len(plan.c) != n:
            given = document["plan"]["c"] if "plan" in values and "c" in document["plan"] else None
            c = list(plan.c) if given is None else given
            of = ""
            if not robot.preset:
                names = ", ".join(["x0", "y0"] + [f"th{i}" for i in range(1, n - 1)])
                of = (
                    f": the Chapter 3 planner and its first-order system run on the planning "
                    f"coordinates [{names}] of robot.description = "
                    f"{robot.source or robot.name!r} (chain {robot.chain.key})"
                )
            raise ScenarioError(f"{source}: plan.c = {c!r}: expected a list of {n} numbers{of}")
        return cls(**values)


def planning_kinematics(robot: Description) -> PlanningKinematics:
    """The planning kinematics (Eq. 3.40 with L0) of a scenario's robot."""
    return PlanningKinematics.from_description(robot)


def chapter3_problem(description):
    """Why the known-target study cannot run on a description, or None if it can.

    The plan needs at least two links (a redundant coordinate to resolve, Sec.
    3.1) and the first-order design (Eqs. 3.32-3.39) a flexible link whose
    vibration it controls. (The real forces ``F0 = G^-1 Q0``, Eq. 2.17, also
    need a nonsingular G: the scenario's robot description is checked for it.)
    """
    if len(description.links) < 2:
        return (
            f"{len(description.links)} link: the planner resolves the redundancy of at least "
            "two links (n = L + 2 > 3 planning coordinates)"
        )
    if not description.modes():
        return "no flexible link: there is no vibration for the first-order design to control"
    return None


def load_any(name_or_path):
    """A Chapter 4 Scenario or a Chapter 3 KnownScenario, by the file's ``kind``."""
    from spacerobot.simulation.scenario import load_scenario, read_document

    document = read_document(name_or_path)
    if document.get("kind") == "known-target":
        return KnownScenario.from_dict(document, source=str(name_or_path))
    return load_scenario(name_or_path)


def compile_parts_of(scenario):
    """The compiled parts a run of `scenario` needs (``spacerobot.simulation.warmup``):
    Chapter 4's closed loop with the kernels of the controller's robot and, under a
    ``[plant]`` with other equations (the stiffening), the plant's mass matrix and velocity
    term, or the known-target study's planner, design and
    check. Listing them builds nothing."""
    if isinstance(scenario, KnownScenario):
        return compile_parts(scenario)
    from spacerobot.simulation.warmup import loop_parts, plant_parts

    parts = loop_parts(scenario.robot)
    if not scenario.plant.matches:
        parts += plant_parts(scenario.plant.plant_of(scenario.robot), scenario.robot)
    return parts


def compile_parts(sc: KnownScenario):
    """The independently compiled parts a known-target run needs (``simulation.warmup``).

    The planner (its shooting map, for this scenario's method, formulation and
    chain), the perturbation kernels of the chain and, when the nonlinear check
    runs, the parts of the closed loop. Listing them compiles nothing: the planner's and
    the perturbation kernels' parts compile in ``spacerobot.studies.known_target``, named by
    string.
    """
    from spacerobot.simulation import warmup

    here = "spacerobot.studies.known_target"  # where the planner and perturbation compile
    chain = planning_kinematics(sc.robot).n
    parts = [
        warmup.Part(
            f"planner n={chain} {sc.plan.method} {sc.plan.formulation}",
            "planner",
            "the planner",
            f"{here}:compile_planner",
            (sc,),
        ),
        warmup.Part(
            f"perturbation {warmup.chain_key(sc.robot)}",
            "perturbation",
            "the perturbation kernels",
            f"{here}:compile_perturbation",
            (sc.robot,),
        ),
    ]
    if sc.simulation.enabled:
        parts += warmup.loop_parts(sc.robot)
    return parts
