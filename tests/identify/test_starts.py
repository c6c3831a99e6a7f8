"""The holds' fit searched from prior draws leaves the basin the statics stopped in.

Seeded true arm 1, the lab's chain (the force-sensor geometry fit and its record as the prior
over every kind, ``identify plan``'s holds for the 0 g reach, seen by the camera model): the
statics, from the prior's mean, end in a basin where 26 of 66 holds have no rest pose near the
one seen, and the fit of the other 40 ends 174 in chi^2 above the basin that holds the truth
(PECM1's cord 18.8 mm off; docs/identify.md, "With the excitation"). Three more fits of the
holds, from seeded prior draws (``fit.STARTS``), find the deeper basin, where the holds dropped
have rest poses near the ones seen again. Holds only (the excitation is the slow part of this
chain; tests/identify/test_planned_lab.py fits it): about 80 s, slow.
"""

import dataclasses

import numpy as np
import pytest

from pantomime.identify.fit import STARTS, identify
from tests.identify.planned_chain import determined_z, planned_chain

pytestmark = pytest.mark.slow

SEED = 1
#: [-] the robust cost the deeper basin saves at least: measured 98.6 (212.7 against 114.0), the
#: Laplace posterior's whole spread is about the number of coordinates (131) in chi^2, half of it in cost
DEEPER = 50.0
DROPPED = 5  # holds at most without a rest pose near the one seen at the deeper basin (measured 3; 26 in the other)
WITHIN = 0.95  # share of the determined parameters within 3 posterior sigma of the truth (test_planned_lab's)


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    truth, arm, prior, _, data = planned_chain(SEED, tmp_path_factory)
    holds = dataclasses.replace(data, motions=())
    return truth, holds, identify(arm, prior, holds, workers=1)


def test_a_prior_draw_finds_the_deeper_basin(searched):
    _, _, result = searched
    costs = result.start_costs
    assert len(costs) == STARTS and result.start_kept > 0, costs  # a draw, not the statics' own basin
    assert costs[0] - costs[result.start_kept] > DEEPER, costs
    assert result.converged, result.chi2 / result.dof


def test_at_the_deeper_basin_the_holds_have_their_rest_poses_again(searched):
    _, data, result = searched
    assert len(data.holds) - len(result.data.holds) <= DROPPED, result.dropped


def test_the_parameters_determined_there_are_within_3_sigma_of_the_truth(searched):
    truth, _, result = searched
    z, det = determined_z(result, truth)
    assert np.mean(z[det] < 3.0) >= WITHIN, (int(np.sum(z[det] < 3.0)), int(det.sum()), z[det].max())
