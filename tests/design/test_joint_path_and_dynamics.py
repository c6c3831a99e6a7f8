"""The joint path's states and the inverse dynamics, against finite differences and a hand derivation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pantomime import load_arm
from pantomime.design.inverse_dynamics import muscle_torques
from pantomime.design.joint_path import JointPath
from pantomime.model import frames
from pantomime.physics.gravity import as_gravity
from tests.conftest import data_file

DERIVATIVE_STEP = 1e-5  # [s] central differences of the path
DERIVATIVE_TOLERANCE = 1e-6  # [rad/s, rad/s^2] quintic spline derivatives vs differences (error ~ step^2)
ID_TOLERANCE = 1e-10  # [N m] RNEA vs the hand-derived planar two-link torques (rounding)


def _wavy_path(arm, at_rest=(True, True)):
    t = np.linspace(0.0, 2.0, 41)
    rest = frames.R_i_u(*arm.rest_euler[:3])
    R = np.array([rest @ pin.exp3(np.array([0.3, -0.5, 0.8]) * np.sin(1.3 * tk)) for tk in t])
    return JointPath.from_samples(t, R, 0.3 + 0.8 * np.sin(0.9 * t) ** 2, at_rest)


def test_path_rates_are_the_derivatives_of_its_poses(arm):
    path = _wavy_path(arm, at_rest=(False, False))
    t = np.array([0.37, 0.9, 1.51])
    q, v, a = path.state(t)
    qp, vp, _ = path.state(t + DERIVATIVE_STEP)
    qm, vm, _ = path.state(t - DERIVATIVE_STEP)
    for k in range(t.size):
        v_fd = pin.difference(arm.model, qm[k], qp[k]) / (2 * DERIVATIVE_STEP)
        # difference() is in the tangent at qm; at second order it is the tangent at q
        np.testing.assert_allclose(v[k], v_fd, atol=DERIVATIVE_TOLERANCE)
        # [rad/s^2]: rounding ~1e-16 / 1e-5 s = 1e-11 and truncation h^2 / 6 x the jerk's rate ~1e-9;
        # 1e-5 leaves room while a missing term would be >= 1e-2
        np.testing.assert_allclose(a[k], (vp[k] - vm[k]) / (2 * DERIVATIVE_STEP), atol=1e-5)


def test_path_goes_through_its_samples_and_rests_at_its_ends(arm):
    path = _wavy_path(arm)
    q, v, a = path.state(np.array([0.0, 0.55, 2.0]))
    R = frames.rotation_from_quaternion(q[1, :4]) @ frames.LAMBDA_TU
    rest = frames.R_i_u(*arm.rest_euler[:3])
    np.testing.assert_allclose(R, rest @ pin.exp3(np.array([0.3, -0.5, 0.8]) * np.sin(1.3 * 0.55)), atol=1e-12)
    for k in (0, 2):
        np.testing.assert_allclose(v[k], 0.0, atol=1e-12)
        np.testing.assert_allclose(a[k], 0.0, atol=1e-12)


def test_a_path_turning_too_far_is_refused(arm):
    t = np.linspace(0, 1, 11)
    R = np.array([pin.exp3(np.array([0.0, 0.0, 3.0 * tk])) for tk in t])
    with pytest.raises(ValueError, match="turns .* deg from its first pose"):
        JointPath.from_samples(t, R, np.full(t.size, 0.5))


def _planar_two_link(arm, theta2, rates, accels):
    """Torques about the common axis x_t from the textbook two-link formulas (Craig, ch. 6)."""
    model = arm.model
    upper, fore = model.inertias[arm.shoulder_joint], model.inertias[arm.elbow_joint]
    l1 = float(np.linalg.norm(model.jointPlacements[arm.elbow_joint].translation))
    m1, m2 = upper.mass, fore.mass
    r1 = float(np.linalg.norm(upper.lever))  # upper-arm centre of mass from the shoulder, on its axis
    c2 = float(fore.lever[0])  # forearm centre of mass from the elbow, along x_f
    # moments about the joint axes (x_t for the upper arm, z_f for the forearm) through the joints
    I1 = float(upper.inertia[0, 0]) + m1 * r1**2
    I2 = float(fore.inertia[2, 2]) + m2 * c2**2
    d1, d2 = rates
    a1, a2 = accels
    h = m2 * l1 * c2
    tau1 = (I1 + I2 + m2 * l1**2 + 2 * h * np.cos(theta2)) * a1 + (I2 + h * np.cos(theta2)) * a2
    tau1 -= h * np.sin(theta2) * (2 * d1 * d2 + d2**2)
    tau2 = (I2 + h * np.cos(theta2)) * a1 + I2 * a2 + h * np.sin(theta2) * d1**2
    return tau1, tau2


def test_inverse_dynamics_of_a_planar_two_link_motion_matches_the_hand_derivation():
    """The seed's planar reduction: phi, psi still (psi = 0), theta1 and theta2 about one axis, 0 g."""
    arm = load_arm(data_file("seed_arm.urdf"), data_file("seed_muscles.toml"))
    assert np.allclose(arm.model.inertias[arm.elbow_joint].lever[1:], 0.0)  # the seed's centre of mass on x_f
    rng = np.random.default_rng(3)
    zero_g = as_gravity(0.0)
    for _ in range(5):
        phi, theta1, theta2 = rng.uniform(-1, 1), rng.uniform(0.3, 2.8), rng.uniform(0.1, 2.4)
        rates, accels = rng.normal(size=2), rng.normal(size=2)
        euler = np.array([phi, theta1, 0.0, theta2])
        q = arm.q_from_euler(euler)
        # with psi = 0 the theta1 axis x' is x_t, and the elbow turns about z_u = x_t too
        v = np.array([rates[0], 0.0, 0.0, rates[1]])
        a = np.array([accels[0], 0.0, 0.0, accels[1]])
        tau = muscle_torques(arm, np.zeros(1), q[None], v[None], a[None], zero_g)[0]
        tau1, tau2 = _planar_two_link(arm, theta2, rates, accels)
        assert tau[0] == pytest.approx(tau1, abs=ID_TOLERANCE)
        assert tau[3] == pytest.approx(tau2, abs=ID_TOLERANCE)


def test_inverse_dynamics_adds_the_bursa_friction_and_the_gravity_setting(arm, tmp_path):
    q, v, a = _wavy_path(arm, (False, False)).state(np.array([0.7]))
    base = muscle_torques(arm, np.zeros(1), q, v, a, as_gravity(0.0))[0]
    damped_urdf = tmp_path / "arm.urdf"
    text = (arm.urdf_path).read_text()
    text = text.replace('<dynamics damping="0.0" friction="0.0"/>', '<dynamics damping="0.05" friction="0.0"/>')
    damped_urdf.write_text(text)
    damped = load_arm(damped_urdf, arm.muscles_path)
    tau = muscle_torques(damped, np.zeros(1), q, v, a, as_gravity(0.0))[0]
    np.testing.assert_allclose(tau - base, 0.05 * v[0], atol=1e-12)  # the muscles also overcome -d v
    g = np.array([-9.81, 0.0, 0.0])
    with_g = muscle_torques(arm, np.zeros(1), q, np.zeros((1, 4)), np.zeros((1, 4)), as_gravity(g))[0]
    data = arm.model.createData()
    arm.model.gravity.linear = g
    np.testing.assert_allclose(with_g, pin.computeGeneralizedGravity(arm.model, data, q[0]), atol=1e-12)
