"""Observed markers from motion capture (.trc, .c3d): the same comparison as the CSV of the same data."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from pantomime.cli import main
from pantomime.observe.errors import ObservationError
from pantomime.observe.markers import read_markers, write_trc
from pantomime.observe.video import read_video

from .conftest import EXAMPLES, REACH

VIDEO = EXAMPLES / "reach_video.csv"
FPS = 30.0  # [Hz] the example's camera
FLOAT32_AGREE = 1e-7  # [m] C3D stores float32: 6e-8 relative of ~2 m lab coordinates
ELBOW_OFFSET = np.array([0.0, -0.2, 0.1])  # [m] a second marker, so the files hold more than the hand


def marker_files(tmp_path, hide=True):
    """reach_video.csv's hand track (camera frame) at exactly 30 fps as CSV, TRC and C3D (mm), plus an elbow marker."""
    video = read_video(VIDEO)
    t = np.arange(video.t.size) / FPS  # the example's times, unrounded
    rows = "\n".join(f"{tk:.17g},{x:.17g},{y:.17g},{z:.17g}" for tk, (x, y, z) in zip(t, 1e3 * video.hand))
    csv = tmp_path / "reach.csv"
    csv.write_text(f"# frame: camera\nTime (s),x (mm),y (mm),z (mm)\n{rows}\n")
    video = read_video(csv)
    markers = {"elbow": video.hand + ELBOW_OFFSET, "hand": video.hand}
    trc = write_trc(tmp_path / "reach.trc", video.t, markers)
    ezc3d = pytest.importorskip("ezc3d", reason="install the extra: pip install 'pantomime[c3d]'")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [FPS]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(markers)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, len(markers), video.t.size))
    points[:3] = np.stack([1e3 * markers[n] for n in markers], axis=1).transpose(2, 1, 0)
    if hide:
        points[:3, 1, 5] = np.nan  # the hand hidden in one frame
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "reach.c3d"))
    return video, csv, trc, tmp_path / "reach.c3d"


def flat(tree, prefix=""):
    """{'errors.rms.x': 0.02, ...} of a nested comparison.json (numbers only)."""
    if isinstance(tree, dict):
        return {k: v for key, sub in tree.items() for k, v in flat(sub, f"{prefix}{key}.").items()}
    if isinstance(tree, list):
        return {k: v for i, sub in enumerate(tree) for k, v in flat(sub, f"{prefix}{i}.").items()}
    return {prefix[:-1]: tree} if isinstance(tree, (int, float)) and not isinstance(tree, bool) else {}


def test_trc_and_c3d_give_the_hand_track(tmp_path):
    video, _, trc, c3d = marker_files(tmp_path)
    from_trc = read_markers(trc)
    assert from_trc.frame == "camera"  # a lab frame: registered like a camera
    np.testing.assert_array_equal(from_trc.t, video.t)
    np.testing.assert_allclose(from_trc.hand, video.hand, rtol=1e-15, atol=1e-15)
    from_c3d = read_markers(c3d)
    keep = np.arange(video.t.size) != 5
    assert "1 frames missing" in from_c3d.source
    np.testing.assert_allclose(from_c3d.t, video.t[keep], rtol=0, atol=1e-15)  # C3D: t = frame / rate
    np.testing.assert_allclose(from_c3d.hand, video.hand[keep], atol=FLOAT32_AGREE)
    np.testing.assert_allclose(read_markers(c3d, "elbow").hand, video.hand + ELBOW_OFFSET, atol=FLOAT32_AGREE)
    with pytest.raises(ObservationError, match=r"no marker 'wrist'.*\['elbow', 'hand'\]"):
        read_markers(trc, "wrist")


def run_compare(observed, out, extra=()):
    args = ["compare", str(observed), "--set", str(REACH), "--landmarks", str(EXAMPLES / "reach_landmarks.csv")]
    args += ["--duration", "3", "--rate", "50", "--ensemble", "0", "--max-lag", "2", "--out", str(out), *extra]
    assert main(args) == 0
    return json.loads((out / "comparison.json").read_text())


@pytest.mark.slow
def test_trc_and_c3d_give_the_same_comparison_as_the_csv(tmp_path):
    _, csv_file, trc, c3d = marker_files(tmp_path, hide=False)
    csv = flat(run_compare(csv_file, tmp_path / "csv"))
    assert csv["errors.rms.x"] > 1e-3 and csv["registration.rms_m"] > 0.001  # a real comparison
    for observed, agree in ((trc, 1e-12), (c3d, FLOAT32_AGREE)):  # [m] TRC: the same digits; C3D: float32
        other = flat(run_compare(observed, tmp_path / observed.suffix[1:]))
        assert other.keys() == csv.keys()
        assert other == pytest.approx(csv, rel=1e-6, abs=agree)
    assert (tmp_path / "csv" / "prediction.mot").is_file() and (tmp_path / "csv" / "prediction.sto").is_file()


def test_c3d_without_ezc3d_names_the_extra(tmp_path, monkeypatch):
    (tmp_path / "x.c3d").write_bytes(b"\0" * 512)
    monkeypatch.setitem(sys.modules, "ezc3d", None)
    with pytest.raises(ObservationError, match=r"pantomime\[c3d\]"):
        read_markers(tmp_path / "x.c3d")
