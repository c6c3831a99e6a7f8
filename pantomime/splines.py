"""Cubic interpolation of command samples in Hermite form: the slopes at the samples, and evaluation.

A cubic on each interval is fixed by the values and slopes at its two ends; the compiled
kernel (``HERMITE`` mode of :func:`pantomime.numerics.kernels.schedules.commands`) and
:class:`pantomime.instructions.InstructionSet` evaluate the same form from the same slopes,
so the fast and reference paths agree to rounding.

Two slope rules, the same as SciPy's (the tests check them against ``PchipInterpolator``
and ``CubicSpline(bc_type="not-a-knot")`` to 1e-12):

- :func:`pchip_slopes`: Fritsch-Butland weighted harmonic means, zero at a local extremum;
  the cubic never overshoots the samples (C1);
- :func:`not_a_knot_slopes`: the C2 cubic spline whose third derivative is continuous at
  the second and second-last samples.

Written here rather than imported because importing ``scipy.interpolate`` costs ~0.3 s on
every command-line prediction; the spline system is solved by parallel cyclic reduction
(vectorised numpy, ~log2(N) steps), which is stable for the diagonally dominant rows it
works on.
"""

from __future__ import annotations

import numpy as np


def pchip_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Shape-preserving slopes (N, m) [y units / s] of samples ``y`` (N, m) at times ``t`` (N,) [s]."""
    h = np.diff(t)[:, None]
    d = np.diff(y, axis=0) / h
    if len(t) == 2:
        return np.vstack([d[0], d[0]])
    m = np.zeros_like(y)
    w1, w2 = 2 * h[1:] + h[:-1], h[1:] + 2 * h[:-1]
    same_sign = d[:-1] * d[1:] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / d[:-1] + w2 / d[1:])
    m[1:-1] = np.where(same_sign, harmonic, 0.0)
    m[0] = _pchip_end(h[0], h[1], d[0], d[1])
    m[-1] = _pchip_end(h[-1], h[-2], d[-1], d[-2])
    return m


def _pchip_end(h0, h1, d0, d1):
    """A one-sided three-point slope, kept inside the shape of the data (SciPy's edge rule)."""
    m = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
    m = np.where(np.sign(m) != np.sign(d0), 0.0, m)
    return np.where((np.sign(d0) != np.sign(d1)) & (np.abs(m) > 3 * np.abs(d0)), 3 * d0, m)


def not_a_knot_slopes(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Slopes (N, m) of the not-a-knot C2 cubic spline through samples ``y`` (N, m) at times ``t`` (N,) [s].

    Two samples give the straight line, three the parabola through them (as SciPy does).
    """
    n = len(t)
    h = np.diff(t)
    d = np.diff(y, axis=0) / h[:, None]
    if n == 2:
        return np.vstack([d[0], d[0]])
    if n == 3:
        curvature = (d[1] - d[0]) / (t[2] - t[0])
        return np.vstack([d[0] - curvature * h[0], d[0] + curvature * h[0], d[1] + curvature * h[1]])
    # rows: a_i m_{i-1} + b_i m_i + c_i m_{i+1} = r_i
    a, b, c = np.zeros(n), np.empty(n), np.zeros(n)
    r = np.empty_like(y, dtype=float)
    a[1:-1], b[1:-1], c[1:-1] = h[1:], 2 * (h[:-1] + h[1:]), h[:-1]
    r[1:-1] = 3 * (h[1:, None] * d[:-1] + h[:-1, None] * d[1:])
    # not-a-knot ends (SciPy's rows): b_0 m_0 + c_0 m_1 = r_0 and a_n m_{n-2} + b_n m_{n-1} = r_n
    span0, span1 = t[2] - t[0], t[-1] - t[-3]
    b[0], c[0] = h[1], span0
    r[0] = ((h[0] + 2 * span0) * h[1] * d[0] + h[0] ** 2 * d[1]) / span0
    a[-1], b[-1] = span1, h[-2]
    r[-1] = (h[-1] ** 2 * d[-2] + (2 * span1 + h[-1]) * h[-2] * d[-1]) / span1
    # the end rows are not diagonally dominant: eliminate m_0 and m_{n-1} from their neighbours
    first, last = (r[0], b[0], c[0]), (r[-1], a[-1], b[-1])
    f = a[1] / b[0]
    b[1], r[1], a[1] = b[1] - f * c[0], r[1] - f * r[0], 0.0
    g = c[-2] / b[-1]
    b[-2], r[-2], c[-2] = b[-2] - g * a[-1], r[-2] - g * r[-1], 0.0
    m = np.empty_like(r)
    m[1:-1] = _cyclic_reduction(a[1:-1], b[1:-1], c[1:-1], r[1:-1])
    m[0] = (first[0] - first[2] * m[1]) / first[1]
    m[-1] = (last[0] - last[1] * m[-2]) / last[2]
    return m


def _cyclic_reduction(a: np.ndarray, b: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve the tridiagonal system (sub a, diagonal b, super c; a[0] = c[-1] = 0) for right sides r (n, m).

    Parallel cyclic reduction: each step eliminates the neighbours at distance s from
    every row at once, doubling s, until every row stands alone.
    """
    a, b, c, r = a.astype(float), b.astype(float), c.astype(float), r.astype(float)
    n, s = len(b), 1
    while s < n:
        # rows beyond the ends act as identity rows (a = c = r = 0, b = 1)
        b_lo, b_hi = _shifted(b, s, 1.0), _shifted(b, -s, 1.0)
        alpha, gamma = -a / b_lo, -c / b_hi
        b = b + alpha * _shifted(c, s, 0.0) + gamma * _shifted(a, -s, 0.0)
        r = r + alpha[:, None] * _shifted(r, s, 0.0) + gamma[:, None] * _shifted(r, -s, 0.0)
        a, c = alpha * _shifted(a, s, 0.0), gamma * _shifted(c, -s, 0.0)
        s *= 2
    return r / b[:, None]


def _shifted(x: np.ndarray, s: int, fill: float) -> np.ndarray:
    """``x[i - s]`` at row i (``fill`` beyond the ends); s < 0 looks ahead."""
    out = np.full_like(x, fill)
    if s > 0:
        out[s:] = x[:-s]
    else:
        out[:s] = x[-s:]
    return out


def hermite(t: np.ndarray, y: np.ndarray, slopes: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and rate (len(x), m) of the piecewise cubic with values ``y`` and ``slopes`` at ``t``.

    ``x`` [s] within [t[0], t[-1]] (clipped to the end intervals outside); the same basis
    as the compiled kernel's HERMITE mode.
    """
    x = np.asarray(x, dtype=float)
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    dt = (t[i + 1] - t[i])[:, None]
    s = (x - t[i])[:, None] / dt
    y0, y1, m0, m1 = y[i], y[i + 1], slopes[i], slopes[i + 1]
    h00, h10, h01, h11 = (1 + 2 * s) * (1 - s) ** 2, s * (1 - s) ** 2, s * s * (3 - 2 * s), s * s * (s - 1)
    d00, d10, d11 = 6 * s * (s - 1), (1 - s) * (1 - 3 * s), s * (3 * s - 2)
    value = h00 * y0 + h10 * dt * m0 + h01 * y1 + h11 * dt * m1
    rate = d00 * (y0 - y1) / dt + d10 * m0 + d11 * m1
    return value, rate


__all__ = ["hermite", "not_a_knot_slopes", "pchip_slopes"]
