"""Spatial robots: forward dynamics per call and per simulated second, beside Pinocchio's
``aba`` on their rigid limit (docs/spatial.md §7).

Part of ``python -m benchmarks.bench``; ``python -m benchmarks.spatial`` runs it alone.
For each shipped example (``spacerobot.studies.spatial``):

- ``forward_us``: `spacerobot.model.spatial.dynamics.forward` (the mass matrix, O(n^2), and
  its Cholesky factor) called in a compiled loop (no Python in between), and
  ``forward_python_us``: called from Python (`Robot.forward_dynamics`, with its checks);
- ``articulated_us``: `spacerobot.model.spatial.articulated.forward_articulated` (the
  articulated-body algorithm, O(n)) in the compiled loop;
- ``rigid_forward_us`` and ``rigid_articulated_us``: the two on the rigid limit (every
  flexible link rigid, ``SpatialDescription.rigid_limit``), in the compiled loop;
- ``rk4_forward_us`` and ``rk4_articulated_us``: one RK4 step (four stages, 1 ms, u held)
  of the example with each forward dynamics, in a compiled loop (what switching the plant's
  forward dynamics would give; the plant, `dynamics.rk4_step`, uses `forward`);
- ``pinocchio_aba_us``: ``pinocchio.aba`` on Pinocchio's model of that rigid limit, called
  from Python (Pinocchio's Python binding has no loop of its own);
- ``inverse_us`` and ``newton_euler_us``: the inverse dynamics ``tau = M nudot + h``,
  `spacerobot.model.spatial.dynamics.inverse_dynamics` (body by body with each body's
  Jacobian, O(n^2)) and `spacerobot.model.spatial.articulated.newton_euler` (the recursive
  Newton-Euler algorithm, O(n), what the spatial controller differentiates) in compiled
  loops; ``rigid_newton_euler_us`` and ``pinocchio_rnea_us``: the second on the rigid limit
  and ``pinocchio.rnea`` on Pinocchio's model of it, from Python;
- ``per_simulated_second_s``: the example's closed loop (1 ms samples, one RK4 step each,
  ``joint_pd``), wall time per simulated second.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from spacerobot.cache import Entry, njit
from spacerobot.model.spatial import articulated
from spacerobot.model.spatial.articulated import FORWARD_ARTICULATED
from spacerobot.model.spatial.dynamics import (
    configuration_rate,
    forward,
    inverse_dynamics,
    rk4_step,
)

__all__ = ["bench_spatial", "main"]


def _median_time(call, target=0.2, repeats=5):
    call()
    n, t = 1, 0.0
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        t = time.perf_counter() - t0
        if t > target / 5 or n > 1e6:
            break
        n *= 4
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        times.append((time.perf_counter() - t0) / n)
    return float(np.median(times))


def _compiled_us(loop, robot, W, q, nu, u, count=2000, repeats=5):
    """Median time of one call in `loop` (`_loop_forward`, `_loop_articulated`, `_loop_inverse`
    or `_loop_newton_euler`: `loop(q, nu, u, A, W, out, count)`), us."""
    out = np.empty(robot.nv)
    A = robot.model.arrays
    loop(q, nu.copy(), u, A, W, out, 10)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        loop(q, nu.copy(), u, A, W, out, count)
        times.append((time.perf_counter() - t0) / count)
    return 1e6 * float(np.median(times))


def _compiled_pair_us(robot, q, nu, u, count):
    """(forward, forward_articulated) in their compiled loops, us."""
    fn = FORWARD_ARTICULATED.dispatcher
    return (
        _compiled_us(_loop_forward, robot, robot.data, q, nu, u, count),
        _compiled_us(
            lambda *args: _loop_articulated(fn, *args), robot,
            articulated.workspace(robot.model), q, nu, u, count,
        ),
    )  # fmt: skip


@njit(cache=True)
def _loop_forward(q, nu, u, A, W, out, count):
    ok = True
    for _ in range(count):
        ok = forward(q, nu, u, A, W, out) and ok
    return ok


@njit(cache=True)
def _loop_inverse(q, nu, a, A, W, tau, count):
    for _ in range(count):
        inverse_dynamics(q, nu, a, A, W, tau)


@njit(cache=True)
def _loop_newton_euler(q, nu, a, A, W, tau, count):
    for _ in range(count):
        articulated.newton_euler(q, nu, a, A, W, tau)


def _inverse_pair_us(robot, q, nu, a, count):
    """(inverse_dynamics, newton_euler) in their compiled loops, us."""
    return (
        _compiled_us(_loop_inverse, robot, robot.data, q, nu, a, count),
        _compiled_us(_loop_newton_euler, robot, articulated.workspace(robot.model), q, nu, a,
                     count),
    )  # fmt: skip


def _fn_signature():
    """`forward_articulated`'s signature and its vector, model-arrays and workspace types."""
    sig = FORWARD_ARTICULATED.dispatcher.nopython_signatures[0]
    return sig, sig.args[0], sig.args[3], sig.args[4]


def _loop_signature():
    from numba import types

    sig, vec, A, W = _fn_signature()
    return types.boolean(types.FunctionType(sig), vec, vec, vec, A, W, vec, types.int64)


def _rk4_loop_signature():
    from numba import types

    sig, vec, A, W = _fn_signature()
    return types.boolean(
        types.FunctionType(sig), vec, vec, A, W, vec, types.int64, types.float64[:, ::1], vec
    )


# The loops below call `forward_articulated` through a pointer (``FORWARD_ARTICULATED``), so
# that their libraries do not compile it again (docs/performance.md, "Why a caller costs what
# its callees cost"); an indirect call costs nanoseconds beside the microseconds of a call.


def _loop_articulated(fn, q, nu, u, A, W, out, count):
    ok = True
    for _ in range(count):
        ok = fn(q, nu, u, A, W, out) and ok
    return ok


_loop_articulated = Entry(_loop_articulated, _loop_signature)


@njit(cache=True)
def _derivative_articulated(fn, x, u, A, W, xdot):
    """`dynamics.state_derivative` with `forward_articulated` (`fn`)."""
    nv = A.G.shape[0]
    nq = x.shape[0] - nv
    q, nu = x[:nq], x[nq:]
    configuration_rate(q, nu, xdot)
    return fn(q, nu, u, A, W, xdot[nq:])


@njit(cache=True)
def _rk4_articulated(fn, x, u, dt, A, W, k, xs):
    """`dynamics.rk4_step` with `forward_articulated` (`fn`; k (4, nx), xs (nx,) its stages)."""
    if not _derivative_articulated(fn, x, u, A, W, k[0]):
        return False
    xs[:] = x + 0.5 * dt * k[0]
    if not _derivative_articulated(fn, xs, u, A, W, k[1]):
        return False
    xs[:] = x + 0.5 * dt * k[1]
    if not _derivative_articulated(fn, xs, u, A, W, k[2]):
        return False
    xs[:] = x + dt * k[2]
    if not _derivative_articulated(fn, xs, u, A, W, k[3]):
        return False
    x += dt / 6.0 * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])
    norm = np.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
    x[3:7] /= norm
    return True


@njit(cache=True)
def _loop_rk4_forward(x0, u, A, W, x, count):
    ok = True
    for _ in range(count):
        x[:] = x0
        ok = rk4_step(x, u, 1e-3, A, W) and ok
    return ok


def _loop_rk4_articulated(fn, x0, u, A, W, x, count, k, xs):
    ok = True
    for _ in range(count):
        x[:] = x0
        ok = _rk4_articulated(fn, x, u, 1e-3, A, W, k, xs) and ok
    return ok


_loop_rk4_articulated = Entry(_loop_rk4_articulated, _rk4_loop_signature)


def _rk4_pair_us(robot, q, nu, u, count, repeats=5):
    """One RK4 step with (forward, forward_articulated) in compiled loops, us (median)."""
    A = robot.model.arrays
    x0 = np.concatenate([q, nu])
    x = x0.copy()
    Wa = articulated.workspace(robot.model)
    fn = FORWARD_ARTICULATED.dispatcher
    k, xs = np.empty((4, x0.size)), np.empty(x0.size)
    calls = (
        lambda n: _loop_rk4_forward(x0, u, A, robot.data, x, n),
        lambda n: _loop_rk4_articulated(fn, x0, u, A, Wa, x, n, k, xs),
    )
    out = []
    for call in calls:
        call(10)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            call(count)
            times.append((time.perf_counter() - t0) / count)
        out.append(1e6 * float(np.median(times)))
    return tuple(out)


def bench_spatial(quick=False):
    """{example: figures} (module docstring)."""
    import pinocchio as pin

    from spacerobot.model.robot import Robot
    from spacerobot.model.spatial.pinocchio import rigid_model, to_pinocchio
    from spacerobot.studies.spatial import EXAMPLES, run_example

    rng = np.random.default_rng(0)
    out = {}
    for name, ex in EXAMPLES.items():
        robot = Robot(description=ex.robot)
        q, nu = ex.initial_state(robot)
        nu = nu + rng.normal(size=robot.nv) * 0.05
        u = np.zeros(robot.nu)
        count = 200 if quick else 3000
        row = {"key": robot.description.key, "nq": robot.nq, "nv": robot.nv}
        row["forward_us"], row["articulated_us"] = _compiled_pair_us(robot, q, nu, u, count)
        row["rk4_forward_us"], row["rk4_articulated_us"] = _rk4_pair_us(
            robot, q, nu, u, max(count // 4, 50)
        )
        a = rng.normal(size=robot.nv)
        row["inverse_us"], row["newton_euler_us"] = _inverse_pair_us(robot, q, nu, a, count)
        row["forward_python_us"] = 1e6 * _median_time(
            lambda r=robot, q=q, nu=nu, u=u: r.forward_dynamics(q, nu, u),
            target=0.02 if quick else 0.2,
        )
        rigid = Robot(description=robot.description.rigid_limit())
        qr, nur = q[: rigid.nq].copy(), nu[: rigid.nv].copy()
        ur = np.zeros(rigid.nu)
        row["rigid_nv"] = rigid.nv
        row["rigid_forward_us"], row["rigid_articulated_us"] = _compiled_pair_us(
            rigid, qr, nur, ur, count
        )
        model = rigid_model(rigid.description)
        data = model.createData()
        qp, vp, _ = to_pinocchio(qr, nur)
        tau = np.zeros(model.nv)
        row["pinocchio_aba_us"] = 1e6 * _median_time(
            lambda m=model, d=data, a=qp, b=vp, t=tau: pin.aba(m, d, a, b, t),
            target=0.02 if quick else 0.2,
        )
        ar = a[: rigid.nv].copy()
        row["rigid_newton_euler_us"] = _inverse_pair_us(rigid, qr, nur, ar, count)[1]
        # an acceleration in Pinocchio's coordinates, as random as ours: its value does not
        # change the cost
        ap = rng.normal(size=model.nv)
        row["pinocchio_rnea_us"] = 1e6 * _median_time(
            lambda m=model, d=data, x=qp, v=vp, w=ap: pin.rnea(m, d, x, v, w),
            target=0.02 if quick else 0.2,
        )
        seconds = 0.2 if quick else 5.0
        robot_run, result = run_example(name, duration=0.01, robot=robot)  # compile, load
        robot_run, result = run_example(name, duration=seconds, robot=robot)
        row["simulated_s"] = float(result.t[-1])
        row["per_simulated_second_s"] = result.wall_time / max(float(result.t[-1]), 1e-12)
        row["status"] = result.status.name
        out[name] = row
    return out


def table(rows):
    lines = [
        "Spatial robots           nq  nv  forward [us]  articulated [us]  from Python [us]  "
        "rigid limit: nv  forward [us]  articulated [us]  Pinocchio aba [us]  "
        "wall per simulated s [s]  RK4 step: forward [us]  articulated [us]  "
        "inverse [us]  Newton-Euler [us]  rigid limit: Newton-Euler [us]  Pinocchio rnea [us]"
    ]
    for name, r in rows.items():
        lines.append(
            f"  {name:<22} {r['nq']:>3} {r['nv']:>3}  {r['forward_us']:>12.1f}  "
            f"{r['articulated_us']:>16.1f}  {r['forward_python_us']:>16.1f}  "
            f"{r['rigid_nv']:>15}  {r['rigid_forward_us']:>12.1f}  "
            f"{r['rigid_articulated_us']:>16.1f}  {r['pinocchio_aba_us']:>18.2f}  "
            f"{r['per_simulated_second_s']:>24.3f}  {r['rk4_forward_us']:>23.1f}  "
            f"{r['rk4_articulated_us']:>16.1f}  {r['inverse_us']:>12.1f}  "
            f"{r['newton_euler_us']:>17.1f}  {r['rigid_newton_euler_us']:>30.1f}  "
            f"{r['pinocchio_rnea_us']:>18.2f}"
        )
    return "\n".join(lines)


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.spatial", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--quick", action="store_true", help="fewer calls and a shorter run")
    args = ap.parse_args(argv)
    print(table(bench_spatial(args.quick)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
