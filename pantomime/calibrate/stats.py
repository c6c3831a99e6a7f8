"""Weighted averages, straight-line fits and error propagation shared by the fits.

Uncertainty policy (every subcommand): the stated per-measurement uncertainties give a
1-sigma error; if the scatter of the repeated measurements is larger than they imply
(reduced chi-square above 1), the error is scaled up by sqrt(chi2 / dof), the
"Birge ratio" (PDG scale factor). It is never scaled down: a few lucky trials do not
make the instrument better than stated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeanResult:
    """Weighted mean of repeated measurements.

    Attributes:
        mean: weighted mean (unit of the inputs).
        sigma: its 1-sigma uncertainty after Birge scaling (same unit).
        chi2: chi-square of the measurements about the mean.
        dof: degrees of freedom (n - 1).
        scale: applied Birge factor max(1, sqrt(chi2/dof)).
    """

    mean: float
    sigma: float
    chi2: float
    dof: int
    scale: float


def birge(chi2: float, dof: int) -> float:
    """Scale factor max(1, sqrt(chi2 / dof)) (1 when dof = 0)."""
    if dof <= 0:
        return 1.0
    return float(max(1.0, np.sqrt(chi2 / dof)))


def weighted_mean(x: np.ndarray, sigma: np.ndarray) -> MeanResult:
    """Inverse-variance weighted mean of ``x`` with stated 1-sigma ``sigma`` (> 0)."""
    x = np.asarray(x, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    w = 1.0 / sigma**2
    mean = float(np.sum(w * x) / np.sum(w))
    chi2 = float(np.sum(w * (x - mean) ** 2))
    dof = len(x) - 1
    scale = birge(chi2, dof)
    return MeanResult(mean, scale / float(np.sqrt(np.sum(w))), chi2, dof, scale)


@dataclass(frozen=True)
class LineFit:
    """Weighted straight-line fit y = intercept + slope * x.

    Attributes:
        intercept, slope: fitted coefficients.
        cov: 2x2 covariance of (intercept, slope), Birge-scaled.
        chi2: chi-square; dof: n - 2; scale: Birge factor applied to ``cov``.
        residuals: y - fit (unit of y); normalized: residuals / sigma.
    """

    intercept: float
    slope: float
    cov: np.ndarray
    chi2: float
    dof: int
    scale: float
    residuals: np.ndarray
    normalized: np.ndarray


def line_fit(x: np.ndarray, y: np.ndarray, sigma: np.ndarray) -> LineFit:
    """Weighted least-squares line through (x, y) with 1-sigma errors ``sigma`` on y."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    sigma = np.broadcast_to(np.asarray(sigma, dtype=float), x.shape)
    A = np.column_stack([np.ones_like(x), x]) / sigma[:, None]
    b = y / sigma
    cov = np.linalg.inv(A.T @ A)
    coef = cov @ A.T @ b
    residuals = y - (coef[0] + coef[1] * x)
    normalized = residuals / sigma
    chi2 = float(np.sum(normalized**2))
    dof = len(x) - 2
    scale = birge(chi2, dof)
    return LineFit(float(coef[0]), float(coef[1]), cov * scale**2, chi2, dof, scale, residuals, normalized)


def propagate(
    func: Callable[[np.ndarray], np.ndarray], x: np.ndarray, cov: np.ndarray, rel_step: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Linear error propagation of ``func`` at ``x`` with input covariance ``cov``.

    Central differences with step ``rel_step * max(|x_i|, sigma_i)`` per input.

    Returns:
        (func(x), covariance of func(x)).
    """
    x = np.asarray(x, dtype=float)
    cov = np.atleast_2d(np.asarray(cov, dtype=float))
    y0 = np.atleast_1d(np.asarray(func(x), dtype=float))
    J = np.zeros((len(y0), len(x)))
    scale = np.maximum(np.abs(x), np.sqrt(np.abs(np.diag(cov))))
    for i in range(len(x)):
        h = rel_step * (scale[i] if scale[i] > 0 else 1.0)
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        J[:, i] = (np.atleast_1d(func(xp)) - np.atleast_1d(func(xm))) / (2 * h)
    return y0, J @ cov @ J.T
