"""Studies built on the simulator and the planner: each answers a question about the system.

``known_target``
    Chapter 3 end to end: plan, inverse dynamics, first-order design, nonlinear check.
``reproduction``
    The variants of Sec. 4.3 against what the dissertation expects of each.
``diagnosis``
    Why a closed loop diverges: the sampled-data loop's spectrum, the acceleration loop.
``sweep``
    Parameter sweeps on Dask.
``convergence``
    How the shape-function families converge with N against a finite-element reference
    (docs/convergence.md, ``make convergence``).
"""
