"""The spatial modal convergence study (spacerobot.studies.spatial_convergence).

1. With the links' own modal shapes, the generalised integrals (any sampled basis,
   `LinkShapes`) give today's model: the arrays of every shipped spatial robot as before;
2. the finite-element reference against exact solutions: one flexible link on a held base
   carrying a tip body, the clamped-free beam with a tip mass in each bending plane and the
   clamped-free shaft with a tip rotary inertia in torsion;
3. the reference converges (its error estimate shrinks with the mesh) and bounds its error;
4. the linear torsion family beats the sines on a link with a tip body;
5. a small study end to end, and the command's refusals of bad input.
"""

import json
import math

import numpy as np
import pytest

from spacerobot.cli import convergence as convergence_cli
from spacerobot.model.spatial.description import SpatialDescription, load_spatial
from spacerobot.model.spatial.model import SpatialModel, modal_shapes
from spacerobot.studies import spatial_convergence as sc
from spacerobot.studies.convergence import clamped_tip_mass_frequencies

#: Frobenius norms of SpatialModel(name).arrays' mode, tip_deflection, tip_rotation, mu, jj,
#: K and G before the integrals took any basis (the shipped results must not move; since
#: the study chose their counts, docs/convergence.md: the booms' shapes, the other two's 4
#: per plane).
SHIPPED_NORMS = {
    "seven-joint-booms": (3091.899652026408, 5.656854249492381, 3.1358723497082135,
                          1878.3052119251242, 6.037134824484206, 20052521.58006413,
                          5.276500126832865),  # quasi-comparison shapes, linear torsion
    "spatial-dissertation": (1490.5166134787758, 5.656854249492381, 1.9899993791709278,
                             717.8239131375882, 0.0, 78167.80957247992,
                             4.971198088494019),  # 4 quasi-comparison shapes per plane
    "tilted-arms": (1490.5166134787758, 5.656854249492381, 1.9899993791709278,
                    717.8239131375882, 0.0, 78167.80957247992,
                    5.07078006178996),  # 4 quasi-comparison shapes per plane
}  # fmt: skip

ARRAYS = ("mode", "tip_deflection", "tip_rotation", "mu", "jj", "K", "G")


def one_link(flexible, tip_mass, tip_inertia):
    """A 10 m, 100 kg link on a base, with a rigid body of length 0 at its tip."""
    return SpatialDescription.from_dict(
        {
            "name": "one link",
            "spatial": True,
            "base": {"mass": 40.0, "inertia": [80.0, 80.0, 83.3]},
            "link": [
                {
                    "name": "boom",
                    "type": "flexible",
                    "mass": 100.0,
                    "length": 10.0,
                    "joint": {"axis": [0, 0, 1]},
                    **flexible,
                },
                {
                    "name": "tip",
                    "type": "rigid",
                    "mass": tip_mass,
                    "length": 0.0,
                    "centre": [0, 0, 0],
                    "inertia": tip_inertia,
                    "joint": {"axis": [0, 0, 1]},
                },
            ],
        }
    )


#: A shaft (GJ 5e3, rho I_p 0.02 kg m) carrying 0.3 kg m^2 about its axis.
SHAFT = {"torsion": {"GJ": 5e3, "inertia": 0.02, "modes": 2}}
TIP_INERTIA = 0.3


@pytest.mark.parametrize("name", sorted(SHIPPED_NORMS))
def test_the_generalised_integrals_with_the_own_shapes_are_todays_model(name):
    d = load_spatial(name)
    model = SpatialModel(d)
    norms = [float(np.linalg.norm(getattr(model.arrays, k))) for k in ARRAYS]
    np.testing.assert_allclose(norms, SHIPPED_NORMS[name], rtol=1e-15, atol=0)
    shapes = {i: modal_shapes(lk) for i, lk in enumerate(d.links, start=1) if lk.flexible}
    given = SpatialModel(d, shapes)
    for a, b in zip(model.arrays, given.arrays):
        assert np.array_equal(a, b)
    assert (given.nv, given.nu) == (d.nv, d.nu)


def test_the_reference_is_the_exact_beam_with_a_tip_mass_in_each_plane():
    """Held base and joints: the two planes (EI 1e4 and 3e4) are the clamped-free beam with
    a 5 kg tip mass, to 1e-8 at 32 elements, within the reference's own error estimate."""
    d = one_link({"bending_y": {"EI": 1e4, "modes": 3}, "bending_z": {"EI": 3e4, "modes": 3}},
                 5.0, [0.0, 0.0, 0.0])  # fmt: skip
    ref = sc.spatial_reference(d, 32, 4, kinds=("held",))
    planes = [
        clamped_tip_mass_frequencies(
            type("Beam", (), {"flexible": True, "mass": 100.0, "length": 10.0, "EI": EI})(), 5.0, 2
        )
        for EI in (1e4, 3e4)
    ]
    exact = np.sort(np.concatenate(planes)) / (2 * math.pi)
    error = np.abs(ref.held - exact) / exact
    assert error.max() < 1e-8
    assert (error <= ref.held_error).all()
    assert ref.free is None


def test_the_reference_is_the_exact_shaft_with_a_tip_inertia():
    """beta L tan(beta L) = rho I_p L / J_t: to 1e-6 at 40 linear elements, within the
    estimate; and J_t -> 0 gives the sines' (2k - 1) pi / 2L sqrt(GJ / rho I_p)."""
    d = one_link(SHAFT, 1.0, [TIP_INERTIA, TIP_INERTIA / 2, TIP_INERTIA / 2])
    exact = sc.clamped_tip_inertia_frequencies(d.links[0], TIP_INERTIA, 3)
    ref = sc.spatial_reference(d, 40, 3, kinds=("held",))
    assert ref.order == 2
    error = np.abs(ref.held - exact) / exact
    assert error.max() < 1e-6
    assert (error <= ref.held_error).all()
    light = sc.clamped_tip_inertia_frequencies(d.links[0], 1e-12, 3)
    sines = (2 * np.arange(1, 4) - 1) * math.pi / 20.0 * math.sqrt(5e3 / 0.02) / (2 * math.pi)
    np.testing.assert_allclose(light, sines, rtol=1e-9)


def test_the_reference_converges_and_its_estimate_shrinks():
    """seven-joint-booms held and free: the estimate shrinks by 6.6 to 16 from 8 to 16
    elements (16 where the extrapolation's h^4 regime holds), and the coarse reference lies
    within its estimate of the fine one."""
    d = load_spatial("seven-joint-booms")
    coarse, fine = sc.spatial_reference(d, 8), sc.spatial_reference(d, 16)
    for key in ("held", "free"):
        a, b = getattr(coarse, key), getattr(fine, key)
        ea, eb = getattr(coarse, f"{key}_error"), getattr(fine, f"{key}_error")
        assert (eb < ea / 4).all()
        assert (np.abs(a - b) / b <= ea).all()
        assert ea.max() < 1e-3


def test_the_linear_torsion_family_beats_the_sines_with_a_tip_body():
    """The sines have zero twist rate at the tip, where the body loads it: 2 sines are 3 %
    high on the first frequency, x/L and one sine 1e-5."""
    d = one_link(SHAFT, 1.0, [TIP_INERTIA, TIP_INERTIA / 2, TIP_INERTIA / 2])
    ref = sc.spatial_reference(d, 40, 3, kinds=("held",))
    errors = {}
    for family in ("sines", "linear"):
        model = sc.with_counts(d, "quasi-comparison", 1, family, 2)
        w = sc.frequencies(sc.rest_linearisation(model))[:2]
        errors[family] = (w - ref.held[:2]) / ref.held[:2]
        assert (errors[family] > 0).all()  # Rayleigh-Ritz: from above
    assert errors["sines"][0] > 0.01 and errors["linear"][0] < 1e-4
    assert (errors["linear"] < errors["sines"]).all()


def test_a_small_study_end_to_end():
    d = load_spatial("tilted-arms")
    r = sc.spatial_study(d, (3, 4), ("quasi-comparison",), elements=8)
    assert [c["N"] for c in r["table"]] == [3, 4] and r["table"][0]["torsion"] is None
    assert r["own"]["N"] == 4 and r["own"]["free_error"] == r["table"][1]["free_error"]
    best = r["smallest"][0]["case"]
    assert best is not None and max(abs(v) for v in best["free_error"]) <= sc.TOLERANCE
    text = sc.format_spatial_table([r])
    assert "### tilted-arms" in text and "free: estimated relative error" in text


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--modes", "0"], ["--modes: N = 0", "1..8"]),
        (["--torsion", "cosines"], ["--torsion", "'cosines'", "sines, linear"]),
        (["--elements", "6"], ["--elements = 6", "multiple of 4"]),
        (["--robots", "seven-joint-booms", "dissertation"], ["spatial", "planar", "one kind"]),
    ],
)
def test_the_spatial_command_refuses_bad_input_naming_the_value(argv, words, capsys):
    if "--robots" not in argv:
        argv = ["--robots", "seven-joint-booms", *argv]
    assert convergence_cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and all(w in err for w in words), err


def test_the_spatial_command_prints_its_tables_and_writes_its_results(tmp_path, capsys):
    argv = ["--robots", "tilted-arms", "--modes", "3", "--families", "quasi-comparison"]
    assert convergence_cli.main([*argv, "--elements", "8", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "### tilted-arms (S-R-F4.4-F4.4-R)" in out and "| quasi-comparison | 3 |" in out
    (r,) = json.loads((tmp_path / convergence_cli.SPATIAL_RESULTS).read_text())
    assert r["reference"]["elements"] == 8 and r["table"][0]["N"] == 3


def test_the_spatial_reference_is_refused_beyond_the_limits(capsys):
    argv = ["--robots", "seven-joint-booms", "--elements", "40000", "--max-memory", "1"]
    assert convergence_cli.main(argv) == 2
    assert "--elements = 40000" in capsys.readouterr().err


def test_every_shipped_spatial_robot_is_within_one_percent_of_converged():
    """The first five free frequencies of each shipped spatial robot, as described, within
    1 % of the reference (docs/convergence.md, "Spatial robots": the counts were chosen so),
    as ``benchmarks.spatial_modes`` reports them; its coarse reference (16 elements) is
    itself within 2e-4 of converged."""
    from benchmarks.spatial_modes import bench_spatial_modes, shipped_spatial_robots

    rows = bench_spatial_modes(quick=True)
    assert (
        set(rows)
        == set(shipped_spatial_robots())
        >= {
            "seven-joint-booms",
            "spatial-dissertation",
            "tilted-arms",
        }
    )
    for name, row in rows.items():
        assert row["reference_error"] < 2e-4, name
        assert 0 < row["free_error"] < sc.TOLERANCE - row["reference_error"], (name, row)
        assert 0 < row["held_error"] < sc.TOLERANCE, (name, row)
