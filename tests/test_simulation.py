"""The closed-loop simulator: plant, zero-order hold, statuses, outputs and CLI."""

import dataclasses
import json
import warnings

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.cache import njit
from spacerobot.cli.sim import main
from spacerobot.control.law import LAW_SIGNATURE, Law
from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.simulation import DIVERGED, FINISHED, INTERRUPTED, Simulator, simulate
from spacerobot.simulation.metrics import rigid_forces
from spacerobot.simulation.results import summarize, write_results
from spacerobot.simulation.scenario import Scenario, load_scenario
from spacerobot.studies import reproduction

warnings.filterwarnings("ignore", message="First-class function type feature is experimental")


def _short(name="unknown-case2", duration=0.05, **overrides):
    sc = load_scenario(name).override("robot.n_modes", 3).override("simulation.duration", duration)
    sc = sc.override("tracking.tip_acceleration", "none")
    for k, v in overrides.items():
        sc = sc.override(k.replace("__", "."), v)
    return sc


@pytest.fixture(scope="module")
def short_run():
    return simulate(_short())


def test_short_run_reaches_the_end(short_run):
    r = short_run
    assert r.status == FINISHED and r.success, r.message
    K = 50
    assert r.t.shape == (K + 1,) and np.allclose(np.diff(r.t), 1e-3)
    for key in ("q", "qd", "F", "F_rigid", "F_disturbance", "F_lqr"):
        assert getattr(r, key).shape == (K + 1, 12)
        assert np.isfinite(getattr(r, key)).all()
    np.testing.assert_allclose(
        r.F, r.F_rigid + r.F_disturbance + r.F_lqr, rtol=1e-9, atol=1e-9 * np.abs(r.F).max()
    )


def test_plant_is_the_full_model_under_a_zero_order_hold(short_run):
    """From each logged state, RK4 of the facade's forward dynamics with the logged F held
    over the period reproduces the next logged state (same substeps)."""
    r = short_run
    robot = Robot(n_modes=3)
    n, steps = 12, r.scenario.simulation.substeps
    dt = 1e-3 / steps

    def f(x, F):
        return np.r_[x[n:], robot.forward_dynamics(x[:n], x[n:], F)]

    for k in (0, 10, 40):
        x = np.r_[r.q[k], r.qd[k]]
        for _ in range(steps):
            k1 = f(x, r.F[k])
            k2 = f(x + dt / 2 * k1, r.F[k])
            k3 = f(x + dt / 2 * k2, r.F[k])
            k4 = f(x + dt * k3, r.F[k])
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        scale = np.abs(x).max()
        np.testing.assert_allclose(x, np.r_[r.q[k + 1], r.qd[k + 1]], rtol=0, atol=1e-9 * scale)


def test_output_is_eq_4_12_of_the_logged_state(short_run):
    r = short_run
    robot = Robot(n_modes=3)
    for k in (0, 25, 50):
        np.testing.assert_allclose(r.y_e[k], robot.output(r.q[k]), atol=1e-12)
        np.testing.assert_allclose(r.e[k], r.y_t[k] - r.y_e[k], atol=1e-12)
        np.testing.assert_allclose([r.u12[k], r.u23[k]], robot.tip_deflections(r.q[k]), atol=1e-14)


def test_rigid_forces_are_the_tracking_law(short_run):
    """The logged rigid real forces are the decoupled law of Eqs. (4.17), (4.22)-(4.34),
    recomputed here in numpy from the logged state and the model's matrices at a few samples.

    With e = y_t - y_e and ed = yd_t - J qd of Eq. (4.12) at the logged state, z = ed + beta e
    and alpha_i = ln(V_i0 / eps) / t_s from the first sample (Eqs. 4.3, 4.22): u_r takes the
    bang-bang values of Eq. (4.59) in the prescribed coordinates and solves J_r u_r = s (Eqs.
    4.30-4.32) in the others, s_i = ydd_t,i - [Jdot qd]_i + beta ed_i + 1/2 alpha_i z_i +
    sgn(z_i) delta_i (no [J_u qdd_u] term: this run's tip_acceleration is "none"); then
    Q_r = M_r u_r + C_r qd_r (Eq. 4.17), M_r and C_r qd_r the rigid rows of M and of the
    velocity term at zero elastic motion (Eqs. 2.26, C.1, C.2), and F_rigid = G^-1 [Q_r; 0].
    The LQR part reaches no rigid row.
    """
    r = short_run
    sc, tr = r.scenario, r.scenario.tracking
    assert (tr.law, tr.redundancy, tr.tip_acceleration) == ("modified", "bang-bang", "none")
    robot = Robot(n_modes=3)
    n, nr = robot.n, robot.n_rigid
    rigid = robot.description.rigid_names()
    pre = [rigid.index(c) for c in tr.prescribed]
    free = [k for k in range(nr) if k not in pre]
    G = robot.input_matrix()
    t_f, D = tr.bang_bang_time, np.array(tr.bang_bang_change)

    def errors(k):
        y_t, yd_t, ydd_t = (np.asarray(v) for v in sc.target.evaluate(r.t[k]))
        e = y_t - robot.output(r.q[k])
        ed = yd_t - robot.output_jacobian(r.q[k]) @ r.qd[k]
        return e, ed, ed + tr.beta * e, ydd_t

    z0 = errors(0)[2]
    alpha = np.log(0.5 * z0**2 / tr.eps) / tr.t_s
    for k in (0, 1, 17, 30, 50):
        t, q, qd = r.t[k], r.q[k], r.qd[k]
        e, ed, z, ydd_t = errors(k)
        np.testing.assert_allclose(r.e[k], e, atol=1e-12)
        h = 1e-6  # Jdot qd: the second derivative of y_e along qd, by central differences
        Jdot_qd = (
            (robot.output_jacobian(q + h * qd) - robot.output_jacobian(q - h * qd)) @ qd / (2 * h)
        )
        s = ydd_t - Jdot_qd + tr.beta * ed + 0.5 * alpha * z + np.sign(z) * np.array(tr.delta)
        bang = 4.0 * D / t_f**2
        u_pre = np.zeros(len(pre)) if t <= 0 else (bang if t < t_f / 2 else -bang)
        J_r = robot.output_jacobian(q)[:, :nr]
        u_r = np.zeros(nr)
        u_r[pre] = u_pre
        u_r[free] = np.linalg.solve(J_r[:, free], s - J_r[:, pre] @ u_pre)
        q0, qd0 = np.r_[q[:nr], np.zeros(n - nr)], np.r_[qd[:nr], np.zeros(n - nr)]
        Q_r = robot.mass_matrix(q0)[:nr, :nr] @ u_r + robot.velocity_term(q0, qd0)[:nr]
        F_rigid = np.linalg.solve(G, np.r_[Q_r, np.zeros(n - nr)])
        np.testing.assert_allclose(
            r.F_rigid[k], F_rigid, rtol=0, atol=1e-7 * np.abs(F_rigid).max(), err_msg=f"k={k}"
        )
    Q_lqr = r.F_lqr @ G.T
    assert np.abs(Q_lqr[:, :nr]).max() < 1e-8 * max(np.abs(Q_lqr).max(), 1e-300)


def test_rigid_channels_are_read_from_the_description():
    """n_rigid comes from the run's robot description, for any chain. one-flexible-arm (F5-R)
    has five rigid coordinates [x0, y0, th0, th1, th2], forces Fx, Fy, M0, M1, M2, then its
    actuators tau1_1..tau1_5. summary.json and the reproduction's judgement measure the
    bursting of those five channels and no other: with smooth rigid forces and an actuator
    channel oscillating at the sampling rate (column 5, which a count of six rigid channels
    takes), both call the force smooth."""
    sc = load_scenario("dock-one-flexible-arm").override("simulation.duration", 0.1)
    r = simulate(sc)
    assert r.success, r.message
    F_rigid, names = rigid_forces(r)
    assert names == ("Fx", "Fy", "M0", "M1", "M2") and F_rigid.shape == (101, 5)
    s = summarize(r)
    assert s["n_rigid"] == 5 and len(s["max_torque_Nm"]) == 3
    F = np.zeros_like(r.F_rigid)
    F[:, :5] = np.linspace(1.0, 2.0, len(r.t))[:, None]
    F[:, 5] = (-1.0) ** np.arange(len(r.t))
    smooth_rigid = dataclasses.replace(r, F_rigid=F)
    assert summarize(smooth_rigid)["bursting"]["verdict"] == "smooth"
    assert reproduction._observed(smooth_rigid)[2].verdict == "smooth"
    F[:, 4] = 10.0 * F[:, 5]  # the same oscillation in M2 is seen
    b = reproduction._observed(dataclasses.replace(r, F_rigid=F))[2]
    assert (b.verdict, b.peak_channel) == ("chatters", "M2")


def test_continuous_mode_differs_but_stays_close(short_run):
    c = simulate(short_run.scenario.override("simulation.continuous", True))
    assert c.success, c.message
    assert not np.allclose(c.F, short_run.F)
    assert np.abs(c.e - short_run.e).max() < 0.05 * np.abs(short_run.e).max()


def test_divergence_stops_at_that_sample_with_time_and_state():
    """The mass-only design of Eq. (4.55) diverges at N = 5 within 20 ms (README, results)."""
    sc = load_scenario("unknown-case1").override("simulation.duration", 0.05)
    sc = sc.override("vibration.modification", "mass")
    r = simulate(sc)
    assert r.status == DIVERGED and not r.success
    assert "diverged at t = " in r.message and "bound" in r.message
    t_stop = float(r.message.split("t = ")[1].split()[0])
    assert t_stop < 0.02
    assert len(r.t) == int(round(t_stop / 1e-3))  # every row before the failure is kept
    assert np.isfinite(r.q).all() and np.isfinite(r.F).all()
    assert np.abs(r.final_state).max() > sc.simulation.divergence_bound


def test_interrupt_keeps_what_was_computed():
    calls = []

    def progress(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    r = simulate(_short(duration=1.0), chunk=100, progress=progress)
    assert r.status == INTERRUPTED
    assert len(r.t) == 200 and np.isfinite(r.q).all()


def test_write_results_is_atomic_and_complete(tmp_path, short_run):
    summary = write_results(short_run, tmp_path)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["results.npz", "scenario.toml", "summary.json"]
    d = np.load(tmp_path / "results.npz")
    for key in (
        "t",
        "q",
        "qd",
        "F",
        "F_rigid",
        "F_disturbance",
        "F_lqr",
        "e",
        "ed",
        "y_t",
        "y_e",
        "V",
        "u12",
        "u23",
        "status",
    ):
        assert key in d.files
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == 0 and s["message"] == short_run.message
    assert s == json.loads(json.dumps(summary, default=list))
    again = load_scenario(tmp_path / "scenario.toml")
    assert again == short_run.scenario


def test_simulator_rejects_singular_actuators():
    sc = load_scenario("unknown-case1").override("robot.n_modes", 2)
    with pytest.raises(ValueError, match="singular"):
        Simulator(sc)


@pytest.mark.parametrize(
    "key, value, words",
    [
        ("simulation.period", -0.001, ["period", "-0.001", "positive"]),
        ("simulation.duration", 0.0, ["duration", "positive"]),
        ("simulation.substeps", 0, ["substeps", ">= 1"]),
        ("simulation.substeps", 1.5, ["substeps", "integer"]),
        ("tracking.law", "fast", ["tracking.law", "'fast'", "original"]),
        ("tracking.beta", "big", ["beta", "number"]),
        ("target.offset", [1.0, 2.0], ["offset", "3 numbers"]),
        ("target.amplitude", [1.0, float("nan"), 0.0], ["amplitude[1]", "finite"]),
        ("tracking.prescribed", ["th0", "th1", "th3"], ["th3"]),
        ("robot.m1", -1.0, ["m1", "-1.0"]),
        ("vibration.law", "strong", ["vibration.law"]),
    ],
)
def test_bad_values_name_the_key(key, value, words):
    with pytest.raises(ScenarioError) as info:
        load_scenario("unknown-case1").override(key, value)
    for w in words:
        assert w in str(info.value), str(info.value)


def test_unknown_key_in_a_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[tracking]\nbeta = 20.0\nbetta = 3\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    msg = str(info.value)
    assert str(f) in msg and "'betta'" in msg and "beta" in msg and "expected keys" in msg


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ScenarioError, match="unknown-case1"):
        load_scenario("unknown-case9")


def test_scenario_toml_round_trip():
    sc = load_scenario("unknown-case2")
    import tomllib

    assert Scenario.from_dict(tomllib.loads(sc.to_toml())) == sc


def test_cli_list(capsys):
    assert main(["--list"]) == 0
    out = capsys.readouterr().out
    assert "unknown-case1" in out and "unknown-case2" in out and "case1" in out


def test_cli_bad_input_exits_2(capsys):
    assert main(["unknown-case9"]) == 2
    assert "known scenarios are" in capsys.readouterr().err
    assert main(["unknown-case1", "--set", "tracking.betta=1"]) == 2
    assert "betta" in capsys.readouterr().err
    assert main(["unknown-case1", "--substeps", "0"]) == 2


def test_cli_run_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "unknown-case2",
            "--modes",
            "3",
            "--duration",
            "0.02",
            "--no-plots",
            "--set",
            "tracking.tip_acceleration=none",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    assert {p.name for p in out.iterdir()} == {"results.npz", "summary.json", "scenario.toml"}
    assert "run" in capsys.readouterr().out


def test_cli_divergence_exits_1_and_keeps_results(tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "unknown-case1",
                "--duration",
                "0.03",
                "--set",
                "vibration.modification=mass",
                "--no-plots",
                "--out",
                str(out),
            ]
        )
        == 1
    )
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == DIVERGED and "diverged" in s["message"]


def test_user_law_compiled_and_python_agree():
    """A law of one's own (spacerobot.control.controller): compiled inside the loop or called from
    Python, the same function gives the same run; the example holds the configuration."""
    from spacerobot.control.controller import (
        measurement_layout,
        station_keeping,
        station_keeping_gains,
    )

    sc = _short("unknown-case1", duration=0.2)
    params = station_keeping_gains(sc)
    a = simulate(sc, law=Law(station_keeping, params, writes="Q"))
    b = simulate(sc, law=Law(station_keeping.py_func, params, writes="Q"))
    assert a.success and b.success, (a.message, b.message)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.abs(a.q[:, :6] - a.q[0, :6]).max() < 1e-2
    # the law saw the layout it was promised: Q_r of the first sample
    lay = measurement_layout(3)
    assert lay["qd_e"].stop == 18 + 12 and lay["ydd_t"].stop == 27 + 12
    Q = a.F[0] @ Robot(n_modes=3).input_matrix().T
    np.testing.assert_allclose(
        Q[:6], -params[0] * (a.q[0, :6] - params[3:]) - params[1] * a.qd[0, :6], atol=1e-6
    )


def test_python_law_rejected_in_continuous_time():
    sc = _short(simulation__continuous=True)
    with pytest.raises(ValueError, match="discrete time only"):
        simulate(sc, law=Law(lambda t, meas, params, Q: None))


@njit(LAW_SIGNATURE.signature, cache=True)
def _constant(t, meas, params, out):
    for i in range(out.shape[0]):
        out[i] = params[i]


def test_a_law_writing_the_inputs_is_the_law_writing_their_generalized_forces():
    """Law(writes="u"): the loop applies Q = G u (Eq. 2.80) and logs F = u; the same run as
    a law writing that Q, compiled or from Python; a bare function still writes Q, and warns."""
    sc = _short("unknown-case1", duration=0.05)
    robot = Robot(n_modes=3)
    F0 = np.linspace(-3.0, 3.0, robot.nu)  # thrusts, torques and piezo moments
    Q0 = robot.model.G @ F0
    by_u = simulate(sc, law=Law(_constant, F0))
    by_Q = simulate(sc, law=Law(_constant, Q0, writes="Q"))
    from_python = simulate(sc, law=Law(_constant.py_func, F0))
    assert by_u.success and by_Q.success and from_python.success
    np.testing.assert_allclose(by_u.F, np.broadcast_to(F0, by_u.F.shape), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(by_u.q, by_Q.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(by_u.q, from_python.q, rtol=0, atol=1e-12)  # G u summed apart
    with pytest.warns(FutureWarning, match="writes='Q'"):
        bare = simulate(sc, law=_constant, law_params=Q0)
    np.testing.assert_array_equal(bare.q, by_Q.q)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Law(3.0), "law = 3.0: expected a function"),
        (lambda: Law(_constant, writes="F"), "writes = 'F'"),
        (lambda: Law(_constant, [1.0, np.nan]), "expected finite numbers"),
        (lambda: Law(_constant, ["a"]), "expected a vector of numbers"),
        (lambda: simulate(_short(), law=Law(_constant), law_params=[1.0]), "beside a Law"),
        (lambda: simulate(_short(), law_params=[1.0]), "without a law"),
        (lambda: simulate(_short(), law="station_keeping"), "expected a Law or a function"),
    ],
)
def test_a_malformed_law_is_refused_in_one_line(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_warm_started_riccati_gain_matches_a_converged_solution():
    """Every sample's gain (Newton-Hewer steps from the previous sample's X until X changes
    by less than 1e-6) agrees with a fully converged solution (SDA + two Newton steps) to
    1e-6 relative. N = 5, 0.3 s of unknown-case2 (without measured tip accelerations)."""
    sc = load_scenario("unknown-case2").override("tracking.tip_acceleration", "none")
    r = simulate(sc.override("simulation.duration", 0.3), check_gain=True)
    assert r.success, r.message
    assert r.gain_error.max() < 1e-6, r.gain_error.max()
    assert (r.gain_error[1:] > 0).all()  # the check ran at every sample


def test_chattering_samples_warm_start_from_the_solution_before():
    """Once the sliding-mode law chatters (about t = 1 s at N = 5), u_r and with it K_e, K_re
    alternate between two branches from sample to sample: the last sample's gain is then often
    not stabilising, and the loop starts Newton from the solution before when its Ad is nearer.
    Measured over these 1.15 s: 80 samples solved from scratch (SDA), 12 of the 150 after
    t = 1 s; with the last sample's X as the only warm start, 319 and 59. The gain stays
    within 1e-6 of a converged solution."""
    sc = load_scenario("unknown-case2").override("simulation.duration", 1.15)
    r = simulate(sc, check_gain=True)
    assert r.success, r.message
    chatter = np.sign(r.F_rigid[1000:, 0])
    assert np.mean(chatter[1:] != chatter[:-1]) > 0.5  # the law does chatter there
    cold = r.riccati_cold_start
    assert cold[0] == 1
    assert cold.sum() < 120 and cold[1000:].sum() < 25, (cold.sum(), cold[1000:].sum())
    assert r.gain_error.max() < 1e-6, r.gain_error.max()


LOOP_ALLOCATIONS = """
import warnings
warnings.filterwarnings("ignore")
from numba.core.runtime import rtsys
from spacerobot.simulation import Simulator
from spacerobot.simulation.scenario import load_scenario

CASES = [("unknown-case2", {}, False),
         ("unknown-case1", {"simulation.continuous": True, "noise.q_r": 1e-5}, True),
         ("unknown-case1", {"tracking.law": "original"}, False)]
for name, changes, check_gain in CASES:
    sc = load_scenario(name).override("robot.n_modes", 3).override("simulation.duration", 0.2)
    for key, value in changes.items():
        sc = sc.override(key, value)
    sim = Simulator(sc, check_gain=check_gain)
    sim.advance(2)
    counts = []
    for m in (1, 50):
        before = rtsys.get_allocation_stats().alloc
        sim.advance(m)
        counts.append(rtsys.get_allocation_stats().alloc - before)
    print(counts[0], counts[1], int(sim.status))
"""


def test_the_whole_loop_allocates_nothing(tmp_path):
    """Numba's allocation counter (NUMBA_NRT_STATS) over 1 and over 50 samples of the loop is
    the same, in discrete time, in continuous time with sensor noise and the gain checked, and
    with the original law: only the call from Python (unboxing the workspace) allocates; the
    samples (plant, tracking law, vibration control, hold, Riccati solve, gain, logs) add
    nothing. One subprocess, because the counter must be on before Numba starts."""
    import os
    import subprocess
    import sys

    script = tmp_path / "loop_allocations.py"
    script.write_text(LOOP_ALLOCATIONS)
    env = {**os.environ, "NUMBA_NRT_STATS": "1"}
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=900
    )
    assert done.returncode == 0, done.stderr
    rows = [[int(v) for v in line.split()] for line in done.stdout.split("\n") if line.strip()]
    assert len(rows) == 3
    for once, fifty, status in rows:
        assert status == -1  # still running: every one of the 51 samples was computed
        assert fifty == once
