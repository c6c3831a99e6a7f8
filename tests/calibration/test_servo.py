import pytest

from pantomime.calibrate import CalibrationDataError, fit_servo
from pantomime.calibrate import synthetic as S
from pantomime.calibrate.servo import rig_toml
from tests.calibration.calib_helpers import write

RECOVERY_SIGMAS = 3.0  # see test_pendulum.py


def test_recovers_pulse_maps_and_horn_radii(tmp_path, rng):
    truth = S.servo_truth(["DELT1", "BIClong", "BRA"], rng)
    pulse, horn = S.servo_csvs(truth, rng)
    r = fit_servo(write(tmp_path, "p.csv", pulse), write(tmp_path, "h.csv", horn), plot=tmp_path / "s.png")
    for name, (p0, spr, radius) in truth.items():
        for key, value in (("pulse_at_zero", p0), ("us_per_rad", spr), ("horn_radius", radius)):
            est = r.estimates[f"{name}.{key}"]
            assert abs(est.value - value) < RECOVERY_SIGMAS * est.sigma, (name, key)
    text = rig_toml(r)
    import tomlkit

    rig = tomlkit.parse(text).unwrap()
    assert rig["channels"]["BRA"]["channel"] == 2
    assert {u["field"] for u in r.updates} == {"servo.horn_radius"}


def test_pulse_in_milliseconds_is_refused(tmp_path, rng):
    pulse, _ = S.servo_csvs(S.servo_truth(["DELT1"], rng), rng)
    lines = pulse.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("DELT1,"))
    cells = lines[i].split(",")
    cells[2] = "1.5"
    lines[i] = ",".join(cells)
    with pytest.raises(CalibrationDataError, match=rf"line {i + 1}: pulse = 1.5 .*microseconds"):
        fit_servo(write(tmp_path, "ms.csv", "\n".join(lines) + "\n"))


def _channel(pulse_text: str, edit) -> str:
    """The pulse CSV with ``edit(cells)`` applied to every DELT1 row."""
    lines = pulse_text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("DELT1,"):
            cells = line.split(",")
            edit(cells)
            lines[i] = ",".join(cells)
    return "\n".join(lines) + "\n"


def test_constant_angle_is_refused_not_written(tmp_path, rng, capsys):
    """A horn that does not move used to give 5.8e18 us/rad in the rig file, with exit 0."""
    from pantomime.cli import main

    pulse, _ = S.servo_csvs(S.servo_truth(["DELT1"], rng), rng)
    csv = write(tmp_path, "still.csv", _channel(pulse, lambda c: c.__setitem__(3, "1.2000")))
    with pytest.raises(CalibrationDataError, match="'DELT1': the angle does not change with the pulse"):
        fit_servo(csv)
    assert main(["calibrate", "servo", str(csv), "-o", str(tmp_path / "out")]) == 1
    assert not (tmp_path / "out" / "still.rig.toml").exists()


def test_constant_pulse_is_refused_without_a_traceback(tmp_path, rng):
    pulse, _ = S.servo_csvs(S.servo_truth(["DELT1"], rng), rng)
    csv = write(tmp_path, "one.csv", _channel(pulse, lambda c: c.__setitem__(2, "1500")))
    with pytest.raises(CalibrationDataError, match="'DELT1': every row has the same pulse"):
        fit_servo(csv)


def test_zero_horn_turns_are_refused_without_a_traceback(tmp_path, rng):
    pulse, horn = S.servo_csvs(S.servo_truth(["DELT1"], rng), rng)
    lines = horn.splitlines()
    lines = [",".join([ln.split(",")[0], "0", *ln.split(",")[2:]]) if ln.startswith("DELT1,") else ln for ln in lines]
    with pytest.raises(CalibrationDataError, match="'DELT1': every row has the same turns"):
        fit_servo(write(tmp_path, "p.csv", pulse), write(tmp_path, "h.csv", "\n".join(lines) + "\n"))
