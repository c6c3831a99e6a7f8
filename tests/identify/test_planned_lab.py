"""The issue's done-when chain as written: the runs ``identify plan`` proposes, every one of them fitted.

Two true arms drawn from the default uncertainties (path points 3 mm per coordinate): seed 3,
whose excitation is fitted, and seed 0, whose excitation's cords BRA and LAT2 go slack and taut
on the fitted arm. Seed 0's chain depends on round-off (the geometry fit's, through the planner's
choices): on the machine it was first measured on, the excitation's markers kinked there and the
fit dropped it, saying why; on an AMD EPYC (67 holds planned) its slopes agree within
KINK_TOLERANCE and it is fitted. There the search's draws at the prior's own spread ended 20
above the truth's basin, with BIClong's points 2 mm off on posterior sigmas of 0.03 mm (89 of
96 determined parameters within 3 sigma); at fit.DRAW_SPREAD a draw reaches it (93 of 97,
docs/identify.md, "Where the search misses the truth's basin").
The lab's order (docs/identify.md): the force-sensor geometry fit of the true arm, applied;
the prior from its record over every kind ``identify fit`` takes (cords, points, curves,
inertias, damping); the reach designed on that arm for 0 g (the flight) and its 1 g version;
``identify plan`` for the flight (holds and the 1 g excitation, at most 15 minutes of lab
time); every planned run driven on the true arm, seen by the camera model (1 mm per axis,
100 Hz) and identified, the excitation by its tangent. Then the reach designed on the
identified arm for 1 g and 0 g is driven on the true arm from its rest. tests/identify/
test_tracking.py runs the same chain with seeded holds and no excitation, and the lab's
trials after it; docs/measure_identify_coverage.py ``--excitation`` measures this chain's
band over twelve arms. 34 s (seed 3) and about 70 s (seed 0) at load 3: slow.
"""

import numpy as np
import pytest

from pantomime.identify.fit import identify
from pantomime.identify.lab import reach_tracking
from tests.identify.planned_chain import determined_z, planned_chain

pytestmark = pytest.mark.slow

#: seed: whether its planned excitation must be fitted (else it is fitted, or dropped for its kink: fit.KINK_TOLERANCE)
EXCITATION_FITTED = {3: True, 0: False}
LAB_TIME = 15 * 60  # [s] the most lab time for the planned runs
#: [m] the issue's figures: RMS and max in 1 g, RMS in 0 g (measured on seed 3: see docs/identify.md, "Coverage")
RMS_1G, MAX_1G, RMS_0G = 5e-3, 10e-3, 10e-3
#: share of the parameters the report calls determined within 3 posterior sigma of the truth: a Gaussian
#: puts 99.7 % there, so of ~100 determined ones a calibrated posterior misses about one in three runs
WITHIN = 0.95


@pytest.fixture(scope="module", params=sorted(EXCITATION_FITTED), ids=lambda seed: f"seed{seed}")
def chain(request, tmp_path_factory):
    seed = request.param
    truth, arm, prior, plan, data = planned_chain(seed, tmp_path_factory)
    return arm, truth, plan, identify(arm, prior, data, workers=1), seed


def test_the_plan_takes_at_most_15_minutes_and_its_excitation_is_fitted_unless_it_kinks(chain):
    _, _, plan, result, seed = chain
    assert plan.lab_time <= LAB_TIME, plan.lab_time
    assert [c.label for c in plan.chosen if c.kind == "motion"] == ["reach_1g"]
    assert result.converged, result.chi2 / result.dof
    fitted = [m.label for m in result.data.motions] == ["reach_1g"]
    if EXCITATION_FITTED[seed] or fitted:
        assert fitted, result.dropped
    else:
        assert result.data.motions == ()
        assert [d for d in result.dropped if d.startswith("reach_1g (") and "slopes" in d], result.dropped


def test_the_parameters_the_report_calls_determined_are_within_3_sigma_of_the_truth(chain):
    _, truth, _, result, seed = chain
    z, det = determined_z(result, truth)
    if EXCITATION_FITTED[seed]:
        only_excitation = np.isin(result.posterior.space.kinds, ("inertia", "damping"))  # what only it informs
        assert det[only_excitation].any()
    assert np.mean(z[det] < 3.0) >= WITHIN, (np.mean(z[det] < 3.0), z[det].max())


def test_the_sets_designed_on_the_identified_arm_track_on_the_true_arm(chain):
    arm, truth, _, result, _ = chain
    identified = result.posterior.space.apply(arm, result.posterior.mean)
    e1, e0 = reach_tracking(identified, truth, 9.81), reach_tracking(identified, truth, 0.0)
    assert np.sqrt(np.mean(e1**2)) <= RMS_1G and e1.max() <= MAX_1G, (np.sqrt(np.mean(e1**2)), e1.max())
    assert np.sqrt(np.mean(e0**2)) <= RMS_0G, np.sqrt(np.mean(e0**2))
