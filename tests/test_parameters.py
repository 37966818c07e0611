"""Tests of spacerobot.model.parameters: defaults, validation, dict and TOML I/O."""

import dataclasses
import math

import numpy as np
import pytest

from spacerobot.errors import ParameterError, ScenarioError
from spacerobot.model.parameters import Parameters

# The parameter table of docs/model.md §6 (Sec. 3.4 of the dissertation).
TABLE = {
    "m0": 40.0,
    "m1": 100.0,
    "m2": 100.0,
    "m3": 2.0,
    "L0": 2.5,
    "L1": 10.0,
    "L2": 10.0,
    "L3": 2.0,
    "S0x": 0.0,
    "S0y": 0.0,
    "I0": 83.333,
    "I3": 333.333,
    "S3": 2.0,
    "EI1": 1.0e4,
    "EI2": 1.0e4,
    "n_modes": 5,
    "actuators1": None,
    "actuators2": None,
}


def test_defaults_equal_the_table():
    assert Parameters().to_dict() == TABLE


def test_numbers_are_stored_as_floats():
    p = Parameters(m1=120, actuators1=[1, 2, 3, 4, 5])
    assert type(p.m1) is float
    assert p.actuators1 == (1.0, 2.0, 3.0, 4.0, 5.0)
    assert all(type(x) is float for x in p.actuators1)
    assert type(p.n_modes) is int


def test_is_frozen_and_hashable():
    p = Parameters()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.m1 = 1.0
    assert hash(p) == hash(Parameters())


def test_default_actuator_positions():
    p = Parameters()
    np.testing.assert_allclose(p.actuator_positions(1), [2.0, 4.0, 6.0, 8.0, 10.0])
    q = Parameters(L2=6.0, n_modes=3)
    np.testing.assert_allclose(q.actuator_positions(2), [2.0, 4.0, 6.0])


def test_given_actuator_positions():
    p = Parameters(n_modes=2, actuators2=(3.0, 9.5))
    np.testing.assert_array_equal(p.actuator_positions(2), [3.0, 9.5])
    np.testing.assert_allclose(p.actuator_positions(1), [5.0, 10.0])
    positions = p.actuator_positions(2)
    positions[0] = -1.0  # a fresh array each time: the parameters do not change
    assert p.actuators2 == (3.0, 9.5)


@pytest.mark.parametrize("arm", [0, 3, True, "1"])
def test_actuator_positions_reject_bad_arm(arm):
    with pytest.raises(ParameterError, match="arm = "):
        Parameters().actuator_positions(arm)


# Each case: field, value, a text the message must contain besides the field name.
INVALID = [
    ("m1", -3.0, "-3.0"),
    ("m0", 0.0, "0.0"),
    ("L1", 0.0, "0.0"),
    ("L3", -2.0, "-2.0"),
    ("EI1", math.nan, "nan"),
    ("EI2", math.inf, "inf"),
    ("I0", -1.0, "-1.0"),
    ("I3", 0.0, "0.0"),
    ("S3", math.nan, "nan"),
    ("S0x", math.inf, "inf"),
    ("n_modes", 0, "0"),
    ("n_modes", 9, "9"),
    ("n_modes", 5.0, "5.0"),
    ("n_modes", True, "True"),
    ("m1", "heavy", "'heavy'"),
    ("m2", True, "True"),
    ("S0y", False, "False"),
    ("actuators1", (0.0, 2.0, 4.0, 6.0, 8.0), "0.0"),
    ("actuators1", (2.0, 4.0, 6.0, 8.0, 10.5), "10.5"),
    ("actuators2", (2.0, 4.0, 6.0, 8.0, -1.0), "-1.0"),
    ("actuators1", (2.0, 4.0, 6.0, 8.0), "(2.0, 4.0, 6.0, 8.0)"),
    ("actuators2", (1.0, 2.0, 3.0, 4.0, 5.0, 6.0), "6.0"),
    ("actuators1", (2.0, 2.0, 6.0, 8.0, 10.0), "(2.0, 2.0"),
    ("actuators1", (2.0, math.nan, 6.0, 8.0, 10.0), "nan"),
    ("actuators1", "2 4 6 8 10", "'2 4 6 8 10'"),
]


@pytest.mark.parametrize("field, value, shown", INVALID)
def test_invalid_values_are_rejected_with_name_and_value(field, value, shown):
    with pytest.raises(ParameterError) as info:
        Parameters(**{field: value})
    message = str(info.value)
    assert field in message
    assert shown in message
    assert "expected" in message


def test_message_format_of_a_negative_mass():
    with pytest.raises(ParameterError, match=r"^m1 = -3.0: expected a positive finite number$"):
        Parameters(m1=-3.0)


def test_actuators_checked_against_their_own_arm_length():
    Parameters(L2=20.0, actuators2=(4.0, 8.0, 12.0, 16.0, 20.0))
    with pytest.raises(ParameterError, match="actuators1"):
        Parameters(L2=20.0, actuators1=(4.0, 8.0, 12.0, 16.0, 20.0))


def test_replace_validates():
    p = Parameters()
    q = p.replace(m1=120.0, n_modes=3)
    assert (q.m1, q.n_modes, q.m2) == (120.0, 3, 100.0)
    assert p.m1 == 100.0
    with pytest.raises(ParameterError, match="m1 = -1.0"):
        p.replace(m1=-1.0)


def test_replace_rejects_unknown_names_listing_the_valid_ones():
    with pytest.raises(ParameterError) as info:
        Parameters().replace(mass1=3.0)
    message = str(info.value)
    assert "mass1" in message
    assert "m1" in message and "actuators2" in message


def test_dict_round_trip():
    p = Parameters(m3=3.5, S0x=-0.25, n_modes=2, actuators1=(2.5, 7.5))
    assert Parameters.from_dict(p.to_dict()) == p


def test_from_dict_keeps_defaults_for_missing_keys():
    assert Parameters.from_dict({"m1": 50.0}) == Parameters(m1=50.0)


def test_from_dict_rejects_unknown_key():
    with pytest.raises(ParameterError) as info:
        Parameters.from_dict({"m1": 50.0, "mass3": 2.0}, source="robot.toml")
    message = str(info.value)
    assert message.startswith("robot.toml: ")
    assert "'mass3'" in message
    assert "m3" in message and "n_modes" in message


@pytest.mark.parametrize(
    "key, value, shown",
    [("m1", "100", "'100'"), ("EI1", True, "True"), ("n_modes", "5", "'5'"), ("L0", None, "None")],
)
def test_from_dict_rejects_wrong_types(key, value, shown):
    with pytest.raises(ParameterError) as info:
        Parameters.from_dict({key: value}, source="robot.toml")
    message = str(info.value)
    assert message.startswith("robot.toml: ")
    assert f"{key} = {shown}" in message
    assert "int" in message  # the expected type


def test_from_dict_rejects_a_non_mapping():
    with pytest.raises(ParameterError, match="<dict>"):
        Parameters.from_dict([("m1", 1.0)])


# ---------------------------------------------------------------- TOML


@pytest.mark.parametrize(
    "p",
    [
        Parameters(),
        Parameters(
            m0=0.1 + 0.2,
            I0=7.5 + 1.0e-5,
            EI1=3.0e17,
            S0y=-1.5,
            n_modes=3,
            actuators2=(1 / 3, 5.0, 10.0),
        ),
        Parameters(n_modes=8, actuators1=tuple(np.linspace(1.25, 10.0, 8))),
    ],
    ids=["defaults", "odd floats", "eight modes"],
)
def test_toml_round_trip(p, tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text(p.to_toml())
    assert Parameters.from_toml(path) == p


def test_to_toml_omits_none():
    text = Parameters(n_modes=1, actuators1=(10.0,)).to_toml()
    assert "actuators1 = [10.0]" in text
    assert "actuators2" not in text


def test_from_toml_reads_a_robot_table(tmp_path):
    path = tmp_path / "scenario.toml"
    path.write_text(
        'title = "case 2"\n'
        "\n"
        "[robot]\n"
        "m1 = 120.0\n"
        "EI2 = 2e4\n"
        "n_modes = 3\n"
        "actuators1 = [2.0, 5, 10.0]\n"
        "\n"
        "[target]\n"
        "amplitude = 10.0\n"
    )
    p = Parameters.from_toml(path)
    assert p == Parameters(m1=120.0, EI2=2.0e4, n_modes=3, actuators1=(2.0, 5.0, 10.0))


def test_from_toml_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("m1 = 100.0\nmass2 = 3.0\n")
    with pytest.raises(ParameterError) as info:
        Parameters.from_toml(path)
    assert str(path) in str(info.value)
    assert "mass2" in str(info.value)

    path.write_text("[robot]\nm1 = true\n")
    with pytest.raises(ParameterError) as info:
        Parameters.from_toml(path)
    assert str(path) in str(info.value)
    assert "m1 = True" in str(info.value)

    path.write_text("[robot]\nL1 = -10.0\n")
    with pytest.raises(ParameterError, match="L1 = -10.0") as info:
        Parameters.from_toml(path)
    assert str(path) in str(info.value)


def test_from_toml_rejects_malformed_files(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("m1 = = 3\n")
    with pytest.raises(ScenarioError, match="broken.toml"):
        Parameters.from_toml(path)
    path.write_text('robot = "big"\n')
    with pytest.raises(ScenarioError, match="robot"):
        Parameters.from_toml(path)
