"""Every command keeps the promise: bad input is one line on stderr, exit status 2.

Each case below feeds one of the newer commands (``python -m spacerobot spatial``,
``spinup``, ``stiffening``, ``convergence``, ``warmup`` and ``--robot``) one malformed or
absurd input: an option's value, an output folder, a description file written to
tmp_path with one defect, or a job too large for the machine. Each must end in exit status
2 with exactly one line on stderr, ``error: ...``, naming the option, file or key and the
value, and leave nothing in its output folder. The commands' ``main(argv)`` run in this
process, and every case is refused before anything is derived or compiled but for the
few marked ``compiles`` (they need the spatial recursion's M, which the spatial tests
compile anyway).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from spacerobot.cli import common
from spacerobot.cli import convergence as convergence_cli
from spacerobot.cli import spatial as spatial_cli
from spacerobot.cli import spinup as spinup_cli
from spacerobot.cli import stiffening as stiffening_cli
from spacerobot.cli import summary as summary_cli
from spacerobot.cli import warmup as warmup_cli

COMMANDS = {
    "spatial": spatial_cli.main,
    "spinup": spinup_cli.main,
    "stiffening": stiffening_cli.main,
    "convergence": convergence_cli.main,
    "warmup": warmup_cli.main,
    "summary": summary_cli.main,
}

#: A small spatial robot: a base, a flexible boom, a rigid hand (each case changes one key).
SPATIAL = {
    "name": "small",
    "spatial": True,
    "base": {"mass": 40.0, "inertia": [80.0, 80.0, 83.3]},
    "link": [
        {
            "name": "boom",
            "type": "flexible",
            "mass": 100.0,
            "length": 10.0,
            "joint": {"position": [0.0, 2.5, 0.0], "axis": [0.0, 0.0, 1.0]},
            "bending_y": {"EI": 1e4, "modes": 2},
            "bending_z": {"EI": 1e4, "modes": 2},
        },
        {
            "name": "hand",
            "type": "rigid",
            "mass": 2.0,
            "length": 2.0,
            "inertia": [0.1, 0.7, 0.7],
            "joint": {"axis": [0.0, 0.0, 1.0]},
        },
    ],
}

#: The dissertation's robot as a planar description file (its kernels are shipped).
PLANAR = {
    "name": "planar",
    "base": {"mass": 40.0, "inertia": 83.333, "first_moment": [0.0, 0.0], "mount": 2.5},
    "link": [
        {"name": "arm 1", "type": "flexible", "mass": 100.0, "length": 10.0, "EI": 1e4,
         "modes": 5},
        {"name": "arm 2", "type": "flexible", "mass": 100.0, "length": 10.0, "EI": 1e4,
         "modes": 5},
        {"name": "end-effector", "type": "rigid", "mass": 2.0, "length": 2.0,
         "first_moment": 2.0, "inertia": 333.333},
    ],
}  # fmt: skip


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)  # nan and inf are TOML too
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    return str(v)


def _dumps(document):
    """TOML of a description: top-level keys, tables, then the [[link]] array."""
    lines = [f"{k} = {_value(v)}" for k, v in document.items() if not isinstance(v, (dict, list))]
    for key, table in document.items():
        if isinstance(table, dict):
            lines += ["", f"[{key}]"] + [f"{k} = {_value(v)}" for k, v in table.items()]
    for link in document.get("link", []):
        lines += ["", "[[link]]"] + [f"{k} = {_value(v)}" for k, v in link.items()]
    return "\n".join(lines) + "\n"


def _edited(base, changes):
    """A copy of `base` with `changes` ({path: value}; a path is a tuple of keys and link
    indices; the value None deletes)."""
    document = json.loads(json.dumps(base))
    for path, value in changes.items():
        holder = document
        for key in path[:-1]:
            holder = holder[key]
        if value is None:
            del holder[path[-1]]
        else:
            holder[path[-1]] = value
    return document


@dataclass
class Case:
    """One malformed input: the command, its arguments and what stderr must name.

    ``{file}`` in `argv` is a file written to tmp_path (`text` or `raw`), ``{out}`` an
    output folder that must stay absent, ``{existing}`` a file that must stay as it is.
    """

    id: str
    command: str
    argv: list
    words: list
    status: int = 2
    text: str | None = None
    raw: bytes | None = None
    compiles: bool = False
    suffix: str = ".toml"


def spatial(id, argv, *words, **kw):
    return Case(id, "spatial", ["seven-joint-booms", "--out", "{out}", *argv], list(words), **kw)


def spinup(id, argv, *words, **kw):
    return Case(id, "spinup", ["--out", "{out}", *argv], list(words), **kw)


def convergence(id, argv, *words, **kw):
    return Case(id, "convergence", ["--out", "{out}", *argv], list(words), **kw)


def stiffening(id, argv, *words, **kw):
    return Case(id, "stiffening", argv, list(words), **kw)


def robot(id, changes, *words, base=SPATIAL, **kw):
    """``python -m spacerobot --robot FILE`` on a description with one defect."""
    text = _dumps(_edited(base, changes))
    return Case(id, "summary", ["--robot", "{file}"], ["{file}", *words], text=text, **kw)


B, L0, L1 = ("base",), ("link", 0), ("link", 1)

CASES = [
    # python -m spacerobot spatial
    Case("spatial-nothing", "spatial", [], ["required", "example", "--out"]),
    Case("spatial-no-out", "spatial", ["seven-joint-booms"], ["required", "--out"]),
    Case("spatial-unknown-example", "spatial", ["nope", "--out", "{out}"], ["'nope'", "choose"]),
    spatial("spatial-piezo-nan", ["--piezo", "nan"], "--piezo", "'nan'", ">= 0"),
    spatial("spatial-piezo-inf", ["--piezo", "inf"], "--piezo", "'inf'", "finite"),
    spatial("spatial-piezo-minus-inf", ["--piezo=-inf"], "--piezo", "'-inf'"),
    spatial("spatial-piezo-negative", ["--piezo", "-1"], "--piezo", "'-1'", ">= 0"),
    spatial("spatial-piezo-word", ["--piezo", "strong"], "--piezo", "'strong'"),
    spatial("spatial-duration-nan", ["--duration", "nan"], "--duration", "'nan'", "positive"),
    spatial("spatial-duration-inf", ["--duration", "inf"], "--duration", "'inf'"),
    spatial("spatial-duration-zero", ["--duration", "0"], "--duration", "'0'", "positive"),
    spatial("spatial-duration-negative", ["--duration", "-5"], "--duration", "'-5'"),
    spatial("spatial-duration-word", ["--duration", "long"], "--duration", "'long'"),
    spatial(
        "spatial-duration-below-a-sample",
        ["--duration", "1e-9"],
        "--duration = 1e-09",
        "one sample",
        "dt = 0.001",
    ),
    spatial(
        "spatial-duration-1e12",
        ["--duration", "1e12"],
        "--duration = 1000000000000.0",
        "the logs of 1e+15 samples",
        "--max-memory",
    ),
    spatial("spatial-duration-1e300", ["--duration", "1e300"], "--duration = 1e+300", "TiB"),
    spatial("spatial-duration-1e5", ["--duration", "1e5"], "--duration = 100000.0", "GiB"),
    Case(
        "spatial-other-example-1e12",
        "spatial",
        ["spatial-dissertation", "--out", "{out}", "--duration", "1e12"],
        ["--duration = 1000000000000.0", "--max-memory"],
    ),
    spatial(
        "spatial-duration-beyond-a-given-memory",
        ["--duration", "100", "--max-memory", "0.001"],
        "--duration = 100.0",
        "MiB",
        "--max-memory",
    ),
    spatial(
        "spatial-beyond-a-given-time",
        ["--max-hours", "1e-6"],
        "duration = 20.0",
        "RK4 steps",
        "--max-hours",
        compiles=True,
    ),
    spatial("spatial-max-memory-negative", ["--max-memory", "-1"], "--max-memory", "'-1'"),
    spatial("spatial-max-memory-nan", ["--max-memory", "nan"], "--max-memory", "'nan'"),
    spatial("spatial-max-hours-zero", ["--max-hours", "0"], "--max-hours", "'0'"),
    spatial("spatial-max-hours-word", ["--max-hours", "long"], "--max-hours", "'long'"),
    spatial("spatial-unknown-option", ["--frobnicate"], "--frobnicate", "expected"),
    spatial("spatial-two-examples", ["spatial-dissertation"], "spatial-dissertation"),
    Case(
        "spatial-out-a-file",
        "spatial",
        ["seven-joint-booms", "--out", "{existing}"],
        ["--out", "{existing}", "is a file"],
    ),
    Case(
        "spatial-out-under-a-file",
        "spatial",
        ["seven-joint-booms", "--out", "{existing}/sub"],
        ["--out", "{existing}", "is a file"],
    ),
    Case("spatial-out-empty", "spatial", ["seven-joint-booms", "--out", ""], ["--out", "''"]),
    # python -m spacerobot spinup
    Case("spinup-no-out", "spinup", [], ["required", "--out"]),
    Case("spinup-out-a-file", "spinup", ["--out", "{existing}"], ["--out", "is a file"]),
    Case(
        "spinup-out-under-a-file",
        "spinup",
        ["--out", "{existing}/deeper/still"],
        ["--out", "is a file"],
    ),
    spinup("spinup-modes-zero", ["--modes", "0"], "--modes = 0", "1..8"),
    spinup("spinup-modes-nine", ["--modes", "9"], "--modes = 9", "1..8"),
    spinup("spinup-modes-word", ["--modes", "five"], "--modes", "'five'", "integer"),
    spinup("spinup-modes-float", ["--modes", "2.5"], "--modes", "'2.5'", "integer"),
    spinup("spinup-elements-zero", ["--elements", "0"], "--elements = 0", ">= 1"),
    spinup("spinup-rate-zero", ["--rate", "0"], "--rate", "'0'", "positive number of rad/s"),
    spinup("spinup-rate-nan", ["--rate", "nan"], "--rate", "'nan'", "positive"),
    spinup("spinup-rate-word", ["--rate", "six"], "--rate", "'six'", "positive"),
    spinup("spinup-elements-negative", ["--elements", "-3"], "--elements = -3"),
    spinup("spinup-elements-word", ["--elements", "ten"], "--elements", "'ten'"),
    spinup(
        "spinup-elements-1e8",
        ["--elements", "100000000"],
        "--elements = 100000000",
        "matrices",
        "--max-memory",
    ),
    spinup(
        "spinup-elements-beyond-a-day",
        ["--elements", "2000"],
        "--elements = 2000",
        "RK4 steps",
        "--max-hours",
    ),
    spinup(
        "spinup-elements-beyond-a-given-time",
        ["--elements", "100", "--max-hours", "0.001"],
        "--elements = 100",
        "--max-hours",
    ),
    spinup("spinup-max-memory-zero", ["--max-memory", "0"], "--max-memory", "'0'"),
    spinup("spinup-max-hours-nan", ["--max-hours", "nan"], "--max-hours", "'nan'"),
    spinup("spinup-unknown-option", ["--fast"], "--fast", "expected"),
    spinup("spinup-positional", ["now"], "now", "expected"),
    # python -m spacerobot stiffening
    stiffening("stiffening-modes-nine", ["--modes", "9"], "--modes = 9", "1..8"),
    stiffening("stiffening-modes-zero", ["--modes", "0"], "--modes = 0", "1..8"),
    stiffening("stiffening-modes-second-bad", ["--modes", "3", "12"], "--modes = 12"),
    stiffening("stiffening-modes-word", ["--modes", "three"], "--modes", "'three'"),
    stiffening("stiffening-modes-none", ["--modes"], "--modes", "expected at least one"),
    stiffening("stiffening-unknown-option", ["--rates", "1"], "--rates", "expected"),
    # python -m spacerobot convergence
    Case("convergence-no-out", "convergence", [], ["required", "--out"]),
    Case("convergence-out-a-file", "convergence", ["--out", "{existing}"], ["--out", "file"]),
    convergence(
        "convergence-elements-4",
        ["--robots", "one-flexible-arm", "--elements", "4"],
        "--elements = 4",
        "E/4 = 1",
        "fewer than the 4 frequencies",
        "at least 8 elements",
    ),
    convergence("convergence-elements-6", ["--elements", "6"], "--elements = 6", "multiple of 4"),
    convergence("convergence-elements-zero", ["--elements", "0"], "--elements = 0"),
    convergence("convergence-elements-word", ["--elements", "many"], "--elements", "'many'"),
    convergence(
        "convergence-elements-4e8",
        ["--elements", "400000000"],
        "--elements = 400000000",
        "matrices",
        "--max-memory",
    ),
    convergence(
        "convergence-elements-beyond-a-given-time",
        ["--elements", "160", "--max-hours", "1e-5"],
        "--elements = 160",
        "--max-hours",
    ),
    convergence("convergence-modes-nine", ["--modes", "9"], "--modes: N = 9", "1..8"),
    convergence("convergence-modes-zero", ["--modes", "0 1"], "--modes: N = 0"),
    convergence("convergence-modes-words", ["--modes", "a b"], "--modes", "'a b'", "integers"),
    convergence("convergence-modes-empty", ["--modes", ""], "--modes = ()"),
    convergence(
        "convergence-family-unknown",
        ["--families", "quasi"],
        "--families = 'quasi'",
        "quasi-comparison",
    ),
    convergence("convergence-robot-unknown", ["--robots", "nope"], "--robots", "'nope'"),
    convergence(
        "convergence-robots-of-two-kinds",
        ["--robots", "seven-joint-booms", "dissertation"],
        "--robots: seven-joint-booms",
        "spatial",
        "planar",
    ),
    convergence(
        "convergence-spatial-modes-zero",
        ["--robots", "seven-joint-booms", "--modes", "0"],
        "--modes: N = 0",
        "1..8",
    ),
    convergence(
        "convergence-spatial-torsion-unknown",
        ["--robots", "seven-joint-booms", "--torsion", "cosines"],
        "--torsion",
        "'cosines'",
    ),
    convergence(
        "convergence-robot-file-bad",
        ["--robots", "{file}"],
        "--robots",
        "{file}",
        "mass = -1.0",
        text=_dumps(_edited(PLANAR, {(*L0, "mass"): -1.0})),
    ),
    convergence(
        "convergence-rigid-robot",
        ["--robots", "{file}"],
        "no flexible link",
        text=_dumps(
            _edited(
                PLANAR,
                {
                    ("link",): [
                        {"type": "rigid", "mass": 1.0, "length": 1.0},
                        {"type": "rigid", "mass": 1.0, "length": 1.0},
                    ]
                },
            )
        ),
    ),
    convergence("convergence-max-hours-zero", ["--max-hours", "0"], "--max-hours", "'0'"),
    # python -m spacerobot warmup
    Case("warmup-unknown-scenario", "warmup", ["nope"], ["'nope'"]),
    Case("warmup-not-toml", "warmup", ["{file}"], ["{file}", "invalid TOML"], text="x = = 1\n"),
    Case("warmup-unknown-option", "warmup", ["--all"], ["--all", "expected"]),
    Case("warmup-a-folder", "warmup", ["{dir}"], ["{dir}"]),
    # python -m spacerobot --robot NAME|FILE
    Case("robot-unknown-name", "summary", ["--robot", "nope"], ["'nope'", "seven-joint-booms"]),
    Case("robot-missing-file", "summary", ["--robot", "no/such.toml"], ["'no/such.toml'"]),
    Case("robot-folder", "summary", ["--robot", "{dir}"], ["{dir}"]),
    Case(
        "robot-not-utf8",
        "summary",
        ["--robot", "{file}"],
        ["{file}", "not UTF-8", "line 1"],
        raw=b'name = "\xff\xfe"\nspatial = true\n',
    ),  # fmt: skip
    Case(
        "robot-invalid-toml",
        "summary",
        ["--robot", "{file}"],
        ["{file}", "invalid TOML"],
        text="spatial = true\n[base\n",
    ),
    Case("robot-modes-nine", "summary", ["--modes", "9"], ["--modes = 9", "1..8"]),
    Case("robot-modes-word", "summary", ["--modes", "many"], ["--modes", "'many'"]),
    Case(
        "robot-spatial-modes",
        "summary",
        ["--robot", "seven-joint-booms", "--modes", "3"],
        ["n_modes = 3", "leave it out"],
    ),
    Case("robot-unknown-command", "summary", ["spatal"], ["spatal", "convergence"]),
    # spatial descriptions: their own fields
    robot("desc-base-mass-negative", {(*B, "mass"): -1.0}, "base.mass = -1.0"),
    robot("desc-base-mass-nan", {(*B, "mass"): float("nan")}, "base.mass = nan"),
    robot("desc-base-inertia-triangle", {(*B, "inertia"): [1.0, 1.0, 5.0]}, "triangle"),
    robot("desc-base-inertia-short", {(*B, "inertia"): [1.0, 1.0]}, "base.inertia"),
    robot("desc-link-type", {(*L1, "type"): "soft"}, "type = 'soft'"),
    robot("desc-link-mass-zero", {(*L1, "mass"): 0.0}, "hand", "mass = 0.0"),
    robot("desc-link-length-inf", {(*L0, "length"): float("inf")}, "boom", "length = inf"),
    robot("desc-link-unknown-key", {(*L1, "colour"): "red"}, "'colour'"),
    robot("desc-rigid-inertia-missing", {(*L1, "inertia"): None}, "inertia is missing"),
    robot("desc-axis-zero", {(*L1, "joint"): {"axis": [0.0, 0.0, 0.0]}}, "joint.axis", "nonzero"),
    robot("desc-axis-nan", {(*L1, "joint"): {"axis": [float("nan"), 0.0, 1.0]}}, "nan"),
    robot("desc-axis-two", {(*L1, "joint"): {"axis": [0.0, 1.0]}}, "joint.axis", "three"),
    robot("desc-modes-nine", {(*L0, "bending_y"): {"EI": 1e4, "modes": 9}}, "modes = 9"),
    robot("desc-ei-negative", {(*L0, "bending_y"): {"EI": -1.0, "modes": 2}}, "EI = -1.0"),
    robot("desc-ei-missing", {(*L0, "bending_z"): {"modes": 2}}, "EI is missing"),
    robot(
        "desc-shapes-unknown",
        {(*L0, "bending_y"): {"EI": 1e4, "modes": 2, "shapes": "sine"}},
        "shapes = 'sine'",
    ),
    robot(
        "desc-actuators-count",
        {(*L0, "bending_y"): {"EI": 1e4, "modes": 2, "actuators": [5.0]}},
        "expected 2 abscissae",
    ),
    robot(
        "desc-actuator-beyond-the-link",
        {(*L0, "bending_y"): {"EI": 1e4, "modes": 2, "actuators": [5.0, 50.0]}},
        "actuators[1] = 50.0",
    ),
    robot(
        "desc-flexible-parent-position",
        {(*L1, "joint"): {"axis": [0.0, 0.0, 1.0], "position": [1.0, 0.0, 0.0]}},
        "leave position out",
    ),
    robot("desc-no-links", {("link",): []}, "[[link]]"),
    robot("desc-thirteen-links", {("link",): [SPATIAL["link"][1]] * 13}, "13 [[link]]", "1..12"),
    robot(
        "desc-torsion-inertia-zero",
        {(*L0, "torsion"): {"GJ": 1e4, "inertia": 0.0, "modes": 1}},
        "inertia = 0.0",
    ),
    robot(
        "desc-rpy-nan",
        {(*L1, "joint"): {"axis": [0.0, 0.0, 1.0], "rpy": [0.0, float("nan"), 0.0]}},
        "joint.rpy[1] = nan",
    ),
    robot(
        "desc-payload-on-flexible",
        {("link",): SPATIAL["link"][:1], ("payload",): {"mass": 1.0}},
        "payload on the flexible link",
    ),  # fmt: skip
    robot(
        "desc-output-on-flexible",
        {("link",): SPATIAL["link"][:1], ("output",): {"position": [1.0, 0.0, 0.0]}},
        "output.position",
    ),  # fmt: skip
    robot("desc-spatial-false", {("spatial",): False}, "unknown key"),
    # spatial descriptions: what the model computes from them
    robot(
        "desc-ei-1e300",
        {(*L0, "bending_y"): {"EI": 1e300, "modes": 2}},
        "boom",
        "bending_y.EI = 1e+300",
    ),
    robot(
        "desc-ei-1e30-too-fast",
        {(*L0, "bending_y"): {"EI": 1e30, "modes": 2}},
        "boom",
        "bending_y.EI = 1e+30",
        "fastest clamped mode",
        "rad/s",
    ),
    robot(
        "desc-gj-1e300",
        {(*L0, "torsion"): {"GJ": 1e300, "inertia": 0.02, "modes": 1}},
        "boom",
        "torsion.GJ = 1e+300",
    ),
    robot("desc-boom-length-1e200", {(*L0, "length"): 1e200}, "boom", "length = 1e+200"),
    robot("desc-boom-length-1e-200", {(*L0, "length"): 1e-200}, "boom", "length = 1e-200"),
    robot("desc-boom-mass-1e308", {(*L0, "mass"): 1e308}, "boom", "mass = 1e+308"),
    robot("desc-hand-length-1e300", {(*L1, "length"): 1e300}, "hand", "length = 1e+300"),
    robot(
        "desc-hand-centre-1e200",
        {(*L1, "centre"): [1e200, 0.0, 0.0]},
        "hand",
        "centre = [1e+200, 0.0, 0.0]",
    ),
    robot(
        "desc-hand-inertia-1e308-far",
        {(*L1, "centre"): [1e160, 0.0, 0.0], (*L1, "inertia"): [1e308, 1e308, 1e308]},
        "hand",
        "inertia about its joint",
    ),
    robot("desc-base-centre-1e200", {(*B, "centre"): [1e200, 0.0, 0.0]}, "base", "1e+200"),
    robot(
        "desc-payload-far",
        {(*L1, "length"): 1e200, ("payload",): {"mass": 10.0}},
        "hand",
        "1e+200",
    ),
    robot(
        "desc-joint-position-1e200",
        {(*L0, "joint"): {"axis": [0.0, 0.0, 1.0], "position": [1e200, 0.0, 0.0]}},
        "the mass matrix M at the zero configuration",
        "expected",
        compiles=True,
    ),
    robot(
        "desc-point-mass-end-body",
        {(*L1, "centre"): [0.0, 0.0, 0.0], (*L1, "inertia"): [0.0, 0.0, 0.0]},
        "link 'hand'",
        "inertia = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
        "is singular along th2d",
        compiles=True,
    ),
    robot(
        "desc-read-as-spatial-whatever-its-name",
        {(*L1, "inertia"): [1.0, 1.0, 5.0]},
        "hand",
        "triangle inequality",
        suffix=".txt",
    ),
    # planar descriptions: what the model computes from them (the shipped kernels)
    robot("planar-mass-negative", {(*L0, "mass"): -1.0}, "mass = -1.0", base=PLANAR),
    robot(
        "planar-arm-length-1e200",
        {(*L0, "length"): 1e200},
        "link 'arm 1'",
        "length = 1e+200",
        "constant",
        base=PLANAR,
    ),
    robot(
        "planar-mount-1e300",
        {(*B, "mount"): 1e300},
        "the mass matrix M at the zero configuration",
        base=PLANAR,
    ),
    robot(
        "planar-first-moment-1e200",
        {("link", 2, "first_moment"): 1e200},
        "first moment^2 / mass",
        base=PLANAR,
    ),
    robot(
        "planar-EI-1e30",
        {(*L0, "EI"): 1e30},
        "link 'arm 1' (EI = 1e+30",
        "fastest clamped mode",
        "expected modes up to 1e+08 rad/s",
        base=PLANAR,
    ),
]


#: How the commands say what compiles (``spacerobot.cli.progress.Compiling``).
COMPILE_REPORTS = ("  compiling ", "  compiled ", "  still compiling ")


def _materialise(case, tmp_path):
    """The argv of `case` with its file, output folder and existing file under tmp_path."""
    file = tmp_path / f"{case.id}{case.suffix}"
    if case.raw is not None:
        file.write_bytes(case.raw)
    elif case.text is not None:
        file.write_text(case.text)
    existing = tmp_path / "existing.txt"
    existing.write_text("keep me\n")
    out = tmp_path / "out"
    fill = {"file": str(file), "out": str(out), "existing": str(existing), "dir": str(tmp_path)}
    return [a.format(**fill) for a in case.argv], [w.format(**fill) for w in case.words], fill


def _run(command, argv, capsys):
    """(exit status, stdout, stderr) of a command's main(argv) in this process."""
    capsys.readouterr()
    try:
        code = COMMANDS[command](argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    "case",
    [pytest.param(c, id=c.id) for c in CASES],
)
def test_bad_input_is_one_line_naming_it(case, tmp_path, capsys, monkeypatch):
    argv, words, fill = _materialise(case, tmp_path)
    code, _, err = _run(case.command, argv, capsys)
    lines = err.splitlines()
    if case.compiles:  # on a cold cache the compilations are said first, a line each
        lines = [x for x in lines if not x.startswith(COMPILE_REPORTS)]
    assert code == case.status, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "unexpected" not in err and "Traceback" not in err, err
    missing = [w for w in words if w not in lines[0]]
    assert not missing, f"{missing} not in {lines[0]!r}"
    out = tmp_path / "out"
    assert not out.exists() or (out.is_dir() and not any(out.iterdir()))
    assert (tmp_path / "existing.txt").read_text() == "keep me\n"


def test_at_least_a_hundred_malformed_inputs():
    assert len(CASES) >= 100
    assert len({c.id for c in CASES}) == len(CASES)


def test_an_unexpected_error_is_one_line_naming_where_its_traceback_is(
    tmp_path, capsys, monkeypatch
):
    """A fault of the program, not of the input: exit status 1, one line naming the file
    under the cache that holds the traceback; --debug prints the traceback as well."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))

    def fault():
        raise ValueError("operands could not be broadcast together")

    assert common.run_reporting_errors(fault) == 1
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: unexpected ValueError: operands could not be broadcast")
    (log,) = (tmp_path / "spacerobot" / "errors").iterdir()
    assert str(log) in line and "Traceback" in log.read_text()
    assert common.run_reporting_errors(fault, debug=True) == 1
    assert "Traceback" in capsys.readouterr().err


def test_ctrl_c_is_one_line_with_status_130(capsys):
    def interrupted():
        raise KeyboardInterrupt

    assert common.run_reporting_errors(interrupted) == common.EXIT_INTERRUPTED
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: interrupted")


def test_a_run_failure_is_one_line_with_status_1(capsys, monkeypatch, tmp_path):
    """spinup: a reference that diverges is a failed run, not bad input; nothing written."""
    from spacerobot.errors import SolverError
    from spacerobot.studies import spinup

    def diverges(**kwargs):
        raise SolverError("elements = 60: the ANCF reference diverged by t = 0.1 s")

    monkeypatch.setattr(spinup, "spinup_study", diverges)
    monkeypatch.setattr(common, "announce_derivations", lambda *a: None)
    monkeypatch.setattr(spinup_cli, "announce_derivations", lambda *a: None)
    out = tmp_path / "out"
    code, stdout, err = _run("spinup", ["--out", str(out), "--elements", "60"], capsys)
    assert code == 1 and err.splitlines() == [
        "error: elements = 60: the ANCF reference diverged by t = 0.1 s"
    ]
    assert stdout.startswith("spin-up: the reference of 60 ANCF elements (about")
    assert not out.exists()


def test_a_joint_axis_of_huge_or_tiny_numbers_is_normalised():
    from spacerobot.model.spatial.description import Joint

    assert Joint(axis=(1e200, 0.0, 0.0)).axis == (1.0, 0.0, 0.0)
    assert Joint(axis=(0.0, 1e-200, 0.0)).axis == (0.0, 1.0, 0.0)
    assert Joint(axis=(0.0, 3e300, 4e300)).axis == pytest.approx((0.0, 0.6, 0.8))


def test_the_reference_elements_are_checked_for_every_robot_before_the_first_runs():
    """convergence: the rule of E/4 (enough coordinates for the frequencies compared) for
    one-flexible-arm refuses E = 4 before the dissertation's reference is computed."""
    from spacerobot.errors import ParameterError
    from spacerobot.studies import convergence as cv

    with pytest.raises(ParameterError, match="elements = 4: the coarsest mesh"):
        cv.check_study(["dissertation", "one-flexible-arm"], [1], ["clamped-free"], 4)
    assert cv.check_study(["dissertation"], [1], ["clamped-free"], 4)[3] == 4


def test_dry_run_lists_the_plants_chain_and_builds_nothing(tmp_path, capsys, monkeypatch):
    """``--dry-run --set plant.stiffening=true`` lists the plant's chain (its derivation and
    its kernels), and derives, builds and compiles nothing."""
    from spacerobot.cli import sim
    from spacerobot.model import build
    from spacerobot.simulation import run, warmup

    def refuse(*args, **kwargs):
        raise AssertionError("a dry run built something")

    derives = build.needs_derivation
    monkeypatch.setattr(build, "_build", refuse)
    monkeypatch.setattr(run, "prepare", refuse)
    monkeypatch.setattr(build, "needs_derivation", lambda c: c.stiffening or derives(c))
    monkeypatch.setattr(warmup, "pending", lambda parts: warmup._unique(parts))
    argv = ["unknown-case1", "--dry-run", "--set", "plant.stiffening=true"]
    code, out, err = _run_sim(sim, [*argv, "--out", str(tmp_path / "out")], capsys)
    assert code == 0, err
    assert "would derive first: the kernels of the chain F5-F5-R-GS (about" in out
    assert "kernels F5-F5-R, " in out and "kernels F5-F5-R-GS" in out
    assert not (tmp_path / "out").exists()


def _run_sim(sim, argv, capsys):
    capsys.readouterr()
    code = sim.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_a_first_use_that_derives_says_so_with_an_estimate(capsys, monkeypatch):
    """The stiffening command's chains: about 40 s for F5-F5-R-GS, 2 min for F8-F8-R-GS (a
    first use derives 0.57 of the 72 s and 238 s measured on the project's machine,
    docs/model.md §11)."""
    from spacerobot.model import build
    from spacerobot.model.description import Description

    stiff = [Description.dissertation(n_modes=N).with_stiffening() for N in (5, 8)]
    seconds = [build.derivation_seconds(d.chain) for d in stiff]
    assert 20 < seconds[0] < 80 and 90 < seconds[1] < 360
    monkeypatch.setattr(build, "needs_derivation", lambda chain: True)
    common.announce_derivations("stiffening", stiff)
    (line,) = capsys.readouterr().err.splitlines()
    assert "derives the kernels of the chains F5-F5-R-GS, F8-F8-R-GS (about" in line
    assert "a line every 15 s" in line


def test_the_warmup_estimate_includes_a_derivation(monkeypatch):
    """A kernels part whose chain is neither shipped nor built: its derivation is said and
    counted in the estimate (the warmup said "about 20 s" and then derived for minutes)."""
    from spacerobot.model import build
    from spacerobot.model.description import Description
    from spacerobot.simulation import warmup

    stiff = Description.dissertation(n_modes=5).with_stiffening()
    parts = warmup.loop_parts(stiff)
    monkeypatch.setattr(build, "needs_derivation", lambda chain: chain.stiffening)
    monkeypatch.setattr(build, "needs_later", lambda chain: chain.stiffening)
    monkeypatch.setattr(warmup, "pending", lambda parts: warmup._unique(parts))
    monkeypatch.setattr(warmup, "_run_here", lambda part, result, say: None)
    monkeypatch.setattr(warmup, "_record", lambda times: None)
    # the controller's kernels: the first use and the partitions it leaves for later
    both = build.derivation_seconds(stiff.chain) + build.derivation_seconds(stiff.chain, True)
    assert warmup.derivations(parts) == {"F5-F5-R-GS": both}
    plant = warmup.plant_parts(stiff, Description.dissertation(n_modes=5))
    assert warmup.derivations(plant) == {"F5-F5-R-GS": build.derivation_seconds(stiff.chain)}
    seconds, _ = warmup.estimate(parts, 1)
    assert seconds > both + warmup.ESTIMATES["loop"] / 2
    said = []
    warmup.ensure(parts, report=said.append, parallel=False)
    assert "(first use; deriving the chain F5-F5-R-GS first; about" in said[0], said
