"""Faults take the safe-stop path: complete log, safe pose or release, non-zero exit."""

import time

import pytest

from pantomime.driver.backends import make_bus
from pantomime.driver.cli import EXIT_FAULT, main
from pantomime.driver.emulator import BrainStemEmulator, MaestroEmulator
from pantomime.driver.stream import Streamer
from pantomime.instructions import InstructionSet

from .conftest import ramp_set, read_log, write_rig

SAFE_QUARTER_US = 600 * 4  # safe pose 0 rad -> 600 us


def _drive(tmp_path, rig_path, port):
    set_path = ramp_set(tmp_path / "set.csv")
    log = tmp_path / "log.csv"
    code = main(["drive", str(set_path), "--rig", str(rig_path), "--port", port, "--log", str(log)])
    return code, read_log(log)


def test_dry_run_completes(tmp_path, capsys):
    set_path = ramp_set(tmp_path / "set.csv")
    log = tmp_path / "log.csv"
    code = main(
        [
            "drive",
            str(set_path),
            "--rig",
            str(write_rig(tmp_path, "maestro")),
            "--dry-run",
            "--log",
            str(log),
        ]
    )
    assert code == 0
    comments, header, rows = read_log(log)
    assert header[3:6] == ["t [s]", "clock [s]", "deadline_error [s]"] and header[-1] == "reply"
    stream = [r for r in rows if r["phase"] == "stream"]
    assert len(stream) == 21 and all(r["sent"] == "1" for r in stream)  # 0.4 s at 50 Hz
    assert comments[-1].startswith("# end: completed: 21 frames sent, 0 dropped")
    assert "worst deadline error" in capsys.readouterr().err


@pytest.mark.parametrize(
    "fault, words",
    [
        ("mute", "no reply"),
        ("error", "reports error 0x0020"),
        ("disappear", "the cable or port is gone"),
    ],
)
def test_maestro_faults(tmp_path, fault, words):
    rig = write_rig(tmp_path, "maestro")
    with MaestroEmulator(initial=[600.0] * 12) as emu:
        emu.schedule_fault(fault, after_targets=6)  # 1 approach frame, then stream frame 4
        code, (comments, _, rows) = _drive(tmp_path, rig, emu.port)
        deadline = time.monotonic() + 5
        while fault != "disappear" and emu.targets != [SAFE_QUARTER_US] * 12 and time.monotonic() < deadline:
            time.sleep(0.01)  # the safe-pose bytes were written before the port closed; the emulator may lag
        targets = list(emu.targets)
    assert code == EXIT_FAULT
    stream = [r for r in rows if r["phase"] == "stream"]
    assert len(stream) == 5
    assert all(r["reply"].endswith("errors=0x0000") for r in stream[:4])
    assert stream[4]["reply"].startswith("FAULT") and words in stream[4]["reply"]
    end = comments[-1]
    assert end.startswith("# end: stopped on a fault") and words in end
    if fault == "disappear":
        assert "could not command the safe pose" in end
    else:
        assert "safe pose commanded" in end
        assert targets == [SAFE_QUARTER_US] * 12


def test_release_on_fault(tmp_path):
    rig = write_rig(tmp_path, "maestro", **{'on_fault = "safe_pose"': 'on_fault = "release"'})
    with MaestroEmulator(initial=[600.0] * 12) as emu:
        emu.schedule_fault("error", after_targets=3)
        code, (comments, _, _) = _drive(tmp_path, rig, emu.port)
        deadline = time.monotonic() + 5
        while emu.targets != [0] * 12 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert code == EXIT_FAULT and "servos released" in comments[-1]
    assert emu.targets == [0] * 12


@pytest.mark.parametrize(
    "fault, words",
    [
        ("mute", "no heartbeat"),
        ("error", "unexpected packet"),
        ("disappear", "the cable or port is gone"),
    ],
)
def test_brainstem_faults(tmp_path, fault, words):
    rig = write_rig(tmp_path, "brainstem")
    initial = {a: [13] * 4 for a in (2, 4, 6)}  # position 13 = 601.6 us, about the safe pose
    with BrainStemEmulator(heartbeat_period=0.05, initial=initial) as emu:
        emu.schedule_fault(fault, after_targets=12 * 3)  # during stream frame 1
        code, (comments, _, rows) = _drive(tmp_path, rig, emu.port)
    assert code == EXIT_FAULT
    stream = [r for r in rows if r["phase"] == "stream"]
    assert stream[-1]["reply"].startswith("FAULT") and words in stream[-1]["reply"]
    assert all(r["reply"].startswith("heartbeat_age") for r in stream[:-1])
    assert len(stream) >= 2
    assert comments[-1].startswith("# end: stopped on a fault")


def test_ctrl_c_takes_the_safe_stop_path(tmp_path, maestro_rig):
    names = maestro_rig.names
    instructions = InstructionSet.constant(names, [0.1] * 12, 0.2)

    def trigger(health):
        health()
        raise KeyboardInterrupt

    with MaestroEmulator(initial=[600.0] * 12) as emu:
        with make_bus(maestro_rig, emu.port) as bus:
            report = Streamer(bus, maestro_rig, instructions, 50.0, trigger=trigger).run()
            assert bus.get_errors() == 0
            assert emu.targets == [SAFE_QUARTER_US] * 12
    assert isinstance(report.fault, KeyboardInterrupt)
    assert "interrupted" in report.outcome and "safe pose commanded" in report.outcome


def test_heartbeats_answered(brainstem_rig):
    with (
        BrainStemEmulator(heartbeat_period=0.02) as emu,
        make_bus(brainstem_rig, emu.port, warn=lambda text: None) as bus,
    ):
        deadline = time.monotonic() + 5
        while len(emu.heartbeat_answers) < 12 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert bus.check_health() < brainstem_rig.link.heartbeat_timeout
    sent = {(a, kind) for _, a, kind in emu.heartbeats_sent}
    answers = emu.heartbeat_answers
    assert len(answers) >= 12
    assert {a for _, a, _ in answers} == {2, 4, 6}
    assert {v for _, _, v in answers} == {2, 3}  # type 0 -> 2, type 1 -> 3
    assert all((a, v - 2) in sent for _, a, v in answers)


def test_bus_open_fails_without_heartbeat(brainstem_rig):
    with BrainStemEmulator(heartbeat_period=0.05) as emu:
        emu.mute()
        with pytest.raises(OSError, match="no heartbeat"):
            make_bus(brainstem_rig, emu.port, warn=lambda text: None).open()
