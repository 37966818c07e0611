"""Reading robot descriptions: the checks of their TOML tables that the planar
(`spacerobot.model.description`) and spatial (`spacerobot.model.spatial.description`)
descriptions share, and how a shipped description or a file is found."""

from __future__ import annotations

import dataclasses
import math
import numbers
import re
import tomllib
from importlib import resources
from pathlib import Path

from spacerobot.errors import ParameterError, ScenarioError

__all__ = [
    "number",
    "only",
    "table",
    "link_tables",
    "abscissae",
    "check_inertia",
    "read_toml",
    "read_description_toml",
    "vector3",
    "shipped_listing",
    "shipped_names",
    "load_named",
]


def number(value, name, positive=True, nonnegative=False):
    """`value` as a float, finite (and positive, or >= 0, if asked); else ParameterError
    naming `name`, the value and what was expected."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} = {value!r}: expected a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0.0):
        kind = "a positive finite number" if positive else "a finite number"
        raise ParameterError(f"{name} = {value!r}: expected {kind}")
    if nonnegative and value < 0.0:
        raise ParameterError(f"{name} = {value!r}: expected a number >= 0")
    return value


def vector3(value, name):
    """`value` as three finite numbers (x, y, z); else ParameterError naming `name`."""
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ParameterError(f"{name} = {value!r}: expected three numbers [x, y, z]")
    return tuple(number(v, f"{name}[{k}]", positive=False) for k, v in enumerate(value))


def only(table, keys, where):
    """Refuse a key of `table` that is not in `keys`, naming it and the keys expected."""
    for key in table:
        if key not in keys:
            raise ParameterError(f"{where}: unknown key {key!r}: expected one of {', '.join(keys)}")


def table(document, key, keys, required=(), default=None):
    """``document[key]`` as a table ``[key]`` with only `keys` and each of `required` (or
    `default` when it is absent); else ParameterError naming what is wrong."""
    t = document.get(key, default)
    if t is None:
        return None
    if not isinstance(t, dict):
        raise ParameterError(f"{key} = {t!r}: expected a table [{key}]")
    only(t, keys, f"[{key}]")
    for k in required:
        if k not in t:
            raise ParameterError(f"[{key}]: {k} is missing")
    return t


def link_tables(document):
    """The document's ``[[link]]`` tables: a nonempty list of tables, else ParameterError."""
    links = document.get("link")
    if not isinstance(links, list) or not links or not all(isinstance(x, dict) for x in links):
        raise ParameterError(
            "no [[link]] tables: expected one [[link]] table per body after the base"
        )
    return links


def abscissae(value, who, N, L, name="actuators", length_name="length"):
    """The N distinct actuator abscissae in (0, L] of a flexible link (or None), as floats:
    the one check of planar links, spatial links and ``Parameters`` (whose keys are
    ``actuators1``, ``actuators2`` over ``L1``, ``L2``: `name`, `length_name`); `who`
    prefixes the messages (a link) or is empty."""
    if value is None:
        return None
    key = f"{who}: {name}" if who else name
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise ParameterError(
            f"{key} = {value!r}: expected None or a sequence of {N} numbers, "
            f"got {type(value).__name__}"
        )
    if len(value) != N:
        raise ParameterError(
            f"{key} = {value!r}: expected {N} abscissae, one per mode "
            f"(modes = {N}, so that G is square), got {len(value)}"
        )
    x = tuple(number(v, f"{key}[{j}]", positive=False) for j, v in enumerate(value))
    for j, v in enumerate(x):
        if not 0.0 < v <= L:
            raise ParameterError(
                f"{key}[{j}] = {v!r}: expected an abscissa in (0, {length_name}] = (0, {L!r}]"
            )
    if len(set(x)) != len(x):
        raise ParameterError(f"{key} = {value!r}: expected distinct abscissae")
    return x


def check_inertia(name, inertia, bound, formula="first moment^2 / mass"):
    """A moment of inertia about a point is at least |S|^2 / m (parallel axes; below it the
    mass matrix is not positive definite): else ParameterError naming `name`, the value and
    the bound (`formula`, its value)."""
    if inertia < bound:
        raise ParameterError(
            f"{name} = {inertia!r}: expected at least {formula} = {bound!r} "
            "(a moment of inertia about a point cannot be below first moment^2 / mass)"
        )


def read_toml(path, source=None, kind="TOML"):
    """The parsed TOML file at `path`; every failure a ScenarioError naming `source` (the
    path by default): no such file, a folder, unreadable, not UTF-8 (the byte and its
    line), not TOML (the line as it reads).

    `kind` names the file in the messages ("scenario", "sweep spec", "robot description").
    """
    source = str(path) if source is None else source
    try:
        data = (path if hasattr(path, "read_bytes") else Path(path)).read_bytes()
    except FileNotFoundError:
        raise ScenarioError(
            f"{source}: no such {kind} file: expected an existing .toml file or a "
            f"shipped {kind} name (see --list)"
        ) from None
    except IsADirectoryError:
        raise ScenarioError(f"{source}: is a directory: expected a {kind} file (.toml)") from None
    except OSError as exc:
        raise ScenarioError(
            f"{source}: cannot be read ({exc.strerror or exc}): expected a readable {kind} file"
        ) from None
    try:
        document = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(
            f"{source}: byte {data[exc.start : exc.start + 1]!r} on line {line} is not "
            "UTF-8: expected a TOML text file"
        ) from None
    try:
        return tomllib.loads(document)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: invalid TOML: {exc}{_quoted_line(document, exc)}") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise ScenarioError(f"{source}: invalid TOML: {exc}") from None


def _quoted_line(document, exc):
    """ ": line N reads '...'" for a TOML error that gives its line, else ""."""
    found = re.search(r"at line (\d+)", str(exc))
    lines = document.splitlines()
    if found is None or not 1 <= int(found.group(1)) <= len(lines):
        return ""
    shown = lines[int(found.group(1)) - 1].strip()
    return f": line {found.group(1)} reads {shown[:80]!r}"


def read_description_toml(path):
    """The document of a robot description file (:func:`read_toml`), its name defaulting to
    the file's stem."""
    document = read_toml(path, kind="robot description")
    if not document.get("name"):
        document["name"] = Path(path).stem
    return document


def shipped_listing(folder):
    """{name: description} of the shipped ``*.toml`` files in `folder` (a package folder)."""
    out = {}
    for f in sorted(folder.iterdir(), key=lambda p: p.name):
        if f.name.endswith(".toml"):
            out[f.name[:-5]] = read_toml(f, f.name).get("description", "")
    return out


def shipped_names(package):
    """The names of the ``*.toml`` files of a package of shipped descriptions."""
    try:
        files = resources.files(package).iterdir()
    except (ModuleNotFoundError, FileNotFoundError):
        return ()
    return tuple(sorted(p.name[:-5] for p in files if p.name.endswith(".toml")))


def load_named(name_or_path, package, shipped, from_toml, what="robot"):
    """``from_toml`` of a shipped description by name (its ``source`` the name) or of a file.

    Raises
    ------
    ScenarioError
        If `name_or_path` is neither one of `shipped` nor a readable file.
    """
    text = str(name_or_path)
    if text in shipped:
        with resources.as_file(resources.files(package) / f"{text}.toml") as path:
            return dataclasses.replace(from_toml(path), source=text)
    path = Path(text)
    if not path.is_file():
        raise ScenarioError(
            f"{what} {text!r}: expected a description file or one of the shipped "
            f"{', '.join(shipped) or '(none)'}"
        )
    return from_toml(path)
