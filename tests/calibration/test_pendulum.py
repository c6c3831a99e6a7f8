import math

import numpy as np
import pytest

from pantomime.calibrate import CalibrationDataError, CalibrationFitError, fit_pendulum
from pantomime.calibrate import synthetic as S
from pantomime.calibrate.pendulum import amplitude_factor, fit_sine_period
from tests.calibration.calib_helpers import replace_line, write

# A recovered value must lie within this many of its own stated sigmas of the truth.
# 3 sigma: a correct 1-sigma fails a single check with probability 0.27 %; the seeds
# are fixed, so the test is deterministic either way.
RECOVERY_SIGMAS = 3.0


def test_amplitude_series_matches_exact_elliptic_period():
    from scipy.special import ellipk

    theta0 = 0.5  # [rad]
    exact = 2 / math.pi * ellipk(math.sin(theta0 / 2) ** 2)  # T / T0 of the full pendulum
    # Series truncated after theta^6: error of order theta^8 ~ 4e-5 at 0.5 rad.
    assert amplitude_factor(theta0) == pytest.approx(exact, abs=1e-5)


@pytest.mark.parametrize("truth,two", [(S.UPPER_ARM, True), (S.FOREARM, False)])
def test_recovers_inertias_from_periods(tmp_path, rng, truth, two):
    csv = write(tmp_path, "p.csv", S.pendulum_csv(truth, rng, two_pivots=two))
    r = fit_pendulum(csv, plot=tmp_path / "p.png")
    for key in ("I_yy", "I_zz", "com_x"):
        est = r.estimates[key]
        assert abs(est.value - truth[key]) < RECOVERY_SIGMAS * est.sigma, key
    assert (tmp_path / "p.png").stat().st_size > 1000
    fields = {u["field"] for u in r.updates}
    assert {"mass", "iyy", "izz", "com_x"} <= fields


def test_recovers_inertia_from_raw_angle_records(tmp_path, rng):
    csv = write(tmp_path, "r.csv", S.pendulum_record_csv(S.FOREARM, rng, records=2, duration=6.0))
    r = fit_pendulum(csv)
    for key in ("I_yy", "I_zz"):
        est = r.estimates[key]
        assert abs(est.value - S.FOREARM[key]) < RECOVERY_SIGMAS * est.sigma, key


def test_sine_fit_period_of_clean_sine():
    t = np.arange(0, 5, 0.01)  # [s]
    theta = 0.01 * np.sin(2 * np.pi * t / 0.9 + 0.3)  # [rad]
    fit = fit_sine_period(t, theta, None)
    # The fit reports the small-amplitude period: the timed 0.9 s divided by the
    # finite-amplitude factor at 0.01 rad. Noise-free data: only round-off (1e-6).
    assert fit.period == pytest.approx(0.9 / amplitude_factor(0.01), rel=1e-6)


def test_sine_fit_that_does_not_converge_is_an_error(rng):
    t = np.arange(0, 5, 0.01)
    with pytest.raises(CalibrationFitError, match="did not converge"):
        fit_sine_period(t, rng.normal(0, 0.05, len(t)), 0.05, "noise.csv, lines 2-501")


@pytest.fixture
def good(rng):
    return S.pendulum_csv(S.UPPER_ARM, rng, trials=4)


def _line_of(path, needle):
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if needle in line:
            return i
    raise KeyError(needle)


def test_negative_period_names_file_and_line(tmp_path, good):
    text = good.replace("y,A,2,", "y,A,2,-", 1)
    csv = write(tmp_path, "neg.csv", text)
    with pytest.raises(CalibrationDataError) as e:
        fit_pendulum(csv)
    assert str(csv) in str(e.value) and f"line {_line_of(csv, 'y,A,2,-')}" in str(e.value)
    assert "positive" in str(e.value)


def test_zero_period(tmp_path, good):
    lines = good.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("z,B,1,"))
    cells = lines[i].split(",")
    cells[3] = "0"
    lines[i] = ",".join(cells)
    csv = write(tmp_path, "zero.csv", "\n".join(lines) + "\n")
    with pytest.raises(CalibrationDataError, match=rf"line {i + 1}: period = 0"):
        fit_pendulum(csv)


def test_nan(tmp_path, good):
    lines = good.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("y,B,3,"))
    cells = lines[i].split(",")
    cells[3] = "nan"
    lines[i] = ",".join(cells)
    csv = write(tmp_path, "nan.csv", "\n".join(lines) + "\n")
    with pytest.raises(CalibrationDataError, match=rf"nan.csv, line {i + 1}, column 'period \[s\]': nan is not finite"):
        fit_pendulum(csv)


def test_too_few_trials(tmp_path, rng):
    csv = write(tmp_path, "few.csv", S.pendulum_csv(S.UPPER_ARM, rng, trials=2))
    with pytest.raises(CalibrationDataError, match="too few trials"):
        fit_pendulum(csv)


def test_pivot_distance_larger_than_segment(tmp_path, rng):
    text = S.pendulum_csv(S.FOREARM, rng, trials=4, two_pivots=False)
    text = replace_line(text, "# param: com_distance", "# param: com_distance [m] = 0.60 +/- 0.001")
    csv = write(tmp_path, "far.csv", text)
    with pytest.raises(CalibrationDataError, match="larger than the segment"):
        fit_pendulum(csv)


def test_centimetres_where_metres_expected(tmp_path, rng):
    text = S.pendulum_csv(S.FOREARM, rng, trials=4, two_pivots=False)
    text = replace_line(text, "# param: com_distance", "# param: com_distance [m] = 17.8 +/- 0.1")
    csv = write(tmp_path, "cm.csv", text)
    with pytest.raises(CalibrationDataError, match="centimetres"):
        fit_pendulum(csv)


def test_wrong_unit_in_header(tmp_path, good):
    csv = write(tmp_path, "ms.csv", good.replace("period [s],", "period [ms],"))
    with pytest.raises(
        CalibrationDataError,
        match=r"column 'period \[ms\]': unit \[ms\] where \[s\] is expected; give it in \[s\] \(1 ms = 0.001 s\)",
    ):
        fit_pendulum(csv)


def test_negative_mass(tmp_path, good):
    text = replace_line(good, "# param: mass", "# param: mass [kg] = -0.18 +/- 0.001")
    csv = write(tmp_path, "m.csv", text)
    with pytest.raises(CalibrationDataError, match="line 4: mass = -0.18 kg is not positive"):
        fit_pendulum(csv)


def test_amplitude_in_degrees(tmp_path, good):
    lines = good.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("y,A,1,"))
    lines[i] = ",".join(lines[i].split(",")[:5] + ["12.0"])
    csv = write(tmp_path, "deg.csv", "\n".join(lines) + "\n")
    with pytest.raises(CalibrationDataError, match="degrees"):
        fit_pendulum(csv)
