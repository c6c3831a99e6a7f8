"""The whole loop on the synthetic lab: plan holds, drive them on a seeded true arm, observe, identify.

Lean by design: the cords and tubing curves (27 parameters, what the holds determine) on
a true arm whose other parameters are the files' values, 16 holds. The full 129-parameter
problem of the issue (path points 3 mm, motions) is the benchmark's (docs/identify.md).
"""

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import run_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.report import _run_sizes, report, residual_plot
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior

KINDS = ("cord", "curve")
HOLDS = 16
Z_LIMIT = 3.0  # [posterior sigma] a determined parameter's error (the done-when)


@pytest.fixture(scope="module")
def arm():
    return load_arm()


@pytest.fixture(scope="module")
def identified(arm, tmp_path_factory):
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    holds = candidate_holds(arm, poses=HOLDS // 2 + 4)[:HOLDS]
    chosen = tuple(hold_candidates(arm, prior, holds))
    plan = Plan(chosen, None, 0.0, 0.0, (), 0.0)
    out = tmp_path_factory.mktemp("lab")
    manifest = write_plan(out, arm, plan, "test")
    truth = true_arm(arm, 3, KINDS)
    session = run_lab(manifest, truth, seed=3)
    data = read_lab(read_manifest(session.manifest), arm)
    return prior, truth, data, identify(arm, prior, data, workers=1)


def test_the_holds_determine_the_cords_within_their_posterior_sigmas(identified):
    prior, truth, data, result = identified
    names = prior.space.names
    true = truth.theta_of(names)
    z = (result.posterior.mean - true) / result.posterior.sigma
    assert len(data.holds) >= HOLDS // 2
    assert np.all(np.abs(z) < Z_LIMIT), dict(zip(names, np.round(z, 2)))
    cords = [i for i, n in enumerate(names) if n.endswith("cord_length")]
    # the prior's cords: 3-6 mm (the points they fold in); the holds pin them far below
    assert np.all(result.posterior.sigma[cords] < 0.2 * prior.sigma[cords])


def test_a_hold_resting_far_from_where_it_was_seen_is_dropped_not_fitted(arm, identified, tmp_path):
    """A hold the model rests 5 cm from its observation (another basin, a slipped hold) is named and left out.

    Seen on a seeded 3 mm arm: one hold's modelled hand 0.6 m from the observed one, kept by
    the statics (the robust loss made it harmless there) and then refused by the whole fit.
    """
    import dataclasses

    prior, _, data, _ = identified
    moved = data.holds[0]
    shifted = dataclasses.replace(moved, markers=moved.markers + np.array([0.05, 0.0, 0.0]))
    given = dataclasses.replace(data, holds=(shifted, *data.holds[1:]))
    result = identify(arm, prior, given, workers=1)
    assert f"{moved.label} (no rest pose near it)" in result.dropped
    assert result.chi2 / result.dof < 1.5  # the others fit as before
    # identify fit's report and residual plot take the manifest's runs: the dropped hold has no residuals
    assert sum(size for _, size in _run_sizes(result.data)) == result.residual.size
    assert residual_plot(tmp_path / "residuals.png", result, given).stat().st_size > 0
    assert report(arm, result, given)["converged"]
