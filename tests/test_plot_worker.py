"""The command line's plot helpers draw exactly what drawing in-process would, and report failures."""

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from pantomime import InstructionSet, simulate
from pantomime.cli.plot_worker import PlotWorker

REPO = Path(__file__).resolve().parents[1]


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


def test_after_a_normal_close_no_thread_is_left_so_the_next_worker_forks_again(traj, tmp_path):
    for k in range(2):  # the demo: one PlotWorker after another
        with PlotWorker(2) as plots:
            assert plots._helper is not None  # forked: no writer thread of the previous one was left
            plots.submit("plot_angles", traj, tmp_path / f"{k}.png")
            plots.results()
        assert threading.active_count() == 1


def test_a_command_interrupted_while_plotting_exits_at_once(tmp_path):
    """Ctrl-C: the renderers are killed with jobs still in the pipe; exit must not wait for their writer thread."""
    script = (
        "from pathlib import Path\n"
        "from pantomime import InstructionSet, load_arm, simulate\n"
        "from pantomime.cli.plot_worker import PlotWorker\n"
        "arm = load_arm()\n"
        "from pantomime.sets import set_path\n"
        "traj = simulate(arm, InstructionSet.from_csv(set_path('reach')), 9.81, sample_rate=1000.0)\n"
        "try:\n"
        "    with PlotWorker(2) as plots:\n"
        "        for k in range(40):\n"
        f"            plots.submit('plot_muscles', traj, Path({str(tmp_path)!r}) / f'{{k}}.png')\n"
        "        raise KeyboardInterrupt\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )
    env = {**os.environ, "PANTOMIME_COMPILE_HELPER": "0", "PYTHONPATH": str(REPO)}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "interrupted", done.stderr
    assert not list(tmp_path.glob("*.tmp"))  # no figure left half-written


def test_a_helper_that_dies_is_reported_not_waited_for(traj, tmp_path):
    with PlotWorker(2) as plots:
        plots.submit("plot_hand", traj, tmp_path / "hand.png")
        plots._helper.kill()  # as the out-of-memory killer would
        with pytest.raises(ChildProcessError, match="plot helper process ended unexpectedly"):
            plots.results()
