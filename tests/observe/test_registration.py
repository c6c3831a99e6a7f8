"""Registration: Kabsch recovers a known transform from noisy landmarks; reflections are refused."""

import json

import numpy as np
import pytest

from pantomime.errors import PantomimeError
from pantomime.observe.errors import ObservationError, RegistrationError
from pantomime.observe.landmarks import read_landmarks
from pantomime.observe.registration import RigidTransform, kabsch, read_transform
from pantomime.observe.synthetic import random_rotation

from .conftest import EXAMPLES

NOISE = 0.002  # [m] 1-sigma per axis, a digitised landmark
SIGMAS = 4.0  # [-] tolerances are 4 standard deviations of the estimate (false failure < 1e-4)


def rotation_angle(r):
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))


def landmarks(rng, n=12):
    """Non-coplanar points spread like an arm's landmarks over several poses [m], inertial frame."""
    return rng.uniform(-0.7, 0.7, size=(n, 3))


def test_kabsch_recovers_rotation_and_translation_from_noisy_landmarks(rng):
    truth = RigidTransform(random_rotation(rng), np.array([0.45, -0.30, 1.60]))
    p_i = landmarks(rng)
    p_c = truth.inverse().apply(p_i) + NOISE * rng.standard_normal(p_i.shape)
    fit = kabsch(p_c, p_i)
    # Small-angle least squares: cov(dtheta) = sigma^2 (sum |r|^2 I - r r^T)^-1 about the centroid.
    r = p_i - p_i.mean(axis=0)
    inertia = np.sum(r**2) * np.eye(3) - r.T @ r
    angle_sd = NOISE / np.sqrt(np.linalg.eigvalsh(inertia).min())
    angle_tol = SIGMAS * np.sqrt(3) * angle_sd  # [rad] over three axes
    assert rotation_angle(fit.transform.rotation @ truth.rotation.T) < angle_tol
    # Translation = centroid noise + rotation error times the camera-frame centroid's distance.
    lever = np.linalg.norm(p_c.mean(axis=0))
    translation_tol = SIGMAS * np.sqrt(3) * NOISE / np.sqrt(len(p_i)) + angle_tol * lever  # [m]
    assert np.linalg.norm(fit.transform.translation - truth.translation) < translation_tol
    # RMS residual: 3n - 6 degrees of freedom of noise left, sd of an RMS ~ 1/sqrt(2 dof).
    dof = 3 * len(p_i) - 6
    expected = NOISE * np.sqrt(dof / len(p_i))
    assert abs(fit.rms - expected) < SIGMAS * expected / np.sqrt(2 * dof)


def test_exact_landmarks_give_zero_residual(rng):
    truth = RigidTransform(random_rotation(rng), np.array([1.0, 2.0, 3.0]))
    p_i = landmarks(rng, 3)  # three points: the minimum, coplanar by construction
    fit = kabsch(truth.inverse().apply(p_i), p_i)
    assert fit.rms < 1e-12  # [m] round-off only
    np.testing.assert_allclose(fit.transform.rotation, truth.rotation, atol=1e-12)


def test_mirrored_landmarks_are_refused(rng):
    p_i = landmarks(rng)
    mirrored = p_i * np.array([1.0, 1.0, -1.0])  # a left-handed camera frame
    with pytest.raises(RegistrationError, match="mirror image"):
        kabsch(mirrored, p_i)


def test_given_reflection_is_refused_and_bad_input_is_named(tmp_path):
    with pytest.raises(RegistrationError, match="reflection"):
        RigidTransform(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    path = tmp_path / "t.json"
    path.write_text(json.dumps({"rotation": np.diag([1.0, -1.0, 1.0]).tolist(), "translation": [0, 0, 0]}))
    with pytest.raises(ObservationError, match="t.json.*reflection.*fix:"):
        read_transform(path)
    path.write_text(json.dumps({"rotation": np.eye(3).tolist(), "translation": [10, 0, 0], "unit": "cm"}))
    np.testing.assert_allclose(read_transform(path).translation, [0.1, 0, 0])


def test_degenerate_landmarks_are_refused():
    line = np.outer(np.linspace(0, 1, 4), [1.0, 2.0, 3.0])
    with pytest.raises(RegistrationError, match="one line"):
        kabsch(line, line)
    with pytest.raises(RegistrationError, match="at least 3"):
        kabsch(np.eye(3)[:2], np.eye(3)[:2])
    assert issubclass(RegistrationError, PantomimeError)


def test_example_landmark_file_recovers_the_synthetic_camera(arm):
    truth = json.loads((EXAMPLES / "truth.json").read_text())["camera_to_inertial"]
    fit = read_landmarks(EXAMPLES / "reach_landmarks.csv", arm)
    assert len(fit.names) == 9
    # 9 landmarks of 2 mm noise spread over ~0.7 m: rotation good to ~5 mrad, translation ~10 mm at 4 sigma.
    assert rotation_angle(fit.transform.rotation @ np.array(truth["rotation"]).T) < 0.005
    assert np.linalg.norm(fit.transform.translation - truth["translation_m"]) < 0.010
    assert 0.001 < fit.rms < 0.005  # [m] expected 2 mm x sqrt(21/9) = 3.1 mm
