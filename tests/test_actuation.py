"""The default muscle set drives every degree of freedom both ways and holds the arm in 1 g."""

import numpy as np
import pytest

from pantomime import InstructionSet, StaticsError, holding_angles
from pantomime.model.poses import euler_from_anatomical
from pantomime.physics.statics import gravity_torque, moment_arms, spanning_margin
from pantomime.simulation import simulate

HOLD_TOL = 1e-6  # [m] hand drift over 2 s when held: integration error, not motion


def working_grid(arm, n=(5, 3, 3, 3)):
    ranges = arm.muscle_file.working_range
    for e in np.linspace(*ranges["elevation"], n[0]):
        for p in np.linspace(*ranges["plane"], n[1]):
            for tw in np.linspace(*ranges["twist"], n[2]):
                for t2 in np.linspace(*ranges["theta2"], n[3]):
                    yield (e, p, tw, t2), arm.q_from_euler(euler_from_anatomical(arm.rest_euler, e, p, tw, t2))


def test_moment_arms_positively_span_torque_space_over_the_working_range(arm):
    margins = []
    for pose, q in working_grid(arm):
        margin = spanning_margin(moment_arms(arm, q))
        assert margin > 0, f"the muscles cannot drive every direction at pose {np.round(pose, 3)}"
        margins.append(margin)
    print(
        f"\npositive-spanning margin over {len(margins)} poses: min {min(margins):.4f}, median {np.median(margins):.4f}"
    )


def test_spanning_margin_detects_a_missing_antagonist(arm):
    A = moment_arms(arm, arm.rest_q())
    flexors_only = A[:, A[3] > 0]  # drop every elbow extensor
    assert spanning_margin(flexors_only) == 0.0


def test_holding_in_1g_at_rest(arm):
    hold = holding_angles(arm, arm.rest_q(), 9.81, pretension=5.0)
    assert np.all(hold.tension >= 5.0 - 1e-9)
    assert hold.residual < 1e-9
    lo, hi = arm.muscles.servo_range.T
    assert np.all((hold.lam >= lo) & (hold.lam <= hi))
    np.testing.assert_allclose(
        moment_arms(arm, arm.rest_q()) @ hold.tension, gravity_torque(arm, arm.rest_q(), 9.81), atol=1e-9
    )
    traj = simulate(arm, InstructionSet.constant(arm.muscle_names, hold.lam, 2.0), 9.81, tol=1e-9)
    drift = np.linalg.norm(traj.hand - traj.hand[0], axis=1).max()
    assert drift < HOLD_TOL, f"the held arm moved {drift:.3g} m"


def test_holding_an_elevated_pose(arm):
    q = arm.q_from_euler(euler_from_anatomical(arm.rest_euler, 0.8, 0.5, 0.0, 1.0))
    hold = holding_angles(arm, q, 9.81)
    traj = simulate(arm, InstructionSet.constant(arm.muscle_names, hold.lam, 1.0), 9.81, q0=q, tol=1e-9)
    assert np.linalg.norm(traj.hand - traj.hand[0], axis=1).max() < HOLD_TOL


def test_impossible_holding_is_reported(arm):
    with pytest.raises(StaticsError, match="outside their range"):
        holding_angles(arm, arm.rest_q(), 9.81, pretension=1e4)  # tubing would stretch ~20 m
