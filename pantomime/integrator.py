"""Adaptive Dormand-Prince 5(4) Runge-Kutta on the configuration manifold.

The seed asks for Runge-Kutta integration. Each step is taken in a local chart around
the step's starting configuration q_n: ``q = integrate(q_n, delta)`` (Pinocchio's
exponential map), so ``delta`` lives in R^nv and obeys ``delta_dot = Jr(delta)^-1 v`` with
Jr the right Jacobian of the exponential (``pin.dIntegrate``). The embedded 5(4) pair
controls the local error of (delta, y) and the quaternion stays unit to rounding, with
no renormalisation. For an all-revolute model (the seed's Euler form) the chart is the
identity and this is the classical method. Coefficients are SciPy's ``RK45`` tableau
(Dormand & Prince 1980, with Shampine's dense output).

The chart maps (``chart_point``, ``chart_rate``) are compiled (numba) for models made of
revolute and spherical joints (the arm), with Pinocchio's ``integrate``/``dIntegrate``
as the fallback for any other model.

Step-size control: the standard controller ``h_new = h * 0.9 * err^(-1/5)`` proposes a
step; inside each interval between breakpoints the steps are then made equal
(``ceil(remaining / proposal)`` of them), so no interval ends with a sliver of a step
and the proposal survives the restart at the next breakpoint.

The integration restarts at every breakpoint (command samples, gravity samples), where
the right-hand side's slope may jump, and evaluates each interval's own formula up to
its ends.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numba import njit
from scipy.integrate import RK45

from .kernels import REVOLUTE, kinematic_tree

A, B, C, E, P = RK45.A, RK45.B, RK45.C, RK45.E, RK45.P
ERROR = np.ascontiguousarray(E, dtype=np.float64)  # the embedded pair's error weights
STAGE_ROWS = [np.ascontiguousarray(A[s, :s]) for s in range(6)]
B_ROW = np.ascontiguousarray(B)
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 5.0


class StepFailure(RuntimeError):
    """The right-hand side rejected the state (``message``) at time ``time`` [s]."""

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


@dataclass
class Stats:
    """Work done by one integration."""

    evaluations: int = 0
    accepted: int = 0
    rejected: int = 0


# ---------------------------------------------------------------------- the chart
@njit(cache=True)
def chart_point(q_base, delta, tree, out):
    """Out = integrate(q_base, delta): revolute q + delta, spherical q * exp(delta) (x, y, z, w)."""
    for j in range(1, tree.shape[0]):
        iq, iv = tree[j, 2], tree[j, 3]
        if tree[j, 0] == REVOLUTE:
            out[iq] = q_base[iq] + delta[iv]
            continue
        d0, d1, d2 = delta[iv], delta[iv + 1], delta[iv + 2]
        theta = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        s = 0.5 - theta * theta / 48.0 if theta < 1e-4 else math.sin(0.5 * theta) / theta  # sin(t/2)/t
        ex, ey, ez, ew = s * d0, s * d1, s * d2, math.cos(0.5 * theta)
        x, y, z, w = q_base[iq], q_base[iq + 1], q_base[iq + 2], q_base[iq + 3]
        out[iq] = w * ex + x * ew + y * ez - z * ey
        out[iq + 1] = w * ey - x * ez + y * ew + z * ex
        out[iq + 2] = w * ez + x * ey - y * ex + z * ew
        out[iq + 3] = w * ew - x * ex - y * ey - z * ez


@njit(cache=True)
def chart_rate(delta, v, tree, out):
    """Out = d(delta)/dt = Jr(delta)^-1 v per spherical joint (Jr: right Jacobian of exp), else v."""
    out[:] = v
    for j in range(1, tree.shape[0]):
        if tree[j, 0] == REVOLUTE:
            continue
        iv = tree[j, 3]
        d0, d1, d2 = delta[iv], delta[iv + 1], delta[iv + 2]
        theta2 = d0 * d0 + d1 * d1 + d2 * d2
        if theta2 < 1e-8:
            c = 1.0 / 12.0 + theta2 / 720.0
        else:
            theta = math.sqrt(theta2)
            c = 1.0 / theta2 - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
        w0, w1, w2 = v[iv], v[iv + 1], v[iv + 2]
        a0, a1, a2 = d1 * w2 - d2 * w1, d2 * w0 - d0 * w2, d0 * w1 - d1 * w0  # delta x v
        b0, b1, b2 = d1 * a2 - d2 * a1, d2 * a0 - d0 * a2, d0 * a1 - d1 * a0  # delta x (delta x v)
        out[iv] = w0 + 0.5 * a0 + c * b0
        out[iv + 1] = w1 + 0.5 * a1 + c * b1
        out[iv + 2] = w2 + 0.5 * a2 + c * b2


@njit(cache=True)
def combine(z0, K, coeffs, h, out):
    """Out = z0 + h * sum_k coeffs[k] K[k] (a Runge-Kutta stage or the new state)."""
    out[:] = z0
    for k in range(coeffs.shape[0]):
        a = h * coeffs[k]
        if a != 0.0:
            for i in range(out.shape[0]):
                out[i] += a * K[k, i]


@njit(cache=True)
def error_norm(z0, z_new, K, h, weights):
    """RMS of the weighted local error estimate h * E.K relative to 1 + |z| (Hairer's norm)."""
    total = 0.0
    for i in range(z0.shape[0]):
        e = 0.0
        for k in range(K.shape[0]):
            e += ERROR[k] * K[k, i]
        e *= h * weights[i] / (1.0 + max(abs(z0[i]), abs(z_new[i])))
        total += e * e
    return math.sqrt(total)


@njit(cache=True)
def stage_point(z0, K, coeffs, h, tree, q_base, z, q):
    """:func:`combine` then :func:`chart_point`: a stage's chart state z and configuration q."""
    combine(z0, K, coeffs, h, z)
    chart_point(q_base, z, tree, q)


class Chart:
    """Local coordinates delta around a base configuration (compiled, or Pinocchio's maps)."""

    def __init__(self, model: pin.Model):
        self.model = model
        self.euclidean = model.nq == model.nv
        try:
            self.tree = kinematic_tree(model)[0]
        except NotImplementedError:
            self.tree = None

    def point(self, q_base: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """Configuration at chart coordinates delta."""
        if self.euclidean:
            return q_base + delta
        if self.tree is None:
            return pin.integrate(self.model, q_base, delta)
        out = np.empty_like(q_base)
        chart_point(q_base, delta, self.tree, out)
        return out

    def stage(self, z0, K, coeffs, h, q_base, z):
        """Z = z0 + h sum_k coeffs[k] K[k], in place; returns the configuration there."""
        if self.tree is not None:
            q = np.empty_like(q_base)
            stage_point(z0, K, coeffs, h, self.tree, q_base, z, q)
            return q
        combine(z0, K, coeffs, h, z)
        return self.point(q_base, z[: self.model.nv])

    def rate(self, delta: np.ndarray, v: np.ndarray, q_base: np.ndarray, out: np.ndarray) -> None:
        """Out = d(delta)/dt for the velocity v at chart coordinates delta."""
        if self.euclidean:
            out[:] = v
        elif self.tree is None:
            J = pin.dIntegrate(self.model, q_base, delta, pin.ArgumentPosition.ARG1)
            out[:] = np.linalg.solve(J, v)
        else:
            chart_rate(delta, v, self.tree, out)


# ---------------------------------------------------------------------- the method
def _merge_close(cuts: np.ndarray) -> np.ndarray:
    """Drop breakpoints within rounding (1e-9 s, relative beyond 1 s) of the previous one.

    Sampled profiles built with ``np.arange`` put a breakpoint at 1.4e-14 s instead of 0;
    such a sliver of an interval would be a step-size underflow. The last cut stays.
    """
    keep = [cuts[0]]
    for c in cuts[1:-1]:
        if c - keep[-1] > 1e-9 * max(1.0, abs(c)):
            keep.append(c)
    if len(cuts) > 1:
        if len(keep) > 1 and cuts[-1] - keep[-1] <= 1e-9 * max(1.0, abs(cuts[-1])):
            keep.pop()
        keep.append(cuts[-1])
    return np.array(keep)


def integrate(
    model: pin.Model,
    rhs: Callable,
    q0: np.ndarray,
    y0: np.ndarray,
    t_eval: np.ndarray,
    breakpoints: np.ndarray,
    tol: float,
    weights: np.ndarray | None = None,
    check: Callable | None = None,
    on_sample: Callable | None = None,
    first_step: float | None = None,
) -> Stats:
    """Integrate ``(q_dot, y_dot) = rhs(t, q, y, segment_time)`` and report samples.

    Args:
        model: Pinocchio model (defines the manifold of q).
        rhs: returns (v, y_dot); v in the tangent space (size nv).
        q0, y0: initial configuration and extra state at ``t_eval[0]``.
        t_eval: increasing output times [s]; integration runs from the first to the last.
        breakpoints: times [s] where the right-hand side may be non-smooth.
        tol: relative tolerance; absolute floors are ``tol`` times 1 rad (angles),
            1 rad/s and 1 (other state entries).
        weights: 0 for entries of y excluded from error control (quadratures).
        check: ``check(t, q, y) -> message | None`` after each accepted step; a message
            stops the integration with :class:`StepFailure`.
        on_sample: ``on_sample(t, q, y)`` at each output time, in order.
        first_step: initial step [s]; default from the tolerance.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    t0, t1 = float(t_eval[0]), float(t_eval[-1])
    cuts = _merge_close(np.unique(np.concatenate([[t0, t1], breakpoints[(breakpoints > t0) & (breakpoints < t1)]])))
    nv = model.nv
    chart = Chart(model)
    n = nv + y0.size
    w_err = np.ones(n)
    if weights is not None:
        w_err[nv:] = weights
    n_err = max(1, int(np.count_nonzero(w_err)))
    w_err = w_err / (tol * math.sqrt(n_err))  # err = |w_err * e / (1 + |z|)|_2, an RMS
    stats = Stats()
    q, y = np.array(q0, dtype=float), np.array(y0, dtype=float)
    proposal = first_step or 1e-3 * tol**0.2  # [s]
    next_sample = 0
    powers = np.arange(1, 5)
    K = np.empty((7, n))  # stage derivatives of z = (delta, y)
    z0 = np.zeros(n)
    raw_v = np.empty(nv)  # the last stage's velocity (the next step's first stage, FSAL)
    z = np.empty(n)  # stage state

    def stage(t, q_here, q_base, z, seg, out):
        v, ydot = rhs(t, q_here, z[nv:], seg)
        stats.evaluations += 1
        raw_v[:] = v
        chart.rate(z[:nv], v, q_base, out[:nv])
        out[nv:] = ydot

    if on_sample is not None:
        while next_sample < t_eval.size and t_eval[next_sample] <= t0:
            on_sample(t_eval[next_sample], q.copy(), y.copy())
            next_sample += 1

    for seg_start, seg_end in zip(cuts[:-1], cuts[1:], strict=True):
        seg = 0.5 * (seg_start + seg_end)
        t = seg_start
        z0[:nv] = 0.0
        z0[nv:] = y
        stage(t, q, q, z0, seg, K[0])
        rejected_last = False
        while t < seg_end:
            # equal steps to the end of the interval, none longer than the proposal
            remaining = seg_end - t
            n_left = max(1, math.ceil(remaining / proposal - 1e-9))
            h = remaining / n_left
            last = n_left == 1
            if h < 1e-12 * max(1.0, abs(t)):
                raise StepFailure(
                    f"t = {t:.6f} s: step size underflow (h = {h:.3g} s); the equations are too stiff "
                    "or singular here", t
                )
            for s in range(1, 6):
                stage(t + C[s] * h, chart.stage(z0, K, STAGE_ROWS[s], h, q, z), q, z, seg, K[s])
            z_new = np.empty(n)
            q_new = chart.stage(z0, K, B_ROW, h, q, z_new)
            stage(t + h, q_new, q, z_new, seg, K[6])
            err = error_norm(z0, z_new, K, h, w_err)
            if not math.isfinite(err):
                err = 1e10  # a stage blew up: retry with a smaller step
            if err <= 1.0:
                t_new = seg_end if last else t + h
                y_new = z_new[nv:]
                if on_sample is not None and next_sample < t_eval.size and t_eval[next_sample] <= t_new:
                    Q = K.T @ P
                    while next_sample < t_eval.size and t_eval[next_sample] <= t_new:
                        theta = (t_eval[next_sample] - t) / h
                        z_s = z0 + h * (Q @ theta**powers)
                        on_sample(t_eval[next_sample], chart.point(q, z_s[:nv]), z_s[nv:])
                        next_sample += 1
                stats.accepted += 1
                if check is not None:
                    message = check(t_new, q_new, y_new)
                    if message:
                        raise StepFailure(message, t_new)
                factor = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err**-0.2)
                if rejected_last:
                    factor = min(1.0, factor)
                rejected_last = False
                t, q, y = t_new, q_new, y_new
                # first-same-as-last: in the new chart (delta = 0, Jr = I) the last
                # stage's raw derivative is the new first stage
                z0[:nv] = 0.0
                z0[nv:] = y
                K[0, :nv] = raw_v
                K[0, nv:] = K[6, nv:]
                proposal = h * factor
            else:
                stats.rejected += 1
                rejected_last = True
                proposal = h * max(MIN_FACTOR, SAFETY * err**-0.2)
    return stats
