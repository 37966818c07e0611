"""Kernels of any chain: the shipped ones, or built on first use into the user's cache.

The dissertation's robot ships its kernels for N = 1..8 (``spacerobot.generated``).
Any other chain (`spacerobot.model.chain.Chain`) is derived the first time it is used, by
``derive.generate.generate_chain`` (the code behind ``python -m derive --robot``),
into

    $XDG_CACHE_HOME/spacerobot/chains/<chain key>-<derive source hash>/

(``~/.cache/spacerobot`` by default), and imported from there. The kernels depend on
the structure only (masses, lengths, stiffnesses and the modal integrals are
arguments), so the folder is keyed by the chain's key (``F5-R``) and the hash of the
derivation's sources and SymPy version that every generated banner records: a
change of either builds again, a change of numbers does not. The build writes into a
temporary folder that replaces the target when complete, under a file lock, so
concurrent first uses build once and an interrupted build leaves nothing half-written.

A stiffened chain's first use derives its equations of motion and kinematics alone
(``spacerobot.model.chain.first_modules``); its perturbation split and partitions are
derived into the same folder when one of their kernels is first used (:func:`later_kernel`),
so that a stiffened chain used as a simulated plant never derives them.
"""

from __future__ import annotations

import fcntl
import importlib.util
import logging
import sys
import threading
import time
from pathlib import Path

from spacerobot import cache
from spacerobot.cache import cache_root
from spacerobot.errors import ParameterError
from spacerobot.model.chain import KERNEL_MODULES, Chain, first_modules
from spacerobot.model.derivation import derivation_hash

__all__ = [
    "chain_module",
    "later_kernel",
    "chain_folder",
    "derivation_hash",
    "needs_derivation",
    "needs_later",
    "derivation_seconds",
    "HEARTBEAT",
]

#: Seconds of a derivation on the project's 2-core machine: ``a n^p`` for a chain of n
#: coordinates, (a, p) without and with the stiffening. Fitted to the builds measured
#: there (docs/performance.md, docs/model.md §11): F5 1.4 s, R-F3-F4-R 13 s, F5-F5-R 20 s;
#: F5-GS 3.4 s, F3-F3-R-GS 24 s, F5-F5-R-GS 72 s, F8-F8-R-GS 238 s. An estimate, meant to
#: tell seconds from minutes from a quarter of an hour.
_DERIVATION_COST = {False: (3.05e-4, 4.0), True: (2.2e-3, 3.75)}
#: (first use, later modules): the shares of that whole derivation a first use and the
#: later modules take, without and with the stiffening (``chain.first_modules``; F5-F5-R-GS:
#: 26.2 s, then 33.3 s, against 46.2 s at once, docs/robots.md). Derived apart, the later
#: modules repeat most of the work, so the two add to more than the whole.
_SHARES = {False: (1.0, 0.0), True: (0.57, 0.72)}

#: Seconds between the lines a derivation logs while it runs.
HEARTBEAT = 15.0

_LOADED = {}


def _cache_root():
    return cache_root() / "chains"


def chain_folder(chain: Chain) -> Path:
    """Where the kernels of `chain` are (or will be) built."""
    return _cache_root() / f"{chain.key}-{derivation_hash()}"


def _import(folder: Path, chain: Chain):
    name = "spacerobot_chain_" + folder.name.replace("-", "_")
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(
        name, folder / "__init__.py", submodule_search_locations=[str(folder)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception:
        del sys.modules[name]
        raise
    if module.CHAIN != chain.key:
        raise ParameterError(
            f"{folder}: holds the kernels of the chain {module.CHAIN!r}, expected {chain.key!r}: "
            "remove the folder and run again"
        )
    return module


def _shipped_modes(chain: Chain):
    """N when the package ships the kernels of `chain` (the dissertation's robot, and at the
    N of ``generated.STIFFENED_MODES`` the robot with the stiffening), else None."""
    N = chain.dissertation_modes()
    if N is not None:
        from spacerobot import generated

        shipped = generated.STIFFENED_MODES if chain.stiffening else generated.SHIPPED_MODES
        if N in shipped:
            return N
    return None


def needs_derivation(chain: Chain) -> bool:
    """Whether the first use of `chain` derives its kernels: neither shipped nor built yet.
    Reads the file system only."""
    if _shipped_modes(chain) is not None or chain.key in _LOADED:
        return False
    return not (chain_folder(chain) / "__init__.py").is_file()


def needs_later(chain: Chain) -> bool:
    """Whether the first use of a later module of `chain` (a stiffened chain's partitions
    or perturbation split) derives it: the chain's folder lacks them. Reads the file system
    only."""
    if _shipped_modes(chain) is not None:
        return False
    later = set(KERNEL_MODULES) - set(first_modules(chain))
    return any(not (chain_folder(chain) / f"{m}.py").is_file() for m in later)


def derivation_seconds(chain: Chain, later=False) -> float:
    """The estimated seconds of deriving the kernels of `chain` on its first use, or with
    `later` its later modules (`_DERIVATION_COST`, `_SHARES`)."""
    a, p = _DERIVATION_COST[bool(chain.stiffening)]
    return a * chain.n**p * _SHARES[bool(chain.stiffening)][bool(later)]


def _about(seconds):
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _derive():
    """(generate_chain, extend_chain) of ``derive.generate``, or a ParameterError saying what
    to install."""
    try:
        from derive.generate import extend_chain, generate_chain
    except ImportError as exc:  # SymPy missing
        raise ParameterError(
            f"building kernels needs the derivation's dependencies ({exc}): expected SymPy "
            "installed (pip install 'spacerobot[derive]')"
        ) from None
    return generate_chain, extend_chain


def _build(folder: Path, chain: Chain, log, later=()):
    """Derive the chain's package into `folder` (its first modules), or the `later` modules
    into the package, under the folder's lock, logging while it runs."""
    generate_chain, extend_chain = _derive()
    folder.parent.mkdir(parents=True, exist_ok=True)
    with open(folder.parent / f".{folder.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        todo = [m for m in later if not (folder / f"{m}.py").is_file()]
        if (folder / "__init__.py").is_file() and not todo:
            return  # built by another process meanwhile
        expected = derivation_seconds(chain, later=bool(later))
        what = f"{' and '.join(todo)} kernels" if later else "kernels"
        log(
            f"building the {what} of the chain {chain.key} (first use, n = {chain.n}; about "
            f"{_about(expected)} on a 2-core machine) into {folder} ..."
        )
        t = time.perf_counter()
        done = threading.Event()

        def heartbeat():
            while not done.wait(HEARTBEAT):
                log(
                    f"still deriving the chain {chain.key}: {time.perf_counter() - t:.0f} s "
                    f"so far, of about {_about(expected)}"
                )

        beat = threading.Thread(target=heartbeat, name="derivation heartbeat", daemon=True)
        beat.start()
        quiet = lambda *a: None  # noqa: E731
        try:
            if later:
                extend_chain(folder, chain, todo, log=quiet)
            else:
                generate_chain(folder, chain, log=quiet, later=True)
        except Exception as exc:
            raise ParameterError(
                f"the chain {chain.key} could not be derived: {type(exc).__name__}: {exc}"
            ) from exc
        finally:
            done.set()
            beat.join()
        log(f"built the {what} of the chain {chain.key} in {time.perf_counter() - t:.1f} s")


#: Where a build reports its progress when no `log` is given: the commands render it
#: (``spacerobot.cli.common.run_reporting_errors``); from Python,
#: ``logging.basicConfig(level=logging.INFO)`` shows it.
LOG = logging.getLogger("spacerobot.model.build")


def chain_module(chain: Chain, log=None):
    """The kernel module of `chain`: shipped for the dissertation's robot (and for its
    stiffened one at the N of ``generated.STIFFENED_MODES``), else built once.

    Parameters
    ----------
    chain : Chain
    log : callable, optional
        Called with a progress line before and after a build; by default the lines go to
        the logger `LOG` (``spacerobot.model.build``, level INFO).

    Returns
    -------
    module
        With the kernels and ``N_COORDINATES``, ``COORDINATES``, ``CONSTANTS``, ``CHAIN``.
    """
    N = _shipped_modes(chain)
    if N is not None:
        from spacerobot import generated

        return generated.load(N, stiffening=chain.stiffening)
    if chain.key in _LOADED:
        return _LOADED[chain.key]
    folder = chain_folder(chain)
    if not (folder / "__init__.py").is_file():
        _build(folder, chain, LOG.info if log is None else log)
    module = _import(folder, chain)
    _LOADED[chain.key] = module
    return module


def later_kernel(chain: Chain, package, name, log=None):
    """The kernel `name` of a later module of `chain`'s built `package` (`chain_module`),
    deriving every later module not yet built into the package's folder at the first use
    of one (derived together, they share the Lagrange equations). The module's kernels are
    then bound to the package, so that later lookups (the planner's, once a sample) are
    plain attribute reads, not file checks.

    AttributeError if the package has no such kernel.
    """
    later = getattr(package, "LATER_KERNELS", {})
    if name not in later:
        raise AttributeError(f"the kernels of the chain {chain.key} have no {name!r}")
    folder = Path(package.__file__).parent
    modules = tuple(dict.fromkeys(later.values()))
    if not all((folder / f"{m}.py").is_file() for m in modules):
        _build(folder, chain, LOG.info if log is None else log, modules)
    cache.configure_numba()  # before the module decorates its functions
    module = importlib.import_module(f"{package.__name__}.{later[name]}")
    for kernel, where in later.items():  # found as the package's own names from now on
        if where == later[name]:
            setattr(package, kernel, getattr(module, kernel))
    return getattr(module, name)
