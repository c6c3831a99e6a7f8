"""Time alignment: the offset between the observation's clock and the instruction set's time.

Convention: ``set time = observation time + offset`` [s]. Two ways to find it:

- a **sync event**: the observation time of an event whose set time is known (the drive
  stream's first frame, e.g. an LED lit by the first command, or the first visible
  motion of a servo horn). Resolution: one observation sample interval.
- **cross-correlation** of the motion's velocity (the hand's velocity components in the
  inertial frame, after registration; the range rate; the angular rates) between
  prediction and observation, summed over the components, on a grid of the coarser
  sample interval, refined by a parabola through the peak. Resolution: the grid step.
  The components, not the speed: a reach out and back has two like speed bumps, and
  the speed's correlation peaked at the wrong one (3 s off on the bundled example);
  out and back have opposite velocities. The prediction itself may be wrong in timing;
  a correlation peak below ``MIN_CORRELATION`` is refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from .errors import AlignmentError

MIN_CORRELATION = 0.5  # [-] Pearson peak below this: the signals do not match well enough to align
MIN_OVERLAP = 0.5  # [-] fraction of the shorter signal that must overlap at every tried lag
SMOOTHING_WINDOW = 0.1  # [s] Savitzky-Golay window for differentiating noisy positions


@dataclass(frozen=True)
class TimeAlignment:
    """An offset between clocks.

    Attributes:
        offset: set time minus observation time [s].
        resolution: how finely the offset is determined [s].
        method: 'sync event', 'cross-correlation' or 'given'.
        correlation: peak normalised correlation (cross-correlation only) [-].
    """

    offset: float
    resolution: float
    method: str
    correlation: float | None = None

    def to_set_time(self, t_observation: np.ndarray) -> np.ndarray:
        """Observation times [s] on the set's time axis [s]."""
        return np.asarray(t_observation, dtype=float) + self.offset


def median_interval(t: np.ndarray) -> float:
    """Median sample interval [s]."""
    return float(np.median(np.diff(np.asarray(t, dtype=float))))


def from_sync(sync_observation: float, sync_set: float, t_observation: np.ndarray) -> TimeAlignment:
    """Offset from one event seen at ``sync_observation`` [s] (observation clock) and ``sync_set`` [s] (set time)."""
    return TimeAlignment(float(sync_set - sync_observation), median_interval(t_observation), "sync event")


def velocity_signal(t: np.ndarray, values: np.ndarray, step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Time derivative of ``values`` (N, k), resampled uniformly: (uniform times [s], (M, k) [unit/s]).

    The data are resampled at ``step`` [s] (default their median interval) and
    differentiated with a Savitzky-Golay filter of ``SMOOTHING_WINDOW`` (quadratic), which
    keeps digitising noise from dominating the rate.
    """
    t = np.asarray(t, dtype=float)
    values = np.asarray(values, dtype=float).reshape(t.size, -1)
    step = median_interval(t) if step is None else step
    grid = np.arange(t[0], t[-1] + 0.5 * step, step)
    grid = grid[grid <= t[-1]]
    resampled = np.column_stack([np.interp(grid, t, values[:, k]) for k in range(values.shape[1])])
    window = max(5, int(round(SMOOTHING_WINDOW / step)) | 1)
    if window > grid.size:
        window = grid.size if grid.size % 2 else grid.size - 1
    if window < 3:
        raise AlignmentError(f"{grid.size} samples are too few to differentiate; record a longer motion")
    return grid, savgol_filter(resampled, window, min(2, window - 1), deriv=1, delta=step, axis=0)


def rate_signal(t: np.ndarray, values: np.ndarray, step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude of :func:`velocity_signal`: (uniform times [s], speed [unit/s]) (frame-independent)."""
    grid, rate = velocity_signal(t, values, step)
    return grid, np.linalg.norm(rate, axis=1)


def cross_correlate(
    t_reference: np.ndarray,
    s_reference: np.ndarray,
    t_observation: np.ndarray,
    s_observation: np.ndarray,
    max_lag: float,
    step: float | None = None,
) -> TimeAlignment:
    """Offset that best overlays ``s_observation(t - offset)`` on ``s_reference(t)``.

    Args:
        t_reference, s_reference: the predicted signal on the set's time axis [s], (N,) or (N, k).
        t_observation, s_observation: the observed signal on its own clock [s], same components.
        max_lag: largest |offset - initial guess| tried [s]; the initial guess lines up
            the two signals' starts.
        step: grid step [s]; default the coarser of the two median sample intervals.

    Raises:
        AlignmentError: no overlap, or a correlation peak below ``MIN_CORRELATION``.
    """
    tr, sr = np.asarray(t_reference, float), np.asarray(s_reference, float).reshape(len(t_reference), -1)
    to, so = np.asarray(t_observation, float), np.asarray(s_observation, float).reshape(len(t_observation), -1)
    step = max(median_interval(tr), median_interval(to)) if step is None else step
    guess = tr[0] - to[0]
    lags = guess + np.arange(-np.floor(max_lag / step), np.floor(max_lag / step) + 1) * step
    grid = np.arange(tr[0], tr[-1] + 0.5 * step, step)
    ref = _resample(grid, tr, sr)
    shorter = min(tr[-1] - tr[0], to[-1] - to[0])
    scores = np.full(lags.size, -np.inf)
    for k, lag in enumerate(lags):
        inside = (grid - lag >= to[0]) & (grid - lag <= to[-1])
        if inside.sum() < 3 or (inside.sum() - 1) * step < MIN_OVERLAP * shorter:
            continue
        a = ref[inside] - ref[inside].mean(axis=0)
        b = _resample(grid[inside] - lag, to, so)
        b = b - b.mean(axis=0)
        denominator = np.sqrt(np.sum(a * a) * np.sum(b * b))
        if denominator > 0:
            scores[k] = float(np.sum(a * b) / denominator)
    if not np.isfinite(scores).any():
        raise AlignmentError(
            f"the observation ({to[0]:.2f}-{to[-1]:.2f} s) and the prediction ({tr[0]:.2f}-{tr[-1]:.2f} s) never "
            f"overlap by {MIN_OVERLAP:.0%} within +/-{max_lag:g} s; give --sync or a larger --max-lag"
        )
    k = int(np.argmax(scores))
    best, peak = float(lags[k]), float(scores[k])
    if 0 < k < lags.size - 1 and np.isfinite(scores[k - 1]) and np.isfinite(scores[k + 1]):
        curvature = scores[k - 1] - 2 * peak + scores[k + 1]
        if curvature < 0:
            best += 0.5 * step * (scores[k - 1] - scores[k + 1]) / curvature
    if peak < MIN_CORRELATION:
        raise AlignmentError(
            f"the best correlation of the motion signals is {peak:.2f} (< {MIN_CORRELATION}); the observation does "
            "not look like the prediction in time: give the sync event (--sync SECONDS) instead"
        )
    return TimeAlignment(best, step, "cross-correlation", peak)


def _resample(at: np.ndarray, t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(N, k) ``values`` sampled at ``t`` [s], linearly interpolated at ``at`` [s]."""
    return np.column_stack([np.interp(at, t, values[:, j]) for j in range(values.shape[1])])
