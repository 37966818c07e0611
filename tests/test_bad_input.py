"""Bad input everywhere: every malformed scenario file, parameter and option is one line on stderr.

Each case below is a shipped scenario (``unknown-case1.toml`` or
``known-case1.toml``) with exactly one defect, or a shipped scenario with one
bad command-line option. For every case ``python -m spacerobot.sim`` must exit
with status 2 and write exactly one non-empty line to stderr, without a
traceback, naming the file (or the option), the offending field and its value.
No case may get as far as a run: loading and validation raise the errors.
"""

import json
import math
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import spacerobot
from spacerobot.cli import sim
from spacerobot.cli.sim import load_any, main

SHIPPED = Path(spacerobot.__file__).parent / "scenarios"
BASES = {"U": "unknown-case1.toml", "K": "known-case1.toml"}
DELETE = object()


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return repr(v)  # nan, inf and -inf are TOML too
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def _dumps(document):
    lines = [f"{k} = {_value(v)}" for k, v in document.items() if not isinstance(v, dict)]
    for key, table in document.items():
        if isinstance(table, dict):
            lines += ["", f"[{key}]"] + [f"{k} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _base(name):
    return tomllib.loads((SHIPPED / BASES[name]).read_text())


def _edited(name, changes):
    """The base document with dotted keys set (or deleted with DELETE)."""
    document = _base(name)
    for key, value in changes.items():
        *tables, last = key.split(".")
        target = document
        for t in tables:
            target = target.setdefault(t, {})
        if value is DELETE:
            del target[last]
        else:
            target[last] = value
    return document


@dataclass
class Case:
    """One defect: the file to write (or none) and the words stderr must hold."""

    id: str
    words: list
    base: str | None = "U"  # "U", "K" or None (no file: argv only)
    changes: dict = field(default_factory=dict)
    raw: bytes | None = None  # the file's bytes, instead of an edited base
    argv: list = field(default_factory=list)  # after the file (or the whole argv)
    make: str = "file"  # file, dir or none (the path given does not exist)


def U(id, changes, *words, argv=()):
    return Case(id, list(words), "U", dict(changes), argv=list(argv))


def K(id, changes, *words, argv=()):
    return Case(id, list(words), "K", dict(changes), argv=list(argv))


def CLI(id, argv, *words):
    return Case(id, list(words), None, argv=list(argv))


CASES = [
    # unknown keys and sections
    U("unknown-top-level-key", {"speed": 3}, "speed", "3"),
    U("unknown-key-in-section", {"tracking.betta": 3}, "tracking", "betta", "3"),
    U("unknown-robot-key", {"robot.mass1": 3.0}, "robot", "mass1", "3.0"),
    U("unknown-section", {"trackin": {"beta": 1.0}}, "trackin"),
    U("unknown-plant-key", {"plant.stiffness": 2.0}, "plant", "stiffness", "2.0"),
    U("unknown-noise-key", {"noise.sigma": 0.1}, "noise", "sigma", "0.1"),
    U("kind-not-known-target", {"kind": "other"}, "kind", "'other'", "known-target"),
    U("kind-not-a-string", {"kind": 3}, "kind", "3", "known-target"),
    # missing fields
    K("known-target-without-kind", {"kind": DELETE}, "plan", "kind"),
    CLI(
        "set-without-equals",
        ["unknown-case1", "--set", "tracking.beta"],
        "--set",
        "tracking.beta",
        "KEY=VALUE",
    ),
    CLI("set-without-key", ["unknown-case1", "--set", "=5"], "--set", "=5", "KEY=VALUE"),
    CLI(
        "set-without-section", ["unknown-case1", "--set", "beta=1"], "--set", "beta", "section.key"
    ),
    CLI("config-without-file", ["--config"], "--config", "expected one argument"),
    CLI("no-scenario", [], "scenario", "--config"),
    CLI(
        "scenario-and-config",
        ["unknown-case1", "--config", "unknown-case2"],
        "unknown-case1",
        "--config",
        "unknown-case2",
    ),
    # wrong types
    U("string-for-number", {"tracking.beta": "big"}, "tracking.beta", "'big'", "number"),
    U("list-for-scalar", {"tracking.beta": [20.0]}, "tracking.beta", "[20.0]", "number"),
    U("bool-for-number", {"simulation.duration": True}, "simulation.duration", "True", "number"),
    U("table-for-number", {"tracking.eps": {"a": 1}}, "tracking.eps", "{'a': 1}", "number"),
    U("short-list", {"target.offset": [0.0, 10.0]}, "target.offset", "[0.0, 10.0]", "3 numbers"),
    U("long-list", {"initial.q_r": [0.0] * 7}, "initial.q_r", "0.0", "6 numbers"),
    U("scalar-for-list", {"target.rate": 1.0}, "target.rate", "1.0", "3 numbers"),
    U(
        "string-in-list",
        {"vibration.q_weight": [1.0, "a", 1.0, 1.0]},
        "vibration.q_weight[1]",
        "'a'",
    ),
    U(
        "number-for-bool",
        {"simulation.continuous": 1},
        "simulation.continuous",
        "1",
        "true or false",
    ),
    U("unknown-choice", {"tracking.law": "fast"}, "tracking.law", "'fast'", "'original'"),
    U("number-for-name", {"name": 5}, "name", "5", "string"),
    U("section-not-a-table", {"simulation": 5}, "simulation", "5", "table"),
    U("robot-not-a-table", {"robot": 5}, "robot", "5", "table"),
    U("string-for-mass", {"robot.m1": "heavy"}, "robot.m1", "'heavy'", "number"),
    U("bool-for-mass", {"robot.m2": True}, "robot.m2", "True", "number"),
    U("list-for-length", {"robot.L1": [10.0]}, "robot.L1", "[10.0]", "number"),
    U("integer-too-large", {"robot.m1": 10**400}, "robot.m1", "1000000000", "finite"),
    U(
        "integer-too-large-for-a-section",
        {"tracking.beta": -(10**400)},
        "tracking.beta",
        "-100000",
        "finite",
    ),
    U("first-moment-too-large", {"robot.S0x": 1.0e200}, "robot.I0", "83.333", "S0x^2"),
    # physical parameters: positive masses, lengths, stiffnesses, inertias
    *[
        U(f"nonpositive-{k}", {f"robot.{k}": v}, f"robot.{k}", repr(v), "positive")
        for k, v in [
            ("m0", 0.0),
            ("m1", -1.0),
            ("m2", 0),
            ("m3", -2.0),
            ("L0", 0.0),
            ("L1", -10.0),
            ("L2", 0.0),
            ("L3", -2),
            ("EI1", 0.0),
            ("EI2", -1.0e4),
            ("I0", 0.0),
            ("I3", -1.0),
        ]
    ],
    U("nan-mass", {"robot.m3": math.nan}, "robot.m3", "nan", "finite"),
    U("inf-stiffness", {"robot.EI1": math.inf}, "robot.EI1", "inf", "finite"),
    U("I3-below-S3-squared-over-m3", {"robot.I3": 1.0}, "robot.I3", "1.0", "S3^2 / m3"),
    U("I0-below-S0-squared-over-m0", {"robot.S0x": 100.0}, "robot.I0", "83.333", "S0x^2"),
    U("nan-first-moment", {"robot.S3": math.nan}, "robot.S3", "nan", "finite"),
    # modes
    U("n_modes-0", {"robot.n_modes": 0}, "robot.n_modes", "0", "1..8"),
    U("n_modes-9", {"robot.n_modes": 9}, "robot.n_modes", "9", "1..8"),
    U("n_modes-float", {"robot.n_modes": 2.5}, "robot.n_modes", "2.5", "int"),
    U("n_modes-string", {"robot.n_modes": "five"}, "robot.n_modes", "'five'", "int"),
    # actuators
    U(
        "actuator-beyond-the-tip",
        {"robot.actuators1": [2.0, 4.0, 6.0, 8.0, 11.0]},
        "robot.actuators1",
        "11.0",
        "(0, L1]",
    ),
    U(
        "actuator-at-the-root",
        {"robot.actuators2": [0.0, 4.0, 6.0, 8.0, 10.0]},
        "robot.actuators2",
        "0.0",
        "(0, L2]",
    ),
    U(
        "actuators-duplicated",
        {"robot.actuators1": [2.0, 4.0, 4.0, 8.0, 10.0]},
        "robot.actuators1",
        "4.0",
        "distinct",
    ),
    U(
        "actuators-wrong-count",
        {"robot.actuators1": [5.0, 10.0]},
        "robot.actuators1",
        "[5.0, 10.0]",
        "5 abscissae",
    ),
    U("actuators-not-a-list", {"robot.actuators2": "tip"}, "robot.actuators2", "'tip'", "sequence"),
    U(
        "actuator-not-a-number",
        {"robot.actuators1": [2.0, 4.0, "x", 8.0, 10.0]},
        "robot.actuators1[2]",
        "'x'",
    ),
    # time discretisation
    U("period-zero", {"simulation.period": 0.0}, "simulation.period", "0.0", "positive"),
    U("period-negative", {"simulation.period": -0.001}, "simulation.period", "-0.001", "positive"),
    U("duration-zero", {"simulation.duration": 0.0}, "simulation.duration", "0.0", "positive"),
    U(
        "duration-negative",
        {"simulation.duration": -5.0},
        "simulation.duration",
        "-5.0",
        "positive",
    ),
    U(
        "period-above-duration",
        {"simulation.period": 10.0},
        "simulation.period",
        "10.0",
        "duration",
    ),
    U("substeps-zero", {"simulation.substeps": 0}, "simulation.substeps", "0", ">= 1"),
    U("substeps-float", {"simulation.substeps": 4.0}, "simulation.substeps", "4.0", "integer"),
    U(
        "divergence-bound-zero",
        {"simulation.divergence_bound": 0.0},
        "simulation.divergence_bound",
        "0.0",
        "positive",
    ),
    # targets, initial state, tracking, vibration
    U("target-nan", {"target.offset": [math.nan, 10.0, 0.0]}, "target.offset[0]", "nan", "finite"),
    U(
        "target-inf",
        {"target.amplitude": [10.0, math.inf, 0.0]},
        "target.amplitude[1]",
        "inf",
        "finite",
    ),
    U(
        "target-minus-inf",
        {"target.rate": [0.0, 0.0, -math.inf]},
        "target.rate[2]",
        "-inf",
        "finite",
    ),
    U("initial-nan", {"initial.xi": math.nan}, "initial.xi", "nan", "finite"),
    U(
        "initial-xi-short-list",
        {"initial.xi": [0.01, 0.0]},
        "initial.xi",
        "[0.01, 0.0]",
        "2 N = 10",
    ),
    U(
        "initial-xi-rate-nan-entry",
        {"initial.xi_rate": [0.0] * 9 + [math.nan]},
        "initial.xi_rate[9]",
        "nan",
    ),
    U("initial-xi-empty-list", {"initial.xi": []}, "initial.xi", "[]", "list of numbers"),
    U(
        "prescribed-twice",
        {"tracking.prescribed": ["th0", "th0", "th1"]},
        "tracking.prescribed",
        "'th0', 'th0'",
        "different",
    ),
    U(
        "prescribed-th3",
        {"tracking.prescribed": ["th0", "th1", "th3"]},
        "tracking.prescribed",
        "th3",
    ),
    U(
        "negative-delta",
        {"tracking.delta": [-1.0, 20.0, 20.0]},
        "tracking.delta[0]",
        "-1.0",
        ">= 0",
    ),
    U("zero-r-weight", {"vibration.r_weight": 0.0}, "vibration.r_weight", "0.0", "positive"),
    U(
        "riccati-max-iter-zero",
        {"vibration.riccati_max_iter": 0},
        "vibration.riccati_max_iter",
        "0",
    ),
    # [plant]
    U("plant-factor-zero", {"plant.EI": 0.0}, "plant.EI", "0.0", "positive"),
    U("plant-factor-negative", {"plant.base_mass": -1.0}, "plant.base_mass", "-1.0", "positive"),
    U("plant-factor-string", {"plant.payload": "x"}, "plant.payload", "'x'", "number"),
    U("plant-factor-nan", {"plant.arm_mass": math.nan}, "plant.arm_mass", "nan", "finite"),
    U(
        "plant-invalid-inertia",
        {"plant.I3": 0.001},
        "plant.I3",
        "0.001",
        "plant's",
        "end-effector",
        "first moment^2 / mass",
    ),
    U("plant-overflowing-mass", {"plant.arm_mass": 1.0e308}, "plant.arm_mass", "1e+308", "plant's"),
    # [noise]
    U("noise-negative-std", {"noise.xi": -0.1}, "noise.xi", "-0.1", ">= 0"),
    U("noise-nan-std", {"noise.q_r": math.nan}, "noise.q_r", "nan", "finite"),
    U("noise-seed-negative", {"noise.seed": -1}, "noise.seed", "-1", ">= 0"),
    U("noise-seed-float", {"noise.seed": 1.5}, "noise.seed", "1.5", "integer"),
    U("noise-seed-string", {"noise.seed": "abc"}, "noise.seed", "'abc'", "integer"),
    # known-target files
    K("known-unknown-key", {"plan.steps": 5}, "plan", "steps", "5"),
    K("known-unknown-section", {"tracking": {"law": "original"}}, "tracking"),
    K("known-chapter-4-key", {"simulation.duration": 3.0}, "simulation", "duration", "3.0"),
    K(
        "known-short-c",
        {"plan.c": [0.0, 0.0, 0.0, 0.0]},
        "plan.c",
        "[0.0, 0.0, 0.0, 0.0]",
        "5 numbers",
    ),
    K("known-nan-c", {"plan.c": [-6.4142, math.nan, 0.0, 0.0, 0.78]}, "plan.c[1]", "nan", "finite"),
    K("known-method", {"plan.method": "fast"}, "plan.method", "'fast'", "'homotopy'"),
    K("known-n-steps-small", {"plan.n_steps": 5}, "plan.n_steps", "5", ">= 10"),
    K("known-n-steps-float", {"plan.n_steps": 100.5}, "plan.n_steps", "100.5", "integer"),
    K("known-grid", {"control.grid": 2}, "control.grid", "2", ">= 3"),
    K("known-r-weight", {"control.r_weight": 0.0}, "control.r_weight", "0.0", "positive"),
    K(
        "known-position-weight",
        {"control.position_weight": -1.0},
        "control.position_weight",
        "-1.0",
    ),
    K("known-period", {"simulation.period": 0.0}, "simulation.period", "0.0", "positive"),
    K("known-substeps", {"simulation.substeps": 0}, "simulation.substeps", "0", ">= 1"),
    K(
        "known-enabled",
        {"simulation.enabled": "yes"},
        "simulation.enabled",
        "'yes'",
        "true or false",
    ),
    K("known-mass", {"robot.m1": -1.0}, "robot.m1", "-1.0", "positive"),
    K("known-n-modes", {"robot.n_modes": 9}, "robot.n_modes", "9", "1..8"),
    K("known-inertia", {"robot.I3": 1.0}, "robot.I3", "1.0", "S3^2 / m3"),
    K("known-kind-type", {"kind": ["known-target"]}, "kind", "['known-target']", "known-target"),
    K("known-set-chapter-4-key", {}, "--set", "tracking.beta", argv=["--set", "tracking.beta=10"]),
    K("known-set-unknown-key", {}, "--set", "[plan]", "'foo' = 1", argv=["--set", "plan.foo=1"]),
    K("known-set-bad-value", {}, "--set", "control.grid", "1", argv=["--set", "control.grid=1"]),
    K("known-duration-option", {}, "--duration", "3", argv=["--duration", "3"]),
    K("known-tracking-option", {}, "--tracking", "original", argv=["--tracking", "original"]),
    # files that cannot be read
    Case("invalid-toml", ["invalid TOML", "line 2"], "U", raw=b"name = 'x'\nbeta = = 3\n"),
    Case("unclosed-list", ["invalid TOML"], "U", raw=b"[target]\noffset = [0.0, 10.0\n"),
    Case(
        "duplicate-key",
        ["invalid TOML", "line 3", "beta = 2.0"],
        "U",
        raw=b"[tracking]\nbeta = 1.0\nbeta = 2.0\n",
    ),
    Case(
        "integer-of-5000-digits",
        ["invalid TOML", "4300 digits"],
        "U",
        raw=b"[tracking]\nbeta = " + b"1" * 5000 + b"\n",
    ),
    Case("not-utf-8", ["UTF-8", "line 2", "xff"], "U", raw=b'\nname = "\xff\xfe"\n'),
    Case("nonexistent-file", ["no such"], "U", make="none"),
    Case("directory", ["directory"], "U", make="dir"),
    CLI("unknown-shipped-name", ["unknown-case9"], "'unknown-case9'", "unknown-case1"),
    CLI("nonexistent-path-no-suffix", ["no/such/scenario"], "'no/such/scenario'", "unknown-case1"),
    # --set
    CLI("set-unknown-key", ["unknown-case1", "--set", "tracking.betta=1"], "--set", "betta", "1"),
    CLI("set-unknown-section", ["unknown-case1", "--set", "trackin.beta=1"], "--set", "trackin"),
    CLI(
        "set-bad-value",
        ["unknown-case1", "--set", "tracking.beta=big"],
        "--set",
        "tracking.beta",
        "'big'",
        "number",
    ),
    CLI("set-negative-mass", ["unknown-case1", "--set", "robot.m1=-1"], "--set", "robot.m1", "-1"),
    CLI(
        "set-nan",
        ["unknown-case1", "--set", "target.offset=[nan, 0.0, 0.0]"],
        "--set",
        "target.offset[0]",
        "nan",
    ),
    CLI(
        "set-period-above-duration",
        ["unknown-case1", "--set", "simulation.period=10.0"],
        "--set",
        "simulation.period",
        "10.0",
        "duration",
    ),
    CLI(
        "set-plant-inertia",
        ["unknown-case1", "--set", "plant.I3=0.001"],
        "--set",
        "plant.I3",
        "0.001",
        "plant's",
    ),
    CLI("set-noise-seed", ["unknown-case1", "--set", "noise.seed=-3"], "--set", "noise.seed", "-3"),
    # options
    CLI("modes-not-a-number", ["unknown-case1", "--modes", "abc"], "--modes", "'abc'", "integer"),
    CLI("modes-float", ["unknown-case1", "--modes", "2.5"], "--modes", "'2.5'", "integer"),
    CLI("modes-zero", ["unknown-case1", "--modes", "0"], "--modes", "0", "1..8"),
    CLI("modes-nine", ["unknown-case1", "--modes", "9"], "--modes", "9", "1..8"),
    CLI(
        "duration-negative-option",
        ["unknown-case1", "--duration", "-1"],
        "--duration",
        "-1",
        "positive",
    ),
    CLI(
        "duration-nan-option", ["unknown-case1", "--duration", "nan"], "--duration", "nan", "finite"
    ),
    CLI("duration-word-option", ["unknown-case1", "--duration", "long"], "--duration", "'long'"),
    CLI("period-zero-option", ["unknown-case1", "--period", "0"], "--period", "0", "positive"),
    CLI(
        "period-above-duration-option",
        ["unknown-case1", "--period", "10"],
        "--period",
        "10",
        "duration",
    ),
    CLI("substeps-zero-option", ["unknown-case1", "--substeps", "0"], "--substeps", "0", ">= 1"),
    CLI("known-modes-option", ["known-case1", "--modes", "9"], "--modes", "9", "1..8"),
    CLI(
        "singular-G",
        ["unknown-case1", "--modes", "2"],
        "unknown-case1",
        "robot.n_modes = 2",
        "robot.actuators1 = [5.0, 10.0] (the default)",
        "invertible",
    ),
    CLI(
        "known-singular-G",
        ["known-case1", "--modes", "2"],
        "known-case1",
        "robot.n_modes = 2",
        "invertible",
    ),
    CLI("case-mode-singular-G", ["case1", "--modes", "2"], "known-case1", "robot.n_modes = 2"),
    U("singular-G-in-a-file", {"robot.n_modes": 2}, "robot.n_modes = 2", "robot.actuators2"),
    CLI(
        "tracking-option",
        ["unknown-case1", "--tracking", "fast"],
        "--tracking",
        "'fast'",
        "original",
    ),
    CLI("vibration-option", ["unknown-case1", "--vibration", "strong"], "--vibration", "'strong'"),
    CLI("unknown-option", ["unknown-case1", "--frobnicate"], "--frobnicate"),
    CLI("two-scenarios", ["unknown-case1", "unknown-case2"], "unknown-case2"),
    U("out-is-a-file", {}, "--out", "out-is-a-file.toml", "folder", argv=["--out", "{path}"]),
    CLI("case-mode-bad-option", ["case1", "--period", "10"], "--period", "10", "duration"),
    CLI("case-mode-bad-set", ["case2", "--set", "control.grid=2"], "--set", "control.grid", "2"),
    CLI(
        "diagnose-not-a-time",
        ["unknown-case1", "--diagnose", "soon"],
        "--diagnose",
        "'soon'",
        "seconds",
    ),
    CLI(
        "diagnose-negative", ["unknown-case1", "--diagnose", "0.1,-1"], "--diagnose", "-1.0", ">= 0"
    ),
    CLI(
        "diagnose-after-the-end",
        ["unknown-case1", "--duration", "1", "--diagnose", "2"],
        "--diagnose",
        "2.0",
        "duration 1.0 s",
    ),
    CLI(
        "diagnose-known-target",
        ["known-case1", "--diagnose", "0.1"],
        "--diagnose",
        "known-case1",
        "Chapter 4",
    ),
    # contradictory options
    CLI("animate-without-plots", ["unknown-case1", "--animate", "--no-plots"], "--animate"),
    CLI(
        "animate-with-diagnose",
        ["unknown-case1", "--diagnose", "0.1", "--animate"],
        "--animate",
        "--diagnose",
    ),
    CLI("max-memory-negative", ["unknown-case1", "--max-memory", "-1"], "--max-memory", "'-1'"),
    CLI("max-hours-text", ["unknown-case1", "--max-hours", "long"], "--max-hours", "'long'"),
    # well formed but impossible: memory, time, overflow (refused before any run)
    CLI(
        "logs-beyond-memory",
        ["unknown-case1", "--duration", "1e7"],
        "simulation.duration = 10000000.0",
        "TiB",
        "--max-memory",
    ),
    CLI(
        "logs-beyond-a-given-memory",
        ["unknown-case1", "--max-memory", "0.001"],
        "simulation.duration = 5.0",
        "1.02 MiB",
    ),
    CLI(
        "substeps-beyond-a-day",
        ["unknown-case1", "--substeps", "10000000"],
        "simulation.substeps = 10000000",
        "hours",
        "--max-hours",
    ),
    CLI(
        # 23 h by the work estimate, within the default day: refused for its step instead
        "substeps-finer-than-resolved",
        ["unknown-case1", "--substeps", "1000000000", "--duration", "0.01"],
        "simulation.substeps = 1000000000",
        "only adds rounding",
        "at most 6283185 substeps",
    ),
    CLI(
        "case-mode-beyond-memory",
        ["case2", "--duration", "1e7"],
        "unknown-case2-full-modification",
        "simulation.duration",
    ),
    U(
        "target-overflows",
        {"target.frequency": [1e300, 0.0, 0.0]},
        "target.amplitude[0] = 10.0",
        "target.frequency[0] = 1e+300",
        "acceleration",
    ),
    U("target-rate-overflows", {"target.rate": [1e308, 0.0, 0.0]}, "target.rate[0]", "position"),
    U("initial-energy-overflows", {"initial.xi": 1e200}, "initial.xi = 1e+200", "energy"),
    # faults
    U("faults-negative-limit", {"faults.force_limit": -1.0}, "faults.force_limit", "-1.0"),
    U(
        "faults-limit-list-length",
        {"faults.torque_limit": [1e4, 1e4]},
        "faults.torque_limit",
        "a list of 4",
    ),
    U("faults-unknown-channel", {"faults.failed_actuator": "M7"}, "'M7'", "tau1_1"),
    U("faults-unknown-mode", {"faults.failure_mode": "stuck"}, "'stuck'", "hold"),
    U("faults-negative-delay", {"faults.delay": -1}, "faults.delay", "-1"),
    U("faults-unknown-key", {"faults.latency": 1}, "faults", "latency"),
]


def _materialise(case, tmp_path):
    """(argv, source): the file is written to tmp_path; source is what stderr must name."""
    if case.base is None:
        return case.argv, None
    path = tmp_path / f"{case.id}.toml"
    argv = [a.format(path=path) for a in case.argv]
    if case.make == "dir":
        path.mkdir()
    elif case.make == "file":
        path.write_bytes(
            case.raw if case.raw is not None else _dumps(_edited(case.base, case.changes)).encode()
        )
    # a bad option on a good file: stderr names the option (in case.words), not the file
    return [str(path), *argv], None if case.argv else str(path)


class _Reached(BaseException):
    """A case got past validation, to the run itself (a BaseException: the commands turn
    any Exception into a one-line report of an unexpected error)."""


@pytest.fixture
def no_runs(monkeypatch):
    def refuse(*args, **kwargs):
        raise _Reached("the scenario was accepted and its run started")

    monkeypatch.setattr(sim, "run_scenario", refuse)
    monkeypatch.setattr(sim, "run_known_target", refuse)
    monkeypatch.setattr(sim, "warm_up", lambda runs, compiling: None)  # compiles nothing


def _run(argv, capsys):
    """(exit status, stderr, problem) of main(argv) in this process."""
    capsys.readouterr()
    problem = None
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    except _Reached as exc:
        code, problem = None, str(exc)
    except Exception as exc:  # a traceback for the user
        code, problem = None, f"raised {type(exc).__name__}: {exc}"
    return code, capsys.readouterr().err, problem


def _offence(case, tmp_path, capsys):
    """None when the case is reported as required, else what is wrong."""
    argv, source = _materialise(case, tmp_path)
    code, err, problem = _run(argv, capsys)
    if problem:
        return problem
    lines = err.splitlines()
    if code != 2:
        return f"exit status {code!r}, expected 2; stderr {err!r}"
    if len(lines) != 1 or not lines[0].strip():
        return f"stderr is {len(lines)} lines, expected one: {err!r}"
    if "Traceback" in err:
        return f"traceback on stderr: {err!r}"
    missing = [w for w in ([source] if source else []) + case.words if w not in lines[0]]
    if missing:
        return f"stderr does not name {missing}: {lines[0]!r}"
    return None


def test_there_are_enough_distinct_cases():
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 30
    assert sum(c.base == "K" for c in CASES) >= 10  # known-target files too


@pytest.mark.parametrize("name", ["U", "K"])
def test_the_unedited_bases_are_valid(name, tmp_path, no_runs, capsys):
    """The cases' files differ from a valid file by their one defect only."""
    path = tmp_path / "base.toml"
    path.write_text(_dumps(_edited(name, {})))
    assert load_any(path) == load_any(SHIPPED / BASES[name])
    code, err, problem = _run([str(path), "--no-plots"], capsys)
    assert problem == "the scenario was accepted and its run started", (code, err)


def test_every_bad_input_is_one_line_naming_file_field_and_value(tmp_path, no_runs, capsys):
    offenders = []
    for case in CASES:
        offence = _offence(case, tmp_path, capsys)
        if offence is not None:
            offenders.append(f"{case.id}: {offence}")
    print("\n".join(offenders))
    assert len(offenders) == 0, f"{len(offenders)} of {len(CASES)} cases:\n" + "\n".join(offenders)


def test_debug_shows_the_traceback(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(_dumps(_edited("U", {"robot.m1": -1.0})))
    code, err, problem = _run([str(path), "--debug"], capsys)
    assert problem is None and code == 2
    assert "Traceback" in err
    assert err.splitlines()[-1].startswith("error: ") and "robot.m1 = -1.0" in err.splitlines()[-1]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["{file}"], ["{file}", "robot.m0", "-40.0", "positive"]),
        (["unknown-case1", "--modes", "abc"], ["--modes", "'abc'", "integer"]),
        (["{missing}"], ["{missing}", "no such"]),
    ],
)
def test_end_to_end(argv, words, tmp_path):
    bad, missing = tmp_path / "bad.toml", tmp_path / "missing.toml"
    bad.write_text(_dumps(_edited("U", {"robot.m0": -40.0})))
    fill = {"file": str(bad), "missing": str(missing)}
    argv = [a.format(**fill) for a in argv]
    words = [w.format(**fill) for w in words]
    p = subprocess.run(
        [sys.executable, "-m", "spacerobot.cli.sim", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2, p.stderr
    assert p.stdout == ""
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--modes", "9"], ["--modes = 9", "1..8"]),
        (["--modes", "x"], ["--modes", "'x'", "integer"]),
    ],
)
def test_the_model_summary_refuses_bad_options_in_one_line(argv, words, capsys):
    from spacerobot.cli import summary

    try:
        code = summary.main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    lines = capsys.readouterr().err.splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in lines[0], lines
    assert all(w in lines[0] for w in words), lines


# --- sweep specs (python -m spacerobot.sweep) ----------------------------------------

SWEEP_BASE = {
    "name": "study",
    "base": "unknown-case2",
    "seed": 0,
    "draws": 2,
    "set": {"robot.n_modes": 3},
    "axis": [
        {"key": "plant.EI", "values": [0.5, 1.0]},
        {
            "key": ["target.amplitude[0]", "target.amplitude[1]"],
            "label": "amplitude",
            "uniform": [2.0, 15.0],
        },
    ],
}


def _sweep_text(doc):
    lines = [f"{k} = {_value(v)}" for k, v in doc.items() if k not in ("set", "axis", "success")]
    for table in ("set", "success"):
        if table in doc:
            lines += ["", f"[{table}]"] + [
                f"{json.dumps(k)} = {_value(v)}" for k, v in doc[table].items()
            ]
    for axis in doc.get("axis", []):
        lines += ["", "[[axis]]"] + [f"{k} = {_value(v)}" for k, v in axis.items()]
    return "\n".join(lines) + "\n"


def _axis(**changes):
    """SWEEP_BASE with its first axis replaced by `changes` (key kept unless given)."""
    return {"axis": [{"key": "plant.EI", **changes}, SWEEP_BASE["axis"][1]]}


SWEEP_CASES = [
    # (id, changes to the spec or raw text, words stderr must hold, extra argv)
    ("sweep-unknown-key", {"speed": 3}, ["speed"], []),
    ("sweep-missing-base", {"base": DELETE}, ["'base'", "missing"], []),
    ("sweep-missing-axes", {"axis": DELETE}, ["'axis'", "missing"], []),
    ("sweep-unknown-base", {"base": "no-such-case"}, ["base = 'no-such-case'"], []),
    ("sweep-draws-zero", {"draws": 0}, ["draws = 0", ">= 1"], []),
    ("sweep-seed-negative", {"seed": -1}, ["seed = -1"], []),
    ("sweep-seed-text", {"seed": "one"}, ["seed = 'one'", "integer"], []),
    ("sweep-axis-no-kind", _axis(), ["axis[0]", "exactly one of values"], []),
    (
        "sweep-axis-two-kinds",
        _axis(values=[1.0], uniform=[0.5, 2.0]),
        ["axis[0]", "values, uniform"],
        [],
    ),
    ("sweep-axis-no-key", {"axis": [{"values": [1.0]}]}, ["axis[0]", "'key'"], []),
    ("sweep-axis-key-not-dotted", _axis(key="EI", values=[1.0]), ["axis[0].key = 'EI'"], []),
    (
        "sweep-axis-unknown-field",
        _axis(key="plant.stiffness", values=[1.0]),
        ["stiffness", "1.0"],
        [],
    ),
    ("sweep-axis-empty-values", _axis(values=[]), ["axis[0].values = []"], []),
    (
        "sweep-axis-reversed-range",
        _axis(uniform=[2.0, 0.5]),
        ["axis[0].uniform = [2.0, 0.5]", "low < high"],
        [],
    ),
    ("sweep-axis-one-bound", _axis(uniform=[2.0]), ["axis[0].uniform = [2.0]", "two numbers"], []),
    (
        "sweep-axis-loguniform-zero",
        _axis(loguniform=[0.0, 2.0]),
        ["axis[0].loguniform", "0 < low"],
        [],
    ),
    (
        "sweep-axis-normal-negative-std",
        _axis(normal=[1.0, -0.1]),
        ["axis[0].normal", "deviation"],
        [],
    ),
    (
        "sweep-axis-nan-bound",
        _axis(uniform=[0.5, math.nan]),
        ["axis[0].uniform[1] = nan", "finite"],
        [],
    ),
    ("sweep-axis-negative-factor", _axis(values=[1.0, -1.0]), ["plant.EI = -1.0", "positive"], []),
    (
        "sweep-axis-index-out-of-range",
        _axis(key="target.amplitude[3]", values=[1.0]),
        ["target.amplitude[3]", "entry 3"],
        [],
    ),
    (
        "sweep-axis-bad-index",
        _axis(key="target.amplitude[x]", values=[1.0]),
        ["target.amplitude[x]"],
        [],
    ),
    (
        "sweep-axis-duplicate-label",
        {
            "axis": [
                {"key": "plant.EI", "label": "a", "values": [1.0]},
                {"key": "plant.I3", "label": "a", "values": [1.0]},
            ]
        },
        ["label 'a'"],
        [],
    ),
    ("sweep-set-zero-mass", {"set": {"robot.m1": 0.0}}, ["set.robot.m1 = 0.0", "positive"], []),
    ("sweep-set-n-modes", {"set": {"robot.n_modes": 12}}, ["set.robot.n_modes = 12"], []),
    ("sweep-success-negative", {"success": {"position": -1.0}}, ["success.position = -1.0"], []),
    ("sweep-success-unknown", {"success": {"speed": 1.0}}, ["success", "speed"], []),
    ("sweep-invalid-toml", b"name = \n", ["invalid TOML"], []),
    ("sweep-workers-negative", {}, ["--workers -1"], ["--workers", "-1"]),
    ("sweep-workers-text", {}, ["--workers", "'many'"], ["--workers", "many"]),
    ("sweep-resume-without-out", {}, ["--resume", "--out"], ["--resume"]),
    ("sweep-dry-run-with-resume", {}, ["--resume", "--dry-run"], ["--resume", "--out", "x"]),
    ("sweep-dry-run-with-save-runs", {}, ["--save-runs", "--dry-run"], ["--save-runs"]),
    (
        "sweep-run-beyond-memory",
        {"set": {"robot.n_modes": 3, "simulation.duration": 1e7}},
        ["run r00000", "simulation.duration = 10000000.0", "--max-memory"],
        [],
    ),
    (
        "sweep-bounded-run-docking-after-its-end",
        {"base": "dock-within-limits-case1", "set": {"simulation.duration": 1.0}},
        ["run r00000", "bounded.t_dock = 15.0", "simulation.duration = 1.0"],
        [],
    ),
]


def _sweep_offence(case, tmp_path, capsys):
    from spacerobot.cli import sweep

    id_, changes, words, argv = case
    path = tmp_path / f"{id_}.toml"
    if isinstance(changes, bytes):
        path.write_bytes(changes)
    else:
        doc = {**SWEEP_BASE, **changes}
        path.write_text(_sweep_text({k: v for k, v in doc.items() if v is not DELETE}))
    capsys.readouterr()
    try:
        code = sweep.main([str(path), "--dry-run", *argv])
    except SystemExit as exc:
        code = exc.code
    except Exception as exc:  # a traceback for the user
        return f"raised {type(exc).__name__}: {exc}"
    err = capsys.readouterr().err
    lines = err.splitlines()
    if code != 2:
        return f"exit status {code!r}, expected 2; stderr {err!r}"
    if len(lines) != 1 or "Traceback" in err:
        return f"stderr is not one line without a traceback: {err!r}"
    missing = [w for w in ([] if argv else [str(path)]) + words if w not in lines[0]]
    return f"stderr does not name {missing}: {lines[0]!r}" if missing else None


def test_every_bad_sweep_spec_is_one_line_naming_file_field_and_value(tmp_path, capsys):
    from spacerobot.cli import sweep

    good = tmp_path / "good.toml"
    good.write_text(_sweep_text(SWEEP_BASE))
    assert sweep.main([str(good), "--dry-run"]) == 0  # the base spec is valid
    assert len(SWEEP_CASES) >= 25 and len({c[0] for c in SWEEP_CASES}) == len(SWEEP_CASES)
    offenders = [f"{c[0]}: {o}" for c in SWEEP_CASES if (o := _sweep_offence(c, tmp_path, capsys))]
    assert len(offenders) == 0, f"{len(offenders)} of {len(SWEEP_CASES)} cases:\n" + "\n".join(
        offenders
    )


def test_a_run_too_long_is_refused_before_its_chain_is_derived(tmp_path, monkeypatch, capsys):
    """The run's memory, time and step are checked from the description before the
    controller's model is built, so that a new chain is not derived (minutes) first."""
    from spacerobot.cli import sim
    from spacerobot.simulation import run

    def no_model(*args):
        raise AssertionError("the model was built before the run was refused")

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # an empty cache: R-F4-R would derive
    monkeypatch.setattr(run, "build_model", no_model)
    out = tmp_path / "out"
    argv = ["dock-three-link", "--modes", "4", "--duration", "1e7", "--no-plots", "--out", str(out)]
    code = sim.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "simulation.duration = 10000000.0" in err[0] and "--max-memory" in err[0], err
    assert not out.exists()
