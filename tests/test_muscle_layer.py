"""Muscle kinematics and forces: finite-difference Jacobians and the virtual-work identity."""

import numpy as np
import pinocchio as pin

from pantomime.physics.statics import moment_arms
from tests.conftest import random_states

FD_STEP = 1e-6  # [rad] central differences: truncation ~1e-12, rounding ~1e-10 m/rad
FD_TOL = 1e-8  # [m/rad] on moment arms of order 1e-2 m


def lengths(arm, q):
    pin.forwardKinematics(arm.model, arm.data, q, np.zeros(arm.nv))
    m = len(arm.muscle_names)
    return arm.muscles.state(arm.data, np.zeros(m), np.zeros(m))[0].length


def test_length_jacobian_matches_finite_differences(arm, euler_arm):
    for a in (arm, euler_arm):
        for q, _ in random_states(a, 10, seed=11):
            pin.forwardKinematics(a.model, a.data, q)
            pin.computeJointJacobians(a.model, a.data, q)
            J = a.muscles.length_jacobian(a.data)
            fd = np.empty_like(J)
            for k in range(a.nv):
                dq = np.zeros(a.nv)
                dq[k] = FD_STEP
                plus = lengths(a, pin.integrate(a.model, q, dq))
                minus = lengths(a, pin.integrate(a.model, q, -dq))
                fd[:, k] = (plus - minus) / (2 * FD_STEP)
            np.testing.assert_allclose(J, fd, atol=FD_TOL)


def test_point_velocities_match_finite_differences(arm):
    layer = arm.muscles
    for q, v in random_states(arm, 10, seed=12):
        pin.forwardKinematics(arm.model, arm.data, q, v)
        xd = layer.points_world_velocity(arm.data)
        pin.forwardKinematics(arm.model, arm.data, pin.integrate(arm.model, q, v * FD_STEP))
        plus = layer.points_world(arm.data)
        pin.forwardKinematics(arm.model, arm.data, pin.integrate(arm.model, q, -v * FD_STEP))
        minus = layer.points_world(arm.data)
        np.testing.assert_allclose(xd, (plus - minus) / (2 * FD_STEP), atol=1e-8)


def test_length_rate_is_jacobian_times_velocity(arm):
    m = len(arm.muscle_names)
    for q, v in random_states(arm, 10, seed=13):
        pin.forwardKinematics(arm.model, arm.data, q, v)
        pin.computeJointJacobians(arm.model, arm.data, q)
        state, _, _ = arm.muscles.state(arm.data, np.zeros(m), np.zeros(m))
        np.testing.assert_allclose(state.length_rate, arm.muscles.length_jacobian(arm.data) @ v, atol=1e-12)


def test_virtual_work_identity_and_fext_equivalence(arm, euler_arm):
    """tau . qdot = -sum f_j dL_j/dt, and the fext route of ABA equals tau = -dL/dq^T f."""
    for a in (arm, euler_arm):
        m = len(a.muscle_names)
        rng = np.random.default_rng(14)
        for q, v in random_states(a, 10, seed=15):
            lam = rng.uniform(2.5, 4.5, m)
            pin.forwardKinematics(a.model, a.data, q, v)
            state, _, unit = a.muscles.state(a.data, lam, np.zeros(m))
            assert state.tension.max() > 0
            tau = moment_arms(a, q) @ state.tension
            np.testing.assert_allclose(tau @ v, -state.tension @ state.length_rate, atol=1e-12)
            pin.forwardKinematics(a.model, a.data, q, v)
            wrenches = a.muscles.joint_wrenches(a.data, a.muscles.point_forces(state.tension, unit))
            fext = pin.StdVec_Force()
            for jid in range(a.model.njoints):
                fext.append(pin.Force(wrenches.get(jid, np.zeros(6))))
            a_fext = pin.aba(a.model, a.data, q, v, np.zeros(a.nv), fext).copy()
            a_tau = pin.aba(a.model, a.data, q, v, tau).copy()
            np.testing.assert_allclose(a_fext, a_tau, atol=1e-9 * max(1.0, np.abs(a_tau).max()))


def test_tension_law(arm):
    """f = max(0, F(s) + c s_dot) for a taut cord; a slack cord (s <= 0) carries nothing."""
    layer = arm.muscles
    m = len(arm.muscle_names)
    q = arm.rest_q()
    pin.forwardKinematics(arm.model, arm.data, q, np.zeros(arm.nv))
    L0 = layer.state(arm.data, np.zeros(m), np.zeros(m))[0].length
    lam_taut = (0.01 - L0 + layer.slack_length) / layer.horn_radius  # stretch 1 cm
    state = layer.state(arm.data, lam_taut, np.full(m, 0.1))[0]
    np.testing.assert_allclose(state.stretch, 0.01, atol=1e-14)
    np.testing.assert_allclose(state.stretch_rate, layer.horn_radius * 0.1, atol=1e-14)
    np.testing.assert_allclose(
        state.tension, layer.elastic_force(state.stretch) + layer.damping * layer.horn_radius * 0.1
    )
    # spooling out fast enough drives the damper below zero: clipped at zero, never pushes
    assert np.all(layer.state(arm.data, lam_taut, np.full(m, -1e4))[0].tension == 0.0)
    slack = layer.state(arm.data, lam_taut - 0.02 / layer.horn_radius, np.full(m, 10.0))[0]
    assert np.all(slack.stretch < 0) and np.all(slack.tension == 0.0)


def test_spooling_shortens_the_muscle(arm):
    """Increasing lambda shortens the rest length: stretch and tension grow."""
    layer = arm.muscles
    m = len(arm.muscle_names)
    pin.forwardKinematics(arm.model, arm.data, arm.rest_q(), np.zeros(arm.nv))
    low = layer.state(arm.data, np.full(m, 3.0), np.zeros(m))[0]
    high = layer.state(arm.data, np.full(m, 3.5), np.zeros(m))[0]
    np.testing.assert_allclose(high.stretch - low.stretch, 0.5 * layer.horn_radius)
    assert np.all(high.tension >= low.tension)
