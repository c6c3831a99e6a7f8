"""Compiled interpolation of the servo commands and of the gravity profile (SI units)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LINEAR, PREVIOUS, PCHIP = 0, 1, 2  # command interpolation; PCHIP: the caller fills the command rows


@njit(cache=True, _nrt=False)
def commands(time, segment_time, t, values, mode, out, row):
    """Commanded horn angles [rad] into ``out[row]``, their rates [rad/s] into ``out[row + 1]``.

    Same rules as InstructionSet.value_and_rate. ``segment_time`` NaN means "the interval
    containing ``time``"; mode LINEAR or PREVIOUS.
    """
    n = t.shape[0]
    hold = -1  # the sample held (rate 0), or -1: linear in interval i
    i = 0
    if not math.isnan(segment_time) and n > 1:
        if segment_time < t[0] or segment_time > t[n - 1]:
            hold = 0 if segment_time <= t[0] else n - 1
        else:
            i = min(np.searchsorted(t, segment_time, side="right") - 1, n - 2)
    elif n == 1 or time <= t[0]:
        hold = 0
    elif time >= t[n - 1]:
        hold = n - 1
    else:
        i = np.searchsorted(t, time, side="right") - 1
    if hold < 0 and mode == PREVIOUS:
        hold = i
    if hold >= 0:
        for j in range(values.shape[1]):
            out[row, j] = values[hold, j]
            out[row + 1, j] = 0.0
    else:
        dt = t[i + 1] - t[i]
        for j in range(values.shape[1]):
            rate = (values[i + 1, j] - values[i, j]) / dt
            out[row + 1, j] = rate
            out[row, j] = values[i, j] + rate * (time - t[i])


@njit(cache=True, _nrt=False)
def gravity_at(time, t, g, out):
    """Gravity [m/s^2] at ``time``; same rule as GravityProfile.__call__ (piecewise linear)."""
    n = t.shape[0]
    if n == 1:
        for r in range(3):
            out[r] = g[0, r]
        return
    i = min(max(np.searchsorted(t, time, side="right") - 1, 0), n - 2)
    s = min(1.0, max(0.0, (time - t[i]) / (t[i + 1] - t[i])))
    for r in range(3):
        out[r] = (1.0 - s) * g[i, r] + s * g[i + 1, r]
