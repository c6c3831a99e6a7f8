"""Error figures: observed minus predicted, per axis and over time.

The prediction is interpolated linearly at the observation's (aligned) times; samples
outside the prediction's time span are left out and counted. With the default 100 Hz
prediction the interpolation error is below 0.1 mm for hand speeds under 1 m/s
(|a| dt^2 / 8 with |a| < 10 m/s^2), far below digitising noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ErrorSeries:
    """Observed minus predicted over time.

    Attributes:
        names: one per component ('x', 'y', 'z'; 'theta2'; 'distance').
        unit: 'm' or 'rad'.
        t: set times of the compared samples [s], (N,).
        error: observed minus predicted, (N, k) [unit]; hand errors in the inertial frame.
        left_out: observation samples outside the prediction's time span.
    """

    names: tuple[str, ...]
    unit: str
    t: np.ndarray
    error: np.ndarray
    left_out: int = 0

    @property
    def rms(self) -> np.ndarray:
        """Root-mean-square error of each component, (k,) [unit]."""
        return np.sqrt(np.mean(self.error**2, axis=0))

    @property
    def max_abs(self) -> np.ndarray:
        """Largest |error| of each component, (k,) [unit]."""
        return np.max(np.abs(self.error), axis=0)

    @property
    def norm(self) -> np.ndarray:
        """|error| over the components at each time (the 3-D distance for the hand), (N,)."""
        return np.linalg.norm(self.error, axis=1)

    @property
    def rms_norm(self) -> float:
        """RMS of :attr:`norm` [unit]."""
        return float(np.sqrt(np.mean(self.norm**2)))

    @property
    def max_norm(self) -> float:
        """Largest :attr:`norm` [unit]."""
        return float(np.max(self.norm))

    @property
    def t_of_max(self) -> float:
        """Set time of the largest :attr:`norm` [s]."""
        return float(self.t[int(np.argmax(self.norm))])

    def summary(self) -> dict:
        """JSON-ready figures."""
        return {
            "unit": self.unit,
            "samples": int(self.t.size),
            "left_out": int(self.left_out),
            "rms": dict(zip(self.names, map(float, self.rms))),
            "max_abs": dict(zip(self.names, map(float, self.max_abs))),
            "rms_norm": self.rms_norm,
            "max_norm": self.max_norm,
            "t_of_max": self.t_of_max,
        }


def interpolate(t_pred: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Prediction ``values`` (M, k) sampled at ``t_pred`` [s], linearly interpolated at ``t`` [s]."""
    values = np.asarray(values, dtype=float).reshape(len(t_pred), -1)
    return np.column_stack([np.interp(t, t_pred, values[:, k]) for k in range(values.shape[1])])


def compare_series(t_pred, predicted, t_obs_set, observed, names, unit, wrap=False) -> ErrorSeries:
    """Observed minus predicted at the observation's set times.

    Args:
        t_pred: prediction times [s], (M,).
        predicted: predicted values, (M, k), same frame and unit as ``observed``.
        t_obs_set: observation times on the set's time axis [s], (N,).
        observed: observed values, (N, k).
        names, unit: component names and unit.
        wrap: angles: wrap each difference into (-pi, pi] [rad].

    Returns:
        The :class:`ErrorSeries` (raises ValueError when no sample overlaps the prediction).
    """
    t_obs_set = np.asarray(t_obs_set, dtype=float)
    observed = np.asarray(observed, dtype=float).reshape(t_obs_set.size, -1)
    inside = (t_obs_set >= t_pred[0] - 1e-9) & (t_obs_set <= t_pred[-1] + 1e-9)
    if not inside.any():
        raise ValueError(
            f"no observation sample ({t_obs_set[0]:.2f}-{t_obs_set[-1]:.2f} s in set time) falls inside the "
            f"prediction ({t_pred[0]:.2f}-{t_pred[-1]:.2f} s); check the time alignment"
        )
    error = observed[inside] - interpolate(t_pred, predicted, t_obs_set[inside])
    if wrap:
        error = (error + np.pi) % (2 * np.pi) - np.pi
    return ErrorSeries(tuple(names), unit, t_obs_set[inside], error, int((~inside).sum()))
