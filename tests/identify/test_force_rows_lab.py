"""The force sensors' rows fitted as data with the holds, in place of the geometry record.

Seeded true arm 1, the lab's chain (tests/identify/planned_chain.py: the geometry fit, the
holds ``identify plan`` chose for the 0 g reach on the geometry-fit arm, seen by the camera
model). The identification here takes the sensors' CSV itself (``LabData.forces``) under the
documented defaults on the nominal arm, from the geometry fit's values (``identify(...,
start=)``): the record, their Laplace Gaussian, is a tangent of the rows' curved valley, and
on seeded arm 9 it held the truth 7.4 sigma out along one direction (docs/identify.md, "The
geometry record's tangent"). The search over starts then draws from the statics' Laplace
Gaussian; on this arm the statics' own basin is the shallow one (as with the record:
tests/identify/test_starts.py). Holds only: about 150 s, slow.
"""

import dataclasses

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.identify.fit import identify
from pantomime.identify.force_rows import ForceRows
from pantomime.identify.lab_geometry import geometry_tensions
from pantomime.parameters import ParameterSpace, default_prior
from tests.identify.planned_chain import KINDS, determined_z, planned_chain

pytestmark = pytest.mark.slow

SEED = 1
#: [-] the robust cost the deeper basin saves at least: measured 103.0 (496.5 against 393.5; the
#: sensors' 479 rows are in both), as test_starts' 98.6 with the record
DEEPER = 50.0
DROPPED = 5  # holds at most without a rest pose near the one seen (measured 3, as with the record)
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
    return truth, holds, identify(nominal, prior, holds, workers=1, start=start)


def test_a_draw_of_the_statics_laplace_gaussian_finds_the_deeper_basin(sensed):
    _, _, result = sensed
    costs = result.start_costs
    assert result.start_kept > 0 and costs[0] - costs[result.start_kept] > DEEPER, costs
    assert result.converged, result.chi2 / result.dof


def test_the_holds_rest_near_where_they_were_seen(sensed):
    _, data, result = sensed
    assert len(data.holds) - len(result.data.holds) <= DROPPED, result.dropped


def test_the_determined_parameters_are_within_3_sigma_of_the_truth(sensed):
    truth, _, result = sensed
    z, det = determined_z(result, truth)
    assert np.mean(z[det] < 3.0) >= WITHIN, (int(np.sum(z[det] < 3.0)), int(det.sum()), z[det].max())
    assert result.posterior.sources[-1].endswith(f"{result.data.forces.size} force-sensor rows of geometry.csv")
