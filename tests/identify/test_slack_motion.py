"""A motion whose cord goes slack and taut smoothly is fitted: the fit drops only a motion with a kink.

Across a cord's slack and taut events the analytical sensitivity does not hold, but the markers
may still be differentiable in theta: a cord paid out well past slack and taken in again bends
them smoothly, and the fit keeps such a motion. What it drops is a motion whose markers kink
(central differences that disagree between steps: seeded arm 0's planned excitation,
tests/identify/test_planned_lab.py). Lean, as test_tangent: test_loop's cords and
curves on seeded true arm 3, 8 holds and the first 2 s of the bundled reach with BRA's servo
paid out by 0.5 rad for half a second, which slackens BRA alone (about 10 s: slow).
"""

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


def test_a_motion_whose_cord_goes_slack_and_taut_smoothly_is_fitted(lab):
    from pantomime.identify.fit import _kinked_motions
    from pantomime.identify.problem import Problem

    arm, prior, data = lab
    result = identify(arm, prior, data, workers=1)
    assert [m.label for m in result.data.motions] == ["slack_bra"], result.dropped
    with Problem(arm, prior, result.data, workers=1) as problem:
        assert problem.state_events(result.x) == [("cord BRA went slack and taut",)]  # the events are there
        assert _kinked_motions(problem, result.x) == {}  # and the slopes agree within KINK_TOLERANCE
