"""Shared fixtures: the Sec. 4.3 runs, each simulated once a session."""
import functools
import warnings

import pytest

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")


@functools.lru_cache(maxsize=None)
def sec43_run(case, variant, **changes):
    """A run of unknown-case{case} as `variant` of spacerobot.studies.reproduction.VARIANTS, at the
    dissertation's values (N = 5), with extra `changes` (keys with "__" for "."), once."""
    from spacerobot.studies import reproduction
    from spacerobot.simulation.scenario import load_scenario
    from spacerobot.simulation import simulate
    sc = load_scenario(f"unknown-case{case}")
    spec = {v.label: v for v in reproduction.VARIANTS}[variant]
    for key, value in list(spec.changes.items()) + [(k.replace("__", "."), v)
                                                     for k, v in changes.items()]:
        sc = sc.override(key, value)
    return simulate(sc)


@pytest.fixture(scope="session")
def sec43():
    """``sec43(case, variant, **changes)``: a cached run (see :func:`sec43_run`)."""
    return sec43_run
