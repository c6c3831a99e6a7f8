"""A positive parameter below its floor is held there: the fit's Jacobian has no slope along it.

:meth:`~pantomime.parameters.space.ParameterSpace.clip` keeps each positive kind at or above
``MIN_FACTOR`` x its nominal value, so below that floor the model does not move with it. The
Jacobian along the prior's factor L promised the data a change they never saw there: seeded arm
1's MAP held TRIlat's damping 1.3 prior sigma below its floor, and its posterior draws stopped by
``xtol`` after 14-36 evaluations with a gradient of 11-27 left. On the lean lab's 2 s of the
reach (tests/identify/lean_lab.py, every damping in the prior too), with every damping below its
floor: the residuals' central differences along the dampings alone are zero, and so is the
Jacobian's slope; along a seeded direction of everything they agree. That last check also holds
the motions' slopes to the residual's sync lateness: the markers fitted are ``m + dt dm/dt``, and
the slopes of ``m`` alone (with -[m]x for the registration) were 0.7 % off in theta and 0.3 % in
the registration at the lab's mean lateness of 5 ms (1.7e-3 of the whole here).
"""

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.identify.problem import Problem
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.parameters.space import MIN_FACTOR
from tests.identify.lean_lab import lean_lab, reach_start

DURATION = 2.0  # [s] of the bundled reach
BELOW = 0.5  # [-] each damping at this share of its floor (MIN_FACTOR x nominal)
STEP = 1e-3  # [whitened units] the central differences' step
#: [-] relative norm of the slope along a generic direction against the central differences: measured
#: 5e-6 (the motion's integrator tolerance of 1e-8, the holds' statics, the step's truncation); x 20
RELATIVE = 1e-4


@pytest.fixture(scope="module")
def problem_below_floor(tmp_path_factory):
    arm = load_arm()
    _, _, data = lean_lab(tmp_path_factory.mktemp("lab"), "reach2", "reach2", reach_start(arm, DURATION), DURATION)
    prior = default_prior(arm, ParameterSpace.of(arm, ("cord", "curve", "damping")))
    damping = np.asarray(prior.space.kinds) == "damping"
    target = prior.mean.copy()
    target[damping] = BELOW * MIN_FACTOR * prior.space.nominal[damping]
    with Problem(arm, prior, data.of_role("fit"), workers=1) as problem:
        x = np.zeros(problem.n)
        x[: problem.r] = np.linalg.solve(problem.L, target - prior.mean)
        yield problem, x, damping


def central_difference(problem, x, d):
    return (problem.residual(x + STEP * d) - problem.residual(x - STEP * d)) / (2 * STEP)


def test_the_dampings_below_their_floor_are_held_there(problem_below_floor):
    problem, x, damping = problem_below_floor
    theta = problem.theta(x)
    assert np.allclose(theta[damping], MIN_FACTOR * problem.space.nominal[damping], rtol=0, atol=1e-12)
    assert not problem.unpredicted(x)


def test_the_jacobian_has_no_slope_along_parameters_held_at_their_floor(problem_below_floor):
    problem, x, damping = problem_below_floor
    d = np.zeros(problem.n)
    d[: problem.r] = np.linalg.solve(problem.L, damping.astype(float))  # moves the dampings alone
    nd = problem.data_size
    assert np.array_equal(central_difference(problem, x, d)[:nd], np.zeros(nd))  # the model does not move
    slope = problem.jacobian(x) @ d
    assert np.abs(slope[:nd]).max() == 0.0, np.abs(slope[:nd]).max()  # along L: up to 0.9 sigma per unit
    assert np.allclose(slope[nd:], d)  # the prior's rows still see x


def test_the_jacobian_agrees_with_central_differences_along_everything_else_the_sync_lateness_too(problem_below_floor):
    problem, x, _ = problem_below_floor
    d = np.random.default_rng(0).standard_normal(problem.n)
    d /= np.linalg.norm(d)
    fd = central_difference(problem, x, d)
    slope = problem.jacobian(x) @ d
    assert np.linalg.norm(slope - fd) <= RELATIVE * np.linalg.norm(fd), np.linalg.norm(slope - fd) / np.linalg.norm(fd)


def test_the_fits_bounds_put_each_damping_at_its_floor(problem_below_floor):
    """The posterior draws take the floors of the parameters that depend on one coordinate as bounds
    (Problem.bounds): there the cost has no kink to stop at. The lean prior's dampings are independent,
    one bound each; each colour's first curve parameter (the first row of its block of L) has one too."""
    problem, _, damping = problem_below_floor
    lower, upper = problem.bounds()
    assert np.isposinf(upper).all() and not np.isfinite(lower[problem.r :]).any()
    sole = {int(np.flatnonzero(row)[0]) for row in problem.L if np.count_nonzero(row) == 1}
    assert set(np.flatnonzero(np.isfinite(lower))) <= sole
    columns = [int(np.flatnonzero(problem.L[i])[0]) for i in np.flatnonzero(damping)]
    assert np.isfinite(lower[columns]).all()
    x = np.where(np.isfinite(lower), lower, 0.0)
    floor = MIN_FACTOR * problem.space.nominal[damping]
    assert np.allclose(problem.prior.mean[damping] + (problem.L @ x[: problem.r])[damping], floor, rtol=1e-12, atol=0)
