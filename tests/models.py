"""Models several test files build (the conftest fixtures and test_appendix share them)."""

import functools


@functools.cache
def symbolic_model(n_modes):
    """derive.SymbolicModel(n_modes), built once a session (tens of seconds at N = 5)."""
    import derive

    return derive.SymbolicModel(n_modes)


#: Parameters with no symmetry between the arms and an off-centre base (S0 != 0), so that
#: every term of the equations shows up in the checks.
ASYMMETRIC = dict(
    m0=40.0,
    m1=100.0,
    m2=80.0,
    m3=2.0,
    L0=2.5,
    L1=10.0,
    L2=8.0,
    L3=2.0,
    S0x=3.0,
    S0y=-2.0,
    I0=83.333,
    I3=333.333,
    S3=2.0,
    EI1=1.0e4,
    EI2=1.5e4,
)
