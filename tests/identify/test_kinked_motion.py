"""A motion whose cords go slack and taut at the fit's optimum is dropped, and the rest fitted as without it.

Across a cord's slack and taut events the markers bend with a kink in theta: no Jacobian
converges there, and neither the motions' tangent nor the Gaussian posterior can describe it
(seeded arm 0's planned excitation: its randomize-then-optimize band covered 28 % of the truth,
docs/identify.md). Lean, as test_tangent: test_loop's cords and curves on seeded true arm 3, 8
holds and the first 2 s of the bundled reach with BRA's servo paid out by 0.5 rad for half a
second, which slackens BRA alone (about 15 s: slow).
"""

import dataclasses

import numpy as np
import pytest

from pantomime import InstructionSet, load_arm
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import run_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Candidate, Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.sets import set_path

pytestmark = pytest.mark.slow

KINDS = ("cord", "curve")
HOLDS = 8
DURATION = 2.0  # [s] of the bundled reach
PAID_OUT = -0.5  # [rad] on BRA's servo over the window below: BRA goes slack, and taut again
WINDOW = (0.5, 1.0)  # [s] from the set's start


def _slackening(arm) -> InstructionSet:
    reach = InstructionSet.from_csv(set_path("reach", "")).reorder(arm.muscle_names)
    keep = reach.t <= reach.t[0] + DURATION
    t, values = reach.t[keep], reach.values[keep].copy()
    values[(t > t[0] + WINDOW[0]) & (t < t[0] + WINDOW[1]), reach.names.index("BRA")] += PAID_OUT
    return InstructionSet(t, reach.names, values, reach.interpolation)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    arm = load_arm()
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    holds = hold_candidates(arm, prior, candidate_holds(arm, poses=HOLDS // 2 + 4)[:HOLDS])
    motion = Candidate("motion", "slack_bra", DURATION, np.zeros((0, prior.factor().shape[1])),
                       ("slack_bra", _slackening(arm), 9.81))  # fmt: skip
    plan = Plan((*holds, motion), None, 0.0, 0.0, (), 0.0)
    session = run_lab(write_plan(tmp_path_factory.mktemp("lab"), arm, plan, "test"), true_arm(arm, 3, KINDS), seed=3)
    data = read_lab(read_manifest(session.manifest), arm)
    assert [m.label for m in data.of_role("fit").motions] == ["slack_bra"]
    return arm, prior, data


def test_a_motion_that_slackens_a_cord_at_the_optimum_is_dropped_with_why(lab):
    arm, prior, data = lab
    result = identify(arm, prior, data, workers=1)
    kinked = [d for d in result.dropped if d.startswith("slack_bra")]
    assert len(kinked) == 1 and "cord BRA went slack and taut" in kinked[0], result.dropped
    assert result.data.motions == ()  # what the posterior and its draws are made of
    # the rest is fitted as if the motion had not been driven
    holds_only = identify(arm, prior, dataclasses.replace(data, motions=()), workers=1)
    assert np.allclose(result.posterior.mean, holds_only.posterior.mean, rtol=0, atol=1e-12)
    assert np.allclose(result.posterior.covariance, holds_only.posterior.covariance, rtol=0, atol=1e-18)
