"""The holds' fit, searched over starts, ends in the basin that holds the truth.

Seeded true arm 1, the lab's chain (the force-sensor geometry fit and its record as the prior
over every kind, ``identify plan``'s holds for the 0 g reach, seen by the camera model). Where the
statics end depends on round-off: on the machine this was first measured on (66 holds planned),
the statics from the prior's mean stopped in a basin where 26 holds had no rest pose near the one
seen and the fit of the other 40 ended 174 in chi^2 above the truth's basin (PECM1's cord 18.8 mm
off; docs/identify.md, "With the excitation"), and a prior draw of the search (``fit.STARTS``)
found the deeper one; on an AMD EPYC with OpenBLAS 0.3.31 the geometry fit's round-off leads the
planner to 64 holds, and the statics and every draw end within 1 of each other (182.5-183.3). So
the test asserts the end, whichever start reached it: the kept fit is the deepest of the starts,
and the holds refitted from the truth find no basin deeper than it (:func:`basin_costs`). Holds
only (the excitation is the slow part of this chain; tests/identify/test_planned_lab.py fits it):
about 100 s, slow.
"""

import dataclasses

import numpy as np
import pytest

from pantomime.identify.fit import DEEPER_BY, STARTS, identify
from tests.identify.planned_chain import basin_costs, determined_z, planned_chain

pytestmark = pytest.mark.slow

SEED = 1
#: [-] share of the holds at most without a rest pose near the one seen, or with a cord near slack, where
#: the fit ends (measured 3 of 66 and 1 of 64 on two machines; 26 of 66 in the shallow basin)
DROPPED = 0.10
WITHIN = 0.95  # share of the determined parameters within 3 posterior sigma of the truth (test_planned_lab's)


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    truth, arm, prior, _, data = planned_chain(SEED, tmp_path_factory)
    holds = dataclasses.replace(data, motions=())
    result = identify(arm, prior, holds, workers=1)
    return truth, holds, result, basin_costs(result, arm, truth)


def test_the_search_keeps_the_deepest_start_and_no_deeper_basin_holds_the_truth(searched):
    _, _, result, (own, true) = searched
    costs = result.start_costs
    assert len(costs) == STARTS and costs[result.start_kept] <= min(costs) + DEEPER_BY, costs
    assert own <= true + DEEPER_BY, (own, true, costs)  # measured 183.25 against 183.26
    assert result.converged, result.chi2 / result.dof


def test_where_the_fit_ends_the_holds_have_their_rest_poses(searched):
    _, data, result, _ = searched
    assert len(data.holds) - len(result.data.holds) <= DROPPED * len(data.holds), result.dropped


def test_the_parameters_determined_there_are_within_3_sigma_of_the_truth(searched):
    truth, _, result, _ = searched
    z, det = determined_z(result, truth)
    assert np.mean(z[det] < 3.0) >= WITHIN, (int(np.sum(z[det] < 3.0)), int(det.sum()), z[det].max())
