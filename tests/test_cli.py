"""The command line as a user runs it (in-process, through pantomime.cli.main)."""

import numpy as np

from pantomime.cli import main
from pantomime.trajectory import Trajectory


def short_set(tmp_path, arm, rest_lambdas, duration=0.6):
    from pantomime import InstructionSet

    lam = rest_lambdas.copy()
    lam[1] += 0.5
    ins = InstructionSet(np.array([0.0, 0.3, duration]), arm.muscle_names, np.vstack([rest_lambdas, lam, lam]))
    return ins.to_csv(tmp_path / "lift.csv")


def test_simulate_writes_csv_and_plots(tmp_path, arm, rest_lambdas, capsys):
    path = short_set(tmp_path, arm, rest_lambdas)
    assert main(["simulate", str(path), "--gravity", "9.81", "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    for name in ("lift.csv", "lift_hand.png", "lift_angles.png", "lift_muscles.png"):
        assert (tmp_path / "out" / name).stat().st_size > 1000
        assert name in out
    traj = Trajectory.from_csv(tmp_path / "out" / "lift.csv")
    assert traj.t[-1] == 0.6 and traj.metadata["gravity"] == "9.81 m/s^2 down"


def test_gravity_compare_summary(tmp_path, arm, rest_lambdas, capsys):
    path = short_set(tmp_path, arm, rest_lambdas)
    assert main(["gravity-compare", str(path), "--out", str(tmp_path / "cmp")]) == 0
    out = capsys.readouterr().out
    assert "hand separation: RMS" in out
    assert (tmp_path / "cmp" / "lift_1g_vs_0g.png").exists()


def test_bad_file_gives_one_clear_line_and_exit_1(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t [s],DELT1 [rad]\n0,1\n0,1\n")
    assert main(["simulate", str(bad), "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "pantomime simulate: error:" in err and "bad.csv, line 3" in err


def test_help_lists_units(capsys):
    try:
        main(["simulate", "--help"])
    except SystemExit:
        pass
    assert "[m/s^2]" in capsys.readouterr().out
