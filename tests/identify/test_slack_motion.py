"""A motion whose cord goes slack and taut smoothly is fitted: the fit drops only a motion with a kink.

Across a cord's slack and taut events the analytical sensitivity does not hold, but the markers
may still be differentiable in theta: a cord paid out well past slack and taken in again bends
them smoothly, and the fit keeps such a motion. What it drops is a motion whose markers kink
(central differences that disagree between steps: seeded arm 0's planned excitation,
tests/identify/test_planned_lab.py). Lean, as test_tangent: test_loop's cords and
curves on seeded true arm 3, 8 holds and the first 2 s of the bundled reach with BRA's servo
paid out by 0.5 rad for half a second, which slackens BRA alone (about 10 s: slow).
"""

import pytest

from pantomime import InstructionSet, load_arm
from pantomime.identify.fit import identify
from tests.identify.lean_lab import lean_lab, reach_start

pytestmark = pytest.mark.slow

DURATION = 2.0  # [s] of the bundled reach
PAID_OUT = -0.5  # [rad] on BRA's servo over the window below: BRA goes slack, and taut again
WINDOW = (0.5, 1.0)  # [s] from the set's start


def _slackening(arm) -> InstructionSet:
    reach = reach_start(arm, DURATION)
    t, values = reach.t, reach.values.copy()
    values[(t > t[0] + WINDOW[0]) & (t < t[0] + WINDOW[1]), reach.names.index("BRA")] += PAID_OUT
    return InstructionSet(t, reach.names, values, reach.interpolation)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    return lean_lab(tmp_path_factory.mktemp("lab"), "slack_bra", "slack_bra", _slackening(load_arm()), DURATION)


def test_a_motion_whose_cord_goes_slack_and_taut_smoothly_is_fitted(lab):
    from pantomime.identify.fit import _kinked_motions
    from pantomime.identify.problem import Problem

    arm, prior, data = lab
    result = identify(arm, prior, data, workers=1)
    assert [m.label for m in result.data.motions] == ["slack_bra"], result.dropped
    with Problem(arm, prior, result.data, workers=1) as problem:
        assert problem.state_events(result.x) == [("cord BRA went slack and taut",)]  # the events are there
        assert _kinked_motions(problem, result.x) == {}  # and the slopes agree within KINK_TOLERANCE
