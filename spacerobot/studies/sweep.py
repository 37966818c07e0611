"""Parameter sweeps: many closed-loop runs of one scenario on Dask, one table row per run.

``python -m spacerobot.sweep SPEC [--scheduler ADDRESS] [--workers K] [--out DIR] [--resume]``
(``spacerobot.cli.sweep``) runs one from the command line.

A sweep spec (TOML) names a base scenario, fixed changes to it, and the axes
to vary::

    name = "mismatch"
    base = "unknown-case2"          # a shipped scenario or a scenario file
    seed = 0                        # seeds the random axes (and the sensor noise)
    draws = 2                       # random draws per grid point

    [set]                           # fixed changes to the base scenario
    "robot.n_modes" = 3

    [[axis]]                        # a grid axis
    key = "plant.EI"
    values = [0.5, 1.0, 2.0]

    [[axis]]                        # a random axis: uniform, loguniform, normal, integers
    key = ["target.amplitude[0]", "target.amplitude[1]"]   # one value set into both
    label = "amplitude"
    uniform = [2.0, 20.0]

    [success]                       # what counts as docked at the end of a run
    position = 0.01                 # |e_x|, |e_y| [m]
    angle = 0.01                    # |e_th| [rad]
    rate = 0.05                     # |ed| [m/s, rad/s]

The runs are the Cartesian product of the grid axes, ``draws`` times each
with fresh values of the random axes. Run ``k``'s random values come from
``numpy.random.default_rng([seed, k])``, so a run's values do not depend on
the order in which runs execute, on the number of workers, or on resuming.

Outputs in ``--out`` (default ``sweeps/<name>-<UTC time>/``):

``results.csv``
    One row per run (see :data:`COLUMNS`), rewritten atomically after each
    run finishes, so a sweep stopped at any moment keeps every finished run.
    Its columns: ``run``; the value of each axis (by label); ``status``
    (finished, diverged, riccati-failed, singular; ``error`` when the run
    raised, ``lost`` when its worker died); ``docked`` (the ``[success]``
    tolerances met at the end); ``message``; ``t_end`` [s]; ``e_x``,
    ``e_y``, ``e_th``, the true final errors; ``ed_max``, the largest final
    rate error; ``max_error_after_settle`` (the logged errors after t_s);
    ``max_force_N`` and ``max_torque_Nm`` (base forces, joint torques);
    ``max_tip_deflection_m`` (true, over the run); ``target_acceleration``
    (the target's peak acceleration in x-y over the scenario) [m/s^2];
    ``wall_time`` [s].
``sweep.json``
    The spec, its fingerprint, the run count and the sweep's state.
``sweep.png``
    Success rate and final error against each axis (``spacerobot.plots.sweep``).
``runs/<run>/``
    With ``--save-runs``, each run's results.npz, summary.json, scenario.toml.

``--resume`` skips the runs that have a row in the folder's results.csv,
except those lost to a dying worker, which run again. Exit status: 0 when
every run has its row (whatever its status), 1 when runs are missing (an
interrupted sweep, lost workers: run again with ``--resume``), 2 for bad input.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path

import numpy as np

from spacerobot.codes import Status
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.tables import read_toml, shipped_listing
from spacerobot.simulation.metrics import Docking, docking_lost_at, true_outcome
from spacerobot.simulation.results import atomic_write, versions
from spacerobot.simulation.scenario import (
    Scenario,
    finite,
    positive,
    text,
)
from spacerobot.simulation.spatial_scenario import SpatialScenario, load_either

__all__ = [
    "SweepSpec",
    "Axis",
    "Run",
    "SweepResult",
    "run_sweep",
    "run_one",
    "read_table",
    "write_table",
    "list_sweeps",
    "format_value",
    "COLUMNS",
]

#: Result columns of every row, after ``run`` and the axis labels.
COLUMNS = (
    "status",
    "docked",
    "message",
    "t_end",
    "e_x",
    "e_y",
    "e_th",
    "ed_max",
    "max_error_after_settle",
    "max_force_N",
    "max_torque_Nm",
    "max_tip_deflection_m",
    "target_acceleration",
    "faults",
    "docking_lost_at",
    "wall_time",
)
#: Columns that differ between two executions of the same run.
VOLATILE = ("wall_time",)
#: Row statuses beyond the simulator's (spacerobot.simulation.STATUS).
ERROR, LOST, INTERRUPTED = "error", "lost", "interrupted"
#: The simulator's statuses as the table writes them (codes.Status: RICCATI_FAILED ->
#: "riccati-failed").
STATUS_NAMES = {int(s): s.name.lower().replace("_", "-") for s in Status if s != Status.RUNNING}

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "integers")


# ---------------------------------------------------------------------------
# the spec
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Axis:
    """One varied quantity: the scenario keys it sets and how its values are chosen.

    ``kind`` is ``"values"`` (a grid) or one of :data:`DISTRIBUTIONS`;
    ``data`` the grid values or the distribution's two parameters.
    """

    keys: tuple
    label: str
    kind: str
    data: tuple

    @property
    def random(self):
        return self.kind != "values"

    def draw(self, rng):
        a, b = self.data
        if self.kind == "uniform":
            return float(rng.uniform(a, b))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(a), math.log(b))))
        if self.kind == "normal":
            return float(rng.normal(a, b))
        return int(rng.integers(a, b, endpoint=True))

    @classmethod
    def from_dict(cls, table, where):
        if not isinstance(table, dict):
            raise ScenarioError(
                f"{where}: expected a table with key and one of values, "
                f"{', '.join(DISTRIBUTIONS)}; got {table!r}"
            )
        allowed = {"key", "label", "values", *DISTRIBUTIONS}
        for k in table:
            if k not in allowed:
                raise ScenarioError(
                    f"{where}: unknown key {k!r}: expected keys are {', '.join(sorted(allowed))}"
                )
        if "key" not in table:
            raise ScenarioError(
                f"{where}: missing field 'key': expected the scenario key to vary, "
                'e.g. key = "plant.EI"'
            )
        keys = table["key"]
        keys = [keys] if isinstance(keys, str) else keys
        if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
            raise ScenarioError(
                f"{where}.key = {table['key']!r}: expected a key 'section.name' or a list of them"
            )
        for k in keys:
            _parse_key(k, f"{where}.key")
        kinds = [k for k in ("values", *DISTRIBUTIONS) if k in table]
        if len(kinds) != 1:
            raise ScenarioError(
                f"{where}: expected exactly one of values, "
                f"{', '.join(DISTRIBUTIONS)}; got {', '.join(kinds) or 'none'}"
            )
        kind = kinds[0]
        data = table[kind]
        label = text(table.get("label", keys[0]), f"{where}.label")
        w = f"{where}.{kind}"
        if kind == "values":
            if not isinstance(data, list) or not data:
                raise ScenarioError(f"{w} = {data!r}: expected a non-empty list of values")
            for i, v in enumerate(data):
                if isinstance(v, (dict, list)):
                    raise ScenarioError(f"{w}[{i}] = {v!r}: expected a number, string or boolean")
                if isinstance(v, float) and not math.isfinite(v):
                    raise ScenarioError(f"{w}[{i}] = {v!r}: expected a finite number")
            return cls(tuple(keys), label, kind, tuple(data))
        if not isinstance(data, list) or len(data) != 2:
            raise ScenarioError(f"{w} = {data!r}: expected a list of two numbers")
        a, b = (finite(v, f"{w}[{i}]") for i, v in enumerate(data))
        if kind == "integers":
            if not all(isinstance(v, int) and not isinstance(v, bool) for v in data) or a > b:
                raise ScenarioError(
                    f"{w} = {data!r}: expected two integers [low, high], low <= high"
                )
            a, b = int(a), int(b)
        elif kind == "normal":
            if b < 0:
                raise ScenarioError(f"{w} = {data!r}: expected [mean, standard deviation >= 0]")
        elif not a < b or (kind == "loguniform" and a <= 0):
            need = "0 < low < high" if kind == "loguniform" else "low < high"
            raise ScenarioError(f"{w} = {data!r}: expected [low, high] with {need}")
        return cls(tuple(keys), label, kind, (a, b))


def _parse_key(key, where):
    """('section.name', index or None) of a key 'section.name' or 'section.name[i]'."""
    base, index = key, None
    if key.endswith("]") and "[" in key:
        base, _, rest = key[:-1].partition("[")
        if not rest.isdigit():
            raise ScenarioError(
                f"{where} = {key!r}: expected an index [0], [1], ... after the name"
            )
        index = int(rest)
    section, dot, name = base.partition(".")
    if not dot or not section or not name:
        raise ScenarioError(
            f"{where} = {key!r}: expected 'section.name' or 'section.name[i]', "
            "e.g. plant.EI or target.amplitude[0]"
        )
    return base, index


def _set_value(scenario, key, value, source):
    """`scenario` with one key ('section.name' or 'section.name[i]') set to `value`.

    Errors begin with `source`, the place in the spec that asked for it.
    """
    base, index = _parse_key(key, f"{source}: key")
    if index is None:
        return scenario.override(base, value, source=source)
    section, _, name = base.partition(".")
    current = scenario.to_dict().get(section, {}).get(name)
    if not isinstance(current, (list, tuple)) or index >= len(current):
        what = (
            f"expected a vector with an entry {index} ({base} has {len(current)} entries)"
            if isinstance(current, (list, tuple))
            else f"{base} is not a vector"
        )
        raise ScenarioError(f"{source}: {key}: {what}")
    new = list(current)
    new[index] = value
    return scenario.override(base, new, source=source)


def _success(table, where):
    """The spec's ``[success]`` table as a ``spacerobot.simulation.metrics.Docking`` criterion."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{where}: expected a table, got {table!r}")
    for k in table:
        if k not in ("position", "angle", "rate"):
            raise ScenarioError(
                f"{where}: unknown key {k!r}: expected keys are angle, position, rate"
            )
    return Docking(**{k: positive(v, f"{where}.{k}") for k, v in table.items()})


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its id, the values of the axes and the scenario they make."""

    index: int
    values: dict
    scenario: Scenario = field(repr=False)

    @property
    def id(self):
        return f"r{self.index:05d}"


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (see the module docstring for the file format)."""

    name: str
    base: str
    axes: tuple
    changes: tuple = ()
    seed: int = 0
    draws: int = 1
    description: str = ""
    success: Docking = field(default_factory=Docking)
    source: str = "<dict>"
    document: dict = field(default_factory=dict, repr=False, compare=False)
    base_scenario: Scenario = field(default=None, repr=False, compare=False)

    @classmethod
    def from_dict(cls, doc, source="<dict>", folder=None):
        """A spec from a parsed TOML document; a relative `base` path is read from `folder`."""
        top = {"name", "description", "base", "seed", "draws", "set", "axis", "success"}
        for k in doc:
            if k not in top:
                raise ScenarioError(
                    f"{source}: unknown key {k!r}: expected keys are {', '.join(sorted(top))}"
                )
        for k in ("name", "base", "axis"):
            if k not in doc:
                hint = {
                    "name": "a name for the sweep",
                    "base": 'the base scenario, e.g. base = "unknown-case2"',
                    "axis": "at least one [[axis]] table",
                }[k]
                raise ScenarioError(f"{source}: missing field {k!r}: expected {hint}")
        name = text(doc["name"], f"{source}: name")
        description = text(doc.get("description", ""), f"{source}: description")
        base = text(doc["base"], f"{source}: base")
        seed, draws = doc.get("seed", 0), doc.get("draws", 1)
        for k, v, low in (("seed", seed, 0), ("draws", draws, 1)):
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ScenarioError(f"{source}: {k} = {v!r}: expected an integer >= {low}")
        changes = doc.get("set", {})
        if not isinstance(changes, dict):
            raise ScenarioError(f"{source}: set = {changes!r}: expected a table of scenario keys")
        flat = []
        for k, v in changes.items():
            if isinstance(v, dict):
                flat += [(f"{k}.{k2}", v2) for k2, v2 in v.items()]
            else:
                flat.append((k, v))
        axes = doc["axis"]
        if not isinstance(axes, list) or not axes:
            raise ScenarioError(f"{source}: axis = {axes!r}: expected one or more [[axis]] tables")
        axes = tuple(Axis.from_dict(a, f"{source}: axis[{i}]") for i, a in enumerate(axes))
        labels = [a.label for a in axes]
        for label in labels:
            if labels.count(label) > 1 or label in ("run", *COLUMNS):
                raise ScenarioError(
                    f"{source}: axis label {label!r} is used twice or names a result "
                    "column: expected distinct labels (set label = ...)"
                )
        success = _success(doc.get("success", {}), f"{source}: success")
        base_path = Path(base)
        if folder is not None and base_path.suffix == ".toml" and not base_path.is_absolute():
            base = str(Path(folder) / base_path)
        try:
            scenario = load_either(base)
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: base = {doc['base']!r}: {exc}") from None
        for k, v in flat:
            scenario = _set_value(scenario, k, v, f"{source}: set.{k} = {v!r}")
        spec = cls(
            name=name,
            base=base,
            axes=axes,
            changes=tuple(flat),
            seed=seed,
            draws=draws,
            description=description,
            success=success,
            source=source,
            document=doc,
            base_scenario=scenario,
        )
        spec.runs()  # every run's scenario is checked before anything runs
        return spec

    @classmethod
    def from_file(cls, name_or_path):
        """A shipped spec by name (:func:`list_sweeps`) or a spec file by path."""
        path = Path(str(name_or_path))
        if path.suffix != ".toml" and not path.exists():
            shipped = resources.files("spacerobot") / "sweeps" / f"{name_or_path}.toml"
            if not shipped.is_file():
                raise ScenarioError(
                    f"unknown sweep {str(name_or_path)!r}: expected a spec file "
                    f"or one of {', '.join(list_sweeps())}"
                )
            path = Path(str(shipped))
        doc = read_toml(path, str(name_or_path), kind="sweep spec")
        return cls.from_dict(doc, source=str(name_or_path), folder=path.parent)

    @property
    def labels(self):
        return tuple(a.label for a in self.axes)

    @property
    def columns(self):
        return ("run", *self.labels, *COLUMNS)

    def fingerprint(self):
        """A hash of everything that decides the runs (resume checks it)."""
        doc = {
            "base": self.base_scenario.to_dict(),
            "axes": [a.__dict__ for a in self.axes],
            "seed": self.seed,
            "draws": self.draws,
            "success": self.success.__dict__,
        }
        text_ = json.dumps(doc, sort_keys=True, default=list)
        return hashlib.sha256(text_.encode()).hexdigest()[:16]

    def runs(self):
        """Every run of the sweep, in order of their ids."""
        grid = [a for a in self.axes if not a.random]
        noise_given = any(k.startswith("noise.seed") for k, _ in self.changes) or any(
            k.startswith("noise.seed") for a in self.axes for k in a.keys
        )
        points = itertools.product(*(a.data for a in grid))
        out = []
        for point in points:
            for _ in range(self.draws):
                index = len(out)
                rng = np.random.default_rng([self.seed, index])
                values, fixed = {}, dict(zip((a.label for a in grid), point))
                for a in self.axes:
                    values[a.label] = a.draw(rng) if a.random else fixed[a.label]
                scenario = self.base_scenario
                for a in self.axes:
                    for k in a.keys:
                        where = (
                            f"{self.source}: axis {a.label!r}: {k} = {values[a.label]!r} "
                            f"(run {index})"
                        )
                        scenario = _set_value(scenario, k, values[a.label], where)
                if scenario.noise.active and not noise_given:
                    seed = int(np.random.SeedSequence([self.seed, index, 1]).generate_state(1)[0])
                    scenario = scenario.override("noise.seed", seed)
                out.append(Run(index, values, scenario.replace(name=f"{self.name}-r{index:05d}")))
        return out


def list_sweeps():
    """{name: description} of the shipped sweep specs."""
    return shipped_listing(resources.files("spacerobot") / "sweeps")


# ---------------------------------------------------------------------------
# one run
# ---------------------------------------------------------------------------


def format_value(value):
    """A table cell: floats by repr (read back exactly), bools as true/false."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def run_one(run: Run, success: Docking, save_dir=None):
    """Simulate one run and return its table row (a dict of strings).

    Never raises for a failing run: a divergence or solver failure is the
    row's status, any other error status "error" with its message. With
    `save_dir`, the run's results.npz, summary.json, scenario.toml go there.
    A spatial scenario's run (``simulation.spatial_scenario``) fills the columns it has.
    """
    row = {"run": run.id, **{k: format_value(v) for k, v in run.values.items()}}
    start = time.perf_counter()
    try:
        kind = _spatial_row if isinstance(run.scenario, SpatialScenario) else _planar_row
        row.update(kind(run.scenario, success, save_dir))
    except Exception as exc:  # noqa: BLE001 - the row records it
        row.update(status=ERROR, docked=False, message=f"{type(exc).__name__}: {exc}")
    row["wall_time"] = time.perf_counter() - start
    return {c: format_value(row.get(c, "nan")) for c in ("run", *run.values, *COLUMNS)}


def _planar_row(scenario, success, save_dir):
    """The row of a planar run."""
    from spacerobot.simulation import simulate
    from spacerobot.simulation.results import summarize, write_results

    result = simulate(scenario)
    summary = write_results(result, save_dir) if save_dir is not None else summarize(result)
    outcome = true_outcome(result)
    e, ed, tip, acc = outcome
    docked = success.docked(result, outcome)
    F = result.F
    return dict(
        status=STATUS_NAMES.get(result.status, str(result.status)),
        docked=docked,
        message=result.message,
        t_end=float(result.t[-1]),
        e_x=float(e[0]),
        e_y=float(e[1]),
        e_th=float(e[2]),
        ed_max=float(np.abs(ed).max()),
        max_error_after_settle=max(summary["max_error_after_settle"]),
        max_force_N=float(np.abs(F[:, :2]).max()),
        max_torque_Nm=max(summary["max_torque_Nm"]),  # M0..M_L, whatever the chain
        max_tip_deflection_m=tip,
        target_acceleration=acc,
        faults=";".join(f"{k}={format_value(v)}" for k, v in summary["faults"].items()),
        docking_lost_at=docking_lost_at(result, success),
    )


def _spatial_row(scenario, success, save_dir):
    """The row of a spatial run (``simulation.spatial_scenario``): the planar columns where
    they have a meaning (e_x, e_y the position error's x and y, e_th the attitude error's
    norm, the peak base force and the peak torque of the base and joints), judged by the
    sweep's tolerances (position, angle as the attitude's, rate)."""
    from spacerobot.simulation.spatial_scenario import DockingTolerances, docking_summary, run

    robot, result = run(scenario)
    tolerances = DockingTolerances(
        position=success.position, attitude=success.angle, rate=success.rate
    )
    summary = docking_summary(result, tolerances, robot)
    if save_dir is not None:
        result.save(save_dir, extra=summary)
    e, ed = result.logs["e"], result.logs["ed"]
    peaks = summary.get("peak_inputs", {})
    last = len(e) - 1
    return dict(
        status=STATUS_NAMES.get(result.status, str(result.status)),
        docked=summary["docked"],
        message=result.message,
        t_end=float(result.t[-1]),
        e_x=float(e[last, 0]) if last >= 0 else np.nan,
        e_y=float(e[last, 1]) if last >= 0 else np.nan,
        e_th=float(np.linalg.norm(e[last, 3:])) if last >= 0 else np.nan,
        ed_max=float(np.abs(ed[last]).max()) if last >= 0 else np.nan,
        max_force_N=peaks.get("base_force", np.nan),
        max_torque_Nm=max(peaks.get("base_torque", np.nan), peaks.get("joint_torques", np.nan)),
        max_tip_deflection_m=float(np.abs(result.tips).max()),
    )


# ---------------------------------------------------------------------------
# the table
# ---------------------------------------------------------------------------


def write_table(path, rows, columns):
    """Write rows (dicts of strings) as CSV, sorted by run id, atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for r in sorted(rows, key=lambda r: r["run"]):
        writer.writerow(r)
    data = buf.getvalue()

    def write(tmp):
        with open(tmp, "w", newline="") as f:
            f.write(data)

    atomic_write(path, write)


def read_table(path):
    """Rows of a results.csv as a list of dicts of strings ([] if the file does not exist)."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------


@dataclass
class SweepResult:
    """Outcome of run_sweep.

    rows : list of dict, every row of the table (this session's and earlier ones)
    ran, skipped : run ids computed in this session, and kept from an earlier one
    complete : bool, every run has a row that is not "lost"
    message : str
    out : Path of the output folder
    """

    rows: list
    ran: list
    skipped: list
    complete: bool
    message: str
    out: Path

    @property
    def success(self):
        """Every run has a row (as every result of the package: success, message)."""
        return self.complete


class _State:
    """The table being filled: rows by run id, written after each new row."""

    def __init__(self, spec, out, runs, resume):
        self.spec, self.out, self.runs = spec, Path(out), runs
        self.table = self.out / "results.csv"
        self.rows = {}
        meta_path = self.out / "sweep.json"
        if resume:
            if meta_path.exists():
                meta = json.loads(meta_path.read_text())
                if meta.get("fingerprint") != spec.fingerprint():
                    raise ScenarioError(
                        f"--resume {self.out}: the folder holds sweep {meta.get('name')!r} with "
                        f"fingerprint {meta.get('fingerprint')}, expected {spec.fingerprint()} "
                        f"(the spec {spec.source} changed): use another --out"
                    )
            old = read_table(self.table)
            if old and list(old[0].keys()) != list(spec.columns):
                raise ScenarioError(
                    f"--resume {self.table}: columns {list(old[0].keys())} differ "
                    f"from the spec's {list(spec.columns)}: use another --out"
                )
            self.rows = {r["run"]: r for r in old if r["status"] != LOST}
        elif self.table.exists() and read_table(self.table):
            raise ScenarioError(
                f"--out {self.out}: already holds a sweep's results.csv: expected an "
                "empty folder, or --resume to complete that sweep"
            )
        self.skipped = sorted(self.rows)
        self.ran = []

    def pending(self):
        return [r for r in self.runs if r.id not in self.rows]

    def add(self, row):
        self.rows[row["run"]] = row
        if row["status"] != LOST:
            self.ran.append(row["run"])
        write_table(self.table, self.rows.values(), self.spec.columns)

    def write_meta(self, state):
        done = sum(1 for r in self.rows.values() if r["status"] != LOST)
        meta = {
            "name": self.spec.name,
            "description": self.spec.description,
            "source": self.spec.source,
            "fingerprint": self.spec.fingerprint(),
            "runs": len(self.runs),
            "done": done,
            "state": state,
            "written": datetime.now(UTC).isoformat(timespec="seconds"),
            "spec": self.spec.document,
            "versions": versions(),
        }
        text_ = json.dumps(meta, indent=2, default=str) + "\n"

        def write(tmp):
            with open(tmp, "w") as f:
                f.write(text_)

        atomic_write(self.out / "sweep.json", write)


def _lost_row(run, exc, columns):
    row = {c: "nan" for c in columns}
    row.update(
        {
            "run": run.id,
            **{k: format_value(v) for k, v in run.values.items()},
            "status": LOST,
            "docked": "false",
            "message": f"{type(exc).__name__}: {exc}",
        }
    )
    return row


@contextlib.contextmanager
def _client(scheduler, workers):
    """A Dask client: on an existing scheduler, or on a LocalCluster of `workers` processes."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler, timeout="20s") as client:
            yield client
        return
    # a task whose worker dies is retried once, then reported (KilledWorker): the
    # sweep marks that run lost and goes on
    with dask.config.set(
        {
            "distributed.scheduler.allowed-failures": 1,
            "distributed.scheduler.worker-saturation": 1.0,
        }
    ):
        with (
            LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=40,
            ) as cluster,
            Client(cluster) as client,
        ):
            yield client


def _parts(run):
    from spacerobot.studies.known_scenario import compile_parts_of

    if isinstance(run.scenario, SpatialScenario):
        from spacerobot.simulation import warmup

        return warmup.spatial_chapter4_parts()
    return compile_parts_of(run.scenario)


class _CtrlC:
    """Notices Ctrl-C during a sweep even where a library swallows its KeyboardInterrupt.

    Within ``with _CtrlC() as ctrl_c:``, SIGINT sets ``ctrl_c.seen`` and then does
    what the handler installed before it does (Python's default raises
    KeyboardInterrupt, and so does a handler that is not a function), so the sweep
    stops after a run that turned the interrupt into an error row (or dropped it)
    and leaves that run missing. An ignored SIGINT stays ignored, and a sweep off
    the main thread cannot install a handler (``seen`` then stays False).
    """

    def __enter__(self):
        self.seen = False
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            if previous is not signal.SIG_IGN:
                self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame):
        self.seen = True
        if callable(self._previous):  # chain: Python's default_int_handler raises
            return self._previous(signum, frame)
        raise KeyboardInterrupt  # SIG_DFL, or a handler installed outside Python

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


def run_sweep(
    spec: SweepSpec,
    out,
    workers=2,
    scheduler=None,
    resume=False,
    progress=None,
    save_runs=False,
    runner=run_one,
    log=None,
):
    """Run every pending run of `spec` and fill `out`/results.csv as they finish.

    Parameters
    ----------
    spec : SweepSpec
    out : path of the output folder
    workers : int
        Worker processes of the LocalCluster; 0 runs serially in this process.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); `workers` is then ignored.
    resume : bool
        Keep the rows already in results.csv and run only the others.
    progress : callable(done, total) or None
    save_runs : bool
        Also write each run's outputs into ``out/runs/<run>/`` (on a cluster,
        the workers must see `out`).
    runner : callable(run, success, save_dir) -> row
        The function that computes a row (default :func:`run_one`).
    log : callable(str), optional
        Told what compiles before the first runs, as it happens.

    Returns
    -------
    SweepResult
        Ctrl-C stops the sweep; the result then holds the rows finished so far.
    """
    out = Path(out)
    runs = spec.runs()
    state = _State(spec, out, runs, resume)
    out.mkdir(parents=True, exist_ok=True)
    state.write_meta("running")
    pending = state.pending()
    total = len(runs)

    def report():
        if progress is not None:
            progress(len(state.rows), total)

    report()
    interrupted = False
    with _CtrlC() as ctrl_c:
        try:
            if workers == 0 and not scheduler:
                for run in pending:
                    row = runner(run, spec.success, out / "runs" / run.id if save_runs else None)
                    if row["status"] == INTERRUPTED or ctrl_c.seen:  # Ctrl-C during the run
                        raise KeyboardInterrupt
                    state.add(row)
                    report()
            elif pending:
                try:
                    from distributed import as_completed
                except ImportError:
                    raise ParameterError(
                        "a sweep on Dask workers needs Dask: expected spacerobot installed with "
                        "its sweep extra (pip install 'spacerobot[sweep]'), or --workers 0 to run "
                        "the sweep in this process"
                    ) from None

                parts = _parts(pending[0])
                if not scheduler:  # both cores compile into the cache the local workers share
                    from spacerobot.simulation import warmup

                    warmup.ensure(parts, report=log)
                with _client(scheduler, workers) as client:
                    from spacerobot.studies.warm_workers import WarmupPlugin

                    client.register_plugin(WarmupPlugin(parts))
                    futures = {}
                    for run in pending:
                        save = out / "runs" / run.id if save_runs else None
                        f = client.submit(
                            runner,
                            run,
                            spec.success,
                            save,
                            pure=False,
                            key=f"{spec.name}-{spec.fingerprint()}-{run.id}-{time.time_ns()}",
                        )
                        futures[f] = run
                    try:
                        for f in as_completed(futures):
                            run = futures[f]
                            try:
                                row = f.result()
                            except Exception as exc:  # noqa: BLE001 - a dead worker or a lost task
                                row = _lost_row(run, exc, spec.columns)
                            if ctrl_c.seen:
                                raise KeyboardInterrupt
                            # a worker got Ctrl-C: the run is missing
                            if row["status"] == INTERRUPTED:
                                continue
                            state.add(row)
                            report()
                    finally:
                        client.cancel(list(futures))
        except KeyboardInterrupt:
            interrupted = True
    done = [r for r in state.rows.values() if r["status"] != LOST]
    lost = [r["run"] for r in state.rows.values() if r["status"] == LOST]
    complete = len(done) == total
    if complete:
        message = f"{total} runs done ({len(state.ran)} in this session, {len(state.skipped)} kept)"
    elif interrupted:
        message = (
            f"interrupted after {len(done)} of {total} runs: the table keeps them; "
            "complete the sweep with --resume"
        )
    else:
        message = (
            f"{len(lost)} of {total} runs lost to failing workers ({', '.join(lost[:5])}"
            f"{', ...' if len(lost) > 5 else ''}): run again with --resume"
        )
    state.write_meta("complete" if complete else "interrupted" if interrupted else "incomplete")
    return SweepResult(
        rows=sorted(state.rows.values(), key=lambda r: r["run"]),
        ran=state.ran,
        skipped=state.skipped,
        complete=complete,
        message=message,
        out=out,
    )
