"""The force sensors' rows fitted as data with the holds, in place of the geometry record.

Seeded true arm 1, the lab's chain (tests/identify/planned_chain.py: the geometry fit, the
holds ``identify plan`` chose for the 0 g reach on the geometry-fit arm, seen by the camera
model). The identification here takes the sensors' CSV itself (``LabData.forces``) under the
documented defaults on the nominal arm, from the geometry fit's values (``identify(...,
start=)``): the record, their Laplace Gaussian, is a tangent of the rows' curved valley, and
on seeded arm 9 it held the truth 7.4 sigma out along one direction (docs/identify.md, "The
geometry record's tangent"). The search over starts then draws from the statics' Laplace
Gaussian. Where the statics end hangs on round-off (tests/identify/test_starts.py): on the machine
this was first measured on (66 holds planned) they stopped at a robust cost of 496.5 and a draw
found the truth's basin at 393.5; with the static-inputs Jacobian of the rows (1e-8 relative
round-off) they stopped at 515.8 and no draw found it; on an AMD EPYC (64 holds planned) the
statics and every draw end at 415.5, with either Jacobian. So the test asserts the end: the
kept fit is the deepest start's, and the holds and rows refitted from the truth find no basin
deeper than it (:func:`~tests.identify.planned_chain.basin_costs`). Holds only: about 130 s, slow.
"""

import dataclasses

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.identify.fit import DEEPER_BY, identify
from pantomime.identify.force_rows import ForceRows
from pantomime.identify.lab_geometry import geometry_tensions
from pantomime.parameters import ParameterSpace, default_prior
from tests.identify.planned_chain import KINDS, basin_costs, determined_z, planned_chain

pytestmark = pytest.mark.slow

SEED = 1
#: [-] share of the holds at most without a rest pose near the one seen, or with a cord near slack, where
#: the fit ends (measured 3 of 66 and 6 of 64 on two machines, each a cord the true arm holds near slack)
DROPPED = 0.10
WITHIN = 0.95  # share of the determined parameters within 3 posterior sigma of the truth (measured 89 of 89)


@pytest.fixture(scope="module")
def sensed(tmp_path_factory):
    truth, arm, _, _, data = planned_chain(SEED, tmp_path_factory)
    csv = tmp_path_factory.mktemp("sensors") / "geometry.csv"
    csv.write_text(geometry_tensions(truth, SEED), encoding="utf-8")  # what calibrate_geometry fitted
    nominal = load_arm()
    holds = dataclasses.replace(data, motions=(), forces=ForceRows.read(csv, nominal))
    prior = default_prior(nominal, ParameterSpace.of(nominal, KINDS))
    start = ParameterSpace.of(arm, KINDS).nominal  # the geometry fit's values
    result = identify(nominal, prior, holds, workers=1, start=start)
    return truth, holds, result, basin_costs(result, nominal, truth)


def test_the_search_keeps_the_deepest_start_and_no_deeper_basin_holds_the_truth(sensed):
    _, _, result, (own, true) = sensed
    costs = result.start_costs
    assert costs[result.start_kept] <= min(costs) + DEEPER_BY, costs
    assert own <= true + DEEPER_BY, (own, true, costs)
    assert result.converged, result.chi2 / result.dof


def test_the_holds_rest_near_where_they_were_seen(sensed):
    _, data, result, _ = sensed
    assert len(data.holds) - len(result.data.holds) <= DROPPED * len(data.holds), result.dropped


def test_the_determined_parameters_are_within_3_sigma_of_the_truth(sensed):
    truth, _, result, _ = sensed
    z, det = determined_z(result, truth)
    assert np.mean(z[det] < 3.0) >= WITHIN, (int(np.sum(z[det] < 3.0)), int(det.sum()), z[det].max())
    assert result.posterior.sources[-1].endswith(f"{result.data.forces.size} force-sensor rows of geometry.csv")
