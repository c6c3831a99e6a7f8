"""The seed's rotations (A1-A6, A8) and the conversions between the two shoulder forms."""

import numpy as np
import pinocchio as pin
import pytest

from pantomime.model import frames
from tests.conftest import random_states

ROUNDING = 1e-12  # double-precision rounding on unit-size quantities


def test_passive_matrices_are_the_transposed_active_rotations():
    phi, theta1, psi = 0.3, 1.1, -0.7
    Lambda = frames.LAMBDA_TU @ frames.lambda_psi(psi) @ frames.lambda_theta1(theta1) @ frames.lambda_phi(phi)
    np.testing.assert_allclose(Lambda.T, frames.R_i_u(phi, theta1, psi), atol=ROUNDING)
    assert np.linalg.det(frames.LAMBDA_TU) == pytest.approx(1.0)


def test_A18_upper_arm_axis_in_the_inertial_frame():
    phi, theta1, psi = 0.4, 0.9, 2.0
    x_u = frames.R_i_u(phi, theta1, psi)[:, 0]
    expected = [np.sin(theta1) * np.sin(phi), -np.sin(theta1) * np.cos(phi), np.cos(theta1)]  # (A18)
    np.testing.assert_allclose(x_u, expected, atol=ROUNDING)


def test_theta1_zero_points_the_arm_forward():
    np.testing.assert_allclose(frames.R_i_u(0.0, 0.0, 0.0)[:, 0], [0, 0, 1], atol=ROUNDING)


def test_euler_round_trip_away_from_gimbal_lock():
    rng = np.random.default_rng(3)
    for _ in range(200):
        e = np.array([rng.uniform(-np.pi, np.pi), rng.uniform(0.05, np.pi - 0.05), rng.uniform(-np.pi, np.pi)])
        back = frames.euler_from_rotation(frames.R_i_t(*e))
        np.testing.assert_allclose(frames.R_i_t(*back), frames.R_i_t(*e), atol=1e-12)
        np.testing.assert_allclose(back, e, atol=1e-9)


def test_quaternion_round_trip():
    rng = np.random.default_rng(4)
    for _ in range(50):
        R = pin.exp3(rng.standard_normal(3))
        np.testing.assert_allclose(frames.rotation_from_quaternion(frames.quaternion_from_rotation(R)), R, atol=1e-12)


def test_A8_angular_velocity_matches_pinocchio(euler_arm):
    """(A8): the upper arm's angular velocity in u, from the Euler rates, against Pinocchio."""
    model, data = euler_arm.model, euler_arm.data
    for q, v in random_states(euler_arm, 20, seed=5):
        phi, theta1, psi, _ = q
        dphi, dtheta1, dpsi, _ = v
        omega_u_A8 = np.array(
            [
                dphi * np.cos(theta1) + dpsi,
                -dphi * np.cos(psi) * np.sin(theta1) + dtheta1 * np.sin(psi),
                dphi * np.sin(psi) * np.sin(theta1) + dtheta1 * np.cos(psi),
            ]
        )
        pin.forwardKinematics(model, data, q, v)
        omega_world = data.oMi[3].rotation @ data.v[3].angular
        np.testing.assert_allclose(frames.R_i_u(phi, theta1, psi).T @ omega_world, omega_u_A8, atol=1e-12)


def test_spherical_and_euler_forms_have_the_same_kinematics(arm, euler_arm):
    for q_e, v_e in random_states(euler_arm, 30, seed=6):
        q_s = arm.q_from_euler(q_e)
        v_s = arm.v_from_euler_rates(q_e, v_e)
        np.testing.assert_allclose(arm.hand_position(q_s), euler_arm.hand_position(q_e), atol=1e-12)
        np.testing.assert_allclose(arm.euler_rates_from_v(q_s, v_s), v_e, atol=1e-9)
        pin.forwardKinematics(arm.model, arm.data, q_s, v_s)
        pin.forwardKinematics(euler_arm.model, euler_arm.data, q_e, v_e)
        np.testing.assert_allclose(
            pin.computeKineticEnergy(arm.model, arm.data, q_s, v_s),
            pin.computeKineticEnergy(euler_arm.model, euler_arm.data, q_e, v_e),
            rtol=1e-12,
        )


def test_gravity_points_down_the_x_axis(arm, euler_arm):
    for a in (arm, euler_arm):
        np.testing.assert_allclose(a.model.gravity.linear, [-9.81, 0, 0])


def test_rest_pose_hangs_the_arm(arm):
    hand = arm.hand_position(arm.rest_q())
    assert hand[0] < -0.7  # below the shoulder
    assert hand[2] > 0  # elbow bent forward (flexion is positive theta2)
