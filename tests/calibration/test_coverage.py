"""Coverage: the stated 1-sigma intervals hold the truth about 68 % of the time.

Each repetition draws a fresh synthetic data set (new noise on every measured quantity:
periods, mass, distances, g; forces and elongations) from the same truth and fits it.
With honest uncertainties the fraction of repetitions with |estimate - truth| <= sigma
is Binomial(N, 0.6827) / N. N = 200 gives a binomial standard deviation of
sqrt(0.6827 * 0.3173 / 200) = 0.033; the test accepts 0.6827 +/- 3 of those,
[0.584, 0.781]: a correct sigma fails with probability 0.3 % (the seeds are fixed, so
the outcome is deterministic), while sigma off by a factor 1.5 either way (coverage
0.48 or 0.87) fails. The Birge scaling never shrinks an error, which biases coverage
slightly upwards by design.
"""

import numpy as np
import pytest

from pantomime.calibrate import fit_hooke, fit_pendulum, fit_torsion
from pantomime.calibrate import synthetic as S
from tests.calibration.calib_helpers import write

N_REPEATS = 200
P_1SIGMA = 0.6827
TOLERANCE = 3 * np.sqrt(P_1SIGMA * (1 - P_1SIGMA) / N_REPEATS)  # = 0.099


def _coverage(make, fit, key, truth, tmp_path):
    hits = 0
    for seed in range(N_REPEATS):
        rng = np.random.default_rng(1000 + seed)
        csv = write(tmp_path, "c.csv", make(rng))
        est = fit(csv).estimates[key]
        hits += abs(est.value - truth) <= est.sigma
    return hits / N_REPEATS


@pytest.mark.parametrize("two", [True, False], ids=["two-pivots", "one-pivot"])
def test_pendulum_inertia_coverage(tmp_path, two):
    frac = _coverage(
        lambda rng: S.pendulum_csv(S.UPPER_ARM, rng, trials=10, two_pivots=two),
        fit_pendulum,
        "I_yy",
        S.UPPER_ARM["I_yy"],
        tmp_path,
    )
    print(f"pendulum I_yy 1-sigma coverage ({'two' if two else 'one'} pivots): {frac:.3f}")
    assert abs(frac - P_1SIGMA) < TOLERANCE


def test_torsion_inertia_coverage(tmp_path):
    frac = _coverage(
        lambda rng: S.torsion_csv(S.UPPER_ARM, rng, trials=10),
        fit_torsion,
        "I_xx",
        S.UPPER_ARM["I_xx"],
        tmp_path,
    )
    print(f"torsion I_xx 1-sigma coverage: {frac:.3f}")
    assert abs(frac - P_1SIGMA) < TOLERANCE


def test_hooke_band_coverage(tmp_path):
    """The fitted tubing curve's 1-sigma band holds the true force at 25, 100 and 200 % strain.

    Truth: the toe law with a realistic toe (toe_strain 0.12, toe_force about half the force
    at 100 %: :data:`~pantomime.calibrate.synthetic.BLUE`); every repetition draws new force
    noise, ruler noise and a new measured rest length, and goes through ``fit_hooke``
    end to end (CSV, fit, band). Each strain's coverage is tested on its own.
    """
    truth = S.true_curve(S.BLUE)
    strains = np.array([0.25, 1.0, 2.0])
    hits = np.zeros(3)
    for seed in range(N_REPEATS):
        rng = np.random.default_rng(1000 + seed)
        r = fit_hooke(write(tmp_path, "c.csv", S.hooke_csv(rng)))
        est = [r.estimates[f"F_at_{100 * e:.0f}_percent"] for e in strains]
        hits += [abs(x.value - truth.force(e)) <= x.sigma for x, e in zip(est, strains, strict=True)]
    frac = hits / N_REPEATS
    print(f"hooke band 1-sigma coverage at 25, 100, 200 %: {np.round(frac, 3)}")
    assert np.all(np.abs(frac - P_1SIGMA) < TOLERANCE)
