"""Failing loudly, and trajectory files."""

import re

import numpy as np
import pytest

from pantomime import InstructionSet, SimulationError, load_arm
from pantomime.sets import set_path
from pantomime.simulation import simulate
from pantomime.trajectory import Trajectory


def test_trajectory_csv_round_trip(arm, tmp_path):
    traj = simulate(arm, InstructionSet.from_csv(set_path("reach")), 9.81, duration=0.5)
    path = traj.to_csv(tmp_path / "reach.csv")
    text = path.read_text()
    assert "# format: pantomime-trajectory/1" in text and "hand_x [m]" in text and "tension_BRA [N]" in text
    back = Trajectory.from_csv(path)
    np.testing.assert_allclose(back.hand, traj.hand, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(back.tension, traj.tension, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(back.q, traj.q, rtol=1e-11, atol=1e-13)
    assert back.muscle_names == traj.muscle_names
    assert back.metadata["status"] == "completed"


def test_over_stretched_tubing_stops_the_run_and_keeps_the_motion(tmp_path, rest_lambdas):
    """A tubing pulled past 250 % stops the prediction with time, muscle and value."""
    from tests.test_model_files import write_pair

    # a very soft tubing on DELT2: the same spooling stretches it beyond its limit
    urdf, muscles = write_pair(
        tmp_path,
        muscles_edit=lambda s: s.replace(
            'tubing = { colour = "gold", rest_length = 0.10, damping = 3.16 }\ncord_length = 0.1667',
            'tubing = { colour = "soft", rest_length = 0.01, k = 0.5, k_measured_at = 0.19, damping = 0.0 }\n'
            "cord_length = 0.2557",
        ),
    )
    arm = load_arm(urdf, muscles)
    lam = rest_lambdas.copy()
    lam[1] += 2.0
    ins = InstructionSet(np.array([0.0, 1.0, 2.0]), arm.muscle_names, np.vstack([rest_lambdas, lam, lam]))
    with pytest.raises(SimulationError, match=r"muscle 'DELT2' is stretched \d+ %") as info:
        simulate(arm, ins, 9.81)
    partial = info.value.trajectory
    assert partial is not None and 0 < partial.t[-1] < 2.0
    assert partial.metadata["status"].startswith("failed")
    failed_at = float(re.search(r"t = ([0-9.]+) s", str(info.value)).group(1))
    assert failed_at == pytest.approx(info.value.time, abs=1e-6)  # the message prints 6 decimals
