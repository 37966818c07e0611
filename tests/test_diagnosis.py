"""The loop diagnosis: the linearised sampled-data loop and the measured-acceleration loop gain.

The mechanism of the mass-only design's failure at N = 5 (Eq. 4.55) is checked three
ways: the loop's leading elastic eigenvalue lies above one along the near-null vector of
the arms' mass matrices E_i while the design model's loop eig(Ad - Bd Kd) stays inside
the unit circle; the full modification (Eqs. 4.54a-c) brings that eigenvalue inside at
the same states; and the eigenvalue predicts the growth the simulation shows.
"""

import json

import numpy as np
import pytest

from spacerobot.cli.sim import main
from spacerobot.simulation import Simulator, simulate
from spacerobot.simulation.scenario import load_scenario
from spacerobot.studies import diagnosis


def _scenario(case, modification, tip="none", **changes):
    sc = load_scenario(f"unknown-case{case}").override("vibration.modification", modification)
    sc = sc.override("tracking.tip_acceleration", tip)
    for k, v in changes.items():
        sc = sc.override(k.replace("__", "."), v)
    return sc


@pytest.fixture(scope="module")
def spectra():
    """Both designs of case 1 at t = 0.3 s, N = 5, without the measured tip accelerations."""
    return {mod: diagnosis.loop_spectrum(_scenario(1, mod), [0.3])[0] for mod in ("mass", "full")}


def test_mass_only_design_has_a_real_eigenvalue_above_one_along_E_null(spectra):
    s = spectra["mass"]
    assert s.success, s.message
    lam = s.elastic_eigenvalue
    assert abs(lam.imag) < 1e-9 and 1.005 < lam.real < 1.05, lam  # measured: 1.0162
    assert s.radius == pytest.approx(abs(lam))  # it leads the spectrum
    assert s.elastic_share > 0.98 and s.rigid_share < 0.2
    assert s.elastic_null_alignment > 0.9  # measured: 0.977
    assert s.design_radius < 1.0  # the design model is stable
    assert s.E_condition[0] > 1e5  # cond E_1 = 3.1e5 at N = 5
    assert s.fd_change < 1e-6


def test_full_modification_keeps_the_vibration_loop_inside(spectra):
    s = spectra["full"]
    assert s.success, s.message
    assert s.elastic_radius < 1.0  # measured: 0.99899
    assert s.radius < 1.001  # near-neutral rigid motion
    assert s.rigid_share > 0.9
    assert s.design_radius < 1.0


def test_eigenvalue_predicts_the_simulated_growth():
    """The near-null component of xi (mass-only design, case 1) grows at the rate the loop's
    eigenvalue predicts: ln(lambda) / T at t = 0.3 s, against the simulation's slope of
    ln |n_1 . xi_1| + |n_2 . xi_2| over [0.25, 0.35] s."""
    sc = _scenario(1, "mass")
    lam = diagnosis.loop_spectrum(sc, [0.3])[0].elastic_radius
    r = simulate(sc.override("simulation.duration", 0.36))
    (n1, n2), _ = diagnosis.near_null_vectors(Simulator(sc).model)
    N = 5
    c = np.abs(r.q[:, 6 : 6 + N] @ n1) + np.abs(r.q[:, 6 + N :] @ n2)
    observed = np.log(c[350] / c[250]) / 0.1
    predicted = np.log(lam) / 1e-3
    assert 0.5 * predicted < observed < 1.5 * predicted, (observed, predicted)


def test_diagnosis_leaves_the_run_as_it_found_it():
    """Diagnosing at 0.1 s on the way to 0.3 s gives the spectrum at 0.3 s of a run that was
    never diagnosed (the probe restores every buffer it perturbed)."""
    sc = _scenario(2, "full", simulation__duration=0.35)
    both = diagnosis.loop_spectrum(sc, [0.3, 0.1])
    alone = diagnosis.loop_spectrum(sc, [0.3])[0]
    assert [s.t for s in both] == [0.1, 0.3]
    assert both[1].radius == pytest.approx(alone.radius, rel=1e-12)
    np.testing.assert_allclose(both[1].eigenvalues, alone.eigenvalues, rtol=1e-9, atol=1e-12)


def test_a_time_after_the_run_stopped_is_reported():
    sc = _scenario(1, "mass", tip="measured", simulation__duration=0.05)
    s = diagnosis.loop_spectrum(sc, [0.02])[0]
    assert not s.success
    assert "stopped before t = 0.02 s" in s.message and "diverged at t = 0.0090 s" in s.message


@pytest.mark.parametrize(
    "modification, t, gain, without",
    [
        ("mass", 0.0, (1.6, 1.7), (1.6, 1.7)),
        ("full", 0.0, (0.45, 0.52), (1.6, 1.7)),
        ("full", 0.3, (0.1, 0.3), (0.5, 2.0)),
    ],
)
def test_acceleration_loop_gain_against_finite_differences(modification, t, gain, without):
    """The tip-acceleration loop of Eq. (4.30) at N = 5, case 2. Through M_r u_r and M_er u_r
    alone its gain is 1.64 at the start (what made the scheme diverge in 9 ms); the path
    through the LQR gain Kd(u_r) (via K_re(u_r), Eq. 4.54c) brings the full modification's
    loop to 0.49. The chain rule (DARE sensitivity, Frechet derivative of the hold) agrees
    with central differences of the compiled measurement and controller: D to 1e-9 of its
    largest entry; the gain to 1e-4 (L = S D sums terms far larger than itself, so the
    differences' rounding in D's small entries shows there)."""
    sc = _scenario(2, modification, tip="measured")
    a = diagnosis.acceleration_loop_gain(sc, t)
    f = diagnosis.acceleration_loop_gain(sc, t, method="fd")
    assert a.channels == ("u12_dd", "u23_dd")
    assert gain[0] < a.gain < gain[1] and without[0] < a.gain_without_lqr < without[1]
    assert a.gain == pytest.approx(f.gain, rel=1e-4)
    np.testing.assert_allclose(a.D, f.D, rtol=0, atol=1e-9 * np.abs(f.D).max())
    np.testing.assert_allclose(a.S, f.S, rtol=0, atol=1e-6 * np.abs(f.S).max())


def test_naive_vibration_closes_a_loop_through_the_rigid_accelerations():
    """The naive law (Eq. 4.43) feeds back the measured rigid accelerations through M_er:
    that loop's gain is in the thousands, so it diverges within a sample."""
    sc = load_scenario("unknown-case1").override("vibration.law", "naive")
    a = diagnosis.acceleration_loop_gain(sc, 0.0)
    f = diagnosis.acceleration_loop_gain(sc, 0.0, method="fd")
    assert a.channels[:6] == ("x0_dd", "y0_dd", "th0_dd", "th1_dd", "th2_dd", "th3_dd")
    assert a.gain > 100
    assert a.gain == pytest.approx(f.gain, rel=1e-6)


def test_no_measured_accelerations_no_loop():
    a = diagnosis.acceleration_loop_gain(_scenario(1, "full"), 0.0)
    assert a.channels == () and a.gain == 0.0


def test_cli_diagnose_writes_diagnosis_json(tmp_path, capsys):
    code = main(
        [
            "unknown-case1",
            "--set",
            "vibration.modification=mass",
            "--set",
            "tracking.tip_acceleration=none",
            "--duration",
            "0.35",
            "--diagnose",
            "0.3",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "sampled-data loop: spectral radius 1.01" in out and "design model" in out
    d = json.loads((tmp_path / "diagnosis.json").read_text())
    rec = d["times"][0]
    assert rec["status"] == 0 and rec["elastic_radius"] > 1.005
    assert rec["acceleration_loop"]["channels"] == []
    code = main(
        [
            "unknown-case1",
            "--set",
            "vibration.modification=mass",
            "--duration",
            "0.05",
            "--diagnose",
            "0.02",
            "--out",
            str(tmp_path / "late"),
        ]
    )
    assert code == 1  # the run stopped before the time asked


def test_the_diagnosis_reads_any_chain():
    """One flexible arm, n_r = 5 (dock-one-flexible-arm, N = 3): the chain rule agrees with
    central differences and the spectrum has one arm's alignment (the diagnosis read n_r = 6
    and two arms before). Here the tip-acceleration loop's terms cancel: S D is 3e-13 of
    terms of 1e3 (the differences give 1e-7, their rounding)."""
    sc = load_scenario("dock-one-flexible-arm").override("robot.n_modes", 3)
    a = diagnosis.acceleration_loop_gain(sc, 0.0)
    f = diagnosis.acceleration_loop_gain(sc, 0.0, method="fd")
    assert a.channels == ("u12_dd",) and a.S.shape == (1, 8) and a.D.shape == (8, 1)
    np.testing.assert_allclose(a.D, f.D, rtol=0, atol=1e-9 * np.abs(f.D).max())
    np.testing.assert_allclose(a.S, f.S, rtol=0, atol=1e-6 * np.abs(f.S).max())
    terms = np.abs(a.S).ravel() @ np.abs(a.D).ravel()
    assert terms > 1e2 and abs(a.gain - f.gain) < 1e-8 * terms and a.gain < 1e-10 * terms
    spec = diagnosis.loop_spectrum(sc, [0.0])[0]
    assert spec.success, spec.message
    assert spec.eigenvalues.shape == (2 * 8 + 5 + 1,) and len(spec.null_alignment_arms) == 1
    assert len(spec.E_condition) == 1
    assert "arm 1 " in diagnosis.format_spectrum(spec, a)


def test_the_loop_gain_reads_the_stiffened_plants_own_mass_matrix():
    """On a stiffened plant (N = 3, case 2, the tip accelerations measured) the chain rule's
    S is the stiffened plant's M^-1, from its own kernels and constants (they have more
    entries than the controller's linear model's): it agrees with central differences of
    the compiled loop, which runs the plant itself."""
    sc = _scenario(2, "full", tip="measured", robot__n_modes=3, plant__stiffening=True)
    a = diagnosis.acceleration_loop_gain(sc, 0.0)
    f = diagnosis.acceleration_loop_gain(sc, 0.0, method="fd")
    print(f"gain {a.gain:.6g} (chain rule), {f.gain:.6g} (differences)")
    np.testing.assert_allclose(a.S, f.S, rtol=0, atol=1e-6 * np.abs(f.S).max())
    assert a.gain == pytest.approx(f.gain, rel=1e-4)
