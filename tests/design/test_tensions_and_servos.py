"""Tension distribution (QP and stiffness LMI), the stiffness decomposition, and the servo inversion."""

from __future__ import annotations

import numpy as np
import pytest

from pantomime import holding_angles
from pantomime.design.designer import tension_limits
from pantomime.design.servo_commands import servo_plan, stretch_carrying
from pantomime.design.stiffness import stiffness_terms
from pantomime.design.tensions import distribute_tensions
from pantomime.errors import DesignError
from pantomime.physics.statics import gravity_torque, moment_arms

BALANCE = 1e-9  # [N m] torque balance the issue asks of the QP's tensions
STIFFNESS_AGREEMENT = 1e-6  # [N m/rad] decomposition vs statics' finite differences (steps 1e-6 rad)
FORWARD_REACH = np.radians([-90.0, 45.0, 180.0, 60.0])  # the unstable pose in 1 g at 2 N


def _slope(arm):
    layer = arm.muscles
    return lambda f: layer.elastic_stiffness(layer.stretch_for_force(f))


def _hold_problem(arm, euler, pretension=2.0):
    q = arm.q_from_euler(euler)
    A = moment_arms(arm, q)
    tau = gravity_torque(arm, q, 9.81)
    lower, upper = tension_limits(arm, pretension)
    terms = stiffness_terms(arm, q, np.array([-9.81, 0.0, 0.0]))
    return q, A, tau, lower, upper, terms


@pytest.mark.parametrize("euler", [None, FORWARD_REACH], ids=["rest", "forward reach"])
def test_the_stiffness_parts_add_up_to_the_statics_stiffness(arm, euler):
    euler = arm.rest_euler if euler is None else euler
    q = arm.q_from_euler(euler)
    hold = holding_angles(arm, q)
    terms = stiffness_terms(arm, q, np.array([-9.81, 0.0, 0.0]))
    K = terms.matrix(hold.tension, arm.muscles.elastic_stiffness(hold.stretch))
    np.testing.assert_allclose(K, hold.stiffness, atol=STIFFNESS_AGREEMENT)


@pytest.mark.parametrize("objective", ["min-tension", "min-tension-rate"])
def test_tensions_balance_the_torque_and_keep_the_floor(arm, objective):
    rng = np.random.default_rng(5)
    poses = [arm.rest_euler + np.array([0.0, -0.4 * s, 0.2 * s, 0.6 * s]) for s in np.linspace(0, 1, 12)]
    q = [arm.q_from_euler(p) for p in poses]
    A = np.array([moment_arms(arm, qk) for qk in q])
    tau = np.array([gravity_torque(arm, qk, 9.81) for qk in q]) + 0.05 * rng.standard_normal((12, 4))
    lower, upper = tension_limits(arm, 2.0)
    plan = distribute_tensions(np.linspace(0, 1.1, 12), A, tau, lower, upper, arm.muscle_names, objective)
    assert plan.balance <= BALANCE
    assert np.abs(np.einsum("kij,kj->ki", A, plan.tension) - tau).max() <= BALANCE
    assert plan.tension.min() >= 2.0 - 1e-12 and np.all(plan.tension <= upper + 1e-12)


def test_the_stiffness_margin_stabilises_the_forward_reach_that_the_least_tensions_do_not(linear_arm):
    # Hooke's-law tubing (tests/data/muscles_linear_k.toml): on the bundled arm's nonlinear
    # tubing the stiff toe already holds this pose stably at 0.5 N (issue 12), and the
    # margin has nothing to add; this checks that the margin repairs an unstable hold.
    arm = linear_arm
    q, A, tau, lower, upper, terms = _hold_problem(arm, FORWARD_REACH, pretension=0.5)
    args = (np.zeros(1), A[None], tau[None], lower, upper, arm.muscle_names, "min-tension", [terms])
    least = distribute_tensions(*args, margin=None, elastic_stiffness=_slope(arm))
    stable = distribute_tensions(*args, margin=0.2, elastic_stiffness=_slope(arm))
    assert not stable.unstable.any()
    assert stable.min_eigenvalue[0] >= 0.2 - 1e-6
    assert stable.balance <= BALANCE and stable.tension.min() >= 0.5 - 1e-12
    assert least.min_eigenvalue[0] < stable.min_eigenvalue[0]


def test_an_unreachable_margin_gives_the_most_stable_tensions_and_says_so(arm):
    q, A, tau, lower, upper, terms = _hold_problem(arm, FORWARD_REACH)
    plan = distribute_tensions(np.zeros(1), A[None], tau[None], lower, upper, arm.muscle_names, "min-tension",
                               [terms], margin=5.0, elastic_stiffness=_slope(arm))  # fmt: skip
    assert plan.unstable[0]
    assert 0.0 < plan.min_eigenvalue[0] < 5.0


def test_torques_beyond_the_servos_are_refused_with_time_joint_and_muscles(arm):
    q, A, tau, lower, upper, _ = _hold_problem(arm, arm.rest_euler)
    huge = tau + np.array([0.0, 0.0, 0.0, 30.0])  # 30 N m at the elbow
    with pytest.raises(DesignError, match=r"t = 0.50 s: torque 3 \(elbow\) short by .* at their limit: .*BRA"):
        distribute_tensions(np.array([0.0, 0.5]), np.array([A, A]), np.array([tau, huge]), lower, upper,
                            arm.muscle_names)  # fmt: skip


def test_stretch_inversion_keeps_the_tension_law_over_every_interval(arm):
    layer = arm.muscles
    t = np.linspace(0.0, 1.0, 51)
    f = 5.0 + 3.0 * np.sin(2 * np.pi * t)[:, None] * np.linspace(0.5, 1.5, 12)
    s = stretch_carrying(layer, t, f)
    h = np.diff(t)[:, None]
    average = 0.5 * (layer.elastic_force(s[1:]) + layer.elastic_force(s[:-1])) + layer.damping * np.diff(s, axis=0) / h
    np.testing.assert_allclose(average, 0.5 * (f[1:] + f[:-1]), atol=1e-10)
    np.testing.assert_allclose(layer.elastic_force(s[0]), f[0], atol=1e-12)


def test_stretch_inversion_for_a_cubic_set_keeps_the_law_at_every_sample_with_the_spline_rates(arm):
    """A ``cubic`` set: F(s_k) + c s_dot_k = f_k, s_dot the true path rate plus the spline's horn rate."""
    from scipy.interpolate import CubicSpline

    layer = arm.muscles
    t = np.linspace(0.0, 1.0, 51)
    f = 5.0 + 3.0 * np.sin(2 * np.pi * t)[:, None] * np.linspace(0.5, 1.5, 12)
    L = 0.3 + 0.02 * np.cos(3 * t)[:, None] * np.ones(12)  # [m] a made-up path, and its rate
    Ld = -0.06 * np.sin(3 * t)[:, None] * np.ones(12)
    s = stretch_carrying(layer, t, f, "cubic", L, Ld)
    lam = (s - L + layer.slack_length) / layer.horn_radius  # what the set says (servo_plan)
    s_dot = Ld + layer.horn_radius * CubicSpline(t, lam)(t, 1)  # how the prediction reads it
    np.testing.assert_allclose(layer.elastic_force(s) + layer.damping * s_dot, f, atol=1e-9)
    with pytest.raises(ValueError, match="path lengths"):
        stretch_carrying(layer, t, f, "cubic")


def test_servo_limits_are_reported_by_muscle_and_time(arm):
    q = np.repeat(arm.rest_q()[None], 3, axis=0)
    v = np.zeros((3, 4))
    f = np.array([[2.0] * 12, [2.0] * 12, [90.0] + [2.0] * 11])  # DELT1 jumps to 90 N in 0.02 s
    plan = servo_plan(arm, np.array([0.0, 0.02, 0.04]), q, v, f)
    assert any(line.startswith("DELT1: horn faster than the servo can slew") for line in plan.violations)
