"""Each backend round-trips through its emulator over a real pty (pyserial on /dev/pts/N)."""

import time

import numpy as np
import pytest

from pantomime.driver.brainstem import CFG_ENABLE, BrainStemBus
from pantomime.driver.emulator import BrainStemEmulator, MaestroEmulator
from pantomime.driver.errors import DriverError
from pantomime.driver.maestro import MaestroBus
from pantomime.driver.rig import load_rig

from .conftest import write_rig


@pytest.mark.parametrize("protocol", ["compact", "pololu"])
def test_maestro_roundtrip(tmp_path, protocol):
    edit = {'protocol = "compact"': f'protocol = "{protocol}"'}
    rig = load_rig(write_rig(tmp_path, "maestro", **edit))
    initial = [1000.0 + 50 * k for k in range(12)]
    with MaestroEmulator(initial=initial) as emu, MaestroBus(rig, emu.port) as bus:
        assert bus.errors_at_open == 0
        np.testing.assert_array_equal(bus.get_positions(), initial)
        assert [r.name for r in emu.commands()][:1] == ["get_errors"]
        # max_slew 6.98 rad/s * 286.479 us/rad = 1999.6 us/s = 79.98 units: 79, rounded down (80 would be
        # 2000 us/s, above the rig's limit)
        assert emu.speeds == [79] * 12
        pulses = [1500.0 + k for k in range(12)]
        bus.set_targets(pulses)
        reply = bus.stream_frame(pulses, 0)
        assert reply.startswith("DELT1=") and reply.endswith("errors=0x0000")
        assert emu.targets == [round(p * 4) for p in pulses]
        assert bus.get_errors() == 0
        bus.release()
        assert bus.get_errors() == 0  # a reply: the emulator has parsed what came before
        assert emu.targets == [0] * 12
        assert np.all(np.isnan(bus.get_positions()))  # off reads as unknown
        bus.go_home()
        assert bus.get_errors() == 0
        assert emu.commands("go_home")
    assert emu.errors == 0  # every byte parsed without a protocol error
    times = [r.time for r in emu.received]
    assert times == sorted(times)


def test_maestro_speed_limit_ramps_position(maestro_rig):
    with MaestroEmulator(initial=[1500.0] * 12) as emu, MaestroBus(maestro_rig, emu.port) as bus:
        bus.go_safe([600.0] * 12, speed=100.0)
        assert bus.get_errors() == 0  # a reply: the emulator has parsed what came before
        assert emu.speeds == [4] * 12  # 100 us/s = 1 us per 10 ms = 4 quarter-us
        assert bus.get_moving_state() is True
        assert np.all(bus.get_positions() > 600.0)


def test_emulator_flags_protocol_errors(maestro_rig):
    with MaestroEmulator() as emu, MaestroBus(maestro_rig, emu.port) as bus:
        bus._write(bytes([0x05, 0x84, 0x00]))  # a stray data byte, then a cut command
        bus._write(bytes([0xA1]))
        assert bus._read(2, "errors") == bytes([0x10, 0x00])


def test_brainstem_roundtrip_with_the_sourced_codes_only(brainstem_rig):
    messages = []
    with (
        BrainStemEmulator(heartbeat_period=0.05) as emu,
        BrainStemBus(brainstem_rig, emu.port, warn=messages.append) as bus,
    ):
        assert messages == []  # every code in use is sourced: nothing to warn about
        np.testing.assert_allclose(bus.get_positions(), 500 + 128 * 7.8125)
        pulses = [1000.0 + 100 * k for k in range(12)]
        bus.stream_frame(pulses, 0)
        np.testing.assert_allclose(bus.get_positions(), pulses, atol=7.8125 / 2)
        modules = zip((0, 4, 8), (2, 4, 6), strict=True)
        expected = {a: [bus.position(p) for p in pulses[i : i + 4]] for i, a in modules}
        assert emu.positions == expected
        started = time.monotonic()
        bus.go_safe([600.0] * 12, speed=2000.0)  # the host ramps: 2000 us/s, 12 positions per 50 ms step
        ramp = time.monotonic() - started
        bus.get_positions()  # replies: the emulator has parsed what came before
        assert all(p == [bus.position(600.0)] * 4 for p in emu.positions.values())
        assert ramp >= (1000.0 + 1100.0 - 600.0 - 1e-9) / 2000.0 * 0.9  # the largest move, never faster
        with pytest.raises(DriverError, match="cmdSRV_CFG is not confirmed"):
            bus.release()
    names = {r.name for r in emu.received}
    assert names <= {"servo_abs", "servo_abs_query", "heartbeat_answer"}  # no configuration packet, ever
    assert all(r.data[2] == 21 for r in emu.received if r.name.startswith("servo_abs"))


def test_brainstem_configures_only_with_a_confirmed_code_and_only_after_the_checks(tmp_path):
    confirmed = {"# cmdSRV_CFG = ...": "cmdSRV_CFG = 30", "confirmed = []": 'confirmed = ["cmdSRV_CFG"]'}
    rig = load_rig(write_rig(tmp_path, "brainstem", **confirmed))
    messages = []
    with (
        BrainStemEmulator(opcodes=rig.link.opcodes, heartbeat_period=0.05) as emu,
        BrainStemBus(rig, emu.port, warn=messages.append) as bus,
    ):
        assert "cmdSRV_CFG = 30: confirmed by you" in messages[0]
        bus.get_positions()
        assert not emu.commands("servo_cfg")  # nothing configured at open or by the present-pose read
        bus.stream_frame([1000.0] * 12, 0)
        bus.get_positions()
        first_target = emu.commands("servo_abs")[0].time
        assert all(r.time <= first_target for r in emu.commands("servo_cfg"))
        assert all(cfg == [CFG_ENABLE] * 4 for cfg in emu.configs.values())
        bus.go_safe([600.0] * 12, 0.0)
        bus.get_positions()
        assert all(cfg == [CFG_ENABLE | 4] * 4 for cfg in emu.configs.values())
        bus.release()
        bus.get_positions()
        assert all(cfg == [0] * 4 for cfg in emu.configs.values())
