"""Whole predictions: Appendix A against the core (Pinocchio ABA), and the bundled arm's
departure from the seed's idealisation; muscle torques of (2) against the core's mapping."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pantomime import load_arm
from pantomime.derivations import appendix_a as aa
from pantomime.simulation import simulate
from tests.appendix_a.predictions import appendix_a_hand_path, start_pose, wiggle_set

DURATION = 5.0  # [s] the prediction span
TOLERANCE = 1e-8  # integrator tolerance on both sides; measured error ~1e-9 m, far below the bound
HAND_BOUND = 1e-6  # [m] the bound on the hand-path difference
TORQUE_AGREE = 1e-9  # relative: the 5-point difference of the path length is good to ~1e-12 m/rad


@pytest.mark.slow
@pytest.mark.parametrize("gravity", [9.81, 0.0])
def test_prediction_matches_appendix_a(seed_arm, gravity):
    instructions = wiggle_set(seed_arm, gravity, DURATION)
    core = simulate(seed_arm, instructions, gravity, tol=TOLERANCE, q0=start_pose(seed_arm, gravity))
    assert np.all(core.stop_penetration == 0.0), "a stop was touched: Appendix A has no stops"
    assert np.all(core.stretch > 0.0), "a muscle went slack"
    hand, min_stretch = appendix_a_hand_path(seed_arm, instructions, gravity, core.t, TOLERANCE)
    assert min_stretch > 0.0
    moved = np.max(np.linalg.norm(core.hand - core.hand[0], axis=1))
    difference = np.max(np.linalg.norm(hand - core.hand, axis=1))
    print(
        f"\n{gravity} m/s^2: hand moved up to {1e3 * moved:.1f} mm; Appendix A vs Pinocchio "
        f"max hand difference over {DURATION} s: {difference:.2e} m"
    )
    assert moved > 0.01  # [m] a real motion, not a hold
    assert difference <= HAND_BOUND


def test_muscle_torques_of_equation_2_match_the_core(seed_arm):
    """(2) with finite-difference d(Delta l)/dq against tau = -dL/dq^T f of the core, and the
    full right-hand side (the core's external wrenches through ABA) against Appendix A."""
    from pantomime.instructions import InstructionSet
    from pantomime.physics.dynamics import ArmDynamics

    model, data = seed_arm.model, seed_arm.data
    p = aa.parameters_from_model(model, g=9.81)
    paths = aa.MusclePaths.from_muscles(seed_arm.muscle_file.muscles)
    rng = np.random.default_rng(11)
    lam = np.full(12, 3.0)  # [rad] nearly fully spooled: every muscle taut near the rest pose
    dyn = ArmDynamics(seed_arm, InstructionSet.constant(seed_arm.muscle_names, lam, 1.0), 9.81)
    for _ in range(30):
        q = start_pose(seed_arm, 9.81) + rng.uniform(-0.3, 0.3, 4)
        v = rng.normal(0.0, 1.0, 4)
        pin.forwardKinematics(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        state, _, _ = seed_arm.muscles.state(data, lam, np.zeros(12))
        assert np.all(state.stretch > 0)
        core_tau = -seed_arm.muscles.length_jacobian(data).T @ state.tension
        ours = paths.torques(p, q, lam)
        np.testing.assert_allclose(ours, core_tau, rtol=0, atol=TORQUE_AGREE * np.abs(core_tau).max())
        _, ydot = dyn.derivative(0.5, q, dyn.initial_y(v, lam))
        expected = aa.accelerations(p, q, v, ours)
        np.testing.assert_allclose(ydot[:4], expected, rtol=0, atol=TORQUE_AGREE * np.abs(expected).max() * 10)


def idealised(arm):
    """The arm with its link inertias projected onto the seed's idealisation (in place)."""
    p = aa.parameters_from_model(arm.model, strict=False)
    upper = arm.model.frames[arm.upper_arm_frame]
    psi_joint, elbow = upper.parentJoint, arm.elbow_joint
    Iu = np.diag([p.I_1u, p.I_2u - p.M_u * p.R_ucm**2, p.I_3u - p.M_u * p.R_ucm**2])
    arm.model.inertias[psi_joint] = upper.placement.act(pin.Inertia(p.M_u, np.array([p.R_ucm, 0, 0]), Iu))
    arm.model.inertias[elbow] = pin.Inertia(p.M_f, np.array([p.R_fcm, 0, 0]), np.diag([p.I_1f, p.I_2f, p.I_3f]))
    return arm


DEPARTURE_DURATION = 2.0  # [s]
DEPARTURE_BOUND = 0.05  # [m] loose: the servos move the products of inertia by ~1 % of I_2u


@pytest.mark.slow
def test_bundled_arm_departure_from_the_seed_idealisation():
    """How far the bundled arm (off-axis humerus servos) predicts from its seed idealisation."""
    bundled = load_arm(shoulder="euler")
    ideal = idealised(load_arm(shoulder="euler"))
    q0 = start_pose(bundled, 9.81)
    instructions = wiggle_set(bundled, 9.81, DEPARTURE_DURATION)
    a = simulate(bundled, instructions, 9.81, q0=q0, tol=1e-8)
    b = simulate(ideal, instructions, 9.81, q0=q0, tol=1e-8)
    departure = np.max(np.linalg.norm(a.hand - b.hand, axis=1))
    moved = np.max(np.linalg.norm(a.hand - a.hand[0], axis=1))
    print(
        f"\nbundled arm vs its seed idealisation over {DEPARTURE_DURATION} s: max hand difference "
        f"{1e3 * departure:.3f} mm (hand moved up to {1e3 * moved:.1f} mm)"
    )
    assert 0.0 < departure < DEPARTURE_BOUND
