import numpy as np
import pytest

from pantomime.calibrate import CalibrationDataError, fit_hooke
from pantomime.calibrate import synthetic as S
from tests.calibration.calib_helpers import write

RECOVERY_SIGMAS = 3.0  # see test_pendulum.py


def test_published_yellow_gives_the_slope_between_the_two_points(tmp_path):
    # theraband.md: yellow 13.3 N at 100 %, 19.1 N at 200 % of a 0.19 m piece.
    # The line through both points has slope (19.1 - 13.3) N / 0.19 m = 30.526 N/m; the
    # secant to 100 % (13.3 N / 0.19 m = 70.0 N/m, the bundled muscle file's value) is not
    # what these numbers imply for a Hooke's-law range. Exact arithmetic: 1e-9 relative.
    csv = write(tmp_path, "yellow.csv", S.published_yellow_csv())
    r = fit_hooke(csv)
    k = r.estimates["k"]
    assert k.value == pytest.approx(5.8 / 0.19, rel=1e-9)
    assert k.value == pytest.approx(30.53, abs=0.01)
    assert abs(k.value - 70.0) > 30 * k.sigma
    assert r.estimates["k_measured_at"].value == 0.19
    assert r.estimates["force_at_zero_elongation"].value == pytest.approx(7.5, abs=1e-9)
    # Rounding to 0.1 lbf (uniform, sigma 0.128 N) on both forces: sigma_k = sqrt(2) 0.128 / 0.19.
    assert k.sigma == pytest.approx(np.sqrt(2) * 0.1 * 4.448 / np.sqrt(12) / 0.19, rel=1e-3)
    assert {u["field"] for u in r.updates} == {"tubing.k", "tubing.k_measured_at"}


def test_bundled_example_file_is_the_published_chart():
    from tests.calibration.calib_helpers import EXAMPLES

    r = fit_hooke(EXAMPLES / "hooke_yellow_published.csv")
    assert r.estimates["k"].value == pytest.approx(30.526, abs=1e-3)


def test_recovers_k_and_excludes_the_nonlinear_start(tmp_path, rng):
    csv = write(tmp_path, "blue.csv", S.hooke_csv(rng))
    r = fit_hooke(csv, plot=tmp_path / "h.png")
    k = r.estimates["k"]
    assert abs(k.value - S.BLUE["k"]) < RECOVERY_SIGMAS * k.sigma
    lo, _hi = r.extra["linear_range_m"]
    # The knee (scale 0.06 strain) bends the first 10-20 % by > 2 sigma: they must be out.
    assert lo > 0.2 * S.BLUE["rest_length"]
    assert r.extra["curve"] is not None
    assert (tmp_path / "h.png").exists()


def test_elongation_in_centimetres(tmp_path, rng):
    text = S.hooke_csv(rng)
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line[:1].isdigit())
    e, f, s = lines[i].split(",")
    lines[i] = f"{float(e) * 100:.3f},{f},{s}"
    csv = write(tmp_path, "cm.csv", "\n".join(lines) + "\n")
    with pytest.raises(CalibrationDataError, match=rf"cm.csv, line {i + 1}: .*centimetres"):
        fit_hooke(csv)


def test_too_few_points(tmp_path):
    text = "\n".join(S.published_yellow_csv().splitlines()[:-1]) + "\n"
    csv = write(tmp_path, "one.csv", text)
    with pytest.raises(CalibrationDataError, match="too few data rows: 1, need at least 2"):
        fit_hooke(csv)
