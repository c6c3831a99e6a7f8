"""Inverse kinematics: the hand follows the target, the swivel criterion holds, bad targets are refused."""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.design.inverse_kinematics import ArmGeometry, solve_hand_path
from pantomime.design.joint_path import quintic_spline
from pantomime.design.targets import hand_key_poses
from pantomime.errors import DesignError
from pantomime.model import frames
from pantomime.physics.bone_stops import Stops
from pantomime.physics.gravity import as_gravity

HAND_TOLERANCE = 1e-9  # [m] the closed-form solution reproduces the hand at the samples (rounding)
ONE_G = as_gravity(9.81)


def _reach(arm, to, duration=2.0):
    start = arm.hand_position(arm.rest_q())
    target = hand_key_poses(np.array([0.0, duration]), np.array([start, to]))
    t = np.linspace(0, duration, 101)
    return t, quintic_spline(target.t, target.hand, (True, True))(t)


def _hands(arm, path, t):
    q, _, _ = path.state(t)
    return np.array([arm.hand_position(qk) for qk in q])


def test_elbow_angle_from_distance_inverts_forward_kinematics(arm):
    geometry = ArmGeometry.of(arm)
    theta2 = np.linspace(0.05, 2.5, 9)
    distance = np.linalg.norm(geometry.hand(theta2), axis=1)
    np.testing.assert_allclose(geometry.elbow_angle(distance), theta2, atol=1e-9)
    assert geometry.reach_range()[1] == pytest.approx(0.7334, abs=1e-4)  # upper arm 0.2904 + forearm 0.443 m


def test_hand_path_is_followed_and_starts_from_the_rest_pose(arm):
    t, hand = _reach(arm, np.array([-0.3, 0.15, 0.5]))
    rest_R = frames.R_i_u(*arm.rest_euler[:3])
    path = solve_hand_path(arm, t, hand, ONE_G, start_pose=rest_R)
    np.testing.assert_allclose(_hands(arm, path, t), hand, atol=HAND_TOLERANCE)
    np.testing.assert_allclose(path.R_i_u(t[:1])[0], rest_R, atol=1e-12)
    margin = Stops(arm).clearance(path.R_i_u(t), path.theta2(t)).min()
    assert margin > 0.0


def test_elbow_down_puts_the_elbow_lower_than_any_other_swivel(arm):
    t, hand = _reach(arm, np.array([-0.2, 0.2, 0.55]))
    down = solve_hand_path(arm, t, hand, ONE_G, swivel="elbow-down")
    elbow = arm.model.jointPlacements[arm.elbow_joint].translation
    heights = {}
    for swivel in ("elbow-down", 0.3, -0.3):
        path = down if swivel == "elbow-down" else solve_hand_path(arm, t, hand, ONE_G, swivel=swivel)
        q, _, _ = path.state(t[-1:])
        heights[swivel] = (frames.rotation_from_quaternion(q[0, :4]) @ elbow)[0]
    assert heights["elbow-down"] < heights[0.3] and heights["elbow-down"] < heights[-0.3]
    # a fixed swivel of +0.3 rad from elbow-down, and its mirror: the elbow rises about equally (5 %:
    # elbow-down is the lowest point of a smooth circle, so +/-0.3 rad differ at third order only)
    assert heights[0.3] == pytest.approx(heights[-0.3], rel=0.05)


def test_unreachable_hand_targets_are_refused_with_their_times(arm):
    t, hand = _reach(arm, np.array([0.0, 0.0, 1.0]))  # 1 m away: the arm reaches 0.733 m
    with pytest.raises(DesignError, match=r"out of this arm's reach \(0\.2\d\d-0\.733 m.*at t = 1\.\d\d-2\.00 s"):
        solve_hand_path(arm, t, hand, ONE_G)


def test_hand_targets_only_reachable_past_the_stops_are_refused(arm):
    # behind the back and up: the shoulder cone forbids it whatever the swivel
    t, hand = _reach(arm, np.array([0.2, 0.0, -0.5]))
    with pytest.raises(DesignError, match="no elbow swivel keeps the humerus .* inside the shoulder's bone stops"):
        solve_hand_path(arm, t, hand, ONE_G)


def test_a_straight_arm_target_is_refused_by_the_elbow_margin(arm):
    full = ArmGeometry.of(arm).reach_range()[1]
    t, hand = _reach(arm, np.array([0.0, 0.0, 0.9995 * full]))
    with pytest.raises(DesignError, match="needs the elbow within 5.0 deg of its limits"):
        solve_hand_path(arm, t, hand, ONE_G)
