"""``identify fit --forces CSV``: the prior without the geometry fit's record, centred on the files before it.

The synthetic lab's geometry step (seeded true arm 1): its force-sensor CSV fitted by
``calibrate geometry`` and applied to copies of the bundled model files, with the record
and the backup ``calibrate apply`` makes. Nothing else was applied, so the prior that
leaves the geometry record out must be the documented defaults on the bundled arm, value
for value (an independent construction: ``default_prior`` reads no record), while the fit
starts from the applied files' values.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.calibrate.records import RECORD_FORMAT
from pantomime.cli import main, parse
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.cli import fit_inputs
from pantomime.identify.errors import IdentifyError
from pantomime.identify.force_prior import force_prior
from pantomime.identify.lab import run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.manifest import read_manifest
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior, from_records

SEED = 1
SAME = 1e-12  # [-] relative: the same numbers through two constructions (sums in another order)
PINNED = 1e-4  # [m] the geometry record pins some combination below this; the defaults none
MOVED = 1e-4  # [m] the geometry fit moves some value of a 3 mm-uncertain arm by more than this


@pytest.fixture(scope="module")
def applied(tmp_path_factory):
    """(geometry step, its CSV, a filled-in manifest of two holds on the applied arm)."""
    folder = tmp_path_factory.mktemp("forces")
    truth = true_arm(load_arm(), SEED)
    step = calibrate_geometry(truth, folder, seed=SEED)
    prior = default_prior(step.arm, ParameterSpace.of(step.arm, ("cord",)))
    holds = hold_candidates(step.arm, prior, candidate_holds(step.arm, poses=4)[:2])
    plan = Plan(tuple(holds), None, 0.0, 0.0, (), 0.0)
    session = run_lab(write_plan(folder / "lab", step.arm, plan, "test"), truth, seed=SEED)
    return step, folder / "geometry.csv", session.manifest


def _records_copy(step, tmp_path, extra=None, backups=True):
    """A copy of the step's records folder, plus record ``extra`` if given; without ``backups``, none to be found."""
    records = tmp_path / "records"
    shutil.copytree(step.records, records, ignore=None if backups else shutil.ignore_patterns("backups"))
    if not backups:  # the record lists its backups where apply ran: point that away too
        for path in records.glob("*-apply.json"):
            record = json.loads(path.read_text(encoding="utf-8"))
            record["backups"] = [str(tmp_path / "gone" / Path(b).name) for b in record["backups"]]
            path.write_text(json.dumps(record), encoding="utf-8")
    if extra is not None:
        (records / "29991231T235959Z-apply.json").write_text(json.dumps(extra), encoding="utf-8")  # the newest
    return records


def test_the_prior_is_the_defaults_on_the_files_before_the_geometry_fit(applied):
    step, csv, _ = applied
    given = force_prior(step.arm, step.records, csv)
    bundled = load_arm()
    space = ParameterSpace.of(bundled)
    assert [p.name for p in given.left_out] == [p.name for p in step.records.glob("*-apply.json")]
    assert given.arm.muscles_path.read_bytes() == bundled.muscles_path.read_bytes()  # the apply's backup
    assert given.prior.space.names == space.names
    np.testing.assert_allclose(given.prior.mean, space.nominal, rtol=SAME, atol=0.0)
    np.testing.assert_allclose(given.prior.covariance, default_prior(bundled).covariance, rtol=SAME, atol=0.0)
    applied_values = ParameterSpace.of(step.arm).nominal
    np.testing.assert_array_equal(given.start, applied_values)
    assert np.max(np.abs(given.start - given.prior.mean)) > MOVED  # the start is the geometry fit's
    # the record left in pins combinations (each muscle's length) the defaults leave at millimetres
    with_record = from_records(step.arm, step.records)
    lengths = np.isin(space.kinds, ("cord", "point"))  # [m] all, so the eigenvalues compare
    narrowest = [np.sqrt(max(np.linalg.eigvalsh(g.covariance[np.ix_(lengths, lengths)])[0], 0.0))
                 for g in (with_record, given.prior)]  # fmt: skip
    assert narrowest[0] < PINNED < narrowest[1]


def test_without_a_geometry_record_the_records_are_the_prior_as_they_are(applied, tmp_path):
    step, csv, _ = applied
    given = force_prior(step.arm, tmp_path / "no-records", csv)
    assert given.left_out == () and given.start is None and given.arm is step.arm
    np.testing.assert_array_equal(given.prior.covariance, from_records(step.arm, tmp_path / "no-records").covariance)


def _record(step, **fields):
    return {"format": RECORD_FORMAT, "urdf": str(step.urdf), "muscles": str(step.muscles),
            "changes": [], **fields}  # fmt: skip


@pytest.mark.parametrize(
    ("extra", "backups", "words"),
    [
        ("posterior", True, "identification's posterior"),
        ("hooke", True, "after the geometry fit"),
        (None, False, "backup"),
    ],
)
def test_refusals_name_the_record_and_the_fix(applied, tmp_path, extra, backups, words):
    step, csv, _ = applied
    record = None
    if extra == "posterior":
        record = _record(step, posterior={"names": [], "covariance": []})
    elif extra == "hooke":
        record = _record(step, changes=[{"file": str(step.muscles), "target": "colour gold", "field": "tubing_curve",
                                         "kind": "hooke", "old": None, "new": None}])  # fmt: skip
    records = _records_copy(step, tmp_path, record, backups)
    with pytest.raises(IdentifyError, match=words) as caught:
        force_prior(step.arm, records, csv)
    said = str(caught.value)
    assert "--forces" in said and ("without --forces" in said or "Restore" in said)


def test_fit_takes_the_rows_and_the_prior_before_the_geometry_fit(applied):
    step, csv, manifest = applied
    args = parse(["identify", "fit", str(manifest), "--forces", str(csv), "--urdf", str(step.urdf), "--records",
                  str(step.records), "--out", "unused"])  # fmt: skip
    arm, prior, data, start = fit_inputs(args, read_manifest(manifest))
    assert arm.muscles_path.parent.parent.name == "backups"
    assert data.forces is not None and data.forces.path == csv and len(data.forces.tension) > 100
    np.testing.assert_array_equal(start, ParameterSpace.of(step.arm).nominal)
    np.testing.assert_allclose(prior.mean, ParameterSpace.of(load_arm()).nominal, rtol=SAME, atol=0.0)


def test_fit_refuses_rows_its_record_was_not_fitted_to_before_any_work(applied, tmp_path, capsys):
    step, csv, manifest = applied
    other = tmp_path / "other.csv"
    shutil.copy(csv, other)
    out = tmp_path / "fit"
    argv = ["identify", "fit", str(manifest), "--forces", str(other), "--urdf", str(step.urdf), "--records",
            str(step.records), "--out", str(out)]  # fmt: skip
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "not of these rows" in err and str(other) in err
    assert not out.exists()


def test_a_missing_csv_is_named(applied, tmp_path):
    step, _, _ = applied
    with pytest.raises(IdentifyError, match="no such file"):
        force_prior(step.arm, step.records, tmp_path / "geometry.csv")
