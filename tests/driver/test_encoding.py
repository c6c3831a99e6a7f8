"""Byte-exact encodings against the documented examples (hardware.md, Pololu 0J40)."""

import pytest

from pantomime.driver import brainstem as b
from pantomime.driver import maestro as m
from pantomime.driver.rig import BrainStemOpcodes


def test_set_target_documented_example():
    # "1500 us on channel 2 is 84 02 70 2E" (6000 quarter-us = 0x1770)
    assert m.set_target(2, 1500.0) == bytes.fromhex("84 02 70 2E")


def test_pololu_protocol_wraps_command():
    assert m.set_target(2, 1500.0, protocol="pololu", device=12) == bytes.fromhex("AA 0C 04 02 70 2E")
    assert m.get_errors(protocol="pololu", device=12) == bytes.fromhex("AA 0C 21")


def test_fixed_commands():
    assert m.set_speed(5, 140) == bytes.fromhex("87 05 0C 01")
    assert m.set_acceleration(1, 255) == bytes.fromhex("89 01 7F 01")
    assert m.get_position(11) == bytes.fromhex("90 0B")
    assert m.get_moving_state() == bytes.fromhex("93")
    assert m.get_errors() == bytes.fromhex("A1")
    assert m.go_home() == bytes.fromhex("A2")


def test_set_multiple_targets():
    # 0x9F, n = 2, first channel 3, then 1500 us and 1000 us (4000 = 0x0FA0 -> 20 1F)
    assert m.set_multiple_targets(3, [1500.0, 1000.0]) == bytes.fromhex("9F 02 03 70 2E 20 1F")


def test_data_bytes_are_seven_bit():
    with pytest.raises(ValueError):
        m.split14(0x4000)
    assert all(x < 0x80 for x in m.set_target(0, 4095.75)[1:])


def test_decode_and_speed_units():
    assert m.decode_u16(bytes([0x70, 0x17])) == 6000
    assert m.speed_units(4000.0) == 160  # 4000 us/s = 40 us per 10 ms = 160 quarter-us
    assert "serial timeout" in m.describe_errors(0x0020)


def test_brainstem_packets():
    op = BrainStemOpcodes()  # the sourced codes only: cmdSRV_ABS = 21, cmdHB = 0
    assert b.servo_abs(2, 0, 128, op) == bytes([2, 3, 21, 0, 128])  # as the BrainStem 1.0 host program sends it
    with pytest.raises(ValueError, match="cmdSRV_CFG is not confirmed"):
        b.servo_cfg(6, 0, 0x80, op)  # never encoded without a confirmed code
    op = BrainStemOpcodes(
        cmdSRV_ABS=32, cmdSRV_CFG=30, cmdSRV_LMT=31, confirmed=("cmdSRV_ABS", "cmdSRV_CFG", "cmdSRV_LMT")
    )
    assert b.servo_abs(4, 1, 200, op) == bytes([4, 3, 32, 1, 200])
    assert b.servo_abs_query(2, 3, op) == bytes([2, 2, 32, 3])
    assert b.servo_cfg(6, 0, 0x80 | 0x0F, op) == bytes([6, 3, 30, 0, 0x8F])
    assert b.servo_lmt(2, 0, 10, 240, op) == bytes([2, 4, 31, 0, 10, 240])
    assert b.heartbeat_answer(2, 0, op) == bytes([2, 2, 0, 2])
    assert b.heartbeat_answer(2, 1, op) == bytes([2, 2, 0, 3])
    with pytest.raises(ValueError):
        b.packet(2, list(range(9)))  # payload at most 8 bytes
