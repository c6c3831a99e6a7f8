"""Bone stops: gradients, no hyperextension, events recorded."""

import numpy as np
import pinocchio as pin

from pantomime import InstructionSet
from pantomime.physics.bone_stops import Stops
from pantomime.simulation import simulate


def test_twist_gradient_matches_finite_differences(arm):
    stops = Stops(arm)
    rng = np.random.default_rng(21)
    for _ in range(20):
        R = stops.R_rest @ pin.exp3(rng.standard_normal(3) * 0.6)
        twist, gradient = stops.twist(R)
        for k in range(3):
            e = np.zeros(3)
            e[k] = 1e-6
            fd = (stops.twist(R @ pin.exp3(e))[0] - stops.twist(R @ pin.exp3(-e))[0]) / 2e-6
            assert abs(fd - gradient[k]) < 1e-8


def test_pure_twist_is_measured_as_twist(arm):
    stops = Stops(arm)
    R = stops.R_rest @ pin.exp3(np.array([0.7, 0.0, 0.0]))
    assert abs(stops.twist(R)[0] - 0.7) < 1e-12


def test_stop_torque_is_conservative_without_damping(arm):
    """With c = 0 the stop torque is minus the gradient of k pen^2 / 2 (cone and twist)."""
    stops = Stops(arm)
    stops.c = 0.0
    x_rest = stops.R_rest[:, 0]
    target = -stops.cone_axis + np.array([0.0, 0.3, 0.0])
    target /= np.linalg.norm(target)  # outside the cone
    axis = np.cross(x_rest, target)
    swing = pin.exp3(axis / np.linalg.norm(axis) * np.arccos(x_rest @ target))
    R = swing @ stops.R_rest @ pin.exp3(np.array([1.6, 0.0, 0.0]))  # and twisted past 1.4 rad
    result = stops.evaluate(R, np.zeros(3), 1.0, 0.0)
    assert result.penetration[1] > 0 and result.penetration[2] > 0
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1e-6
        plus = stops.evaluate(R @ pin.exp3(e), np.zeros(3), 1.0, 0.0).energy
        minus = stops.evaluate(R @ pin.exp3(-e), np.zeros(3), 1.0, 0.0).energy
        torque_body = R.T @ result.shoulder_torque_world
        assert abs(-(plus - minus) / 2e-6 - torque_body[k]) < 1e-6


def test_elbow_cannot_hyperextend(arm, rest_lambdas):
    """Slack every elbow flexor and pull the extensors: the stop at theta2 = 0 holds."""
    lam = rest_lambdas.copy()
    names = list(arm.muscle_names)
    for name in ("TRIlat", "TRIlong"):
        lam[names.index(name)] += 1.5
    for name in ("BRA", "BIClong"):
        lam[names.index(name)] -= 1.5
    t = np.array([0.0, 0.3, 1.5])
    traj = simulate(arm, InstructionSet(t, arm.muscle_names, np.vstack([rest_lambdas, lam, lam])), 9.81)
    assert traj.euler[:, 3].min() > -0.15  # a stiff stop lets the bone press in a little
    events = [e for e in traj.stop_events() if e[1] == "elbow"]
    assert events, "the elbow stop should have been hit and recorded"
    time, _, depth = events[0]
    assert 0.0 < time < 1.5 and 0 < depth < 0.15
