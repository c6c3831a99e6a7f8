"""Adaptive Dormand-Prince 5(4) Runge-Kutta on the configuration manifold.

The seed asks for Runge-Kutta integration. Each step is taken in a local chart around
the step's starting configuration q_n: ``q = integrate(q_n, delta)`` (Pinocchio's
exponential map), so ``delta`` lives in R^nv and obeys ``delta_dot = Jr(delta)^-1 v`` with
Jr the right Jacobian of the exponential (``pin.dIntegrate``). The embedded 5(4) pair
controls the local error of (delta, y) and the quaternion stays unit to rounding, with
no renormalisation. For an all-revolute model (the seed's Euler form) the chart is the
identity and this is the classical method. Coefficients are SciPy's ``RK45`` tableau
(Dormand & Prince 1980, with Shampine's dense output).

The integration restarts at every breakpoint (command samples, gravity samples), where
the right-hand side's slope may jump, and evaluates each interval's own formula up to
its ends.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import RK45

A, B, C, E, P = RK45.A, RK45.B, RK45.C, RK45.E, RK45.P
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
    cuts = np.unique(np.concatenate([[t0, t1], breakpoints[(breakpoints > t0) & (breakpoints < t1)]]))
    nv = model.nv
    euclidean = model.nq == model.nv
    n = nv + y0.size
    w_err = np.ones(n)
    if weights is not None:
        w_err[nv:] = weights
    n_err = max(1, int(np.count_nonzero(w_err)))
    stats = Stats()
    q, y = np.array(q0, dtype=float), np.array(y0, dtype=float)
    h = first_step or 1e-3 * tol ** 0.2
    next_sample = 0

    last_raw = [None]

    def chart_rhs(t, q_base, z, seg):
        delta, yy = z[:nv], z[nv:]
        q_here = q_base + delta if euclidean else pin.integrate(model, q_base, delta)
        v, ydot = rhs(t, q_here, yy, seg)
        stats.evaluations += 1
        last_raw[0] = np.concatenate([v, ydot])
        if not euclidean and np.any(delta):
            v = np.linalg.solve(pin.dIntegrate(model, q_base, delta, pin.ArgumentPosition.ARG1), v)
        return np.concatenate([v, ydot])

    def to_q(q_base, delta):
        return q_base + delta if euclidean else pin.integrate(model, q_base, delta)

    if on_sample is not None:
        while next_sample < t_eval.size and t_eval[next_sample] <= t0:
            on_sample(t_eval[next_sample], q.copy(), y.copy())
            next_sample += 1

    K = np.empty((7, n))
    for seg_start, seg_end in zip(cuts[:-1], cuts[1:]):
        seg = 0.5 * (seg_start + seg_end)
        t = seg_start
        z0 = np.concatenate([np.zeros(nv), y])
        K[0] = chart_rhs(t, q, z0, seg)
        rejected_last = False
        while t < seg_end:
            h = min(h, seg_end - t)
            last = t + h >= seg_end - 1e-12 * max(1.0, abs(seg_end))
            if last:
                h = seg_end - t
            for s in range(1, 6):
                K[s] = chart_rhs(t + C[s] * h, q, z0 + h * (K[:s].T @ A[s, :s]), seg)
            z_new = z0 + h * (K[:6].T @ B)
            K[6] = chart_rhs(t + h, q, z_new, seg)
            scale = tol * (1.0 + np.maximum(np.abs(z0), np.abs(z_new)))
            err = np.sqrt(np.sum((w_err * h * (K.T @ E) / scale) ** 2) / n_err)
            if not np.isfinite(err):
                err = 1e10  # a stage blew up: retry with a smaller step
            if h < 1e-12 * max(1.0, abs(t)):
                raise StepFailure(f"t = {t:.6f} s: step size underflow (h = {h:.3g} s); the equations are too stiff or singular here", t)
            if err <= 1.0:
                t_new = seg_end if last else t + h
                q_new = to_q(q, z_new[:nv])
                y_new = z_new[nv:]
                if on_sample is not None:
                    Q = K.T @ P
                    while next_sample < t_eval.size and t_eval[next_sample] <= t_new:
                        theta = (t_eval[next_sample] - t) / h
                        z_s = z0 + h * (Q @ (theta ** np.arange(1, 5)))
                        on_sample(t_eval[next_sample], to_q(q, z_s[:nv]), z_s[nv:])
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
                z0 = np.concatenate([np.zeros(nv), y])
                # first-same-as-last: in the new chart (delta = 0, Jr = I) the last
                # stage's raw derivative is the new first stage
                K[0] = last_raw[0]
                if not last:
                    h *= factor
            else:
                stats.rejected += 1
                rejected_last = True
                h *= max(MIN_FACTOR, SAFETY * err**-0.2)
    return stats
