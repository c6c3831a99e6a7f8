"""The command line's plot helpers draw exactly what drawing in-process would, and report failures."""

import numpy as np
import pytest

from pantomime import InstructionSet, simulate
from pantomime.cli.plot_worker import PlotWorker


@pytest.fixture(scope="module")
def traj(arm, rest_lambdas):
    ins = InstructionSet(np.array([0.0, 0.3]), arm.muscle_names, np.vstack([rest_lambdas, rest_lambdas + 0.2]))
    return simulate(arm, ins, 9.81, sample_rate=50.0)


def test_helpers_draw_the_same_files_as_drawing_here_in_the_order_submitted(traj, tmp_path):
    names = ("hand", "muscles", "angles")
    results = {}
    for helpers in (2, 0):  # 0: no helper process, everything drawn here
        out = tmp_path / str(helpers)
        out.mkdir()
        with PlotWorker(helpers) as plots:
            assert len(plots._processes) == helpers
            for name in names:
                plots.submit(f"plot_{name}", traj, out / f"{name}.png")
            results[helpers] = plots.results()
        assert results[helpers] == [out / f"{name}.png" for name in names]
    for name in names:
        assert (tmp_path / "2" / f"{name}.png").read_bytes() == (tmp_path / "0" / f"{name}.png").read_bytes()


def test_a_failed_plot_is_raised_in_the_command(traj, tmp_path):
    with PlotWorker(2) as plots:
        plots.submit("plot_angles", traj, tmp_path / "missing" / "angles.png")
        plots.submit("plot_hand", traj, tmp_path / "hand.png")
        with pytest.raises(FileNotFoundError):
            plots.results()
    assert (tmp_path / "hand.png").exists()  # the other job was still drawn
