"""Compiled interpolation of the servo commands and of the gravity profile (SI units)."""

from __future__ import annotations

import math

from numba import njit

from .jit_options import ENTRY, internal

#: command interpolation: LINEAR and PREVIOUS between samples; HERMITE, a cubic through the
#: samples with given slopes at them (the ``pchip`` and ``cubic`` sets: C1 and C2 smooth)
LINEAR, PREVIOUS, HERMITE = 0, 1, 2


@njit(**ENTRY, inline="always")
def interval(t, time):
    """The i with ``t[i] <= time < t[i + 1]``, clipped to [0, len(t) - 2] (bisection; len(t) >= 2).

    Written out: numba's ``np.searchsorted`` compiles a generic sort-order machinery (seconds).
    """
    lo, hi = 0, t.shape[0] - 1  # invariant: t[lo] <= time < t[hi], as far as the ends allow
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t[mid] <= time:
            lo = mid
        else:
            hi = mid
    return lo


@internal
def commands(time, segment_time, t, values, slopes, mode, out, row):
    """Commanded horn angles [rad] into ``out[row]``, their rates [rad/s] into ``out[row + 1]``.

    Same rules as InstructionSet.value_and_rate. ``segment_time`` NaN means "the interval
    containing ``time``"; HERMITE ignores it (the command is smooth across samples).
    ``slopes`` (N, m) [rad/s]: the HERMITE cubic's slopes at the samples (unused otherwise).
    """
    n = t.shape[0]
    hold = -1  # the sample held (rate 0), or -1: interpolate in the interval containing ``at``
    at = time
    if mode != HERMITE and not math.isnan(segment_time) and n > 1:
        if segment_time < t[0] or segment_time > t[n - 1]:
            hold = 0 if segment_time <= t[0] else n - 1
        at = segment_time
    elif n == 1 or time < t[0] or (time == t[0] and mode != HERMITE):
        hold = 0  # HERMITE starts at t[0] with the cubic's own rate, as value_and_rate does
    elif time >= t[n - 1]:
        hold = n - 1
    i = interval(t, at) if hold < 0 else 0  # (one call: each is a copy of the bisection to compile)
    if hold < 0 and mode == PREVIOUS:
        hold = i
    if hold >= 0:
        for j in range(values.shape[1]):
            out[row, j] = values[hold, j]
            out[row + 1, j] = 0.0
    elif mode == HERMITE:  # cubic Hermite basis on [t_i, t_i+1], s in [0, 1]
        dt = t[i + 1] - t[i]
        s = (time - t[i]) / dt
        h00, h10, h01, h11 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2, s * s * (3 - 2 * s), s * s * (s - 1)
        d00, d10, d11 = 6 * s * (s - 1), (1 - s) * (1 - 3 * s), s * (3 * s - 2)
        for j in range(values.shape[1]):
            y0, y1, m0, m1 = values[i, j], values[i + 1, j], slopes[i, j], slopes[i + 1, j]
            out[row, j] = h00 * y0 + h10 * dt * m0 + h01 * y1 + h11 * dt * m1
            out[row + 1, j] = d00 * (y0 - y1) / dt + d10 * m0 + d11 * m1
    else:
        dt = t[i + 1] - t[i]
        for j in range(values.shape[1]):
            rate = (values[i + 1, j] - values[i, j]) / dt
            out[row + 1, j] = rate
            out[row, j] = values[i, j] + rate * (time - t[i])


@internal
def gravity_at(time, t, g, out):
    """Gravity [m/s^2] at ``time``; same rule as GravityProfile.__call__ (piecewise linear)."""
    n = t.shape[0]
    if n == 1:
        for r in range(3):
            out[r] = g[0, r]
        return
    i = interval(t, time)
    s = (time - t[i]) / (t[i + 1] - t[i])
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    for r in range(3):
        out[r] = (1.0 - s) * g[i, r] + s * g[i + 1, r]
