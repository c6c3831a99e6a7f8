"""Issue 13, options and errors: every bad value or path is one line naming it, exit 1, before any work.

Each case here is one the issue reports as a hang, a traceback or a silent change.
"""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pantomime import InstructionSet, load_arm
from pantomime.cli import EXIT_BUG, main, parse, predict
from pantomime.errors import GravityError, InstructionSetError, ModelFileError, OptionError
from pantomime.physics.arm import bundled_model_dir
from pantomime.physics.gravity import as_gravity

REPO = Path(__file__).resolve().parents[1]
SET = str(REPO / "pantomime" / "sets" / "reach.csv")
URDF = bundled_model_dir() / "pantomime_arm.urdf"


def one_line_error(capsys, command: str) -> str:
    """The single stderr line of a refused command (no traceback, nothing else)."""
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert "Traceback" not in err, err
    assert len(lines) == 1 and lines[0].startswith(f"pantomime {command}: error: "), err
    return lines[0]


@pytest.fixture
def unwritable(tmp_path) -> Path:
    """A path that cannot be created on any system: below a regular file."""
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory\n")
    return blocker / "out"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["simulate", SET, "--rate", "0"], ["--rate", "0 [Hz]", "[1, 1000]"]),  # was a 100 % CPU hang
        (["simulate", SET, "--rate", "-5"], ["--rate", "-5 [Hz]", "[1, 1000]"]),
        (["simulate", SET, "--tol", "-1"], ["--tol", "-1", "[1e-12, 0.01]"]),
        (["simulate", SET, "--tol", "0"], ["--tol", "0 is not in"]),  # was silently the default 1e-7
        (["simulate", SET, "--rate", "nan"], ["--rate", "nan is not a finite number"]),
        (["simulate", SET, "--gravity", "abc"], ["--gravity", "'abc' is not a number [m/s^2], 'parabola'"]),
        (["simulate", SET, "--gravity", "981"], ["--gravity", "981 [m/s^2]", "[-50, 50]"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--duration", "-5"], ["--duration", "-5 [s]"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--noise", "-1"], ["--noise", "-1 [m or rad]"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--max-lag", "1e9"], ["--max-lag", "(0, 120]"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--ensemble", "1"], ["--ensemble", "no spread"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--seed", "-1"], ["--seed", "[0, 4294967295]"]),
        (["compare", "obs.csv", "--set", SET, "--out", "x", "--mounting", "1 2"], ["--mounting", "9 finite"]),
        (["view", "--fps", "0"], ["--fps", "0 [Hz]", "[1, 120]"]),
        (["export-mjcf", "--out", "m.xml", "--timestep", "-1"], ["--timestep", "-1 [s]", "(0, 0.01]"]),
        (["calibrate", "geometry", "x.csv", "--bound", "5"], ["--bound", "5 [m]"]),
        (["design", "reach", "--swivel", "inf"], ["--swivel", "[-180, 180] deg"]),
        (["contraction-compare", "--speeds", "0.5,1e-9"], ["--speeds", "1e-9", "[0.1, 10]"]),
        (["drive", SET, "--rig", "default_maestro", "--rate", "0"], ["--rate", "0 [Hz]"]),
        (["simulate"], ["required: set"]),
    ],
)
def test_a_bad_option_value_is_one_line_naming_option_value_and_range(argv, words, capsys):
    assert main(argv) == 1
    line = one_line_error(capsys, argv[0] if argv[0] != "calibrate" else "calibrate geometry")
    for word in words:
        assert word in line, line


@pytest.mark.parametrize(
    "argv, option",
    [
        (["simulate", SET, "--out", "{bad}"], "--out"),
        (["gravity-compare", SET, "--out", "{bad}"], "--out"),
        (["demo", "--out", "{bad}"], "--out"),
        (["export-mjcf", "--out", "{bad}/arm.xml"], "--out"),
        (["calibrate", "hooke", "x.csv", "-o", "{bad}"], "--out"),
        (["compare", "obs.csv", "--set", SET, "--out", "{bad}"], "--out"),
        (["accelerometer-gravity", "log.csv", "--out", "{bad}/g.csv"], "--out"),
        (["view", "--html", "{bad}/page.html"], "--html"),
        (["design", "reach", "--out", "{bad}"], "--out"),
    ],
)
def test_an_unwritable_output_path_is_refused_before_any_work(argv, option, unwritable, capsys):
    argv = [a.replace("{bad}", str(unwritable)) for a in argv]
    assert main(argv) == 1  # the input files do not even exist: the output is checked first
    line = one_line_error(capsys, argv[0])
    assert f"{option} {unwritable}" in line and "cannot write there" in line, line


def test_drive_refuses_an_unwritable_log_before_the_port_opens(unwritable, capsys):
    from pantomime.driver.emulator import MaestroEmulator

    with MaestroEmulator(initial=[600.0] * 12) as emu:
        code = main(["drive", SET, "--rig", "default_maestro", "--port", emu.port, "--log", str(unwritable / "x.csv")])
        received = list(emu.raw)
    assert code == 1
    err = capsys.readouterr().err
    assert f"--log {unwritable / 'x.csv'}: cannot write there" in err and "nothing was sent" in err
    assert received == []  # not one byte reached the controller


def test_a_one_row_set_is_an_input_error_naming_the_file(tmp_path, capsys):
    one = tmp_path / "one.csv"
    InstructionSet(np.array([0.0]), load_arm().muscle_names, np.full((1, 12), 3.0)).to_csv(one)
    assert main(["simulate", str(one), "--out", str(tmp_path / "o")]) == 1
    line = one_line_error(capsys, "simulate")
    assert str(one) in line and "spans 0 s" in line and "add a row" in line


def test_the_library_refuses_what_the_options_refuse(arm):
    from pantomime import simulate
    from pantomime.export.mjcf import to_mjcf

    reach = InstructionSet.from_csv(SET)
    with pytest.raises(OptionError, match="sample rate 0"):
        simulate(arm, reach, sample_rate=0.0)  # was a hang
    with pytest.raises(OptionError, match="tolerance 0"):
        simulate(arm, reach, tol=0.0)
    with pytest.raises(OptionError, match="duration -1"):
        simulate(arm, reach, duration=-1.0)
    with pytest.raises(InstructionSetError, match="spans 0 s"):
        simulate(arm, InstructionSet(np.array([0.0]), arm.muscle_names, np.full((1, 12), 3.0)))
    with pytest.raises(OptionError, match="timestep -1"):
        to_mjcf(arm, 9.81, -1.0)  # MuJoCo loads such a file


def test_gravity_text_that_is_no_file_is_called_a_bad_setting_not_a_missing_file():
    with pytest.raises(GravityError, match=r"'abc' is not a number \[m/s\^2\], 'parabola' or an existing CSV"):
        as_gravity("abc")


def test_a_missing_urdf_is_reported_as_the_urdf(tmp_path, capsys):
    missing = tmp_path / "my_arm.urdf"
    assert main(["simulate", SET, "--urdf", str(missing), "--out", str(tmp_path / "o")]) == 1
    line = one_line_error(capsys, "simulate")
    assert f"{missing}: URDF file not found" in line and "muscles.toml" not in line


@pytest.mark.parametrize(
    "old, new, where, words",
    [
        ("</joint>", "</joitn>", ", line 45, column 11:", "not well-formed XML"),
        ('<joint name="elbow" type="revolute">', '<joint name="elbow">', ", line 103 (joint 'elbow'):", "has no type"),
        ('<child link="forearm"/>', '<child link="forarm"/>', ", line 103 (joint 'elbow'):", "[forarm]"),
        ('<mass value="0.18"/>', '<mass value="abc"/>', ", line 79 (link 'upper_arm'):", "mass [abc] is not a float"),
    ],
)
def test_a_broken_urdf_names_its_line_and_nothing_strays_on_stderr(tmp_path, capfd, old, new, where, words):
    text = URDF.read_text()
    assert old in text
    broken = tmp_path / "arm.urdf"
    broken.write_text(text.replace(old, new, 1))
    with pytest.raises(ModelFileError) as refused:
        load_arm(broken, bundled_model_dir() / "muscles.toml")
    message = str(refused.value)
    line = int(re.search(r"line (\d+)", where).group(1))
    assert message.startswith(f"{broken}{where}") and words in message, message
    assert "at line" not in message and ".cpp" not in message  # urdfdom's own source lines are not the user's
    shown = broken.read_text().splitlines()[line - 1]
    assert ("joitn" in shown) if "XML" in words else ("<joint" in shown or "<link" in shown), shown
    assert capfd.readouterr().err == ""  # urdfdom's messages are in the error, not stray on stderr


@pytest.mark.parametrize("joint", ["shoulder_phi", "shoulder_theta1"])
def test_a_damping_the_model_would_ignore_is_refused(tmp_path, joint):
    text = URDF.read_text()
    start = text.index(f'<joint name="{joint}"')
    head, tail = text[:start], text[start:]
    broken = tmp_path / "arm.urdf"
    broken.write_text(head + tail.replace('damping="0.0"', 'damping="0.3"', 1))
    with pytest.raises(ModelFileError, match=rf"{joint}' has damping 0.3 N m s/rad, which is ignored") as refused:
        load_arm(broken, bundled_model_dir() / "muscles.toml")
    assert "read from shoulder_psi" in str(refused.value) and ", line " in str(refused.value)


def test_the_damping_read_is_shoulder_psis_and_the_elbows(tmp_path):
    from pantomime.physics.dynamics import joint_damping

    text = URDF.read_text()
    for joint, value in (("shoulder_psi", "0.02"), ("elbow", "0.01")):
        start = text.index(f'<joint name="{joint}"')
        text = text[:start] + text[start:].replace('damping="0.0"', f'damping="{value}"', 1)
    files = tmp_path / "arm.urdf"
    files.write_text(text)
    for shoulder in ("spherical", "euler"):
        assert joint_damping(load_arm(files, bundled_model_dir() / "muscles.toml", shoulder=shoulder)) == (0.02, 0.01)
    psi = text[text.index('<joint name="shoulder_psi"') :]
    assert "the only shoulder damping read" in psi[: psi.index("</joint>")]  # documented where it is set


def test_friction_is_refused_as_not_modelled(tmp_path):
    broken = tmp_path / "arm.urdf"
    broken.write_text(URDF.read_text().replace('friction="0.0"', 'friction="0.1"', 1))
    with pytest.raises(ModelFileError, match="friction 0.1 N m, which PANTOMIME does not model"):
        load_arm(broken, bundled_model_dir() / "muscles.toml")


def test_an_internal_error_shows_its_traceback_flagged_as_a_bug(monkeypatch, capsys):
    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(predict, "run_simulate", broken)
    assert main(["simulate", SET]) == EXIT_BUG
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError: a bug" in err
    assert "this is a bug in pantomime, not in your input; please report it" in err


def test_the_tolerance_given_is_the_tolerance_used():
    assert parse(["simulate", SET, "--tol", "1e-9"]).tol == 1e-9
    assert parse(["simulate", SET]).tol == 1e-7  # the default, shown in the help
    for module in (REPO / "pantomime").rglob("*.py"):  # an option's 0 never falls back to a default
        text = module.read_text()
        assert not re.search(r"\bargs\.\w+ or [A-Z_]{3,}", text), module
        assert not re.search(r"\btol=tol or\b", text), module


def test_ctrl_c_during_start_up_is_one_line_not_a_traceback():
    # a SIGINT while the command's parser is being built (its modules importing): before, a traceback
    code = (
        "import os, signal, sys\n"
        # a background job of a non-interactive shell starts with SIGINT ignored: a terminal's Ctrl-C is the case
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "import pantomime.cli as cli\n"
        "real = cli.build_parser\n"
        "def interrupted(*a, **k):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    return real(*a, **k)\n"
        "cli.build_parser = interrupted\n"
        "sys.exit(cli.main(['simulate', '--help']))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert done.returncode == 130 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.strip() == "pantomime simulate: interrupted"
