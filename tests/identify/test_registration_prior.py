"""The registration's covariance against Monte Carlo registrations of landmarks set with a goniometer."""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.identify.camera import LANDMARK_POSES
from pantomime.identify.errors import ManifestError
from pantomime.identify.manifest import read_manifest
from pantomime.identify.registration import kabsch_covariance, landmark_covariance
from pantomime.observe.landmarks import model_landmarks
from pantomime.observe.registration import RigidTransform, kabsch
from pantomime.observe.synthetic import random_rotation

POSE_SIGMA, LANDMARK_SIGMA = 0.003, 1e-3  # [rad], [m]: the synthetic camera's
DRAWS = 2000  # Monte Carlo registrations: a standard deviation to 1.6 %
SIGMA_RTOL = 0.08  # 5 x that: the covariance's sigmas against the draws'


def _poses(arm):
    return [np.asarray(arm.rest_euler) if p == "rest" else np.radians(p) for p in LANDMARK_POSES]


def _registration_errors(arm, rng):
    """(DRAWS, 6) (omega [rad], tau [m]) of Kabsch registrations, as the synthetic lab makes them."""
    to_i = RigidTransform(random_rotation(rng), rng.normal(0, 1, 3), "camera")
    stated = [model_landmarks(arm, p) for p in _poses(arm)]
    model = np.array([v for pts in stated for v in pts.values()])
    out = []
    for _ in range(DRAWS):
        held = [model_landmarks(arm, p + POSE_SIGMA * rng.standard_normal(4)) for p in _poses(arm)]
        seen = to_i.inverse().apply(np.array([v for pts in held for v in pts.values()]))
        seen = seen + LANDMARK_SIGMA * rng.standard_normal(seen.shape)
        fit = kabsch(seen, model).transform
        # observed = fit(to_i^-1 true) = D true + d, D = I + [omega]x to first order
        D = fit.rotation @ to_i.rotation.T
        d = fit.translation - D @ to_i.translation
        omega = 0.5 * np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
        out.append(np.concatenate([omega, d]))
    return np.array(out), model


def test_the_covariance_is_the_monte_carlo_registrations(arm):
    errors, points = _registration_errors(arm, np.random.default_rng(7))
    names = [n for p in _poses(arm) for n in model_landmarks(arm, p)]
    poses = [p for p in _poses(arm) for _ in model_landmarks(arm, p)]
    C = landmark_covariance(arm, names, poses, POSE_SIGMA, LANDMARK_SIGMA)
    cov, birge = kabsch_covariance(points, C, np.zeros_like(points))
    assert birge == 1.0
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), errors.std(axis=0), rtol=SIGMA_RTOL)
    # the landmarks' scatter alone, as if independent (the earlier estimate), misses the poses' share
    iid, _ = kabsch_covariance(points, LANDMARK_SIGMA**2 * np.eye(C.shape[0]), np.zeros_like(points))
    assert np.max(np.sqrt(np.diag(cov) / np.diag(iid))) > 1.5


def test_a_scatter_above_the_stated_sigmas_scales_the_covariance_up(arm):
    poses = [np.asarray(arm.rest_euler)] * 3
    names = ["shoulder", "elbow", "hand"]
    points = np.array([model_landmarks(arm, p)[n] for n, p in zip(names, poses)])
    C = landmark_covariance(arm, names, poses, POSE_SIGMA, LANDMARK_SIGMA)
    quiet, b1 = kabsch_covariance(points, C, np.zeros((3, 3)))
    loud, b2 = kabsch_covariance(points, C, np.full((3, 3), 0.01))
    assert b1 == 1.0 and b2 > 1.0 and loud == pytest.approx(b2 * quiet)


BAD_SIGMAS = ["pose_sigma = -1", "pose_sigma = 3.0", 'landmark_sigma = "1 mm"', "landmark_sigma = true"]


@pytest.mark.parametrize("text", BAD_SIGMAS)
def test_a_stated_registration_sigma_out_of_range_is_refused_naming_it(tmp_path, text):
    path = tmp_path / "runs.toml"
    path.write_text(
        'format = "pantomime-lab-runs/1"\n[registration.camera]\nlandmarks = "l.csv"\n' + text + "\n"
        '[[run]]\nname = "a"\nkind = "motion"\nset = "a.csv"\ngravity = 9.81\nregistration = "camera"\n'
    )
    with pytest.raises(ManifestError, match=r"\[registration\.camera\] (pose|landmark)_sigma = .*give a 1-sigma in"):
        read_manifest(path)
