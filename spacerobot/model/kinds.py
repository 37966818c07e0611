"""The two kinds of robot, planar and spatial, told apart in one place.

Descriptions and models of both kinds answer one protocol (docs/architecture.md,
"One robot, built once"): ``nq``, ``nv``, ``nu``, ``n_rigid``, ``key`` and the names of q,
v, u and the tip deflections (``coordinate_names()``, ``speed_names()``,
``input_names()``, ``tip_names()``); a planar robot has nq = nv = nu = n. Everything
downstream of this module reads that protocol and never asks which kind it holds, but for
the algorithms themselves (the facade's two implementations, ``spacerobot.model.robot``).

- :func:`load_description` reads a shipped name or a file, of either kind, the kind
  read from the file's content (``spatial = true``), whatever its name;
- :func:`build_model` gives the constant model of a description (planar: the generated
  whole-chain kernels and their constants, `spacerobot.model.robot.Model`; spatial: the
  arrays of the recursion, `spacerobot.model.spatial.model.SpatialModel`), built once per
  description and shared; ``model.create_data()`` allocates the buffers its algorithms
  compute in, as Pinocchio's ``model.createData()``.
"""

from __future__ import annotations

import functools
from pathlib import Path

from spacerobot.errors import ScenarioError
from spacerobot.model.description import SHIPPED, Description, as_description, load_planar
from spacerobot.model.spatial.description import (
    SHIPPED_SPATIAL,
    SpatialDescription,
    is_spatial_document,
    load_spatial,
)
from spacerobot.model.tables import read_toml

__all__ = [
    "load_description",
    "build_model",
    "forget_models",
    "DESCRIPTIONS",
    "SHIPPED_NAMES",
]

#: The description types of the two kinds.
DESCRIPTIONS = (Description, SpatialDescription)
#: Every shipped description's name, planar then spatial (the names are unique).
SHIPPED_NAMES = SHIPPED + SHIPPED_SPATIAL


def load_description(name_or_path) -> Description | SpatialDescription:
    """The description of a shipped name or of a file, planar or spatial.

    A file's kind is read from its content: a top-level ``spatial = true`` makes it
    spatial (docs/spatial.md §1), whatever the file is called.

    Parameters
    ----------
    name_or_path : str or path-like
        One of `SHIPPED_NAMES`, or the path of a description file.

    Raises
    ------
    ScenarioError
        If it is neither a shipped name nor a readable TOML file.
    ParameterError
        If the file's values are not a description (naming the file and key).
    """
    if isinstance(name_or_path, DESCRIPTIONS):
        return name_or_path
    text = str(name_or_path)
    if text in SHIPPED:
        return load_planar(text)
    if text in SHIPPED_SPATIAL:
        return load_spatial(text)
    path = Path(text)
    if not path.is_file():
        raise ScenarioError(
            f"robot {text!r}: expected a description file or one of the shipped "
            f"{', '.join(SHIPPED_NAMES)}"
        )
    document = read_toml(path)
    kind = SpatialDescription if is_spatial_document(document) else Description
    return kind.from_document(document, str(path))


def build_model(description=None):
    """The constant model of a robot, built once per description and shared (never change it).

    Parameters
    ----------
    description : Description, SpatialDescription, str or path-like, optional
        A description, a shipped name or a file (`load_description`); None, an N or the
        dissertation's `Parameters`: the dissertation's robot (`as_description`).

    Returns
    -------
    Model or SpatialModel
        Either answers the protocol of this module's docstring and ``create_data()``.
    """
    if description is None or not isinstance(description, (*DESCRIPTIONS, str, Path)):
        description = as_description(description)
    elif not isinstance(description, DESCRIPTIONS):
        description = load_description(description)
    # equal descriptions share a model; the source is part of the key (the model keeps it)
    return _build(description, description.source)


def forget_models():
    """Forget every model `build_model` has built: the next call builds anew."""
    _build.cache_clear()


@functools.lru_cache(maxsize=32)
def _build(description, source):
    if isinstance(description, SpatialDescription):
        from spacerobot.model.spatial.model import SpatialModel

        return SpatialModel(description)
    from spacerobot.model.planar import Model

    return Model(description)
