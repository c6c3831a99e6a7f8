"""A fit with a motion: the motions' tangent (one Jacobian a stage) against the exact Jacobian.

The tangent (:mod:`pantomime.identify.tangent`) is a shortcut of the solver, not of the
model: the fit must find the same optimum and the same posterior as the fit that takes
the motions' exact Jacobian at every iteration (``exact_jacobian``).
Lean: test_loop's cords and curves (27 parameters, where the holds' optimum is a point,
not the path points' slide) on seeded true arm 3, 8 holds and the first 2 s of the
bundled reach driven in 1 g as the excitation (about 16 s, and 8-16 s for each of the three
control paths refitted at the end: slow); the full problem is the benchmark's
(``bench_identify.py --excitation --exact-jacobian``).
"""

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.identify.fit import TANGENT_MISFIT, TANGENT_ROUNDS, identify
from tests.identify.lean_lab import lean_lab, reach_start

EXCITATION = 2.0  # [s] of the bundled reach driven as the excitation
#: [posterior sigma] the two fits' means may differ by this: both stop at the solver's relative
#: tolerance (1e-8 in cost and x) or its 40 evaluations a stage, far inside a twentieth of a sigma
MEAN_TOLERANCE = 0.05
#: [-] relative difference of the posterior sigmas: both are the exact Jacobian's at nearly the same x
SIGMA_TOLERANCE = 0.02


pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def fits(tmp_path_factory):
    out = tmp_path_factory.mktemp("lab")
    arm, prior, data = lean_lab(out, "reach_1g", "reach", reach_start(load_arm(), EXCITATION), EXCITATION)
    return identify(arm, prior, data, workers=1), identify(arm, prior, data, workers=1, exact_jacobian=True), data


def test_the_tangent_finds_the_exact_jacobians_optimum(fits):
    tangent, exact, _ = fits
    shift = np.abs(tangent.posterior.mean - exact.posterior.mean) / exact.posterior.sigma
    assert shift.max() < MEAN_TOLERANCE, shift.max()
    assert tangent.tangent_misfit < TANGENT_MISFIT


def test_the_tangent_fits_posterior_is_the_exact_jacobians(fits):
    tangent, exact, _ = fits
    ratio = tangent.posterior.sigma / exact.posterior.sigma
    assert np.all(np.abs(ratio - 1.0) < SIGMA_TOLERANCE), (ratio.min(), ratio.max())
    assert abs(tangent.chi2 - exact.chi2) < 0.01 * exact.chi2


def test_the_tangent_takes_a_finite_difference_jacobian_a_stage_not_an_iteration(fits):
    tangent, exact, _ = fits
    # one a stage (linear, robust), one a re-linearized rerun, one for the posterior at the optimum
    assert tangent.motion_jacobians <= 2 + TANGENT_ROUNDS + 1
    assert exact.motion_jacobians > tangent.motion_jacobians


def test_the_reported_tangent_misfit_is_the_optimums_when_the_reruns_run_out(fits, monkeypatch):
    """With no rerun left the fit still reports how far the motions left the tangent it ended on, there."""
    from pantomime.identify import fit
    from pantomime.identify.problem import Problem

    tangent, _, data = fits
    measured, real = [], Problem.tangent_misfit

    def recorded(problem, x):
        measured.append((np.array(x), real(problem, x)))
        return measured[-1][1]

    monkeypatch.setattr(fit, "TANGENT_ROUNDS", 0)
    monkeypatch.setattr(Problem, "tangent_misfit", recorded)
    ended = identify(load_arm(), tangent.prior, data, workers=1)
    at_optimum = [value for x, value in measured if np.array_equal(x, ended.x)]
    assert at_optimum, "the misfit was never measured at the optimum"  # the old code reported the 0 it began with
    assert ended.tangent_misfit == at_optimum[-1] and 0.0 < ended.tangent_misfit < np.inf


def test_a_stage_whose_tangent_ends_where_the_motion_fails_is_fitted_again_exactly(fits, monkeypatch):
    """The first stage's end is reported lost (a motion the model cannot predict there): the fit redoes it exactly.

    The tangent cannot see a motion fail (it extrapolates), so the stage is refitted with the
    exact Jacobian from the same start; the fit must still reach the exact-Jacobian fit's optimum.
    """
    from pantomime.identify import fit

    _, exact, data = fits
    real, calls = fit._motion_lost, []

    def lost_once(problem, x):
        calls.append(1)
        return len(calls) == 1 or real(problem, x)

    monkeypatch.setattr(fit, "_motion_lost", lost_once)
    redone = identify(load_arm(), exact.prior, data, workers=1)
    shift = np.abs(redone.posterior.mean - exact.posterior.mean) / exact.posterior.sigma
    assert shift.max() < MEAN_TOLERANCE, shift.max()
    # the redone stage took the exact Jacobian at every iteration: more motion Jacobians than the tangent's
    # bound (a stage each, the reruns, the posterior's); without the refit the fit stays within it
    assert redone.motion_jacobians > 2 + TANGENT_ROUNDS + 1


def test_a_stage_whose_tangent_leads_uphill_is_fitted_again_exactly(fits, monkeypatch):
    """The first stage's tangent points the wrong way (its Jacobian negated): the stage ends uphill of its
    start in the exact cost, and the fit redoes it exactly, reaching the exact-Jacobian fit's optimum.

    (Seeded arm 1's planned excitation: a tangent stage that ended at chi^2/dof 37.5 was kept.)
    """
    from pantomime.identify import fit
    from pantomime.identify.problem import Problem
    from pantomime.identify.tangent import MotionTangent

    _, exact, data = fits
    real_tangent, real_misled, verdicts = Problem._tangent_at, fit._tangent_misled, []

    def backwards_once(problem, x):
        if verdicts and getattr(problem.tangent, "backwards", False):
            problem.tangent = None  # the guard has seen it: the exact refit takes the true Jacobian there
        tangent = real_tangent(problem, x)
        if not verdicts:  # the first stage's tangent, until the guard has looked at it
            tangent = MotionTangent(tangent.xi, tangent.markers, [-J for J in tangent.jacobian])
            tangent.backwards = True
            problem.tangent = tangent
        return tangent

    def recorded(*args):
        verdicts.append(real_misled(*args))
        return verdicts[-1]

    monkeypatch.setattr(Problem, "_tangent_at", backwards_once)
    monkeypatch.setattr(fit, "_tangent_misled", recorded)
    redone = identify(load_arm(), exact.prior, data, workers=1)
    assert verdicts[0], "the backwards tangent's stage was not seen to go uphill"
    shift = np.abs(redone.posterior.mean - exact.posterior.mean) / exact.posterior.sigma
    assert shift.max() < MEAN_TOLERANCE, shift.max()
    assert redone.motion_jacobians > 2 + TANGENT_ROUNDS + 1  # the redone stage's exact Jacobians
