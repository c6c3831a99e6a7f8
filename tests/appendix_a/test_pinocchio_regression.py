"""Appendix A against Pinocchio (CRBA, RNEA, ABA) on the seed-idealised arm, Euler form."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pantomime.derivations import appendix_a as aa

N_STATES = 1000  # the count of random states
RELATIVE = 1e-10  # the bound on each quantity's relative error (norm-wise)
THETA1_MARGIN = 0.2  # [rad] states stay this far from the Euler singularities theta1 = 0, pi


def random_state(rng):
    q = np.array(
        [
            rng.uniform(-np.pi, np.pi),
            rng.uniform(THETA1_MARGIN, np.pi - THETA1_MARGIN),
            rng.uniform(-np.pi, np.pi),
            rng.uniform(0.0, 2.53),
        ]
    )
    return q, rng.normal(0.0, 3.0, 4), rng.normal(0.0, 0.5, 4)


def relative(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.fixture(scope="module")
def errors(seed_arm):
    model = seed_arm.model
    data = model.createData()
    p = aa.parameters_from_model(model, g=9.81)
    rng = np.random.default_rng(2024)
    out = {"M": [], "bias": [], "gravity": [], "aba": []}
    gravity = model.gravity.linear.copy()
    for _ in range(N_STATES):
        q, v, tau = random_state(rng)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        model.gravity.linear[:] = 0.0
        b = pin.rnea(model, data, q, v, np.zeros(4)).copy()
        model.gravity.linear[:] = gravity
        G = pin.computeGeneralizedGravity(model, data, q).copy()
        a = pin.aba(model, data, q, v, tau).copy()
        out["M"].append(relative(aa.mass_matrix(p, q), M))
        out["bias"].append(relative(aa.bias(p, q, v), b))
        out["gravity"].append(relative(aa.gravity_torques(p, q), G))
        out["aba"].append(relative(aa.accelerations(p, q, v, tau), a))
    return {k: max(v) for k, v in out.items()}


@pytest.mark.parametrize("quantity", ["M", "bias", "gravity", "aba"])
def test_against_pinocchio(errors, quantity):
    print(f"\nmax relative error of {quantity} over {N_STATES} states: {errors[quantity]:.2e}")
    assert errors[quantity] <= RELATIVE


def test_parameters_of_the_bundled_arm_are_refused():
    """The bundled arm's humerus servos sit off the x_u axis: not the seed's idealisation."""
    from pantomime import load_arm

    with pytest.raises(aa.SeedAssumptionError, match="products of inertia"):
        aa.parameters_from_model(load_arm(shoulder="euler").model)


def test_hand_and_muscle_lengths_match_the_core(seed_arm):
    """Appendix A's own kinematics (A1-A6) against the core's: hand point and path lengths."""
    model, data = seed_arm.model, seed_arm.data
    p = aa.parameters_from_model(model)
    paths = aa.MusclePaths.from_muscles(seed_arm.muscle_file.muscles)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q, _, _ = random_state(rng)
        np.testing.assert_allclose(aa.hand_position(p, q), seed_arm.hand_position(q), atol=1e-15 * 10)
        pin.forwardKinematics(model, data, q, np.zeros(4))
        state, _, _ = seed_arm.muscles.state(data, np.zeros(12), np.zeros(12))
        np.testing.assert_allclose(paths.lengths(p, q), state.length, atol=1e-15 * 10)
