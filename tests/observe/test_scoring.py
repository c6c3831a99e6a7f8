"""Scoring: a perfect observation scores zero within noise; a perturbed one scores the right errors."""

import numpy as np
import pytest

from pantomime.observe import AngleObservation, DistanceObservation, HandObservation
from pantomime.observe.compare import compare
from pantomime.observe.landmarks import model_landmarks
from pantomime.observe.registration import RigidTransform, kabsch
from pantomime.observe.scoring import interpolate
from pantomime.observe.synthetic import camera_landmarks, camera_track, random_rotation, with_stiffness
from pantomime.simulation import simulate

from .conftest import DURATION, RATE

NOISE = 0.002  # [m] digitising noise per axis
FPS = 30.0  # [Hz]
SIGMAS = 4.0  # [-] tolerance in standard deviations of the estimated figure
# Registration from 9 landmarks of 2 mm spread over ~0.7 m: rotation ~2 mrad, translation ~1 mm (1 sigma);
# at the hand (<= 0.75 m from the shoulder) that moves every error by at most ~2.5 mm at 4 sigma.
REGISTRATION_BOUND = 0.0025  # [m]


@pytest.fixture(scope="module")
def truth(arm, reach):
    """The 'real' arm: DELT1's tubing pulling twice as hard as the model says.

    (x2: the designed reach set holds its poses with a stiffness margin and the tubing's stiff
    toe (issue 12) adds to it, so a 50 % error moved the hand only 8 mm RMS vertically, too
    close to the 2 mm noise for the test's 5-sigma premise.)
    """
    return simulate(
        with_stiffness(arm, "DELT1", 2.0), reach, 9.81, duration=DURATION, sample_rate=RATE, check_start=False
    )


def test_perfect_observation_scores_zero_within_noise(nominal, rng):
    t = np.arange(0.0, DURATION, 1 / FPS)
    hand = interpolate(nominal.t, nominal.hand, t) + NOISE * rng.standard_normal((t.size, 3))
    c = compare(HandObservation(t, hand, "inertial", "perfect"), nominal, offset=0.0)
    n = t.size
    # RMS of n Gaussian samples: mean sigma, sd sigma / sqrt(2 n).
    np.testing.assert_allclose(c.errors.rms, NOISE, atol=SIGMAS * NOISE / np.sqrt(2 * n))
    assert c.errors.max_abs.max() < 5 * NOISE  # 5 sigma over 3 x 90 samples: p(false fail) ~ 1e-4
    assert abs(np.mean(c.errors.error)) < SIGMAS * NOISE / np.sqrt(3 * n)  # no bias


def test_perturbed_observation_in_a_camera_frame_is_scored_with_the_right_errors(arm, nominal, truth, rng):
    camera = RigidTransform(random_rotation(rng), np.array([0.45, -0.30, 1.60]))
    offset = -0.8  # [s] set time - camera time
    t_obs, hand_c = camera_track(truth.t, truth.hand, camera, FPS, 0.0, offset, NOISE, rng)
    observation = HandObservation(t_obs, hand_c, "camera", "synthetic", sync=-offset)
    poses = [arm.rest_euler, np.radians([-90.0, 60.0, 180.0, 45.0]), np.radians([-60.0, 45.0, 150.0, 80.0])]
    names, _, points_c = camera_landmarks(arm, poses, camera, NOISE, rng)
    points_i = np.array([model_landmarks(arm, pose)[n] for pose in poses for n in ("shoulder", "elbow", "hand")])
    registration = kabsch(points_c, points_i, names)
    c = compare(observation, nominal, registration=registration)

    # What the figures must be: truth minus nominal at the compared set times (no noise, no registration).
    expected = interpolate(truth.t, truth.hand, c.errors.t) - interpolate(nominal.t, nominal.hand, c.errors.t)
    assert c.errors.left_out > 0  # camera frames before the stream / after the prediction are not scored
    assert np.sqrt(np.mean(expected**2, axis=0)).min() > 5 * NOISE  # the perturbation is well above the noise
    # Per-sample error = expected + noise + registration error.
    residual = c.errors.error - expected
    bound = NOISE * (1 + SIGMAS / np.sqrt(2 * len(residual))) + REGISTRATION_BOUND
    np.testing.assert_array_less(np.sqrt(np.mean(residual**2, axis=0)), bound)
    rms_expected = np.sqrt(np.mean(expected**2, axis=0) + NOISE**2)
    np.testing.assert_allclose(c.errors.rms, rms_expected, atol=REGISTRATION_BOUND)
    np.testing.assert_allclose(c.errors.max_abs, np.abs(expected).max(axis=0), atol=5 * NOISE + REGISTRATION_BOUND)
    norm_expected = np.linalg.norm(expected, axis=1)
    assert c.errors.max_norm == pytest.approx(norm_expected.max(), abs=5 * NOISE + REGISTRATION_BOUND)


def test_elbow_angle_and_sonic_range_are_scored(nominal, truth, rng):
    sigma_angle = np.radians(0.5)  # [rad] goniometer noise
    t = np.arange(0.0, DURATION, 0.02)
    theta2 = np.interp(t, truth.t, truth.euler[:, 3]) + sigma_angle * rng.standard_normal(t.size)
    c = compare(AngleObservation(t, ("theta2",), theta2[:, None], "goniometer"), nominal, offset=0.0)
    expected = np.interp(t, truth.t, truth.euler[:, 3]) - np.interp(t, nominal.t, nominal.euler[:, 3])
    assert c.errors.rms[0] == pytest.approx(
        np.sqrt(np.mean(expected**2) + sigma_angle**2), abs=SIGMAS * sigma_angle / np.sqrt(2 * t.size)
    )

    sigma_d, origin, direction = 0.001, np.array([-0.3, 0.0, 1.0]), np.array([0.0, 0.0, -1.0])
    hand = interpolate(truth.t, truth.hand, t)
    d = (hand - origin) @ direction + sigma_d * rng.standard_normal(t.size)
    c = compare(DistanceObservation(t, d, origin, direction, "inertial", "sonic"), nominal, offset=0.0)
    expected = (hand - interpolate(nominal.t, nominal.hand, t)) @ direction
    assert c.errors.rms[0] == pytest.approx(
        np.sqrt(np.mean(expected**2) + sigma_d**2), abs=SIGMAS * sigma_d / np.sqrt(2 * t.size)
    )


def test_figures_draw_the_observation_the_prediction_and_their_difference(nominal, rng, tmp_path):
    from pantomime.observe.figures import components_figure, paths_3d_figure
    from tests.plot_checks import assert_legends_clear_of_data, assert_no_overlapping_text, legend_labels

    t = np.arange(0.0, DURATION, 1 / FPS)
    hand = interpolate(nominal.t, nominal.hand, t) + NOISE * rng.standard_normal((t.size, 3))
    c = compare(HandObservation(t, hand, "inertial", "perfect"), nominal, offset=0.0)
    fig = components_figure(c)
    assert "gravity 9.81 m/s^2 down" in fig._suptitle.get_text()
    for j, axis in enumerate("xyz"):
        top, bottom = fig.axes[j], fig.axes[3 + j]
        predicted, observed = (line for line in top.get_lines() if len(line.get_xdata()) > 1)
        np.testing.assert_array_equal(predicted.get_ydata(), nominal.hand[:, j])
        np.testing.assert_array_equal(observed.get_ydata(), c.observed[:, j])
        assert top.get_ylabel() == f"{axis}_i [m]" and f"RMS {c.errors.rms[j] * 1e3:.2f} mm" in top.get_title()
        residual = [line for line in bottom.get_lines() if len(line.get_xdata()) > 2][0]
        np.testing.assert_allclose(residual.get_ydata(), c.errors.error[:, j] * 1e3)  # [mm]
    assert legend_labels(fig.legends[0]) == ["predicted", "observed"]
    assert_no_overlapping_text(fig)
    assert_legends_clear_of_data(fig)
    fig = paths_3d_figure(c)
    assert legend_labels(fig.legends[0]) == ["predicted", "observed (registered)", "shoulder (origin of i)"]
