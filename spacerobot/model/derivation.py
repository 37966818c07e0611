"""What a chain's kernels are derived from: the hash of the derivation's sources.

The generated kernels' banners (``derive.generate``, ``make derive``) and the folders of
the chains built on first use (``spacerobot.model.build``) both record
:func:`derivation_hash`. It lives here, in the runtime and apart from the build, so that
the derivation imports it without importing the build that imports the derivation.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from spacerobot.errors import ParameterError

__all__ = ["derivation_hash"]


def derivation_hash():
    """A hash of the derivation's sources and the SymPy version, as every banner records it.

    The sources are ``derive/*.py`` and the structure it reads
    (``spacerobot/model/chain.py``). Neither SymPy nor ``derive`` is imported:
    the files are read where the import system would find them, and SymPy's
    version from its installed metadata, so a robot whose kernels are built
    already loads without the derivation's dependencies.
    """
    from importlib import metadata

    from spacerobot.cache import digest_files

    try:
        version = metadata.version("sympy")
    except metadata.PackageNotFoundError:
        version = "none"
    spec = importlib.util.find_spec("derive")
    if spec is None or not spec.submodule_search_locations:
        raise ParameterError(
            "building kernels needs the derivation (the derive package): expected "
            "spacerobot installed with it (pip install 'spacerobot[derive]')"
        )
    sources = sorted(Path(next(iter(spec.submodule_search_locations))).glob("*.py"))
    files = [(f.name, f) for f in [*sources, Path(__file__).with_name("chain.py")]]
    return digest_files(files, seed=version.encode())
