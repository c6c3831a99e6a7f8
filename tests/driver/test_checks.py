"""Limits are checked, and the link budget, before any byte is written."""

import pytest

from pantomime.driver.checks import best_rate, check_link_budget, link_budget
from pantomime.driver.cli import main
from pantomime.driver.emulator import MaestroEmulator
from pantomime.driver.errors import LinkBudgetError
from pantomime.driver.rig import load_rig

from .conftest import ramp_set, write_rig


def test_violations_refused_before_any_byte(tmp_path, capsys):
    # BRA (column 10) at 7.0 rad in sample 5 (t = 0.2 s): out of range, and far too fast.
    set_path = ramp_set(tmp_path / "set.csv", bump=(4, 10, 7.0))
    rig = write_rig(tmp_path, "maestro")
    with MaestroEmulator() as emu:
        code = main(
            [
                "drive",
                str(set_path),
                "--rig",
                str(rig),
                "--port",
                emu.port,
                "--log",
                str(tmp_path / "log.csv"),
            ]
        )
        assert code == 1
        assert emu.raw == [] and emu.received == []  # the port was never written
    err = capsys.readouterr().err
    assert "nothing was sent" in err
    assert "BRA at t = 0.2000 s: lambda = 7 rad, limit [0, 6.28319] rad" in err
    assert "slew" in err and "max_slew 6.98 rad/s" in err
    assert not (tmp_path / "log.csv").exists()


def test_unknown_column_refused(tmp_path, capsys):
    set_path = ramp_set(tmp_path / "set.csv")
    set_path.write_text(set_path.read_text().replace("TRIlat", "TRIxx"))
    code = main(["drive", str(set_path), "--rig", "default_maestro", "--dry-run"])
    assert code == 1
    assert "TRIxx" in capsys.readouterr().err


def test_link_budget_brainstem_9600():
    rig = load_rig("default_brainstem")  # 9600 baud
    needed, available = link_budget(rig, 16.0)
    # 12 packets of 5 bytes = 600 bits per frame, plus 3 modules' heartbeats answered
    assert needed == pytest.approx(600 * 16 + 3 * 4 * 4 * 10)
    assert available == 9600
    assert best_rate(rig) == 15.2
    check_link_budget(rig, 15.0)
    with pytest.raises(LinkBudgetError) as e:
        check_link_budget(rig, 50.0)
    assert e.value.best_rate == 15.2 and "--rate 15.2" in str(e.value)


def test_link_budget_maestro(tmp_path):
    rig = load_rig("default_maestro")
    # 9F n first + 24 target bytes, 90 ch, A1 = 30 bytes per frame
    assert link_budget(rig, 50.0) == (30 * 50 * 10, 115200)
    slow = load_rig(write_rig(tmp_path, "maestro", **{"baud = 115200": "baud = 9600"}))
    assert best_rate(slow) == 32.0
    pololu = load_rig(write_rig(tmp_path, "maestro", **{'protocol = "compact"': 'protocol = "pololu"'}))
    assert link_budget(pololu, 1.0)[0] == (29 + 4 + 3) * 10  # AA 0C prefixes each command


def test_cli_refuses_rate_the_link_cannot_carry(tmp_path, capsys):
    set_path = ramp_set(tmp_path / "set.csv")
    assert main(["drive", str(set_path), "--rig", "default_brainstem", "--dry-run"]) == 1
    assert "best this link can do is 15.2 Hz" in capsys.readouterr().err
