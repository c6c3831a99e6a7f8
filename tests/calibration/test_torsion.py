import math

import pytest

from pantomime.calibrate import CalibrationDataError, bifilar_inertia, fit_torsion
from pantomime.calibrate import synthetic as S
from tests.calibration.calib_helpers import write

RECOVERY_SIGMAS = 3.0  # see test_pendulum.py


def test_bifilar_equation_for_a_uniform_rod():
    # A uniform rod of length l hung horizontally from its ends (d = l): I = m l^2 / 12,
    # so T = 2 pi sqrt(I L / (m g (d/2)^2)) = 2 pi sqrt(L / (3 g)); equation (4) must invert it.
    m, length, L, g = 0.3, 0.4, 0.8, 9.81  # [kg, m, m, m/s^2]
    T = 2 * math.pi * math.sqrt(L / (3 * g))
    assert bifilar_inertia(m, g, length, T, L) == pytest.approx(m * length**2 / 12, rel=1e-12)


@pytest.mark.parametrize("truth", [S.UPPER_ARM, S.FOREARM])
def test_recovers_long_axis_inertia(tmp_path, rng, truth):
    csv = write(tmp_path, "t.csv", S.torsion_csv(truth, rng))
    r = fit_torsion(csv, plot=tmp_path / "t.png")
    est = r.estimates["I_xx"]
    assert abs(est.value - truth["I_xx"]) < RECOVERY_SIGMAS * est.sigma
    assert r.updates[0]["field"] == "ixx" and (tmp_path / "t.png").exists()


def test_too_few_tare_trials(tmp_path, rng):
    text = S.torsion_csv(S.UPPER_ARM, rng, trials=4)
    lines = [ln for ln in text.splitlines() if not ln.startswith(("tare,2", "tare,3", "tare,4"))]
    csv = write(tmp_path, "few.csv", "\n".join(lines) + "\n")
    with pytest.raises(CalibrationDataError, match="too few 'tare' trials: 1"):
        fit_torsion(csv)


def test_thread_separation_in_centimetres(tmp_path, rng):
    text = S.torsion_csv(S.UPPER_ARM, rng).replace("thread_separation [m] = 0.08", "thread_separation [m] = 8.0")
    csv = write(tmp_path, "cm.csv", text)
    with pytest.raises(CalibrationDataError, match=r"cm.csv, line 6: .*centimetres"):
        fit_torsion(csv)


def test_negligible_suspension_needs_no_tare(tmp_path, rng):
    """No tare rows and no tare_mass: I_xx from (4) for the segment alone, and the result says so."""
    text = S.torsion_csv(S.UPPER_ARM, rng, tare_mass=1e-9, tare_inertia=1e-14)  # a weightless suspension
    lines = [ln for ln in text.splitlines() if not ln.startswith(("tare,", "# param: tare_mass"))]
    r = fit_torsion(write(tmp_path, "bare.csv", "\n".join(lines) + "\n"))
    est = r.estimates["I_xx"]
    assert abs(est.value - S.UPPER_ARM["I_xx"]) < RECOVERY_SIGMAS * est.sigma
    assert "T_tare" not in r.estimates and any("no tare measured" in n for n in r.notes)


def test_half_a_tare_is_refused(tmp_path, rng):
    text = S.torsion_csv(S.UPPER_ARM, rng)
    lines = [ln for ln in text.splitlines() if not ln.startswith("tare,")]
    with pytest.raises(CalibrationDataError, match="the tare is half given: 'tare' rows"):
        fit_torsion(write(tmp_path, "half.csv", "\n".join(lines) + "\n"))
