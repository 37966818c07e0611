"""Reading robot descriptions: the checks of their TOML tables that the planar
(`spacerobot.model.description`) and spatial (`spacerobot.model.spatial.description`)
descriptions share, and how a shipped description or a file is found."""

from __future__ import annotations

import dataclasses
import math
import numbers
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
    "read_toml",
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


def abscissae(value, who, N, L):
    """The N distinct actuator abscissae in (0, L] of a flexible link (or None), as floats."""
    if value is None:
        return None
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise ParameterError(f"{who}: actuators = {value!r}: expected {N} numbers")
    if len(value) != N:
        raise ParameterError(
            f"{who}: actuators = {value!r}: expected {N} abscissae, one per mode "
            f"(modes = {N}, so that G is square), got {len(value)}"
        )
    x = tuple(number(v, f"{who}: actuators[{j}]", positive=False) for j, v in enumerate(value))
    for j, v in enumerate(x):
        if not 0.0 < v <= L:
            raise ParameterError(
                f"{who}: actuators[{j}] = {v!r}: expected an abscissa in (0, length] = (0, {L!r}]"
            )
    if len(set(x)) != len(x):
        raise ParameterError(f"{who}: actuators = {value!r}: expected distinct abscissae")
    return x


def read_toml(path):
    """The document of a TOML file, its name defaulting to the file's stem."""
    try:
        with open(path, "rb") as f:
            document = tomllib.load(f)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: invalid TOML: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    if not document.get("name"):
        document["name"] = Path(path).stem
    return document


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
