"""contraction-compare's band: the ratio on arms drawn from the prior, or from an identification's posterior."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pantomime.cli import main
from pantomime.design.contraction import compare_contractions, contraction_band
from pantomime.parameters.prior import from_records
from pantomime.table import CsvTable

ONE_ROW = {"speeds": (1.0,), "floors": (2.0,)}  # one (speed, floor) pair: 1.2 s an arm
POSTERIOR_SIGMA = 1e-9  # [parameter units] a posterior that pins every parameter: its arms are the nominal one


def _posterior_record(arm, space, path):
    """An identification's record whose posterior knows every parameter to POSTERIOR_SIGMA."""
    post = {"names": list(space.names), "covariance": (POSTERIOR_SIGMA**2 * np.eye(space.size)).tolist()}
    record = {"urdf": str(arm.urdf_path), "muscles": str(arm.muscles_path), "changes": [], "posterior": post}
    path.mkdir()
    (path / "20261224T000000Z-apply.json").write_text(json.dumps(record))
    return path


def test_the_band_is_the_beliefs_the_prior_spreads_and_a_sharp_posterior_does_not(arm, tmp_path):
    nominal = compare_contractions(arm, "reach", **ONE_ROW).rows[0].overall
    prior = from_records(arm, tmp_path / "no-records")
    wide = contraction_band(arm, prior, 3, seed=1, workers=1, **ONE_ROW)
    posterior = from_records(arm, _posterior_record(arm, prior.space, tmp_path / "records"))
    assert posterior.label.startswith("posterior of identify")
    sharp = contraction_band(arm, posterior, 2, seed=1, workers=1, **ONE_ROW)
    n, mean, sd, lo, hi = wide.summary()[0]
    assert n == 3 and sd > 0.02 * nominal  # the documented uncertainties move the ratio (sd 0.23 of 1.76 seen)
    # pinned: the drawn arms are the nominal arm to 1e-9 of each unit; the ratio to 1e-6 of itself
    assert sharp.overall == pytest.approx(np.full((2, 1), nominal), rel=1e-6)
    assert sharp.label.startswith("posterior of identify") and wide.label.startswith("prior")


def test_the_band_is_the_same_whichever_process_designs_which_arm(arm, tmp_path):
    prior = from_records(arm, tmp_path / "no-records")
    here = contraction_band(arm, prior, 2, seed=4, workers=1, **ONE_ROW)
    pool = contraction_band(arm, prior, 2, seed=4, workers=2, **ONE_ROW)
    np.testing.assert_array_equal(here.overall, pool.overall)


def test_contraction_compare_writes_the_band_it_prints(tmp_path, capsys):
    out = tmp_path / "cc"
    args = ["contraction-compare", "reach", "--speeds", "1", "--floors", "2", "--ensemble", "2", "--seed", "3",
            "--records", str(tmp_path / "no-records"), "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "Overall ratio on 2 arms drawn from the prior (documented defaults) (seed 3)" in printed
    table = CsvTable.read(out / "contraction_compare.csv")
    mean = table.floats(table.column("overall_mean", "-"))[0]
    assert np.isfinite(mean) and f"{mean:8.2f}" in printed
    assert table.floats(table.column("members_designed", "-"))[0] == 2
