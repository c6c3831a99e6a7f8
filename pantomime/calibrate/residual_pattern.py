"""Residual-pattern tests: is a model's misfit noise, or a shape it does not follow.

Two tests per model, on residuals r [unit of the data] with 1-sigma errors s, ordered
by the independent variable (elongation for the tubing):

- chi-square: sum (r / s)^2 against the chi-square distribution with n - (parameters)
  degrees of freedom (p-value of a worse fit by chance);
- Wald-Wolfowitz runs test of the signs of r: a curve the model cannot follow leaves long
  runs of one sign (a toe fitted by a line: positive at small strain, negative after),
  which the chi-square may miss when the errors are generous. With n+ positive and n-
  negative residuals and R runs, mu = 2 n+ n- / n + 1 and var = (mu - 1)(mu - 2) / (n - 1);
  p is the one-sided normal probability of R or fewer runs (too few runs is a pattern).

A model is flagged when either p is below ``PATTERN_P``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2 as chi2_dist
from scipy.stats import norm

PATTERN_P = 0.01  # [-] p-value below which a pattern is reported (1 % false alarms per test)


@dataclass(frozen=True)
class PatternTest:
    """One model's tests.

    Attributes:
        chi2: sum of squared normalised residuals. dof: degrees of freedom.
        p_chi2: its p-value. runs: sign runs; expected_runs: mu; p_runs: one-sided p.
    """

    chi2: float
    dof: int
    p_chi2: float
    runs: int
    expected_runs: float
    p_runs: float

    @property
    def flagged(self) -> bool:
        """True when either test says the residuals are not noise."""
        return self.p_chi2 < PATTERN_P or self.p_runs < PATTERN_P

    def to_dict(self) -> dict:
        """JSON-ready mapping."""
        return {
            "chi2": self.chi2,
            "dof": self.dof,
            "p_chi2": self.p_chi2,
            "runs": self.runs,
            "expected_runs": self.expected_runs,
            "p_runs": self.p_runs,
            "flagged": self.flagged,
        }


def runs_test(residuals: np.ndarray) -> tuple[int, float, float]:
    """(runs, expected runs, one-sided p of so few) of the residuals' signs (zeros dropped)."""
    signs = np.sign(np.asarray(residuals, dtype=float))
    signs = signs[signs != 0]
    n_plus, n_minus = int(np.sum(signs > 0)), int(np.sum(signs < 0))
    n = n_plus + n_minus
    runs = int(1 + np.sum(signs[1:] != signs[:-1])) if n else 0
    if n_plus == 0 or n_minus == 0:  # all one sign: one run, as unlikely as 2^-(n-1)
        return runs, 1.0, float(2.0 ** -(n - 1)) if n > 1 else 1.0
    mu = 2.0 * n_plus * n_minus / n + 1.0
    var = (mu - 1.0) * (mu - 2.0) / (n - 1.0)
    p = float(norm.cdf((runs - mu) / math.sqrt(var))) if var > 0 else 1.0
    return runs, mu, p


def pattern_test(residuals: np.ndarray, sigma: np.ndarray, parameters: int) -> PatternTest:
    """Both tests of one model with ``parameters`` fitted parameters."""
    r = np.asarray(residuals, dtype=float) / np.asarray(sigma, dtype=float)
    dof = max(r.size - parameters, 1)
    chi2 = float(r @ r)
    runs, mu, p_runs = runs_test(r)
    return PatternTest(chi2, dof, float(chi2_dist.sf(chi2, dof)), runs, mu, p_runs)


def pattern_tests(residuals: dict, sigma: np.ndarray, parameters: dict) -> dict[str, PatternTest]:
    """:func:`pattern_test` of several models: name -> residuals, name -> number of parameters."""
    return {name: pattern_test(r, sigma, parameters[name]) for name, r in residuals.items()}
