"""Tubing stiffness from a force-elongation curve (the seed's Figure 6, Hooke's law).

Thera-Band force depends on percent elongation, not on the piece's length
(``../shared/reference/theraband.md``), so a stiffness is stored with the rest length
L0 it was measured at (``tubing.k`` and ``tubing.k_measured_at`` in the muscle file)
and each muscle scales it as k * L0 / rest_length (``pantomime.model.muscle_file``).

The tubing is stiffer below about 50 % elongation and nearly linear beyond, so the fit
first finds the linear range: the longest run of consecutive points (sorted by
elongation) that a straight line fits within the stated force errors (chi-square
p-value >= ``P_LINEAR``). In that range F = F_0 + k e, with e the elongation [m]; the
effective rest length is where the line reaches zero force, L_eff = L0 - F_0 / k.

Published yellow tubing (13.3 N at 100 %, 19.1 N at 200 % for a 0.19 m piece): the
slope between the two points is k = 5.8 N / 0.19 m = 30.5 N/m, with F_0 = 7.5 N. This is
*not* the 70 N/m secant to 100 % (13.3 N / 0.19 m) that the bundled muscle file uses:
the two agree only for a line through the origin, which the published data are not.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import chi2 as chi2_dist

from . import limits
from .errors import CalibrationDataError
from .estimate import Estimate
from .results import CalibrationResult, utc_now
from .stats import line_fit, propagate
from .table import check_param_range, read_table

MIN_POINTS = 2  # two points define a line (the published two-point charts)
MIN_LINEAR = 4  # shortest window tested for linearity when there are more points
P_LINEAR = 0.01  # chi-square p-value above which a window counts as linear
TRIM_SIGMAS = 2.5  # an end point this far off the line through the others is cut
MAX_ELONGATION = 2.5  # 250 %: Thera-Band's practical limit (theraband.md)


def find_linear_range(e: np.ndarray, f: np.ndarray, sigma: np.ndarray) -> tuple[int, int, float]:
    """Longest window [i, j) of sorted points that a line fits with p >= ``P_LINEAR``.

    Returns:
        (i, j, p-value of that window); the whole set when it has < ``MIN_LINEAR`` points.
    """
    n = len(e)
    if n < MIN_LINEAR:
        return 0, n, 1.0
    best = None
    for length in range(n, MIN_LINEAR - 1, -1):
        for i in range(0, n - length + 1):
            fit = line_fit(e[i : i + length], f[i : i + length], sigma[i : i + length])
            p = float(chi2_dist.sf(fit.chi2, fit.dof))
            if p >= P_LINEAR and (best is None or p > best[2]):
                best = (i, i + length, p)
        if best is not None:
            return best
    # Nothing is linear within the errors: the best-fitting shortest window.
    cands = []
    for i in range(0, n - MIN_LINEAR + 1):
        fit = line_fit(e[i : i + MIN_LINEAR], f[i : i + MIN_LINEAR], sigma[i : i + MIN_LINEAR])
        cands.append((fit.chi2, i))
    _, i = min(cands)
    fit = line_fit(e[i : i + MIN_LINEAR], f[i : i + MIN_LINEAR], sigma[i : i + MIN_LINEAR])
    return i, i + MIN_LINEAR, float(chi2_dist.sf(fit.chi2, fit.dof))


def trim_ends(e, f, sigma, i, j, limit: float = TRIM_SIGMAS) -> tuple[int, int]:
    """Drop end points of [i, j) that the line through the others misses by > ``limit`` sigma.

    A single curved point at the knee hardly moves a long window's chi-square but biases
    its slope; this catches it.
    """
    while j - i > max(MIN_LINEAR, 2):
        changed = False
        for end in (i, j - 1):
            keep = np.arange(i, j) != end
            fit = line_fit(e[i:j][keep], f[i:j][keep], sigma[i:j][keep])
            x = np.array([1.0, e[end]])
            pred_sigma = math.sqrt(sigma[end] ** 2 + float(x @ fit.cov @ x))
            if abs(f[end] - fit.intercept - fit.slope * e[end]) > limit * pred_sigma:
                i, j = (i + 1, j) if end == i else (i, j - 1)
                changed = True
                break
        if not changed:
            break
    return i, j


def fit_hooke(path, plot: str | None = None) -> CalibrationResult:
    """Fit a force-elongation CSV: ``elongation [m]``, ``force [N]``, ``force_sigma [N]``.

    Parameters in the file: colour (tubing colour the result applies to), rest_length [m]
    of the measured piece (+/- sigma), optionally elongation_sigma [m] (ruler error, added
    to the force error through the slope).

    Returns:
        The result: k [N/m] at rest length L0 [m], zero-force intercept [N], effective
        rest length [m], linear range, and a cubic force-strain curve (extra.curve).
    """
    table = read_table(path, {"elongation": "m", "force": "N", "force_sigma": "N"}, min_rows=MIN_POINTS)
    colour = str(table.param("colour").value)
    L0 = table.param("rest_length", "m")
    check_param_range(table, L0, *limits.LENGTH, limits.CM_HINT)
    e_sig = float(table.param("elongation_sigma", "m", default=0.0).value)
    table.check_range(
        "elongation",
        0.0,
        min(limits.LENGTH[1], 1.1 * MAX_ELONGATION * float(L0.value)),
        f"elongation beyond {MAX_ELONGATION:.0%} of the rest length: give metres [m] (centimetres are 100x larger)",
        low_inclusive=True,
    )
    table.check_range("force", *limits.FORCE, "give newtons [N], > 0 (1 lbf = 4.448 N)")
    table.check_range("force_sigma", 0.0, limits.FORCE[1], "give each force's 1-sigma error (> 0 N)")
    order = np.argsort(table.columns["elongation"], kind="stable")
    e = table.columns["elongation"][order]
    f = table.columns["force"][order]
    lines = table.lines[order]
    sigma = table.columns["force_sigma"][order]
    if e_sig > 0:  # slope-weighted ruler error, from a first unweighted slope
        slope0 = np.polyfit(e, f, 1)[0] if len(e) > 1 else 0.0
        sigma = np.sqrt(sigma**2 + (slope0 * e_sig) ** 2)
    if len(np.unique(e)) < 2:
        raise CalibrationDataError(
            "all elongations are equal", table.path, int(lines[-1]), fix="measure at two or more different elongations"
        )
    i, j, p = find_linear_range(e, f, sigma)
    i, j = trim_ends(e, f, sigma, i, j)
    fit = line_fit(e[i:j], f[i:j], sigma[i:j])
    k, F0 = fit.slope, fit.intercept
    sk, sF0 = math.sqrt(fit.cov[1, 1]), math.sqrt(fit.cov[0, 0])
    # (F0, k) covariance plus the rest length's own error -> effective rest length.
    x = np.array([F0, k, float(L0.value)])
    cov = np.zeros((3, 3))
    cov[:2, :2] = fit.cov
    cov[2, 2] = L0.sigma**2
    leff, leff_cov = propagate(lambda v: np.array([v[2] - v[0] / v[1]]), x, cov)
    # k is relative to the piece: its L0 error scales k e/L0-wise only through the
    # elongation values, which were measured directly; so sigma_k stays the fit's.
    estimates = {
        "k": Estimate(k, sk, "N/m"),
        "k_measured_at": Estimate(float(L0.value), L0.sigma, "m"),
        "force_at_zero_elongation": Estimate(F0, sF0, "N"),
        "effective_rest_length": Estimate(float(leff[0]), math.sqrt(float(leff_cov[0, 0])), "m"),
    }
    notes = []
    if not k > 0:
        notes.append("the fitted slope is not positive: this is not a usable spring")
    if abs(F0) > 3 * sF0 and abs(F0) > 0.05 * abs(k) * float(np.max(e)):
        notes.append(
            f"the linear range does not pass through zero force at the rest length "
            f"(intercept {F0:.3g} N): the muscle model's F = k * stretch, measured from the rest "
            "length, will be off by about that force; the curve in extra.curve is the full shape"
        )
    if j - i < len(e):
        notes.append(
            f"linear range: points {i + 1}-{j} of {len(e)} by elongation "
            f"({e[i] / float(L0.value):.0%} to {e[j - 1] / float(L0.value):.0%} elongation)"
        )
    strain = e / float(L0.value)
    curve = None
    if len(e) >= 4:
        A = np.column_stack([strain, strain**2, strain**3]) / sigma[:, None]
        coef = np.linalg.lstsq(A, f / sigma, rcond=None)[0]
        curve = {
            "model": "F = c1 s + c2 s^2 + c3 s^3, s = elongation / rest_length",
            "coefficients_N": coef.tolist(),
        }
    normalized = (f - (F0 + k * e)) / sigma
    in_range = np.zeros(len(e), bool)
    in_range[i:j] = True
    residuals = {
        "rms_normalized": float(np.sqrt(np.mean(fit.normalized**2))),
        "max_abs_normalized": float(np.max(np.abs(fit.normalized))),
        "chi2": fit.chi2,
        "dof": fit.dof,
        "p_value_linear": p,
        "birge_scale": fit.scale,
        "per_row": [
            {"line": int(ln), "force_residual_N": float(r * s), "in_linear_range": bool(ir)}
            for ln, r, s, ir in zip(lines, normalized, sigma, in_range, strict=True)
        ],
    }
    updates = (
        {
            "file": "muscles",
            "colour": colour,
            "field": "tubing.k",
            "value": k,
            "sigma": sk,
            "unit": "N/m",
        },
        {
            "file": "muscles",
            "colour": colour,
            "field": "tubing.k_measured_at",
            "value": float(L0.value),
            "sigma": L0.sigma,
            "unit": "m",
        },
    )
    result = CalibrationResult(
        "hooke",
        str(table.path),
        utc_now(),
        estimates,
        updates,
        residuals,
        tuple(notes),
        {"colour": colour, "curve": curve, "linear_range_m": [float(e[i]), float(e[j - 1])]},
    )
    if plot:
        from .plotting import new_figure, save_figure

        fig, axes = new_figure(2, 1, size=(6, 6))
        ax, axr = axes[0, 0], axes[1, 0]
        ax.errorbar(
            e[~in_range],
            f[~in_range],
            sigma[~in_range],
            fmt="o",
            color="0.6",
            label="outside linear range",
        )
        ax.errorbar(e[in_range], f[in_range], sigma[in_range], fmt="o", label="linear range")
        xs = np.linspace(0, e.max(), 100)
        ax.plot(xs, F0 + k * xs, "-", label=f"k = {estimates['k']}")
        if curve:
            c = np.array(curve["coefficients_N"])
            s = xs / float(L0.value)
            ax.plot(xs, c[0] * s + c[1] * s**2 + c[2] * s**3, "--", label="cubic curve")
        ax.set_xlabel("elongation [m]")
        ax.set_ylabel("force [N]")
        ax.set_title(f"{colour} tubing, L0 = {L0.value:g} m", fontsize=9)
        ax.legend(fontsize=8)
        axr.axhline(0, color="k", lw=0.5)
        axr.plot(e, normalized, "o")
        axr.set_xlabel("elongation [m]")
        axr.set_ylabel("residual / sigma")
        save_figure(fig, plot)
    return result
