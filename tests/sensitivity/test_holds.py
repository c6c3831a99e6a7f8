"""Static holds solved together (pantomime.sensitivity.holds.equilibria) against independent paths.

A fit takes the rest poses of every hold at every evaluation, so they are solved a Newton step
at a time for all holds, their forces and stiffnesses in one compiled call each. Checked here:
each rest pose has no generalised force left by the numpy and Pinocchio path
(``restoring_force_reference``); its stiffness is the analytical one of
``physics.statics.stiffness_matrix`` (the tubing's slope, and differences at fixed tensions);
the compiled stiffness equals differences through ``pin.integrate``; a hold in a batch
comes out as it does alone, the ones without a rest pose, past a stop or far away included;
and the force's derivatives in theta, which evaluate only the muscles a direction moves, equal
differences of the reference path on the arms ``space.apply`` builds.
"""

import numpy as np
import pinocchio as pin
import pytest

from pantomime.errors import StaticsError
from pantomime.identify.candidates import candidate_holds
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.physics.statics import holding_angles, restoring_force_reference, stiffness_matrix
from pantomime.sensitivity.holds import (
    NEWTON_TOLERANCE,
    STATIC_STEP,
    STIFFNESS_STEP,
    Hold,
    equilibria,
    equilibrium,
    force_derivatives,
    stiffnesses,
)

GRAVITY = np.array([-9.81, 0.0, 0.0])  # [m/s^2] 1 g, inertial frame (x_i up)
START_OFF = 0.05  # [rad] the starts' seeded offsets from the poses the holds were made for
#: [N m] generalised force left at a rest pose by the reference path: Newton's tolerance (1e-10)
#: and the two paths' rounding (~1e-13 of forces of ~10 N m)
LEFT = 1e2 * NEWTON_TOLERANCE
#: [-] of the largest entry: central differences at 1e-6 rad (truncation ~1e-12, rounding of
#: forces of ~10 N m over 2e-6 rad ~1e-9) against the analytical tubing term
STIFFNESS_AGREE = 1e-6
ALONE = 1e-12  # [rad] a hold solved in a batch against alone: the same arithmetic, up to BLAS's blocking
#: [N m per unit] the force's differences in theta against the reference path's with the same steps: the
#: same truncation, so only rounding (~1e-15 of forces of ~10 N m, over steps of 2e-4 units: 5e-11)
DIFFERENCES_AGREE = 1e-9


@pytest.fixture(scope="module")
def holds(arm):
    rng = np.random.default_rng(11)
    out = []
    for h in candidate_holds(arm, poses=8):
        start = arm.q_from_euler(arm.euler_from_q(h.q) + rng.normal(0.0, START_OFF, 4))
        out.append(Hold(h.lam, GRAVITY, start, h.label))
    rest = np.array(arm.rest_euler, dtype=float)
    rest[3] = -0.05  # [rad] elbow past its stop at 0: holding angles that rest it there
    past = arm.q_from_euler(rest)
    out.append(Hold(holding_angles(arm, past, 9.81, 2.0).lam, GRAVITY, past, "past the elbow stop"))
    out.append(Hold(out[0].lam * 0.0, GRAVITY, out[0].q_start, "horns at zero"))  # cords slack: it falls
    return out


@pytest.fixture(scope="module")
def solved(arm, holds):
    return equilibria(arm, holds)


def test_each_rest_pose_leaves_no_force_by_the_reference_path_and_is_stable(arm, holds, solved):
    rested = [(h, f) for h, f in zip(holds, solved) if not isinstance(f, StaticsError)]
    assert len(rested) >= 0.8 * len(holds)
    for h, (q, K) in rested:
        left = restoring_force_reference(arm, q, h.lam, GRAVITY)
        assert np.max(np.abs(left)) < LEFT, (h.label, left)
        assert np.linalg.eigvalsh(0.5 * (K + K.T)).min() > 0


def test_the_stiffness_is_the_analytical_one(arm, holds, solved):
    for h, found in zip(holds, solved):
        if isinstance(found, StaticsError):
            continue
        q, K = found
        analytical = stiffness_matrix(arm, q, h.lam, GRAVITY)
        Ks = 0.5 * (K + K.T)
        assert np.max(np.abs(Ks - analytical)) < STIFFNESS_AGREE * np.abs(analytical).max(), h.label


def test_the_compiled_stiffness_is_the_differences_through_pinocchios_integrate(arm, holds):
    q = np.array([h.q_start for h in holds])
    lam = np.array([h.lam for h in holds])
    K = stiffnesses(arm, q, lam, np.tile(GRAVITY, (len(holds), 1)))
    for i, h in enumerate(holds):
        ref = np.empty((arm.nv, arm.nv))
        for k in range(arm.nv):
            dq = np.zeros(arm.nv)
            dq[k] = STIFFNESS_STEP
            plus, minus = (restoring_force_reference(arm, pin.integrate(arm.model, h.q_start, s * dq), h.lam, GRAVITY)
                           for s in (1.0, -1.0))  # fmt: skip
            ref[:, k] = -(plus - minus) / (2 * STIFFNESS_STEP)
        assert np.max(np.abs(K[i] - ref)) < STIFFNESS_AGREE * np.abs(ref).max(), h.label


def test_a_hold_in_a_batch_comes_out_as_it_does_alone(arm, holds, solved):
    for h, together in zip(holds, solved):
        try:
            alone = equilibrium(arm, h)
        except StaticsError as e:
            assert isinstance(together, StaticsError) and str(together).split("(")[0] == str(e).split("(")[0]
            continue
        assert not isinstance(together, StaticsError), (h.label, together)
        assert np.max(np.abs(together[0] - alone[0])) < ALONE


def test_the_failures_say_which_hold_and_why(solved, holds):
    why = {h.label: str(f) for h, f in zip(holds, solved) if isinstance(f, StaticsError)}
    assert why["past the elbow stop"] == "hold past the elbow stop: the rest pose lies 2.9 deg past the elbow stop"
    assert why["horns at zero"].startswith("hold horns at zero: ")
    assert equilibria(None, []) == []


def test_the_forces_derivatives_in_theta_are_the_reference_paths_differences_on_the_arms_built(arm, holds):
    space = ParameterSpace.of(arm)  # every kind: inertias and damping leave the statics alone
    prior = default_prior(arm, space)
    rng = np.random.default_rng(5)
    L = prior.factor()
    directions = np.hstack([L, L @ rng.normal(size=(L.shape[1], 4))])  # each its own, and mixed ones
    steps = rng.uniform(0.5, 2.0, directions.shape[1])
    q = np.array([h.q_start for h in holds])  # any pose: past the stop, and with cords slack, too
    dQ = force_derivatives(arm, space, prior.mean, holds, q, directions, steps)
    for c, d in enumerate(directions.T):
        h = STATIC_STEP * steps[c]
        plus, minus = (space.apply(arm, prior.mean + s * h * d) for s in (1.0, -1.0))
        ref = np.array([restoring_force_reference(plus, qi, hold.lam, GRAVITY)
                        - restoring_force_reference(minus, qi, hold.lam, GRAVITY)
                        for qi, hold in zip(q, holds)]) / (2 * h)  # fmt: skip
        assert np.max(np.abs(dQ[:, :, c] - ref)) < DIFFERENCES_AGREE, c
    dynamics_only = np.isin(space.kinds, ("inertia", "damping"))
    moves_dynamics_only = ~np.abs(L[~dynamics_only]).any(axis=0)  # of L's own columns
    assert moves_dynamics_only.any() and not dQ[:, :, : L.shape[1]][:, :, moves_dynamics_only].any()  # exactly 0
    assert np.abs(dQ).max() > 1e3 * DIFFERENCES_AGREE  # the derivatives are not all ~0
