"""Robot descriptions (spacerobot.model.description), the kernels of any chain
(spacerobot.model.chain, spacerobot.model.build) and the shape-function families
(spacerobot.model.modes)."""

import filecmp
import sys
from pathlib import Path

import numpy as np
import pytest

import spacerobot
from derive.generate import main as derive_main
from spacerobot.errors import ParameterError, ScenarioError, SingularInputWarning
from spacerobot.model import build
from spacerobot.model.chain import Chain, Link
from spacerobot.model.description import SHIPPED, Description, load_planar
from spacerobot.model.modes import modal_integrals, shape_functions

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
ROBOTS = ROOT / "spacerobot" / "robots"


# ------------------------------------------------------------------ the dissertation's robot


def test_the_dissertation_description_is_the_default_parameters():
    d = load_planar("dissertation")
    assert d.chain == Chain.dissertation(5)
    assert d.to_parameters() == spacerobot.Parameters()
    a = spacerobot.Robot()
    b = spacerobot.Robot(description="dissertation")
    assert np.array_equal(a.model.p, b.model.p)
    assert np.array_equal(a.model.G, b.model.G)


def test_parameters_map_onto_a_description_and_back(asymmetric):
    P = spacerobot.Parameters(n_modes=3, actuators1=(1.0, 4.0, 10.0), **asymmetric)
    d = Description.from_parameters(P)
    assert d.to_parameters() == P
    assert d.chain.key == "F3-F3-R"


def test_a_payload_is_merged_into_the_last_link():
    """heavy-payload: 20 kg and 2 kg m^2 at x = L3 of the end-effector (parallel axes)."""
    d = load_planar("heavy-payload")
    P = d.to_parameters()
    base = spacerobot.Parameters()
    assert P.m3 == base.m3 + 20.0
    assert P.S3 == base.S3 + 20.0 * base.L3
    assert P.I3 == base.I3 + 2.0 + 20.0 * base.L3**2
    a = spacerobot.Robot(description=d, n_modes=2)
    b = spacerobot.Robot(params=P.replace(n_modes=2))
    assert np.array_equal(a.model.p, b.model.p)


@pytest.mark.parametrize(
    "name, key", [("dissertation", "F5-F5-R"), ("heavy-payload", "F5-F5-R"),
                  ("one-flexible-arm", "F5-R"), ("three-link", "R-F5-R")]
)  # fmt: skip
def test_shipped_descriptions(name, key):
    d = load_planar(name)
    assert d.chain.key == key
    assert d.name == name
    assert d.with_modes(2).chain.key == key.replace("5", "2")


def test_every_shipped_description_is_listed():
    assert sorted(SHIPPED) == sorted(p.stem for p in ROBOTS.glob("*.toml"))


# ------------------------------------------------------------ derivation of a description


def _description_with_modes(tmp_path, n_modes):
    text = (ROBOTS / "dissertation.toml").read_text().replace("modes = 5", f"modes = {n_modes}")
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def _same_package(a: Path, b: Path):
    names = sorted(p.name for p in a.glob("*.py"))
    assert names == sorted(p.name for p in b.glob("*.py"))
    match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    assert not mismatch and not errors, (mismatch, errors)


def test_derive_robot_gives_generated_for_the_dissertation(tmp_path, capsys):
    """``python -m derive --robot FILE --out DIR`` on the dissertation's description with
    N = 2 writes generated/n2 to the byte (same kernels, same banner)."""
    out = tmp_path / "kernels"
    path = _description_with_modes(tmp_path, 2)
    # the default actuators at N = 2 make G singular: said when the file is read (derived anyway)
    with pytest.warns(SingularInputWarning, match="G is singular") as record:
        assert derive_main(["--robot", str(path), "--out", str(out)]) == 0
    assert ["link 'arm 1'" in str(w.message) for w in record] == [True, False]
    _same_package(out, GENERATED / "n2")
    assert "derived the chain F2-F2-R" in capsys.readouterr().out


@pytest.mark.slow
def test_derive_shipped_dissertation_description_gives_generated_n5(tmp_path):
    out = tmp_path / "kernels"
    assert derive_main(["--robot", "dissertation", "--out", str(out)]) == 0
    _same_package(out, GENERATED / "n5")


def test_derive_robot_refusals(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[link]]\ntype = "elastic"\nmass = 1.0\nlength = 1.0\n')
    assert derive_main(["--robot", str(bad), "--out", str(tmp_path / "k")]) == 2
    err = capsys.readouterr().err
    assert "type = 'elastic': expected 'rigid' or 'flexible'" in err and "bad.toml" in err
    # a folder of the user's is never replaced
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    assert derive_main(["--robot", "one-flexible-arm", "--out", str(mine)]) == 2
    assert "is not a kernel package" in capsys.readouterr().err
    assert (mine / "notes.txt").read_text() == "keep"
    with pytest.raises(SystemExit):
        derive_main(["--robot", "one-flexible-arm", "--modes", "3", "--out", str(tmp_path)])


@pytest.fixture
def first_use(tmp_path, monkeypatch):
    """A process that has built no chain yet, its cache in `tmp_path`: the build's table of
    loaded chains emptied and the chains' modules that an earlier test imported hidden
    (``build`` finds a chain's module by its name in ``sys.modules``), both restored after."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(build, "_LOADED", {})
    for name in [m for m in sys.modules if m.startswith("spacerobot_chain_")]:
        monkeypatch.delitem(sys.modules, name)


def test_kernels_are_built_on_first_use_into_the_cache(first_use, tmp_path, monkeypatch):
    chain = Chain((Link(1), Link(0)))
    lines = []
    module = build.chain_module(chain, log=lines.append)
    folder = build.chain_folder(chain)
    assert folder.parent == tmp_path / "spacerobot" / "chains"
    assert folder.name.startswith("F1-R-")
    assert (folder / "__init__.py").is_file() and (folder / "perturbation.py").is_file()
    assert not hasattr(module, "LATER_KERNELS")  # without the stiffening: all at once
    assert module.CHAIN == "F1-R" and module.N_COORDINATES == 6
    assert len(lines) == 2 and "building the kernels of the chain F1-R" in lines[0]
    assert "built the kernels of the chain F1-R in" in lines[1]
    # no temporary folders are left, and the second use does not build again
    assert sorted(p.name for p in folder.parent.iterdir() if not p.name.startswith(".F1-R")) == [
        folder.name
    ]
    monkeypatch.setattr(build, "_LOADED", {})
    again = []
    build.chain_module(chain, log=again.append)
    assert again == []


def test_later_modules_are_derived_when_first_used_as_a_whole_derivation_writes_them(
    first_use, tmp_path, monkeypatch
):
    """A first use derives the dynamics and kinematics; the perturbation split and the
    partitions are derived into the package when one of their kernels is first used, each
    file the one a whole derivation writes (python -m derive --robot)."""
    from derive.generate import _KERNEL_NAMES, MODULES, SymbolicModel, generate_chain
    from spacerobot.model import kernels as typed

    chain = Chain((Link(1), Link(0)), stiffening=True)
    lines = []
    module = build.chain_module(chain, log=lines.append)
    folder = build.chain_folder(chain)
    assert sorted(p.name for p in folder.glob("*.py")) == [
        "__init__.py", "dynamics.py", "kinematics.py"
    ]  # fmt: skip
    later = ("perturbation", "partition")  # the stiffening leaves the partitions for later
    for mod in later:
        kernels = [k.name for k in SymbolicModel(chain).modules((mod,))[mod][1]]
        assert tuple(kernels) == _KERNEL_NAMES[mod]
        f = build.later_kernel(chain, module, kernels[0], log=lines.append)
        assert f.__name__ == kernels[0]
        assert all((folder / f"{m}.py").is_file() for m in later)  # both, at the first use
        assert build.later_kernel(chain, module, kernels[-1], log=lines.append) is not None
    assert sum("building" in line for line in lines) == 2, lines  # the first use, then both
    assert "building the perturbation and partition kernels of the chain F1-R-GS" in lines[2]
    monkeypatch.setattr(typed, "_CACHE", {})  # the typed handles find them too
    assert typed.load_chain(chain).partition_elastic.__name__ == "partition_elastic"
    assert module.partition_elastic is typed.load_chain(chain).partition_elastic  # bound once
    assert not list(folder.glob(".*"))  # no temporary file left
    whole = tmp_path / "whole"
    generate_chain(whole, chain, log=lambda *a: None)
    for mod in MODULES:
        assert (folder / f"{mod}.py").read_text() == (whole / f"{mod}.py").read_text(), mod
    with pytest.raises(AttributeError, match="no 'nothing'"):
        build.later_kernel(chain, module, "nothing")


def test_the_shipped_kernels_are_not_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    lines = []
    module = build.chain_module(Chain.dissertation(3), log=lines.append)
    assert module.__name__ == "spacerobot.generated.n3" and lines == []


# ---------------------------------------------------------------------------- refusals


def _doc(**changes):
    d = {
        "base": {"mass": 40.0, "inertia": 83.333, "mount": 2.5},
        "link": [
            {"type": "flexible", "mass": 100.0, "length": 10.0, "EI": 1e4, "modes": 3},
            {"type": "rigid", "mass": 2.0, "length": 2.0},
        ],
    }
    for key, value in changes.items():
        where, _, name = key.partition("__")
        if where == "link0":
            d["link"][0][name] = value
        elif where == "link1":
            d["link"][1][name] = value
        elif where == "base":
            d["base"][name] = value
        else:
            d[key] = value
    return d


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"link": []}, "no [[link]] tables"),
        ({"link0__type": "beam"}, "type = 'beam': expected 'rigid' or 'flexible'"),
        ({"link0__modes": 9}, "modes = 9: expected an int in 1..8"),
        ({"link0__modes": 0}, "modes = 0: expected an int in 1..8"),
        ({"link0__modes": 2.5}, "modes = 2.5: expected an int in 1..8"),
        ({"link0__EI": -1.0}, "EI = -1.0: expected a positive finite number"),
        ({"link0__shapes": "legendre"}, "shapes = 'legendre': expected one of"),
        ({"link0__actuators": [1.0, 2.0]}, "expected 3 abscissae, one per mode"),
        ({"link0__actuators": [1.0, 2.0, 11.0]}, "actuators[2] = 11.0: expected an abscissa in"),
        ({"link0__actuators": [1.0, 1.0, 2.0]}, "expected distinct abscissae"),
        ({"link0__inertia": 5.0}, "a flexible link is a uniform beam"),
        ({"link0__colour": "red"}, "unknown key 'colour'"),
        ({"link1__EI": 1e4}, "unknown key 'EI'"),
        ({"link1__inertia": 1.0}, "expected at least first moment^2 / mass"),
        ({"link1__mass": float("nan")}, "mass = nan: expected a positive finite number"),
        ({"link1__mass": True}, "mass = True: expected a number, got bool"),
        ({"base__mass": 0.0}, "base.mass = 0.0: expected a positive finite number"),
        ({"base__first_moment": [1.0]}, "expected two numbers [S0x, S0y]"),
        ({"base__inertia": 0.01, "base__first_moment": [3.0, 0.0]}, "base.inertia = 0.01"),
        ({"payload": {"inertia": 1.0}}, "[payload]: mass is missing"),
        ({"payload": {"mass": -2.0}}, "payload.mass = -2.0"),
        ({"wheels": 4}, "unknown key 'wheels'"),
    ],
)
def test_bad_descriptions_are_refused_in_one_line(changes, expected):
    with pytest.raises(ParameterError) as info:
        Description.from_dict(_doc(**changes), source="robot.toml")
    message = str(info.value)
    assert expected in message and message.startswith("robot.toml: ")
    assert "\n" not in message


def test_a_payload_on_a_flexible_last_link_is_refused():
    d = _doc(payload={"mass": 5.0})
    d["link"] = d["link"][:1]
    with pytest.raises(ParameterError, match="fixed to a rigid last link"):
        Description.from_dict(d)


def test_ten_links_are_refused():
    d = _doc()
    d["link"] = [{"type": "rigid", "mass": 1.0, "length": 1.0}] * 10
    with pytest.raises(ParameterError, match="10 \\[\\[link\\]\\] tables: expected 1..9"):
        Description.from_dict(d)


def test_unknown_robot_names_and_files(tmp_path):
    with pytest.raises(ScenarioError, match="one of the shipped dissertation"):
        load_planar("no-such-robot")
    broken = tmp_path / "broken.toml"
    broken.write_text("[[link]\n")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_planar(broken)


def test_the_chapter_runtime_refuses_another_chain():
    with pytest.raises(ParameterError, match="expects the dissertation's F<N>-F<N>-R"):
        load_planar("one-flexible-arm").to_parameters()
    d = load_planar("dissertation").with_shapes("orthonormal")
    with pytest.raises(ParameterError, match="uses the quasi-comparison functions"):
        d.to_parameters()


# ------------------------------------------------------------------------- shape families


def test_clamped_free_family_is_the_odd_quasi_comparison_functions():
    x = np.linspace(0.0, 7.0, 13)
    cf = shape_functions(4, x, 7.0, 2, family="clamped-free")
    qc = shape_functions(7, x, 7.0, 2)
    np.testing.assert_array_equal(cf, qc[[0, 2, 4, 6]])


@pytest.mark.parametrize("N", [3, 8])
def test_orthonormal_family_is_orthonormal_and_nested(N):
    """int phi_i phi_j = L delta_ij (a mass matrix m I), and the set for N - 1 is the first
    N - 1 functions of the set for N. Tolerance: the QR of the quadrature samples leaves
    about cond(R) eps (cond(R) = sqrt(cond of the Gram matrix), 5e4 at N = 8); measured
    2e-12 of m at N = 8."""
    mi = modal_integrals(100.0, 10.0, 1e4, N, np.linspace(10.0 / N, 10.0, N), family="orthonormal")
    assert np.abs(mi.mass_matrix - 100.0 * np.eye(N)).max() < 1e-9 * 100.0
    x = np.linspace(0.0, 10.0, 11)
    a = shape_functions(N, x, 10.0, family="orthonormal")
    b = shape_functions(N - 1, x, 10.0, family="orthonormal")
    np.testing.assert_allclose(a[: N - 1], b, rtol=0, atol=1e-12 * np.abs(a).max())


def test_orthonormal_family_spans_the_quasi_comparison_set():
    """Same span, same physics: every natural frequency (rigid coordinates locked and
    free) of the orthonormalised set equals the quasi-comparison set's. At N = 5 the
    Gram matrix's condition (3e5) leaves about 1e-10; asserted 1e-8 relative."""
    d = load_planar("dissertation").with_modes(5)
    qc = spacerobot.Robot(description=d)
    on = spacerobot.Robot(description=d.with_shapes("orthonormal"))
    for locked in (True, False):
        np.testing.assert_allclose(
            on.natural_frequencies(locked=locked), qc.natural_frequencies(locked=locked),
            rtol=1e-8,
        )  # fmt: skip
    nr = qc.n_rigid
    assert np.linalg.cond(on.mass_matrix(np.zeros(qc.n))[nr:, nr:]) < 1e-3 * np.linalg.cond(
        qc.mass_matrix(np.zeros(qc.n))[nr:, nr:]
    )


# ------------------------------------------------------------------------ a robot of any chain


@pytest.mark.parametrize("name", ["one-flexible-arm", "three-link"])
def test_a_robot_of_another_chain(name):
    r = spacerobot.Robot(description=name, n_modes=2)
    nr = r.n_rigid
    assert not r.description.fits_parameters() and r.n == nr + 2
    assert r.model.coordinates[:3] == ("x0", "y0", "th0")
    q = np.zeros(r.n)
    q[nr:] = [0.1, -0.02]
    assert r.tip_deflections(q).shape == (1,)
    P = r.frames(q)[1:, :2, 3]
    assert P.shape == (r.chain.n_links + 1, 2)
    np.testing.assert_allclose(P[-1], r.output(q)[:2])
    assert r.natural_frequencies().shape == (2,)
    assert repr(r) == f"Robot(key={r.chain.key!r})"


def test_robot_from_toml_reads_a_description_or_parameters(tmp_path):
    r = spacerobot.Robot.from_toml(ROBOTS / "three-link.toml", n_modes=2)
    assert r.chain.key == "R-F2-R"
    path = tmp_path / "params.toml"
    path.write_text("[robot]\nm1 = 120.0\n")
    r = spacerobot.Robot.from_toml(path, n_modes=2)
    assert r.description.to_parameters().m1 == 120.0 and r.chain.key == "F2-F2-R"


def test_the_summary_of_a_description(capsys):
    from spacerobot.cli import summary

    assert summary.main(["--robot", "three-link", "--modes", "2"]) == 0
    out = capsys.readouterr().out
    assert "three-link, chain R-F2-R, n = 8 coordinates" in out
    assert "natural frequencies, free [rad/s]" in out
    assert summary.main(["--robot", "no-such-robot"]) == 2
    assert "expected a description file or one of the shipped" in capsys.readouterr().err


F2_ORTHONORMAL = """
name = "f2-orthonormal"
[base]
mass = 40.0
inertia = 83.333
[[link]]
type = "flexible"
name = "arm"
mass = 100.0
length = 10.0
EI = 1.0e4
modes = 2
shapes = "orthonormal"
[[link]]
type = "rigid"
mass = 2.0
length = 2.0
"""


def test_a_description_whose_G_is_singular_warns_when_loaded(tmp_path):
    """Two actuators at L/2 and L on the F2 orthonormal set make G singular: said at load,
    naming the link and its actuators, not later by the first run that needs G^-1."""
    path = tmp_path / "f2.toml"
    path.write_text(F2_ORTHONORMAL)
    with pytest.warns(SingularInputWarning, match=r"link 'arm': actuators = \[5.0, 10.0\]"):
        d = load_planar(path)
    ((link, condition),) = d.singular_actuators()
    assert link == 1 and condition > 1e12
    assert load_planar("one-flexible-arm").singular_actuators() == []
