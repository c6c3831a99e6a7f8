"""Issue 26, silent data loss: no command replaces an existing output without ``--overwrite``.

The rule lives in :mod:`pantomime.cli.outputs`: each writing command lists its outputs
before any work (a planner), and an existing one is refused in one line. Here: every
writing command declares them; for the commands the issue names, what the planner lists
covers what the command writes, and a second run is refused with the files unchanged;
``--overwrite`` replaces them and says so; a drive log is never replaced; ``--name`` stays
in ``--out``; a symbolic link on the way is said.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from pantomime.cli import build_parser, main, parse
from pantomime.cli.outputs import fresh_name, planned

REPO = Path(__file__).resolve().parents[1]
SET = str(REPO / "pantomime" / "sets" / "reach.csv")
HOOKE = str(REPO / "calibration" / "data" / "hooke_blue.csv")
EXAMPLES = REPO / "pantomime" / "observe" / "examples"


def parsers(parser: argparse.ArgumentParser, name: str = "pantomime"):
    """(command name, parser) of every (sub)command, depth first."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub, child in action.choices.items():
                yield from parsers(child, f"{name} {sub}")


def test_every_command_that_writes_declares_its_outputs_and_takes_overwrite():
    writers = []
    for name, parser in parsers(build_parser(full=True)):
        outputs = parser.get_default("_outputs") or ()
        if not outputs:
            continue
        writers.append(name.split(" ", 1)[1])
        options = {o for a in parser._actions for o in a.option_strings}
        assert "--overwrite" in options, name
        if any(kind == "dir" for _, _, kind in outputs):
            assert parser.get_default("_planner") is not None, f"{name} writes in a directory and lists nothing"
    expected = {"simulate", "gravity-compare", "demo", "design", "contraction-compare", "export-mjcf",
                "export-osim", "compare", "accelerometer-gravity", "view", "calibrate apply"}  # fmt: skip
    expected |= {f"calibrate {fit}" for fit in ("pendulum", "torsion", "hooke", "geometry", "servo")}
    expected |= {f"video {step}" for step in ("calibrate", "track", "triangulate")}
    expected |= {"sensitivity", "correct", "identify plan", "identify fit", "rig-design"}
    assert set(writers) == expected


def written(directory: Path) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def refused_twice(argv: list[str], out: Path, capsys) -> str:
    """Run ``argv`` once (everything it writes is planned), then again: refused, nothing changed; the refusal."""
    assert main(argv) == 0
    files = written(out)
    assert files and set(files) <= {p for p in planned(parse(argv))}, set(files) - set(planned(parse(argv)))
    capsys.readouterr()
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "exist already: add --overwrite to replace them" in err and "Traceback" not in err, err
    assert written(out) == files
    return err


def test_simulate_refuses_to_replace_its_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    refused_twice(["simulate", SET, "--out", str(out), "--rate", "20"], out, capsys)


def test_design_refuses_to_replace_its_report_and_set(tmp_path, capsys):
    out = tmp_path / "design"
    argv = ["design", "reach", "--gravity", "0", "--out", str(out), "--no-refine", "--ensemble", "0", "--rate", "20"]
    err = refused_twice(argv, out, capsys)
    assert str(out / "reach.csv") in err


def test_calibrate_hooke_refuses_to_replace_an_earlier_result(tmp_path, capsys):
    out = tmp_path / "res"
    refused_twice(["calibrate", "hooke", HOOKE, "-o", str(out)], out, capsys)


def test_compare_refuses_to_replace_its_report(tmp_path, capsys):
    out = tmp_path / "cmp"
    argv = ["compare", str(EXAMPLES / "reach_elbow_angle.csv"), "--set", SET, "--out", str(out), "--ensemble", "0"]
    refused_twice(argv, out, capsys)


def test_an_output_file_option_is_refused_when_the_file_exists(tmp_path, capsys):
    arm = tmp_path / "arm.xml"
    arm.write_text("a user's file\n")
    assert main(["export-mjcf", "--out", str(arm)]) == 1
    assert "arm.xml exists already: add --overwrite to replace it" in capsys.readouterr().err
    assert arm.read_text() == "a user's file\n"
    assert main(["export-mjcf", "--out", str(arm), "--overwrite"]) == 0 and "<mujoco" in arm.read_text()
    assert f"--overwrite: replacing {arm}" in capsys.readouterr().err


def test_design_name_cannot_leave_the_output_directory(tmp_path, capsys):
    for name in ("../../X", "a/b", "..", ""):
        assert main(["design", "reach", "--name", name, "--out", str(tmp_path / "out")]) == 1
        assert "argument --name" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_an_output_through_a_symbolic_link_is_said(tmp_path, capsys):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    out = tmp_path / "link" / "mjcf" / "arm.xml"
    assert main(["export-mjcf", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"goes through the symbolic link {tmp_path / 'link'}: writing into {tmp_path / 'real'}" in err
    assert (tmp_path / "real" / "mjcf" / "arm.xml").is_file()


def test_fresh_name_numbers_beside_an_existing_file(tmp_path):
    log = tmp_path / "flight1.csv"
    assert fresh_name(log) == log
    log.write_text("x")
    assert fresh_name(log) == tmp_path / "flight1-2.csv"
    (tmp_path / "flight1-2.csv").write_text("y")
    assert fresh_name(log) == tmp_path / "flight1-3.csv"


@pytest.mark.parametrize("overwrite", [[], ["--overwrite"]])
def test_an_empty_output_path_is_refused_as_empty(overwrite, capsys):
    assert main(["export-osim", "--out", "", *overwrite]) == 1
    assert "argument --out: '' is an empty path; give a file name" in capsys.readouterr().err


def test_an_output_that_would_replace_an_input_is_refused_even_with_overwrite(tmp_path, capsys):
    own = tmp_path / "reach.csv"
    own.write_text(Path(SET).read_text())
    assert main(["simulate", str(own), "--out", str(tmp_path), "--overwrite"]) == 1
    assert f"would overwrite the set file {own} with its output reach.csv" in capsys.readouterr().err
    assert own.read_text() == Path(SET).read_text()
