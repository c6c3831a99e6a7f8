"""Time alignment: a known offset is recovered by cross-correlation and by a sync event."""

import numpy as np
import pytest

from pantomime.observe import HandObservation
from pantomime.observe.compare import align, compare
from pantomime.observe.errors import AlignmentError
from pantomime.observe.observable import observable
from pantomime.observe.registration import RigidTransform
from pantomime.observe.synthetic import camera_track, random_rotation
from pantomime.observe.time_alignment import cross_correlate, from_sync, rate_signal

NOISE = 0.002  # [m] digitising noise per axis
FPS = 30.0  # [Hz] video
OFFSET = -1.30  # [s] set time - camera time: the camera started 1.3 s before the stream


def camera_observation(nominal, rng, sync=None):
    camera = RigidTransform(random_rotation(rng), np.array([0.45, -0.30, 1.60]))
    t, hand_c = camera_track(nominal.t, nominal.hand, camera, FPS, 0.0, OFFSET, NOISE, rng)
    return HandObservation(t, hand_c, "camera", "synthetic", sync), camera


def test_cross_correlation_recovers_a_known_offset(nominal, rng):
    observation, camera = camera_observation(nominal, rng)
    # Hand speed does not depend on the frame, so no registration is needed to align.
    alignment = align(observable(observation, camera), nominal, None, 0.0, None, max_lag=3.0)
    assert alignment.method == "cross-correlation"
    assert alignment.resolution == pytest.approx(1 / FPS)
    assert abs(alignment.offset - OFFSET) <= alignment.resolution  # within one video frame
    assert alignment.correlation > 0.95  # same motion, 2 mm noise


def test_sync_event_gives_the_offset_and_frame_resolution(nominal, rng):
    observation, camera = camera_observation(nominal, rng, sync=-OFFSET)
    comparison = compare(observation, nominal, transform=camera)
    assert comparison.alignment.method == "sync event"
    assert comparison.alignment.offset == pytest.approx(OFFSET, abs=1e-12)
    assert comparison.alignment.resolution == pytest.approx(1 / FPS)
    assert from_sync(2.0, 0.5, np.arange(10) * 0.01).offset == pytest.approx(-1.5)


def test_unrelated_signals_are_refused(rng):
    t = np.arange(0, 5, 0.01)
    reference = np.sin(2 * np.pi * 0.5 * t) ** 2
    with pytest.raises(AlignmentError, match="sync"):
        cross_correlate(t, reference, t, rng.standard_normal(t.size), max_lag=1.0)
    with pytest.raises(AlignmentError, match="too few"):
        rate_signal(t[:2], reference[:2])
