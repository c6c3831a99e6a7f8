"""Importers: good files are read in SI units; malformed ones are refused with file, row, column and fix."""

import numpy as np
import pytest

from pantomime.driver.frame_log import FrameLog
from pantomime.errors import PantomimeError
from pantomime.observe import AngleObservation, DistanceObservation, HandObservation, ObservationError
from pantomime.observe.accelerometer import convert, gravity_from_specific_force
from pantomime.observe.drive_log import read_drive_log
from pantomime.observe.landmarks import read_landmarks
from pantomime.observe.load import load_observation
from pantomime.physics.gravity import from_csv as read_gravity

from .conftest import EXAMPLES


def write(tmp_path, text, name="obs.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_example_files_are_read_in_si_and_marked_synthetic():
    video = load_observation(EXAMPLES / "reach_video.csv")
    assert isinstance(video, HandObservation) and video.frame == "camera" and video.sync is None
    assert np.all(np.abs(video.hand) < 3.0)  # cm were converted to m
    angle = load_observation(EXAMPLES / "reach_elbow_angle.csv")
    assert isinstance(angle, AngleObservation) and angle.names == ("theta2",) and angle.sync == pytest.approx(0.5)
    assert np.all(np.abs(angle.angles) < np.pi)  # deg -> rad
    sonic = load_observation(EXAMPLES / "reach_sonic.csv")
    assert isinstance(sonic, DistanceObservation)
    np.testing.assert_allclose(sonic.direction, [0, 0, -1])
    for name in (
        "reach_video.csv",
        "reach_landmarks.csv",
        "reach_elbow_angle.csv",
        "reach_sonic.csv",
        "flight_accelerometer.csv",
    ):
        assert "SYNTHETIC" in (EXAMPLES / name).read_text().splitlines()[0]


def test_videopoint_tab_export_with_units_on_the_command_line(tmp_path):
    path = write(tmp_path, "Time\tx1\ty1\tz1\n0.0\t10\t20\t30\n0.0333\t11\t21\t31\n")
    obs = load_observation(path, units="mm", frame="camera")
    np.testing.assert_allclose(obs.hand[1], [0.011, 0.021, 0.031])


@pytest.mark.parametrize(
    "text, kwargs, row, column, message",
    [
        ("# frame: camera\nTime (s),x (m),y (m),z (m)\n0,1,2,3\n0.1,1,,3\n", {}, 4, "y (m)", "blank"),
        ("# frame: camera\nTime (s),x (m),y (m),z (m)\n0,1,2,3\n0.1,1,abc,3\n", {}, 4, "y (m)", "not a number"),
        ("# frame: camera\nTime (s),x (m),y (m),z (m)\n0,1,2,3\n0.1,1,2\n", {}, 4, None, "3 values for 4"),
        ("# frame: camera\nTime (s),x (m),y (m),z (m)\n0,1,2,3\n0,1,2,3\n", {}, 4, "Time (s)", "does not increase"),
        ("# frame: camera\nTime (s),x,y,z\n0,1,2,3\n0.1,1,2,3\n", {}, 2, "x", "no length unit"),
        (
            "# frame: camera\nTime (s),x (furlong),y (m),z (m)\n0,1,2,3\n0.1,1,2,3\n",
            {},
            2,
            "x (furlong)",
            "unknown length unit",
        ),
        (
            "# frame: camera\nTime (s),x (m),y (m),z (m)\n0,1,2,3\n0.1,1,2,3\n",
            {"units": "cm"},
            2,
            "x (m)",
            "command line says",
        ),
        ("Time (s),x (m),y (m),z (m)\n0,1,2,3\n0.1,1,2,3\n", {}, 1, None, "frame of x, y, z is not declared"),
        ("0,1,2,3\n0.1,1,2,3\n", {}, 1, None, "numbers, not a header"),
        ("# frame: inertial\nTime (s),Distance (m)\n0,1\n0.1,1\n", {}, 2, None, "no '# origin:'"),
        ("# frame: camera\nTime (s),speed (m/s)\n0,1\n0.1,1\n", {}, 2, None, "cannot tell what was observed"),
        ("# sync: soon\nTime (s),theta2 (deg)\n0,1\n0.1,1\n", {}, 1, None, "is not a time"),
    ],
)
def test_malformed_observations_are_refused_clearly(tmp_path, text, kwargs, row, column, message):
    path = write(tmp_path, text)
    with pytest.raises(ObservationError, match=message) as info:
        load_observation(path, **kwargs)
    text = str(info.value)
    assert text.startswith(str(path)) and f"row {row}" in text and "fix:" in text
    if column is not None:
        assert f"column '{column}'" in text
    assert isinstance(info.value, PantomimeError)


def test_missing_file_and_bad_landmarks_are_refused(tmp_path, arm):
    with pytest.raises(ObservationError, match="cannot read"):
        load_observation(tmp_path / "nope.csv")
    bad = write(tmp_path, "landmark,pose,x (m),y (m),z (m)\nshoulder,rest,0,0,0\nknee,rest,1,0,0\nhand,rest,0,1,0\n")
    with pytest.raises(ObservationError, match=r"row 3, column 'landmark': unknown landmark 'knee'.*fix:"):
        read_landmarks(bad, arm)
    bad = write(tmp_path, "landmark,pose,x (m),y (m),z (m)\nshoulder,rest,0,0,0\nelbow,up,1,0,0\nhand,rest,0,1,0\n")
    with pytest.raises(ObservationError, match=r"row 3, column 'pose'.*fix:"):
        read_landmarks(bad, arm)


def test_drive_log_gives_the_commands_as_sent(tmp_path, reach):
    path = tmp_path / "drive.csv"
    log = FrameLog(path, reach.names, {"set": "reach.csv"})
    log.frame(0, "approach", True, 0.0, 0.0, 0.0, reach.values[0], "ok")
    for k in range(5):
        t = 0.02 * k
        log.frame(k, "stream", k != 3, t, t + 0.001 * k, 0.001 * k, reach.values[0], "ok")
    log.finish("completed: 4 frames sent, 1 dropped")
    drive = read_drive_log(path)
    assert drive.t.size == 4 and drive.dropped == 1 and drive.outcome.startswith("completed")
    sent = drive.as_sent()
    np.testing.assert_allclose(sent.t, [0.0, 0.021, 0.042, 0.084])  # t0 + clock: the real timing
    assert drive.worst_late == pytest.approx(0.004)
    not_a_log = write(tmp_path, "frame,phase\n", "x.csv")
    with pytest.raises(ObservationError, match="row 1.*not a drive log.*fix:"):
        read_drive_log(not_a_log)


def test_accelerometer_log_becomes_gravity_with_the_right_sign(tmp_path):
    # On the ground the sensor reads +1 g along x_i (up): gravity is 9.81 m/s^2 along -x_i.
    np.testing.assert_allclose(gravity_from_specific_force(np.array([[9.81, 0, 0]])), [[-9.81, 0, 0]])
    # A sensor mounted with its x axis forward (z_i): R_i_s columns are its axes in i.
    r = np.column_stack([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]).astype(float)  # x_s = z_i, y_s = y_i, z_s = -x_i
    np.testing.assert_allclose(gravity_from_specific_force(np.array([[0, 0, -9.81]]), r), [[-9.81, 0, 0]], atol=1e-12)
    out = convert(EXAMPLES / "flight_accelerometer.csv", tmp_path / "g.csv")
    profile = read_gravity(out)  # the core reads it back
    assert profile.g[0, 0] == pytest.approx(-1.8 * 9.80665, abs=0.2)  # pull-up: 1.8 g down
    assert np.abs(profile(10.0)).max() < 0.2 * 9.80665  # 0 g phase: residual and noise only
    spike = write(tmp_path, "Time (s),ax (g),ay (g),az (g)\n0,1,0,0\n0.1,9,0,0\n", "a.csv")
    with pytest.raises(ObservationError, match=r"> 5 g.*fix:"):
        convert(spike, tmp_path / "g2.csv")
