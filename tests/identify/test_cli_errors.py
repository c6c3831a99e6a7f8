"""``pantomime identify fit`` on bad input: one line naming the file and what is wrong, exit 1, nothing written."""

import pytest

from pantomime.cli import main


@pytest.mark.parametrize(
    "text, words",
    [
        (None, "cannot read it"),  # no such file
        ('[[run]]\nname = "holds"\n', "pantomime-lab-runs/1"),  # not a manifest of identify plan
    ],
)
def test_a_bad_manifest_is_one_line_and_writes_nothing(tmp_path, capsys, text, words):
    manifest = tmp_path / "runs.toml"
    if text is not None:
        manifest.write_text(text, encoding="utf-8")
    out = tmp_path / "fit"
    assert main(["identify", "fit", str(manifest), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(manifest) in err[0] and words in err[0], err
    assert "Traceback" not in err[0]
    assert not out.exists()


def test_the_plans_budget_bound_is_the_planners():
    """The command line states the planner's 15 min without importing it (--help stays light)."""
    from pantomime.identify.cli import PLAN_BUDGET_S
    from pantomime.identify.plan import BUDGET

    assert PLAN_BUDGET_S == BUDGET


def test_the_fits_starts_are_identifys():
    """The command line's default number of starts is identify's own, stated without importing it."""
    from pantomime.identify.cli import FIT_STARTS
    from pantomime.identify.fit import DEEPER_BY, STARTS

    assert FIT_STARTS == STARTS
    assert DEEPER_BY == 2.0  # --starts' help states it


@pytest.mark.parametrize(
    "argv",
    [
        ["identify", "plan", "reach", "--budget", "-5", "--out", "p"],
        ["identify", "plan", "reach", "--gravity", "5", "--out", "p"],
        ["identify", "lab", "runs.toml", "--seed", "-1"],
        ["identify", "lab", "runs.toml", "--noise", "-1"],
        ["identify", "fit", "runs.toml", "--out", "fit", "--starts", "0"],
        ["correct", "reach", "--lab", "0", "--gravity", "parabola"],
    ],
)
def test_identify_and_correct_refuse_bad_numbers_in_one_line(argv, tmp_path, monkeypatch, capsys):
    """Before: a negative budget planned 0 holds, --gravity 5 planned on the 1 g set, a negative seed
    or noise raised a traceback, correct --lab with a parabola ended in 'internal error' (exit 70)."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "argument --" in err and "Traceback" not in err, err


def test_a_second_synthetic_lab_session_does_not_replace_the_first(tmp_path, capsys):
    """Before: identify lab wrote landmarks.csv, observed/*.trc and truth.json over an earlier
    session's, so that session's filled-in manifest pointed at another true arm's data."""
    (tmp_path / "runs.toml").write_text("# a plan\n")
    (tmp_path / "truth.json").write_text("{}\n")  # an earlier session's
    assert main(["identify", "lab", str(tmp_path / "runs.toml"), "--seed", "2"]) == 1
    err = capsys.readouterr().err
    assert "truth.json" in err and "--overwrite" in err
    assert (tmp_path / "truth.json").read_text() == "{}\n"
