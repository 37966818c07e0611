"""Every generated kernel against the SymPy expression it was printed from.

The expressions are rebuilt by ``derive`` and evaluated by ``sympy.lambdify``
(a second code path: no CSE text in common with the kernels) at random states
with the robot's real constant vector. Agreement is required to 1e-12 relative
to the largest entry of each output.

The printed text is what is compared, run by Python (each kernel's ``py_func``): it is
the same at every N, and compiling every kernel of N = 1, 2, 3 and 5 cost the suite about
a tenth of its time. That Numba's compiled kernel computes what its text says is a claim
about the compiler, checked once on the shipped default, N = 5, every kernel
(`test_compiled_kernels_compute_their_printed_text`).
"""

import numpy as np
import pytest
import sympy as sp

import spacerobot

MODES = [1, 2, 3, pytest.param(5, marks=pytest.mark.slow)]


@pytest.fixture(scope="module", params=MODES)
def case(request, symbolic):
    n_modes = request.param
    model = symbolic(n_modes)
    robot = spacerobot.Robot(n_modes=n_modes)
    kernels = [k for _, ks in model.modules().values() for k in ks]
    return model, robot, kernels


def _inputs(kernel, values):
    return {name: np.array([values[s] for s in syms], dtype=float) for name, syms in kernel.args}


def _random_values(model, robot, rng):
    s = model.s
    values = dict(zip(model.p, robot.model.p))
    for sym in s.q[:6]:
        values[sym] = rng.uniform(-np.pi, np.pi)
    for sym in s.q[6:]:
        values[sym] = rng.uniform(-0.05, 0.05)
    for sym in list(s.qd) + list(s.qdd):
        values[sym] = rng.uniform(-1.0, 1.0)
    for sym in list(s.u) + list(s.ud):
        values[sym] = rng.uniform(-0.1, 0.1)
    return values


def _kernel_arrays(kernel, values):
    """The inputs of `kernel` at `values` and zeroed outputs."""
    return list(_inputs(kernel, values).values()), [np.zeros(o.shape) for o in kernel.outputs]


def test_every_kernel_matches_its_expression(case):
    model, robot, kernels = case
    rng = np.random.default_rng(7)
    module = robot.model.kernels  # a chain's later modules are derived when first used
    states = [_random_values(model, robot, rng) for _ in range(3)]
    checked = 0
    for kernel in kernels:
        symbols = [s for _, syms in kernel.args for s in syms]
        for k, out in enumerate(kernel.outputs):
            f = sp.lambdify(symbols, out.value, modules="numpy", cse=True)
            for values in states:
                ins, outs = _kernel_arrays(kernel, values)
                getattr(module, kernel.name).py_func(*ins, *outs)
                want = np.array(f(*[values[s] for s in symbols]), dtype=float).reshape(out.shape)
                scale = max(np.abs(want).max(), 1e-300)
                err = np.abs(outs[k] - want).max() / scale
                assert err < 1e-12, f"{kernel.name}: {out.name} differs by {err:.2e} (relative)"
                checked += 1
    assert checked == 3 * sum(len(k.outputs) for k in kernels)


@pytest.mark.slow
def test_compiled_kernels_compute_their_printed_text(symbolic):
    """Every kernel of N = 5, compiled, against its text run by Python: within 1e-14 of
    the largest entry (``x**3`` is a pow call in Python and products once compiled)."""
    model = symbolic(5)
    robot = spacerobot.Robot(n_modes=5)
    module = robot.model.kernels
    rng = np.random.default_rng(11)
    values = _random_values(model, robot, rng)
    kernels = [k for _, ks in model.modules().values() for k in ks]
    checked = 0
    for kernel in kernels:
        fn = getattr(module, kernel.name)
        ins, compiled = _kernel_arrays(kernel, values)
        _, printed = _kernel_arrays(kernel, values)
        fn(*ins, *compiled)
        fn.py_func(*ins, *printed)
        for out, a, b in zip(kernel.outputs, compiled, printed):
            scale = max(np.abs(b).max(), 1e-300)
            err = np.abs(a - b).max() / scale
            assert err < 1e-14, f"{kernel.name}: {out.name} compiled differs by {err:.1e}"
            checked += 1
    assert checked == sum(len(k.outputs) for k in kernels)


def test_generated_constants_order_matches_derivation(case):
    model, robot, _ = case
    assert robot.model.kernels.constants == tuple(str(s) for s in model.p)
    assert robot.model.kernels.module.COORDINATES == tuple(str(s) for s in model.s.q)
