"""The claims of Sec. 4.3 re-measured at the dissertation's values (N = 5, EI = 1e4, T = 1 ms,
delta = 20, every xi = 0.01): what reproduces and what does not (README, results).

Each test asserts what this implementation observes; where the dissertation claims
otherwise, the docstring says so. The runs are the variants of
``spacerobot.studies.reproduction.VARIANTS`` (what ``python -m spacerobot.sim case1`` and
``case2`` run), simulated once per session (conftest.sec43) in 0.1-3 s each.
"""

import numpy as np
import pytest

from spacerobot import Robot
from spacerobot.simulation import FINISHED
from spacerobot.simulation.metrics import Docking, bursting, true_outcome
from spacerobot.studies import reproduction

VARIANTS = {v.label: v for v in reproduction.VARIANTS}


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize("variant", ["full-modification", "full-no-tip-acceleration"])
def test_full_modification_docks(sec43, case, variant):
    """The project's defaults: the full modification (Eqs. 4.53, 4.54a-c) docks both cases,
    with and without the measured tip accelerations: true final |e_pos| < 1e-2 m, |e_th| <
    1e-2 rad (measured: 4e-5 / 2.4e-4 m with them, 1.7e-4 / 3.6e-4 m without)."""
    r = sec43(case, variant)
    assert r.status == FINISHED, r.message
    e = true_outcome(r)[0]
    assert max(abs(e[0]), abs(e[1])) < 1e-3 and abs(e[2]) < 1e-4, e
    assert Docking().docked(r)
    assert reproduction.judge(VARIANTS[variant], r).agrees


@pytest.mark.parametrize("case", [1, 2])
def test_errors_do_not_enter_the_eps_neighbourhood(sec43, case):
    """Sec. 4.3 claims e and ed reach an eps-neighbourhood (eps = 1e-6) after t_s = 2.5 s.
    The errors are small after t_s, but V_i stays above eps: the sgn(z_i) delta_i term of
    Eq. (4.30), held over T, makes z_i chatter with amplitude about delta T / 2, so V_i sits
    near (delta T)^2 / 8 = 5e-5."""
    r = sec43(case, "full-modification")
    after = r.t >= 2.5
    assert np.abs(r.e[after]).max() < 1e-2
    floor = (20.0 * 1e-3) ** 2 / 8
    V_after = r.V[after].max(axis=0)
    assert (V_after > 1e-6).all()  # not inside the eps-neighbourhood
    assert floor / 3 < V_after[2] < 3 * floor  # the orientation sits on the floor
    assert np.abs(r.u12[after]).max() < 0.05  # tip vibration after t_s [m]


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize(
    "variant, stop", [("mass-only", (0.007, 0.0095)), ("mass-only-no-tip-acceleration", (0.5, 2.0))]
)
def test_mass_only_design_fails(sec43, case, variant, stop):
    """Sec. 4.2.3 says the mass-only design (Eq. 4.55) "still is able to produce good system
    performance". At N = 5 it does not: with the measured tip accelerations both cases
    diverge at 9 ms (the tip-acceleration loop gain is 1.64, test_diagnosis); without them
    the vibration loop's real eigenvalue above one (test_diagnosis) ends case 1 at 0.545 s,
    when the state diverges (scipy's scaled fallback solves the DARE of 0.544 s), and case 2
    at 1.968 s, when the Riccati solve fails on the runaway state."""
    r = sec43(case, variant)
    assert r.status != FINISHED
    assert stop[0] <= r.t[-1] <= stop[1], r.message
    assert not reproduction.judge(VARIANTS[variant], r).agrees


def test_naive_vibration_control_is_unstable(sec43):
    """Sec. 4.2.2 reports the naive version unstable: here it diverges in the first sample
    (its measured rigid accelerations close a loop of gain about 2700, test_diagnosis)."""
    r = sec43(1, "naive-vibration")
    assert r.status != FINISHED
    assert r.t[-1] <= 0.002
    assert reproduction.judge(VARIANTS["naive-vibration"], r).agrees


def test_original_law_bursts_in_discrete_time_only(sec43):
    """Sec. 4.1.1 and Fig. 4.1: the original law (Eqs. 4.4, 4.9, 4.10) bursts in discrete
    time. At N = 5 with the full modification both time bases dock; in discrete time about
    14 % of the 20-ms windows oscillate at the sampling rate, in 4 separate bursts, against
    0.4 % in continuous time (metrics.bursting). The decoupled law chatters instead (its
    held sgn(z) delta term switches in more than 90 % of the windows): no bursts, as the
    dissertation says, but no smooth force either."""
    disc = sec43(1, "original-discrete")
    cont = sec43(1, "original-continuous")
    mod = sec43(1, "full-modification")
    for r in (disc, cont, mod):
        assert r.status == FINISHED, r.message
        assert Docking().docked(r)
    b_disc, b_cont, b_mod = (bursting(r.F_rigid[:, :6]) for r in (disc, cont, mod))
    assert b_disc.verdict == "bursts" and b_disc.events >= 2
    assert b_cont.verdict == "smooth"
    assert b_disc.share > 10 * b_cont.share
    assert b_mod.verdict == "chatters"
    assert reproduction.judge(VARIANTS["original-discrete"], disc).agrees
    assert reproduction.judge(VARIANTS["original-continuous"], cont).agrees


def test_bursting_measure_separates_bursts_chatter_and_smooth():
    """Synthetic histories: a smooth ramp, a ramp with two short sampling-rate bursts, and a
    ramp with a sampling-rate oscillation throughout."""
    t = np.arange(5001) * 1e-3
    smooth = 1e4 * np.sin(0.5 * t)[:, None]
    burst = smooth.copy()
    alt = (-1.0) ** np.arange(t.size)
    for a, b in ((1.0, 1.2), (3.0, 3.1)):
        m = (t >= a) & (t < b)
        burst[m, 0] += 5e3 * alt[m]
    chatter = smooth + 3e3 * alt[:, None]
    assert bursting(smooth).verdict == "smooth"
    b = bursting(burst)
    assert b.verdict == "bursts" and b.events == 2 and 0.05 < b.share < 0.07
    assert bursting(chatter).verdict == "chatters"


@pytest.mark.parametrize("case", [1, 2])
def test_measured_tip_accelerations_cost_force_at_the_start(sec43, case):
    """The role of the measured tip accelerations (Sec. 4.1.2): both configurations dock, but
    with them the peak force is 1.2e6 N against 6.7e4 N without, at the first samples, where
    the initial strain energy (every xi = 0.01) drives tip accelerations near 1500 m/s^2.
    After 0.1 s the peaks are about 1.4e5 N and 2.2e4 N."""
    from spacerobot.simulation.results import peak_forces

    with_tip = peak_forces(sec43(case, "full-modification"))["force"]
    without = peak_forces(sec43(case, "full-no-tip-acceleration"))["force"]
    assert 1.0e6 < with_tip["max"] < 1.4e6 and with_tip["t"] <= 0.005
    assert 5e4 < without["max"] < 8e4 and without["t"] <= 0.005
    assert 1e5 < with_tip["max_after_start"] < 2e5
    assert 1.5e4 < without["max_after_start"] < 3e4


@pytest.mark.parametrize(
    "n_modes, energy, tip_acc",
    [(5, (15.0, 20.0), (1000.0, 2000.0)), (3, (1.5, 2.2), (0.0, 1000.0))],
)
def test_initial_strain_energy_and_tip_accelerations(n_modes, energy, tip_acc):
    """Every xi = 0.01 stores about 17 J of strain energy at N = 5 against 1.8 J at N = 3
    (the higher shape functions are stiffer), and at N = 5 it gives tip accelerations near
    1500 m/s^2 with no input: the forces of the first samples come from this start."""
    robot = Robot(n_modes=n_modes)
    q = np.zeros(robot.n)
    q[:6] = [0.0, -15.0, 0.0, 0.5 * np.pi, 0.4775 * np.pi, 0.25 * np.pi]
    q[6:] = 0.01
    V = robot.strain_energy(q)
    assert energy[0] < V < energy[1], V
    qdd = robot.forward_dynamics(q, np.zeros(robot.n), np.zeros(robot.n))
    u_dd = np.abs(robot.tip_deflections(qdd))
    assert tip_acc[0] < u_dd.max() < tip_acc[1], u_dd


def test_gentle_start_carries_the_tip_deflections_in_the_first_mode():
    """unknown-case2-gentle (not the dissertation's): the same tip deflections as every
    xi = 0.01, in the first mode alone, store 0.012 J instead of 16.9 J, and the run docks."""
    from spacerobot.simulation import simulate
    from spacerobot.simulation.scenario import load_scenario

    robot = Robot(n_modes=5)
    sc = load_scenario("unknown-case2-gentle")
    q = np.zeros(robot.n)
    q[:6], q[6:] = sc.initial.q_r, sc.initial.xi
    uniform = q.copy()
    uniform[6:] = 0.01
    np.testing.assert_allclose(robot.tip_deflections(q), robot.tip_deflections(uniform), rtol=1e-12)
    assert 0.01 < robot.strain_energy(q) < 0.015 < 15.0 < robot.strain_energy(uniform)
    r = simulate(sc)
    assert Docking().docked(r), r.message


def test_exit_status_rule():
    """0 when every default agrees and every run reached an outcome, whatever the others."""
    J = reproduction.Judgement
    ok = [J("a", "docks", "", "docks", True, True), J("b", "docks", "", "fails", False, False)]
    assert reproduction.exit_status(ok) == 0
    assert reproduction.exit_status(ok + [J("c", "docks", "", "fails", False, True)]) == 1
    assert (
        reproduction.exit_status(
            ok + [J("d", "bursts", "", "could not run", False, False, ran=False)]
        )
        == 1
    )


@pytest.mark.slow
def test_case2_command_shows_expected_against_observed(tmp_path, capsys):
    """``python -m spacerobot.sim case2``: exit status 0 (the defaults dock and every variant
    ran), a row per run with the expectation, the observation and whether they agree."""
    from spacerobot.cli.sim import main

    assert main(["case2", "--no-plots", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    table = out[out.index("\nrun ") :]
    rows = {line.split()[0]: line for line in table.strip().splitlines()[1:] if line.strip()}
    assert {"known-target", *VARIANTS} <= rows.keys()
    assert "NO" in rows["mass-only"] and "fails" in rows["mass-only"]
    for label in (
        "known-target",
        "full-modification",
        "full-no-tip-acceleration",
        "naive-vibration",
        "original-discrete",
        "original-continuous",
    ):
        assert " NO " not in rows[label] and "did not run" not in rows[label], rows[label]
        assert " yes " in rows[label], rows[label]
    assert "defaults met their expectations" in out
    for label in VARIANTS:
        assert (tmp_path / label / "summary.json").exists()
