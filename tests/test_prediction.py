"""Physical checks of whole predictions: energy, convergence, manifold, shoulder forms."""

import numpy as np
import pytest

from pantomime import InstructionSet, holding_angles, load_arm
from pantomime.sets import set_path
from pantomime.simulation import simulate

ENERGY_DRIFT = 1e-8  # relative to |E0|, over 10 s (issue requirement)
BALANCE_TOL = 1e-6  # [J] energy balance with dampers and servos, at tol 1e-9
FORMS_TOL = 1e-6  # [m] spherical vs Euler hand paths over 2 s (issue requirement)
CONVERGED = 1e-6  # [m] hand-path change between the two tightest tolerances (issue)


@pytest.mark.slow
def test_energy_is_conserved_without_damping_linear_tubing(undamped_linear_files):
    """Damping off, servos still, gravity on, Hooke's-law tubing: T + U_g + U_e stays constant over 10 s."""
    arm = load_arm(*undamped_linear_files)
    hold = holding_angles(arm, arm.rest_q(), 9.81)
    q0 = arm.q_from_euler(arm.rest_euler + np.array([0.05, -0.05, 0.05, 0.1]))  # a swing, no stop touched
    traj = simulate(
        arm, InstructionSet.constant(arm.muscle_names, hold.lam, 10.0), 9.81, q0=q0, tol=1e-10, sample_rate=20
    )
    energy = traj.total_energy
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    print(f"\nrelative energy drift over 10 s: {drift:.2e} (kinetic energy peak {traj.energy['kinetic'].max():.3g} J)")
    assert traj.energy["kinetic"].max() > 1e-3, "the test must actually move the arm"
    assert traj.tension.min() > 0 and not traj.stop_events(), "keep the swing smooth (taut cords, no stops)"
    assert drift < ENERGY_DRIFT


@pytest.mark.slow
def test_energy_is_conserved_without_damping(undamped_files):
    """Damping off, servos still, gravity on: T + U_g + U_e stays constant over 10 s.

    U_e is the integral of the nonlinear tubing curve; the swing runs the cords up and
    down its toe (their slope changes by more than 10 %), so a U_e that was not the
    integral of the force the dynamics use would show.
    """
    arm = load_arm(*undamped_files)
    hold = holding_angles(arm, arm.rest_q(), 9.81)
    # a swing small enough that the 2 N cords stay taut on the steep toe, and no stop is touched
    q0 = arm.q_from_euler(arm.rest_euler + np.array([0.02, -0.02, 0.02, 0.04]))
    traj = simulate(
        arm, InstructionSet.constant(arm.muscle_names, hold.lam, 10.0), 9.81, q0=q0, tol=1e-10, sample_rate=20
    )
    energy = traj.total_energy
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    print(f"\nrelative energy drift over 10 s: {drift:.2e} (kinetic energy peak {traj.energy['kinetic'].max():.3g} J)")
    assert traj.energy["kinetic"].max() > 1e-3, "the test must actually move the arm"
    assert traj.tension.min() > 0 and not traj.stop_events(), "keep the swing smooth (taut cords, no stops)"
    assert not arm.muscles.tubing.linear.any(), "the bundled tubing law is nonlinear"
    slope = arm.muscles.elastic_stiffness(traj.stretch)  # [N/m] (samples, muscles)
    assert np.max(np.ptp(slope, axis=0) / slope.mean(axis=0)) > 0.1, "the swing must exercise the curve"
    assert drift < ENERGY_DRIFT


def test_energy_balance_with_dampers_and_servos(arm):
    """T + U - W_servo + E_dissipated is constant along a bundled motion (constant gravity)."""
    traj = simulate(arm, InstructionSet.from_csv(set_path("reach")), 9.81, duration=2.0, tol=1e-9)
    balance = traj.total_energy - traj.energy["servo_work"] + traj.energy["dissipated"]
    assert np.ptp(traj.energy["servo_work"]) > 1e-3 and traj.energy["dissipated"][-1] > 1e-4
    assert np.ptp(balance) < BALANCE_TOL
    assert np.all(np.diff(traj.energy["dissipated"]) >= -1e-12), "dampers never give energy back"


def test_quaternion_stays_unit(arm):
    traj = simulate(arm, InstructionSet.from_csv(set_path("wave")), 0.0, duration=3.0)
    norms = np.linalg.norm(traj.q[:, :4], axis=1)
    assert np.max(np.abs(norms - 1.0)) < 1e-12


def test_spherical_and_euler_forms_agree(arm, euler_arm):
    """Away from theta1 = 0 both forms predict the same hand path (2 s of the reach)."""
    instructions = InstructionSet.from_csv(set_path("reach"))
    paths = []
    for a in (arm, euler_arm):
        traj = simulate(a, instructions, 9.81, duration=2.0, tol=1e-11)
        assert np.all(np.abs(np.sin(traj.euler[:, 1])) > 0.3), "stay away from the Euler singularity"
        paths.append(traj.hand)
    gap = np.linalg.norm(paths[0] - paths[1], axis=1).max()
    print(f"\nspherical vs Euler hand paths: max {gap:.2e} m")
    assert gap < FORMS_TOL


@pytest.mark.slow
def test_tightening_the_tolerance_converges(arm):
    instructions = InstructionSet.from_csv(set_path("reach"))
    hands = {tol: simulate(arm, instructions, 9.81, duration=5.0, tol=tol).hand for tol in (1e-7, 1e-9, 1e-11)}
    coarse = np.linalg.norm(hands[1e-7] - hands[1e-11], axis=1).max()
    fine = np.linalg.norm(hands[1e-9] - hands[1e-11], axis=1).max()
    print(f"\nhand-path change vs tol 1e-11: tol 1e-7 {coarse:.2e} m, tol 1e-9 {fine:.2e} m")
    assert fine < CONVERGED
    assert fine < coarse


def test_zero_g_changes_the_motion(arm):
    """The seed's question: the same servo sequence moves the arm differently without gravity."""
    instructions = InstructionSet.from_csv(set_path("reach"))
    one_g = simulate(arm, instructions, 9.81, duration=1.0)
    zero_g = simulate(arm, instructions, 0.0, duration=1.0)
    assert np.linalg.norm(one_g.hand[-1] - zero_g.hand[-1]) > 0.01
    np.testing.assert_allclose(one_g.hand[0], zero_g.hand[0])


def test_gravity_vector_and_magnitude_agree(arm):
    instructions = InstructionSet.from_csv(set_path("reach"))
    a = simulate(arm, instructions, 9.81, duration=0.5)
    b = simulate(arm, instructions, [-9.81, 0.0, 0.0], duration=0.5)
    np.testing.assert_array_equal(a.hand, b.hand)
