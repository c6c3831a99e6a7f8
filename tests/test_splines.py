"""The command splines (pantomime.splines) against SciPy's own interpolants, an independent implementation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator

from pantomime.splines import hermite, not_a_knot_slopes, pchip_slopes

#: relative agreement with SciPy: both solve the same equations, by different eliminations
#: (SciPy: banded LU; here: cyclic reduction), so they differ by rounding only
SCIPY_RTOL = 1e-12


def samples(n: int, seed: int, uneven: bool):
    """Sample times [s] (uneven: spacing varying 20-fold) and values (n, 3), with flat runs and extrema."""
    rng = np.random.default_rng(seed)
    steps = rng.uniform(0.005, 0.1, n - 1) if uneven else np.full(n - 1, 0.01)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    y = np.column_stack([np.sin(7 * t), rng.normal(size=n), np.round(rng.normal(size=n))])  # the last has flat runs
    return t, y


@pytest.mark.parametrize("n", [2, 3, 4, 5, 17, 600, 2001])
@pytest.mark.parametrize("uneven", [False, True])
def test_slopes_equal_scipys(n, uneven):
    t, y = samples(n, seed=n, uneven=uneven)
    scale = 1 + np.abs(np.diff(y, axis=0) / np.diff(t)[:, None]).max()  # [1/s] the steepest chord
    for ours, theirs in (
        (not_a_knot_slopes(t, y), CubicSpline(t, y, axis=0, bc_type="not-a-knot")(t, 1)),
        (pchip_slopes(t, y), PchipInterpolator(t, y, axis=0)(t, 1)),
    ):
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=SCIPY_RTOL * scale)


def test_hermite_form_reproduces_scipys_curves_between_the_samples():
    t, y = samples(40, seed=1, uneven=True)
    x = np.linspace(t[0], t[-1], 997)
    for slopes, spline in (
        (not_a_knot_slopes(t, y), CubicSpline(t, y, axis=0, bc_type="not-a-knot")),
        (pchip_slopes(t, y), PchipInterpolator(t, y, axis=0)),
    ):
        value, rate = hermite(t, y, slopes, x)
        np.testing.assert_allclose(value, spline(x), rtol=0, atol=1e-11)
        np.testing.assert_allclose(rate, spline(x, 1), rtol=0, atol=1e-9)


def test_pchip_never_overshoots_and_is_flat_at_extrema():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    y = np.array([[0.0], [1.0], [1.0], [0.0], [2.0]])
    m = pchip_slopes(t, y)
    assert m[1, 0] == 0.0 and m[2, 0] == 0.0 and m[3, 0] == 0.0  # plateau and minimum: zero slope
    value, _ = hermite(t, y, m, np.linspace(0, 4, 401))
    assert value.min() >= 0.0 and value.max() <= 2.0
