"""The analytical forward sensitivity of a motion equals central differences of whole predictions.

One second of the bundled reach in 1 g from the rest pose of the arm it runs on, along a
direction of every kind of parameter (a cord, path points on the torso and on both links, each
tubing-curve parameter, both segments' inertias, two dampers, each one prior sigma) and two
dense combinations of all of them, for both servo models and both shoulder forms.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantomime import InstructionSet
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.sensitivity.analytic import motion_jacobian
from pantomime.sensitivity.motion import Motion, predict_markers
from pantomime.sets import set_path

TOL = 1e-10  # integrator tolerance of both: the predictions repeat to ~1e-10 m at nearby theta
STEP = 0.02  # [prior sigmas] the central differences' step (finite_differences.STEP_SIGMAS)
#: [-] of each column's largest value: the central differences' truncation, (STEP^2 / 6) m''', measured
#: as the change from STEP to 2 STEP, at most 3.4e-5 at 2 STEP here (so ~1e-5 at STEP): x 10
RELATIVE = 1e-4
#: [m per sigma] the differences' integrator noise: predictions at theta +/- h repeat to ~1e-10 m,
#: over 2 STEP ~2.5e-9 m, measured up to 2.3e-9 m (the servo model's dampers): x 4
FLOOR = 1e-8
PARAMETERS = (
    "DELT1.cord_length",
    "DELT1.path[0].y",  # on the torso: fixed in the world
    "DELT1.path[1].z",  # on the upper arm
    "BIClong.path[4].x",  # on the forearm
    "curve.gold.k",
    "curve.gold.toe_force",
    "curve.gold.toe_strain",
    "upper_arm.izz",
    "forearm.ixx",
    "DELT1.damping",
    "BRA.damping",
)


def directions(space, prior) -> np.ndarray:
    """One prior sigma along each of PARAMETERS, then two seeded whitened combinations of everything."""
    D = np.zeros((space.size, len(PARAMETERS) + 2))
    for c, name in enumerate(PARAMETERS):
        D[space.index(name), c] = prior.sigma_of(name)
    D[:, -2:] = prior.factor() @ np.random.default_rng(5).normal(size=(prior.factor().shape[1], 2)) / 4
    return D


def central_differences(arm, space, theta, motion, D) -> np.ndarray:
    columns = []
    for c in range(D.shape[1]):
        plus = predict_markers(space.apply(arm, theta + STEP * D[:, c]), motion)
        minus = predict_markers(space.apply(arm, theta - STEP * D[:, c]), motion)
        columns.append((plus - minus) / (2 * STEP))
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize(("shoulder", "servo"), [("arm", "ideal"), ("arm", "servo"), ("euler_arm", "ideal")])
def test_analytical_jacobian_equals_central_differences(shoulder, servo, request):
    arm = request.getfixturevalue(shoulder)
    prior = default_prior(arm, ParameterSpace.of(arm))
    space, theta = prior.space, prior.mean
    assert [space.parameters[space.index(n)].frame for n in PARAMETERS[1:4]] == ["torso", "upper_arm", "forearm"]
    reach = InstructionSet.from_csv(set_path("reach", ""))
    motion = Motion(reach, 9.81, np.arange(0.0, 1.0, 0.01), servo=servo, tol=TOL, start=arm.rest_q(), label="reach")
    D = directions(space, prior)
    analytic = motion_jacobian(arm, space, theta, motion, D)
    assert analytic.events == ()  # no cord changes between slack and taut here
    markers = predict_markers(space.apply(arm, theta), motion)
    assert np.abs(analytic.markers - markers).max() < 1e-9  # [m] both within ~1e-10 m of the converged motion
    fd = central_differences(arm, space, theta, motion, D)
    for c in range(D.shape[1]):
        scale = np.abs(fd[..., c]).max()
        assert scale > 10 * FLOOR  # each direction moves the markers
        error = np.abs(analytic.jacobian[..., c] - fd[..., c]).max()
        label = PARAMETERS[c] if c < len(PARAMETERS) else f"combination {c - len(PARAMETERS)}"
        assert error <= RELATIVE * scale + FLOOR, (label, error, scale)


#: [prior sigmas] the central differences' step on the motion where a cord goes slack and taut: the
#: markers' second derivative in theta jumps where the crossing time moves, so the differences converge
#: only as step^2 from ~3e-4 at STEP (measured 2.8e-4, 7.0e-5, 1.7e-5, 4.0e-6 at 0.02, 0.01, 0.005, 0.0025)
TAUT_STEP = 0.005
#: [-] of each column's largest value, at TAUT_STEP: measured 1.7e-5, x 6. Without the jump of S where
#: the cord goes taut (its damper pulls at once) the analytical columns were 1.1e-2 off
TAUT_RELATIVE = 1e-4
#: [-] the same where a command's step at a breakpoint takes DELT1 taut ('previous'): the differences
#: converge as step^2 from further (5.5e-4 at 0.01, 1.3e-4 at TAUT_STEP), x 3; with a jump taken at the
#: command's step (no event of theta: it is at a fixed time) the columns were 9e-3 off
STEP_COMMAND_RELATIVE = 4e-4


def unspool_motion(arm, servo: str = "ideal", interpolation: str = "pchip", until: int = 3) -> Motion:
    """The reach's first second with DELT1 paid out 0.6 rad (0.3 for 'previous') from 0.3 s to breakpoint
    ``until`` (2: 0.6 s, 3: 1 s): DELT1 and another cord go slack and taut."""
    reach = InstructionSet.from_csv(set_path("reach", ""))
    values = np.tile(reach(0.0), (4, 1))
    values[1:until, reach.names.index("DELT1")] -= 0.3 if interpolation == "previous" else 0.6  # [rad]
    unspool = InstructionSet(np.array([0.0, 0.3, 0.6, 1.0]), reach.names, values, interpolation)
    return Motion(unspool, 9.81, np.arange(0.0, 1.0, 0.01), servo=servo, tol=TOL, start=arm.rest_q(), label="unspool")


@pytest.mark.parametrize(
    ("interpolation", "until", "relative"), [("pchip", 3, TAUT_RELATIVE), ("previous", 2, STEP_COMMAND_RELATIVE)]
)
def test_the_sensitivity_jumps_where_a_cord_goes_taut(arm, interpolation, until, relative):
    """A cord going taut while stretching: its damper pulls at once, S jumps there; equals central differences.

    With 'previous' the commands step at the breakpoints, and the step at 0.6 s takes DELT1 taut
    at a fixed time: no event of theta, no jump; DELT1 and another cord then cross by themselves.
    """
    from pantomime.sensitivity.analytic import integrate_sensitivity

    prior = default_prior(arm, ParameterSpace.of(arm))
    space, theta = prior.space, prior.mean
    motion = unspool_motion(arm, interpolation=interpolation, until=until)
    D = directions(space, prior)[:, [0, 1, 2, 9, -2, -1]]  # DELT1's cord, points, damper; two combinations
    run = integrate_sensitivity(arm, space, theta, motion, D)
    assert "cord DELT1 went slack and taut" in run.events and run.unhandled == () and run.jumps >= 1
    analytic = motion_jacobian(arm, space, theta, motion, D)
    assert analytic.events == ()  # carried by the jumps: no finite differences needed
    for c in range(D.shape[1]):
        plus = predict_markers(space.apply(arm, theta + TAUT_STEP * D[:, c]), motion)
        minus = predict_markers(space.apply(arm, theta - TAUT_STEP * D[:, c]), motion)
        fd = (plus - minus) / (2 * TAUT_STEP)
        scale = np.abs(fd).max()
        assert np.abs(analytic.jacobian[..., c] - fd).max() <= relative * scale + FLOOR, c


def test_jacobians_fall_back_to_finite_differences_where_the_jumps_do_not_hold(arm):
    """analytic.jacobians: each motion analytical, but one with events S's jumps do not carry (the servo
    model's cords: their horn rates follow the tension) by its finite differences (same Batch)."""
    from pantomime.sensitivity import analytic, finite_differences

    prior = default_prior(arm, ParameterSpace.of(arm))
    space, D = prior.space, prior.factor()[:, :2]
    reach = InstructionSet.from_csv(set_path("reach", ""))
    t = np.arange(0.0, 1.0, 0.01)
    motions = [Motion(reach, 9.81, t, tol=1e-8, start=arm.rest_q(), label="reach"), unspool_motion(arm, "servo")]
    steps = np.full(2, finite_differences.STEP_SIGMAS)
    with finite_differences.open_batch(arm, space, motions, workers=1) as batch:
        smooth, slack = analytic.jacobians(batch, space, prior.mean, motions, steps, directions=D)
        (fd,) = finite_differences.jacobians(batch, space, prior.mean, motions[1:], steps, directions=D, indices=[1])
    assert smooth.events == () and np.array_equal(
        smooth.jacobian, analytic.motion_jacobian(arm, space, prior.mean, motions[0], D).jacobian
    )
    assert "cord DELT1 went slack and taut" in slack.events
    assert np.array_equal(slack.jacobian, fd.jacobian)


def test_a_cord_slack_and_taut_again_within_one_step_is_reported_not_jumped(arm):
    """At a loose tolerance a short dip of DELT1's command (0.06 rad for 50 ms) lets other cords go
    slack and taut again inside one step: no jump is seen, so the run reports the event and the
    motion's Jacobian names it (analytic.jacobians then takes finite differences for it)."""
    from pantomime.sensitivity.analytic import integrate_sensitivity

    prior = default_prior(arm, ParameterSpace.of(arm))
    space, theta, D = prior.space, prior.mean, prior.factor()[:, :2]
    reach = InstructionSet.from_csv(set_path("reach", ""))
    values = np.tile(reach(0.0), (5, 1))
    values[2, reach.names.index("DELT1")] -= 0.06  # [rad]
    dip = InstructionSet(np.array([0.0, 0.3, 0.325, 0.35, 1.0]), reach.names, values, "pchip")
    motion = Motion(dip, 9.81, np.arange(0.0, 1.0, 0.01), tol=0.03, start=arm.rest_q(), label="dip")
    run = integrate_sensitivity(arm, space, theta, motion, D)
    within = [event for event in run.unhandled if event.endswith("went slack and taut within one step")]
    assert within and "a bone stop was touched" not in run.events, run.unhandled
    assert motion_jacobian(arm, space, theta, motion, D).events == run.unhandled
