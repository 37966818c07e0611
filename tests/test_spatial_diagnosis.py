"""The spatial loop diagnosis (spacerobot.studies.spatial_diagnosis): the linearised
sampled-data loop of a spatial Chapter 4 run.

Checked three ways: the linearisation against the run itself (its step, and a perturbation
along the leading eigenvector propagated by a plain simulator grows by the eigenvalue a
sample); the physics it finds (seven-joint-booms diverges at T = 1 ms through an elastic
mode that alternates sign every sample, which T = 0.25 ms removes; case 1 on the spatial
robot splits into the planar loop and an out-of-plane one, the planar loop's eigenvalues
those of the planar robot's); and the command that writes diagnosis.json.
"""

import json

import numpy as np
import pytest

from spacerobot.cli.sim import main
from spacerobot.simulation.scenario import load_scenario
from spacerobot.simulation.spatial import SpatialSimulator
from spacerobot.simulation.spatial_scenario import load_spatial_scenario
from spacerobot.studies import diagnosis
from spacerobot.studies.spatial_diagnosis import (
    retract,
    spatial_loop_spectrum,
    steps,
    tangent,
)

#: The periods of seven-joint-booms: Sec. 4.3's, at which the scheme diverges within 3-10
#: samples, and the shipped one, at which it docks (docs/spatial_control.md §6).
DIVERGING, SHIPPED = 1e-3, 2.5e-4


def _booms(period):
    return (
        load_spatial_scenario("dock-seven-joint-booms")
        .override("simulation.period", period)
        .override("simulation.duration", 0.01)
    )


@pytest.fixture(scope="module")
def booms():
    """seven-joint-booms diagnosed at t = 0 at both periods."""
    return {T: spatial_loop_spectrum(_booms(T), [0.0])[0] for T in (DIVERGING, SHIPPED)}


def test_t_0_is_diagnosed_at_the_first_sample_that_holds_the_decay_rates(booms):
    for T, spec in booms.items():
        assert spec.success, spec.message
        assert spec.sample == 1 and spec.t == pytest.approx(T)
        n = len(spec.coordinates)
        assert spec.jacobian.shape == (n, n) and spec.eigenvalues.shape == (n,)
        assert np.isnan(spec.null_alignment) and np.isnan(spec.E_condition[0])


def test_the_linearisation_does_not_depend_on_its_step(booms):
    """The spectral radius from steps h and 2h: the differences are of a smooth map (signs
    held, Riccati solves converged), so they agree to far below the radius."""
    for spec in booms.values():
        assert spec.fd_change < 1e-6 * spec.radius, (spec.radius, spec.fd_change)


def test_a_perturbation_along_the_leading_mode_grows_by_its_eigenvalue():
    """At T = 1 ms one eigenvalue leads by a factor of three. A perturbation along its
    eigenvector, given to a plain simulator of the run (its own settings: Riccati to
    newton_tol, signs computed; delta = 0, so they do not switch), has its component along
    the left eigenvector multiplied by the eigenvalue over the sample diagnosed, and by
    nearly as much over the next three (the map changes along the run)."""
    sc = _booms(DIVERGING)
    spec = spatial_loop_spectrum(sc, [0.0])[0]
    lam, V = np.linalg.eig(spec.jacobian)
    i = int(np.argmax(np.abs(lam)))
    mu, W = np.linalg.eig(spec.jacobian.T)
    left = W[:, int(np.argmin(np.abs(mu - lam[i])))]
    runs = []
    for _ in range(2):
        robot, controller, q0, v0 = sc.setup()
        s = sc.simulation
        sim = SpatialSimulator(
            robot, controller, 10 * s.period, q0=q0, v0=v0, dt=s.period, substeps=s.substeps
        )
        sim.advance(spec.sample)
        runs.append(sim)
    a, b = runs
    nq, nv = robot.nq, robot.nv
    scale = steps(b.x, b.u, nq)
    dz = 1e-6 * V[:, i].real / np.abs(V[:, i].real / scale).max()
    b.x[:] = np.r_[retract(b.x[:nq], dz[:nv]), b.x[nq:] + dz[nv : 2 * nv]]
    b.u[:] += dz[2 * nv :]

    def component():
        d = np.r_[tangent(a.x[:nq], b.x[:nq]), b.x[nq:] - a.x[nq:], b.u - a.u]
        return left.conj() @ d

    c = [component()]
    for _ in range(4):
        a.advance(1)
        b.advance(1)
        c.append(component())
    ratios = np.array(c[1:]) / np.array(c[:-1])
    print(f"eigenvalue {lam[i]:.6f}; the perturbation's ratios {np.round(ratios, 5)}")
    assert ratios[0] == pytest.approx(lam[i], rel=1e-4)
    mean = abs(c[-1] / c[0]) ** (1 / 4)
    assert mean == pytest.approx(abs(lam[i]), rel=0.1)


def test_seven_joint_booms_diverges_at_1_ms_through_an_alternating_elastic_mode(booms):
    """At T = 1 ms the loop has a real eigenvalue below -1 (an elastic mode flipping sign
    every sample: the booms' held-pose modes reach 997 rad/s, six samples a period), though
    the design model eig(Ad - Bd Kd) is stable; at T = 0.25 ms the leading eigenvalue is a
    rigid motion within 1e-3 of one and every elastic one is inside the unit circle."""
    fast, slow = booms[SHIPPED], booms[DIVERGING]
    lead = slow.eigenvalues[0]
    print(f"radius {slow.radius:.6f} at 1 ms, {fast.radius:.6f} at 0.25 ms")
    assert lead.real < -1.5 and abs(lead.imag) < 1e-9 * abs(lead)
    assert slow.elastic_share > 0.9 and slow.design_radius < 1.0
    assert fast.radius < 1.0 + 1e-3 and fast.rigid_share > 0.9
    assert fast.elastic_radius < 1.0 and fast.design_radius < 1.0


def _in_plane(names):
    """Which entries of the spatial z of the spatial dissertation robot lie in the x-y
    plane: x0, y0, phi_z, the joints, the y-bending coordinates, their speeds, and the
    inputs Fx, Fy, Mz, M1..M3 and the y-bending moments."""
    plane = {"x0", "y0", "phi_z", "vx", "vy", "wz", "Fx", "Fy", "Mz"}

    def inside(name):
        base = name.removesuffix("_held")
        joint = base.startswith("th") or base[0] == "M" and base[1:].isdigit()
        return base in plane or joint or "y_" in base

    return np.array([inside(name) for name in names])


@pytest.fixture(scope="module")
def case1():
    """Case 1 on the spatial robot and on the planar robot at N = 4 (the spatial robot's
    in-plane modes), at the first sample and at 0.3 s."""
    planar = load_scenario("unknown-case1").override("robot.n_modes", 4)
    spatial = load_spatial_scenario("spatial-case1")
    return (
        diagnosis.loop_spectrum(planar.override("simulation.duration", 0.31), [1e-3, 0.3]),
        spatial_loop_spectrum(spatial.override("simulation.duration", 0.31), [0.0, 0.3]),
    )


def test_case1_in_the_plane_is_the_planar_loop(case1):
    """The spatial loop of case 1 (a motion in the plane) does not couple the in-plane and
    out-of-plane coordinates at all, and its in-plane eigenvalues are the planar robot's:
    at 0.3 s every planar eigenvalue above 0.8 in modulus (the rigid and elastic modes)
    has an in-plane one within 1e-4, the radii agree to 1e-6. The planar state carries the
    measured accelerations where the spatial one carries the held input: the two maps are
    the same loop cut at two places, whose eigenvalues agree where the loop changes little
    over a sample."""
    planar, spatial = case1
    for p, s in zip(planar, spatial, strict=True):
        assert p.success and s.success, (p.message, s.message)
        assert p.sample == s.sample
        inside = _in_plane(s.coordinates)
        assert inside.sum() == 2 * 14 + 14  # [q; v] of x, y, th0, 3 joints, 8 modes; 14 inputs
        J = s.jacobian
        assert np.abs(J[np.ix_(inside, ~inside)]).max() == 0.0
        assert np.abs(J[np.ix_(~inside, inside)]).max() == 0.0
    p, s = planar[1], spatial[1]
    inside = _in_plane(s.coordinates)
    ours = np.linalg.eigvals(s.jacobian[np.ix_(inside, inside)])
    gaps = [np.abs(ours - lam).min() for lam in p.eigenvalues if abs(lam) > 0.8]
    print(
        f"t = 0.3 s: radius {s.radius:.9f} spatial, {p.radius:.9f} planar; largest gap "
        f"{max(gaps):.1e} over {len(gaps)} eigenvalues"
    )
    assert max(gaps) < 1e-4
    assert s.radius == pytest.approx(p.radius, abs=1e-6)


def test_case1_starts_with_an_out_of_plane_mode_above_the_planar_loop(case1):
    """At the first sample the in-plane eigenvalues near one are the planar ones (within
    1e-4: measured 2.0e-5 at 4 shapes per plane, 4.0e-6 at 3), but the spatial loop leads
    with an out-of-plane eigenvalue above them, which the measured tip accelerations of
    Eq. (4.30) make: with them taken as zero (Eq. 4.27) the out-of-plane loop stays within
    1e-3 of one. The run itself stays in the plane, so nothing excites that mode."""
    p, s = case1[0][0], case1[1][0]
    inside = _in_plane(s.coordinates)

    def radii(spec):
        J = spec.jacobian
        return [
            np.abs(np.linalg.eigvals(J[np.ix_(part, part)])).max() for part in (inside, ~inside)
        ]

    ours = np.linalg.eigvals(s.jacobian[np.ix_(inside, inside)])
    top = [lam for lam in p.eigenvalues if abs(lam) > 0.999]
    assert max(np.abs(ours - lam).min() for lam in top) < 1e-4
    zero = spatial_loop_spectrum(
        load_spatial_scenario("spatial-case1").override("tracking.tip_acceleration", "none"),
        [0.0],
    )[0]
    (r_in, r_out), (z_in, z_out) = radii(s), radii(zero)
    print(
        f"sample 1: radius {s.radius:.6f} (in the plane {r_in:.6f}, out of it {r_out:.6f}), "
        f"planar {p.radius:.6f}; tip accelerations zero: in {z_in:.6f}, out {z_out:.6f}"
    )
    assert r_out == pytest.approx(s.radius) and s.radius > p.radius + 1e-3
    v = s.vector  # [dq; v] of the leading eigenvector
    assert np.linalg.norm(v[inside[: v.shape[0]]]) < 1e-6 * np.linalg.norm(v)
    assert z_out < 1.0 + 1e-3 < r_out


def test_the_diagnosis_leaves_the_run_as_it_found_it():
    """Diagnosing at 10 ms on the way to 20 ms gives the spectrum at 20 ms of a run that
    was never diagnosed (every buffer the evaluations changed is restored)."""
    sc = load_spatial_scenario("spatial-case1").override("simulation.duration", 0.05)
    both = spatial_loop_spectrum(sc, [0.02, 0.01])
    alone = spatial_loop_spectrum(sc, [0.02])[0]
    assert [s.sample for s in both] == [10, 20]
    np.testing.assert_array_equal(both[1].jacobian, alone.jacobian)


def test_a_time_after_the_run_stopped_is_reported_and_the_command_writes_diagnosis_json(
    tmp_path, capsys, booms
):
    out = tmp_path / "d"
    argv = ["dock-seven-joint-booms", "--period", "0.001", "--duration", "0.05"]
    assert main([*argv, "--diagnose", "0,0.04", "--out", str(out)]) == 1
    printed = capsys.readouterr().out
    assert "at t = 0.0010 s (sample 1):" in printed and "sampled-data loop" in printed
    d = json.loads((out / "diagnosis.json").read_text())
    first, late = d["times"]
    assert first["status"] == 0 and first["radius"] == pytest.approx(
        booms[DIVERGING].radius, rel=1e-12
    )
    assert first["state_size"] == len(booms[DIVERGING].coordinates)
    assert late["status"] == 1 and "the run stopped before t = 0.04 s" in late["message"]
    assert main([*argv, "--diagnose", "0.06", "--out", str(tmp_path / "late")]) == 2
    err = capsys.readouterr().err
    assert "--diagnose 0.06: expected times within the duration 0.05 s" in err
    assert err.count("\n") == 1 and not (tmp_path / "late").exists()
