"""The command line's plot helpers draw exactly what drawing in-process would, and report failures."""

import os

import numpy as np
import pytest

from pantomime import InstructionSet, simulate
from pantomime.cli.plot_worker import PlotWorker


@pytest.fixture(scope="module")
def traj(arm, rest_lambdas):
    ins = InstructionSet(np.array([0.0, 0.3]), arm.muscle_names, np.vstack([rest_lambdas, rest_lambdas + 0.2]))
    return simulate(arm, ins, 9.81, sample_rate=50.0)


def test_helpers_draw_the_same_files_as_drawing_here_in_the_order_submitted(traj, tmp_path):
    names = ("hand", "muscles", "angles", "hand", "angles", "muscles")
    results, drawers = {}, {}
    for renderers in (2, 0):  # 0: no helper process, everything drawn here
        out = tmp_path / str(renderers)
        out.mkdir()
        with PlotWorker(renderers) as plots:
            for k, name in enumerate(names):
                plots.submit(f"plot_{name}", traj, out / f"{k}_{name}.png")
            results[renderers] = plots.results()
            drawers[renderers] = set(plots.drawn_by)
        assert results[renderers] == [out / f"{k}_{name}.png" for k, name in enumerate(names)]
    assert drawers[0] == {os.getpid()}
    assert len(drawers[2]) == 2 and os.getpid() not in drawers[2]  # two renderers shared the six figures
    for k, name in enumerate(names):
        assert (tmp_path / "2" / f"{k}_{name}.png").read_bytes() == (tmp_path / "0" / f"{k}_{name}.png").read_bytes()


def test_a_failed_plot_is_raised_in_the_command(traj, tmp_path):
    with PlotWorker(2) as plots:
        plots.submit("plot_angles", traj, tmp_path / "missing" / "angles.png")
        plots.submit("plot_hand", traj, tmp_path / "hand.png")
        with pytest.raises(FileNotFoundError):
            plots.results()
    assert (tmp_path / "hand.png").exists()  # the other job was still drawn
