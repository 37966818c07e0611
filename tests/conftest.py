"""Shared fixtures: what several test files build, built once a session.

- ``sec43(case, variant, **changes)``: a run of the Sec. 4.3 example (simulated once);
- ``symbolic(n_modes)``: ``derive.SymbolicModel(n_modes)`` (tens of seconds at N = 5, built once);
- ``asymmetric``: parameters with no symmetry between the arms and an off-centre base,
  so that every term of the equations shows up in the checks.
"""

import functools
import gc
import os
import sys
import warnings

import pytest
from models import ASYMMETRIC, symbolic_model

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")


def pytest_sessionstart(session):
    """Compile what most tests run, once, on every core, before the first test (the suite's
    processes then load it from the shared cache instead of each compiling it): the parts of
    the Chapter 4 loop and of the Chapter 3 study for the dissertation's robot at N = 5, the
    kernels at N = 3, the spatial recursion and loops and the articulated-body recursion
    (``spacerobot.simulation.warmup``). In a pytest-xdist worker, nothing: the controlling
    process has done it."""
    if hasattr(session.config, "workerinput") or os.environ.get("SPACEROBOT_TEST_WARMUP") == "0":
        return  # (SPACEROBOT_TEST_WARMUP=0: a few tests, each compiling what it needs)
    from spacerobot.model.description import Description
    from spacerobot.simulation import warmup
    from spacerobot.studies.known_scenario import compile_parts_of, load_any

    parts = (
        compile_parts_of(load_any("known-case1"))
        + warmup.loop_parts(Description.dissertation(n_modes=3))
        + warmup.spatial_parts()
        + [warmup.articulated_part()]
    )
    result = warmup.ensure(parts, report=lambda line: print(f"warmup: {line}", file=sys.stderr))
    if result.compiled:
        print(f"warmup: {len(result.compiled)} parts in {result.wall:.0f} s", file=sys.stderr)


#: The test files that take longest in a cold run of the suite (CI's), heaviest first: the
#: sum of their tests' times in seconds, from ``XDG_CACHE_HOME=<new folder> python -m pytest
#: -q --junitxml=times.xml`` (an empty cache, as CI's: a clean clone's ``.ci/run`` at
#: 067ef63, 2026-12-25). pytest-xdist hands each process a whole file in the order
#: collected (``--dist loadfile --no-loadscope-reorder``), so these start first and the
#: short files fill in at the end: the two processes finish within seconds of each other
#: instead of one running the largest files alone (longest processing time first). Files
#: not listed keep their order after these.
HEAVIEST_FILES = {
    "test_bounded_docking.py": 125,
    "test_naive.py": 118,
    "test_stiffening.py": 90,
    "test_docs_commands_runs.py": 89,
    "test_spatial_scenario.py": 66,
    "test_generated_fresh.py": 36,
    "test_sweep.py": 31,
    "test_docs_commands.py": 28,
    "test_kernels.py": 27,
    "test_planning_chains.py": 24,
    "test_description.py": 24,
    "test_spatial_symbolic.py": 23,
    "test_warmup.py": 22,
    "test_reproduction.py": 21,
    "test_spatial_diagnosis.py": 21,
    "test_riccati.py": 17,
    "test_splits.py": 15,
}


def pytest_collection_modifyitems(session, config, items):
    """The files of :data:`HEAVIEST_FILES` first, by their times, heaviest first; each file's
    tests in their order (a stable sort on the file alone)."""
    heaviest = sorted(HEAVIEST_FILES, key=HEAVIEST_FILES.get, reverse=True)
    rank = {name: i for i, name in enumerate(heaviest)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


@functools.cache
def sec43_run(case, variant, **changes):
    """A run of unknown-case{case} as `variant` of spacerobot.studies.reproduction.VARIANTS, at the
    dissertation's values (N = 5), with extra `changes` (keys with "__" for "."), once."""
    from spacerobot.simulation import simulate
    from spacerobot.simulation.scenario import load_scenario
    from spacerobot.studies import reproduction

    sc = load_scenario(f"unknown-case{case}")
    spec = {v.label: v for v in reproduction.VARIANTS}[variant]
    for key, value in list(spec.changes.items()) + [
        (k.replace("__", "."), v) for k, v in changes.items()
    ]:
        sc = sc.override(key, value)
    return simulate(sc)


@pytest.fixture
def without_gc():
    """The cyclic garbage collector off for one test that signals itself. A signal's Python
    handler runs at the next point the interpreter checks, and that can be inside a
    collector's callback (hypothesis installs one): the handler's KeyboardInterrupt is then
    raised there, where Python reports it as unraisable and drops it (seen once in a
    suite's output, from hypothesis's callback), and the test waits for an interrupt that
    never comes."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


@pytest.fixture(scope="session")
def sec43():
    """``sec43(case, variant, **changes)``: a cached run (see :func:`sec43_run`)."""
    return sec43_run


@pytest.fixture(scope="session")
def symbolic():
    """``symbolic(n_modes)``: derive.SymbolicModel(n_modes), built once a session (models.py)."""
    return symbolic_model


@pytest.fixture(scope="session")
def asymmetric():
    """A copy of models.ASYMMETRIC, keyword arguments of Parameters."""
    return dict(ASYMMETRIC)
