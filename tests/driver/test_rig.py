"""Rig files: the bundled rigs load; errors name the file, the field and the fix."""

import pytest

import pantomime.driver as driver
from pantomime.driver.rig import RigFileError, load_rig

from .conftest import NAMES, write_rig


def test_public_names_exist():
    assert driver.__all__ == sorted(driver.__all__)
    for name in driver.__all__:
        assert getattr(driver, name) is not None


@pytest.mark.parametrize("name", ["default_maestro", "default_brainstem"])
def test_bundled_rigs(name):
    rig = load_rig(name)
    assert rig.names == tuple(NAMES)
    for c in rig.channels:
        assert (c.lambda_min, c.lambda_max) == (0.0, 6.28319)
        assert c.max_slew == pytest.approx(3.14159 / 3 / 0.15, rel=1e-3)  # 0.15 s per 60 deg
        assert c.pulse(c.angle(1234.5)) == pytest.approx(1234.5)
    assert {c.controller for c in rig.channels} == ({12} if "maestro" in name else {2, 4, 6})


def test_inverted_channel_maps_the_other_way(tmp_path):
    path = write_rig(
        tmp_path,
        "maestro",
        **{'name = "BRA"\nchannel = 10\n': 'name = "BRA"\nchannel = 10\ninverted = true\npulse_at_zero = 2400.0\n'},
    )
    bra = load_rig(path).channels[10]
    assert bra.pulse(0.0) == 2400.0 and bra.pulse(1.0) == pytest.approx(2400.0 - 286.479)


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("channel = 3\n", "channel = 14\n", ["SUPSP", "channel = 14", "0-11"]),
        ("us_per_rad = 286.479", "us_per_rad = -286.479", ["us_per_rad", "inverted = true"]),
        ('on_fault = "safe_pose"', 'on_fault = "panic"', ["on_fault", "release"]),
        ("channel = 1\n", "channel = 0\n", ["used twice"]),
        ("pulse_at_zero = 600.0", "pulse_at_zero = 300.0", ["pulse_min", "calibrate servo"]),
        ('backend = "maestro"', 'backend = "arduino"', ["backend", "brainstem"]),
        ("safe = 0.0", "safe = -1.0", ["safe", "inside the range"]),
        ("max_slew = 6.98", "max_slew = '6.98'", ["max_slew", "number"]),
    ],
)
def test_errors_name_file_field_and_fix(tmp_path, old, new, words):
    path = write_rig(tmp_path, "maestro", **{old: new})
    with pytest.raises(RigFileError) as e:
        load_rig(path)
    message = str(e.value)
    assert str(path) in message
    for word in words:
        assert word in message


def test_missing_file_lists_bundled_rigs(tmp_path):
    with pytest.raises(RigFileError, match="default_maestro"):
        load_rig(tmp_path / "nope.toml")


def test_brainstem_opcodes_come_from_the_file(tmp_path):
    confirmed = {"confirmed = []": 'confirmed = ["cmdSRV_ABS"]'}
    path = write_rig(tmp_path, "brainstem", **{"cmdSRV_ABS = 21": "cmdSRV_ABS = 40", **confirmed})
    assert load_rig(path).link.opcodes.cmdSRV_ABS == 40
    path = write_rig(tmp_path, "brainstem", **{"cmdSRV_ABS = 21": "cmdSRV_ABS = 0", **confirmed})
    with pytest.raises(RigFileError, match="share one opcode"):
        load_rig(path)


def test_the_bundled_brainstem_rig_uses_only_sourced_opcodes():
    op = load_rig("default_brainstem").link.opcodes
    assert (op.cmdSRV_ABS, op.cmdHB, op.cmdSRV_CFG, op.cmdSRV_LMT, op.confirmed) == (21, 0, None, None, ())
    assert op.is_sourced("cmdSRV_ABS") and "BrainStem 1.0 host program" in op.status("cmdSRV_ABS")


@pytest.mark.parametrize(
    "edit, words",
    [
        ({"# cmdSRV_CFG = ...": "cmdSRV_CFG = 30"}, ["cmdSRV_CFG = 30 is not confirmed", 'confirmed = ["cmdSRV_CFG"]']),
        ({"cmdSRV_ABS = 21": "cmdSRV_ABS = 32"}, ["cmdSRV_ABS = 32 is not confirmed", "its sourced value is 21"]),
        ({"confirmed = []": 'confirmed = ["cmdSRV_LMT"]'}, ["confirmed lists cmdSRV_LMT, which has no value"]),
        ({"confirmed = []": 'confirmed = ["cmdFOO"]'}, ["confirmed lists ['cmdFOO']"]),
        ({'on_fault = "safe_pose"': 'on_fault = "release"'}, ["needs cmdSRV_CFG", "not confirmed"]),
    ],
)
def test_an_unconfirmed_opcode_is_refused_not_sent(tmp_path, edit, words):
    # the issue: placeholder codes went out at open (32 is cmdINH_ON in the BrainStem 1.0 source)
    with pytest.raises(RigFileError) as refused:
        load_rig(write_rig(tmp_path, "brainstem", **edit))
    for word in words:
        assert word in str(refused.value), str(refused.value)


def test_a_speed_limit_below_the_maestros_step_is_refused(tmp_path):
    with pytest.raises(RigFileError, match="below the slowest speed limit the Maestro can set"):
        slow = {"max_slew = 6.98": "max_slew = 0.05", "approach_speed = 0.5": "approach_speed = 0.01"}
        load_rig(write_rig(tmp_path, "maestro", **slow))  # 0.05 rad/s * 286 us/rad = 14 us/s < 25 us/s
