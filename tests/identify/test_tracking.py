"""The issue's done-when figure at the default 3 mm path points: the lab's chain on a seeded true arm.

A true arm drawn from the default uncertainties (path points 3 mm per coordinate, cords
1 mm, curves from the muscle file's covariance: about 10 % on each colour's force
scale). The lab's order (docs/identify.md): the force-sensor geometry fit of the true arm
(points, cords and each colour's curve, 40 poses at 0.3 N), applied to copies of the
model files; the identification's prior from its record (``from_records``: points, cords
and curves correlated); the holds of ``POSES`` seeded poses planned on that arm,
observed by the camera model (1 mm per axis, 100 Hz), identified from the statics (cords,
points, curves: 111 parameters). Then the bundled reach is designed on the identified
arm for 1 g and for 0 g, and each set is driven on the true arm from its own rest: its
hand must track the designed target within the issue's figures. One arm (the fit takes
minutes on a loaded machine; the coverage over 10 true arms is tests/identify/test_coverage.py's,
on the cords and curves).

Then the lab's last step, issue 25's lab iteration: the 1 g reach designed on the identified
arm is driven on the true arm, observed by the same camera (its registration as the
identification fitted it), corrected, three trials; the true tracking is scored on the
true arm itself, free of the camera's errors.
"""

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.identify.camera_registration import identified_camera, read_registration, registration_record
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import _rest, reach_tracking, run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.lab_iteration import iterate_in_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, from_records

pytestmark = pytest.mark.slow

KINDS = ("cord", "point", "curve")
POSES = 12  # seeded poses of the holds (two pretensions each, those safe on the geometry-fit arm)
SEED = 3
#: [m] the issue's figures: RMS and max in 1 g, RMS in 0 g (measured 2.0 / 3.2 and 1.9 mm, docs/identify.md)
RMS_1G, MAX_1G, RMS_0G = 5e-3, 10e-3, 10e-3
WITHIN = 0.95  # share of the parameters within 3 sigma of the truth (measured 99-100 %: prior and posterior)
TRIALS, ITERATED = 3, 2e-3  # [m RMS] issue 25: three trials bring 1 g tracking of the bundled reach to 2 mm


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    nominal = load_arm()
    truth = true_arm(nominal, SEED)
    step = calibrate_geometry(truth, tmp_path_factory.mktemp("geometry"), seed=SEED)
    arm = step.arm
    prior = from_records(arm, step.records, ParameterSpace.of(arm, KINDS))
    plan = Plan(tuple(hold_candidates(arm, prior, candidate_holds(arm, poses=POSES))), None, 0.0, 0.0, (), 0.0)
    manifest = write_plan(tmp_path_factory.mktemp("lab"), arm, plan, "test")
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=SEED).manifest), arm)
    result = identify(arm, prior, data, workers=1)
    return nominal, arm, step, prior, truth, result, data


def _within(belief, truth) -> float:
    """Share of ``belief``'s parameters within 3 of its sigmas of the truth."""
    true = truth.theta_of(belief.space.names)
    return float(np.mean(np.abs(belief.mean - true) < 3.0 * belief.sigma))


def test_the_geometry_fit_on_the_true_arm_is_honest(world):
    _, _, step, prior, truth, _, _ = world
    # 480 taut rows of correct sigmas: the normalized RMS is 1 within about 0.1 (measured 0.87)
    assert 0.7 < step.result.residuals["rms_normalized"] < 1.2
    assert _within(prior, truth) >= WITHIN  # the prior from its record (measured 100 %)


def test_the_identified_parameters_are_within_their_posterior_sigmas(world):
    *_, truth, result, _ = world
    assert _within(result.posterior, truth) >= WITHIN


def test_the_set_designed_on_the_identified_arm_tracks_on_the_true_arm(world):
    nominal, arm, _, prior, truth, result, _ = world
    identified = prior.space.apply(arm, result.posterior.mean)
    e1, e0 = reach_tracking(identified, truth, 9.81), reach_tracking(identified, truth, 0.0)
    assert np.sqrt(np.mean(e1**2)) <= RMS_1G and e1.max() <= MAX_1G, (e1.mean(), e1.max())
    assert np.sqrt(np.mean(e0**2)) <= RMS_0G, e0.mean()
    before = reach_tracking(nominal, truth, 9.81)  # what calibration and identification bought (measured 131 mm)
    assert np.sqrt(np.mean(before**2)) > 4 * RMS_1G


def test_the_plan_can_take_the_target_designed_on_the_calibrated_arm(world):
    """identify plan --design: the bundled reach (designed on the nominal arm) rests seed 3's fitted arm past a stop.

    (So the plan was refused: docs/identify.md.)
    """
    from pantomime.errors import StaticsError
    from pantomime.identify.cli import target_set

    _, arm, *_ = world
    bundled = target_set(arm, "reach", 0.0, designed=False)
    with pytest.raises(StaticsError, match="past the elbow stop"):
        _rest(arm, bundled, 0.0, float(bundled.t[0]), arm.rest_q())
    designed = target_set(arm, "reach", 0.0, designed=True)
    q = _rest(arm, designed, 0.0, float(designed.t[0]), arm.rest_q())  # raises if it rests past a stop
    assert np.all(np.isfinite(q))


@pytest.fixture(scope="module")
def trials(world, tmp_path_factory):
    _, arm, _, prior, truth, result, data = world
    model = prior.space.apply(arm, result.posterior.mean)
    reach = design(model, gesture(model, "reach"), 9.81)
    return iterate_in_lab(model, truth, reach.instructions, 9.81, reach.t, reach.target_hand, TRIALS,
                          tmp_path_factory.mktemp("trials"), camera_seed=SEED,
                          registration=identified_camera(result, data))  # fmt: skip


def test_three_trials_bring_the_reach_designed_on_the_identified_arm_within_2_mm_on_the_true_arm(trials):
    rms = [trial.true_rms for trial in trials]
    print(f"\ntrue tracking [mm RMS] by trial: {np.round(1e3 * np.array(rms), 2)}")
    assert len(rms) == TRIALS + 1 and rms[-1] <= ITERATED, np.round(1e3 * np.array(rms), 2)
    assert rms[-1] < rms[0]  # the iteration bought something over the identified arm's own design


def test_the_registration_identify_fit_reports_reads_back_for_correct(world, tmp_path):
    import json

    *_, result, data = world
    (tmp_path / "report.json").write_text(json.dumps({"registration": registration_record(result, data)}))
    mean, cov = read_registration(tmp_path / "report.json")
    want_mean, want_cov = identified_camera(result, data)
    assert np.array_equal(mean, want_mean) and np.array_equal(cov, want_cov)
    assert np.all(np.linalg.eigvalsh(cov) > 0)  # a covariance the camera-error prior can whiten
