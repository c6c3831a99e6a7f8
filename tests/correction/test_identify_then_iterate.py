"""The lab's order on the synthetic lab: identify a seeded true arm, design the reach on it, iterate three trials.

The true arm is drawn from the default uncertainties except the path points, at
``PATH_SIGMA`` per coordinate (prior and truth; at the default 3 mm the identification does
not converge yet, docs/identify.md: set ``PATH_SIGMA = DEFAULT_PATH_SIGMA`` when it does).
The holds of ``POSES`` seeded poses are observed by the camera model and identified from
the statics (as tests/identify/test_tracking.py); the bundled reach is designed on the
identified arm for 1 g and corrected on the true arm by the lab iteration, with the same
camera (its registration as the identification fitted it). The true tracking is scored on
the true arm itself, free of the camera's errors.
"""

import numpy as np
import pytest

from pantomime import load_arm
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.identify.camera_registration import identified_camera, read_registration, registration_record
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import run_lab
from pantomime.identify.lab_iteration import iterate_in_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior

pytestmark = pytest.mark.slow

KINDS = ("cord", "point", "curve")  # what the identification fits (the truth also has inertia and damping off)
PATH_SIGMA = 1e-3  # [m] the path points' prior and truth (module docstring)
POSES = 12  # seeded poses of the holds
SEED = 3  # true arm and camera (identify lab's --seed: one camera for the holds and the trials)
GOAL = 2e-3  # [m RMS] issue 25: three trials bring 1 g tracking of the bundled reach to 2 mm on the true arm


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """(nominal arm, truth, identification, its lab data) of the module docstring's holds."""
    arm = load_arm()
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS), path_sigma=PATH_SIGMA)
    plan = Plan(tuple(hold_candidates(arm, prior, candidate_holds(arm, poses=POSES))), None, 0.0, 0.0, (), 0.0)
    manifest = write_plan(tmp_path_factory.mktemp("holds"), arm, plan, "test")
    truth = true_arm(arm, SEED, path_sigma=PATH_SIGMA)
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=SEED).manifest), arm)
    return arm, prior, truth, identify(arm, prior, data, workers=1), data


@pytest.fixture(scope="module")
def trials(identified, tmp_path_factory):
    arm, prior, truth, result, data = identified
    model = prior.space.apply(arm, result.posterior.mean)
    reach = design(model, gesture(model, "reach"), 9.81)
    return iterate_in_lab(
        model,
        truth,
        reach.instructions,
        9.81,
        reach.t,
        reach.target_hand,
        3,
        tmp_path_factory.mktemp("trials"),
        camera_seed=SEED,
        registration=identified_camera(result, data),
    )


def test_three_trials_bring_the_reach_designed_on_the_identified_arm_within_2_mm_on_the_true_arm(trials):
    rms = [tr.true_rms for tr in trials]
    assert rms[-1] <= GOAL, np.round(1e3 * np.array(rms), 2)
    assert rms[-1] < rms[0]  # the iteration bought something over the identified arm's own design


def test_the_registration_identify_fit_reports_reads_back_for_correct(identified, tmp_path):
    import json

    _, _, _, result, data = identified
    (tmp_path / "report.json").write_text(json.dumps({"registration": registration_record(result, data)}))
    mean, cov = read_registration(tmp_path / "report.json")
    want_mean, want_cov = identified_camera(result, data)
    assert np.array_equal(mean, want_mean) and np.array_equal(cov, want_cov)
    assert np.all(np.linalg.eigvalsh(cov) > 0)  # a covariance the camera-error prior can whiten
