"""The posterior is a band to trust: over 10 seeded true arms its 2-sigma band of the 0 g reach covers the truth.

The issue's done-when, on the problem the holds identify: the cords and tubing curves (27
parameters) of true arms whose other parameters are the files' values (test_loop's
set-up, one plan of 16 holds, a true arm and a camera noise per seed). For each arm:
identify from its holds, draw MEMBERS arms from the posterior and predict the bundled 0 g
reach on them (the band: the identified arm's prediction +/- 2 members' sd, per axis, as
``compare`` draws it), and predict the same set on the true arm.

What is reached (docs/identify.md, "Coverage"): the fits that converge (chi^2/dof near 1;
9 of the 10 arms) cover the truth at 92 % of samples together, one of them at 52 % (its
parameters within 2.7 posterior sigma, the posterior about 1.3 x too narrow along what the
0 g reach needs); the one that does not converge (chi^2/dof 53) is flagged by it and covers
69 %. So the test asserts the converged arms' coverage, and that a fit which did not
converge says so. The full 3 mm problem (129 parameters, the planned holds) is measured by
docs/measure_identify_coverage.py, 30-60 s an arm: there the Laplace band covers 99.9 %,
2-17 x wider than the error, and is not the band to assert (docs/identify.md).
"""

import numpy as np
import pytest

from pantomime import InstructionSet, load_arm, simulate
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import STALLED_CHI2_DOF, identify
from pantomime.identify.lab import run_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.report import determined
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.parameters.ensemble import BAND_SIGMAS, run_ensemble
from pantomime.sets import set_path

KINDS = ("cord", "curve")
HOLDS = 16
ARMS = range(10)  # the issue: at least 10 true arms
MEMBERS = 16  # posterior draws per arm: the sd to ~18 %, the band's coverage to a few per cent
COVERAGE = (0.90, 0.99)  # the range for a 2-sigma band (95 % if Gaussian and linear)
CONVERGED = STALLED_CHI2_DOF  # chi^2/dof at or below which a fit has converged (0.74-1.02 seen; the other 53)
MIN_CONVERGED = 8  # of the 10 arms (seen: 9)
Z_LIMIT = 3.0  # [posterior sigma] a determined parameter's error (the done-when)
Z_OUTLIERS = 0.01  # share of determined parameters allowed beyond Z_LIMIT (0.27 % for a Gaussian)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    arm = load_arm()
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    holds = candidate_holds(arm, poses=HOLDS // 2 + 4)[:HOLDS]
    plan = Plan(tuple(hold_candidates(arm, prior, holds)), None, 0.0, 0.0, (), 0.0)
    manifest = write_plan(tmp_path_factory.mktemp("plan"), arm, plan, "coverage")
    return arm, prior, manifest, tmp_path_factory


def _one_arm(lab, seed):
    """(covered share of samples and axes, chi^2/dof, z of the determined parameters) for true arm ``seed``."""
    arm, prior, manifest, tmp = lab
    truth = true_arm(arm, seed, KINDS)
    session = run_lab(manifest, truth, seed=seed, out=tmp.mktemp(f"arm{seed}"))
    result = identify(arm, prior, read_lab(read_manifest(session.manifest), arm), workers=1)
    post = result.posterior
    reach = InstructionSet.from_csv(set_path("reach", "_0g"))
    ensemble = run_ensemble(arm, reach, 0.0, post, MEMBERS, seed, workers=2)
    assert not ensemble.failed, f"arm {seed}: {len(ensemble.failed)} posterior draws could not be predicted"
    centre = simulate(post.space.apply(arm, post.mean), reach, 0.0, check_start=False).hand
    true = simulate(truth.arm, reach, 0.0, check_start=False).hand
    n = min(centre.shape[0], true.shape[0], ensemble.hand.shape[1])
    covered = np.abs(true[:n] - centre[:n]) <= BAND_SIGMAS * ensemble.hand_sigma()[:n]
    theta_true = truth.theta_of(post.space.names)
    z = ((post.mean - theta_true) / post.sigma)[determined(result)]
    return covered.mean(), result.chi2 / result.dof, result.birge, z


@pytest.mark.slow
def test_the_posterior_band_covers_the_true_arms_0g_reach(lab):
    arms = {seed: _one_arm(lab, seed) for seed in ARMS}
    seen = {seed: (round(a[0], 3), round(a[1], 2)) for seed, a in arms.items()}  # coverage, chi^2/dof
    print(f"\n(coverage, chi^2/dof) by arm: {seen}")
    converged = [a for a in arms.values() if a[1] <= CONVERGED]
    assert len(converged) >= MIN_CONVERGED, seen
    assert COVERAGE[0] <= np.mean([a[0] for a in converged]) <= COVERAGE[1], seen
    # a fit that did not converge says so: its Birge ratio widens the posterior
    assert all(a[2] > 1.0 for a in arms.values() if a[1] > CONVERGED), seen
    z = np.concatenate([a[3] for a in converged])
    assert z.size >= 10 * len(converged), "the holds should determine the cords of every arm"
    assert np.mean(np.abs(z) > Z_LIMIT) <= Z_OUTLIERS, np.round(z[np.abs(z) > Z_LIMIT], 2)
