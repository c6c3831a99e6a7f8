"""Adaptive Runge-Kutta (Dormand-Prince 5(4) or Bogacki-Shampine 3(2)) on the configuration manifold: the driver.

The seed asks for Runge-Kutta integration. Each step is taken in a local chart around
the step's starting configuration (:mod:`pantomime.numerics.manifold_chart`), so the quaternion of a
spherical joint stays unit to rounding with no renormalisation; for an all-revolute
model (the seed's Euler form) this is the classical method. The method itself is
compiled (:mod:`pantomime.numerics.dopri5`: tableau, step-size control, breakpoints, dense
output); this module feeds it derivatives, runs the per-step check and hands the output
samples on.

Two kinds of right-hand side:

- a Python callable ``rhs(t, q, y, segment_time) -> (v, y_dot)``, any model (the
  reference physics, the Appendix A equations);
- :class:`CompiledForces`, the arm's fast path: the compiled kernel computes everything
  but ABA inside the method's own call, and the driver only calls ``pin.aba``. One
  compiled call and one ``pin.aba`` per evaluation.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

from ..errors import StepFailure
from . import compiled_cache, dopri5
from .dopri5 import ACCEPTED, ADVANCE, DONE, NEED, RESUME, SAMPLES
from .manifold_chart import chart_layout

__all__ = ["CompiledForces", "Stats", "StepFailure", "integrate", "stepper_state_type"]


@dataclass
class Stats:
    """Work done by one integration."""

    evaluations: int = 0
    accepted: int = 0
    rejected: int = 0


@dataclass
class CompiledForces:
    """The arm's compiled force kernel as a right-hand side: ``a = pin.aba(model, data, q, v, tau)``.

    On this path the state check after each step is compiled (:func:`pantomime.numerics.kernels.state_check`);
    ``check`` is called only to name the limit a state broke.

    Attributes:
        kernel: the :class:`~pantomime.numerics.kernels.ArmKernelData` (its ``arm_forces`` fills
            ``tau`` [N m], ``gravity`` [m/s^2] and the non-velocity rates of y).
        model, data: the Pinocchio model ABA runs on (the dynamics' own copy: the gravity of
            each instant is set on it) and its data.
        tau, gravity: numpy views of the kernel's output buffers.
        constant_gravity: gravity is set on the model once, not at every evaluation.
        check: ``check(t, q, y) -> message`` for a state the compiled check rejected
            (:meth:`pantomime.physics.dynamics.ArmDynamics.check`).
    """

    kernel: object
    model: pin.Model
    data: pin.Data
    tau: np.ndarray
    gravity: np.ndarray
    constant_gravity: bool
    check: Callable


REPORTS_PER_RUN = 20  # how often (at least) the fast path hands its output samples on, per run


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


def _entry(dispatcher, *args):
    """The compiled function of ``dispatcher`` for these arguments' types, called without re-typing them.

    Why: numba's dispatcher types every argument on every call, 1.6 us for a structref
    against 0.4 us for the compiled wrapper itself; this loop calls it once per evaluation.
    The wrapper does not check types: every later call must pass arguments of exactly
    these types (here the same objects, and ``pin.aba``'s float64 C-contiguous vector).
    """
    return dispatcher.compile(tuple(numba.typeof(a) for a in args))


def integrate(
    model: pin.Model,
    rhs: Callable | CompiledForces,
    q0: np.ndarray,
    y0: np.ndarray,
    t_eval: np.ndarray,
    *,
    tol: float,
    breakpoints: np.ndarray | None = None,
    weights: np.ndarray | None = None,
    check: Callable | None = None,
    on_sample: Callable | None = None,
    first_step: float | None = None,
    samples: tuple[np.ndarray, np.ndarray] | None = None,
    on_samples: Callable | None = None,
    method: str = "dopri5",
    segment_times: bool = True,
    step_control: str = "i",
    jump: Callable | None = None,
) -> Stats:
    """Integrate ``(q_dot, y_dot) = rhs(t, q, y, segment_time)`` and report samples.

    Args:
        model: Pinocchio model (defines the manifold of q: vector and spherical joints). With
            :class:`CompiledForces`, ABA runs on the forces' own model of the same joints.
        rhs: returns (v, y_dot); v in the tangent space (size nv). Or :class:`CompiledForces`.
        q0, y0: initial configuration and extra state at ``t_eval[0]``.
        t_eval: increasing output times [s]; integration runs from the first to the last.
        tol: relative tolerance; absolute floors are ``tol`` times 1 rad (angles),
            1 rad/s and 1 (other state entries).
        breakpoints: times [s] where the right-hand side may be non-smooth (None: none).
        weights: error weights of the entries of y (0: excluded from error control, as
            quadratures are), or of the chart coordinates of q and then y (nv + y size);
            default 1. The error norm is their RMS, each relative to 1 + |entry|.
        check: ``check(t, q, y) -> message | None`` after each accepted step; a message
            stops the integration with :class:`StepFailure`. q and y are valid during the call.
            With :class:`CompiledForces` the check is compiled: pass None or ``rhs.check``.
        on_sample: ``on_sample(t, q, y)`` at each output time, in order (own copies).
        first_step: initial step [s]; default from the tolerance.
        samples: ``(q_out, y_out)`` arrays (len(t_eval), nq) and (len(t_eval), y size),
            float64 C-contiguous, that the method writes row by row: the cheap way to
            collect the output (no call per sample).
        on_samples: ``on_samples(n)`` whenever rows up to n (exclusive) of the output are
            final (the rows of steps that passed the check), for progress reports.
        method: the embedded pair, ``dopri5`` (Dormand-Prince 5(4)) or ``bs3``
            (Bogacki-Shampine 3(2)); see :mod:`pantomime.numerics.dopri5`.
        segment_times: pass each evaluation the midpoint of its interval between
            breakpoints as ``segment_time`` (False: NaN to a compiled right-hand side, None to
            a Python one: the right-hand side picks its formula by the time alone).
        step_control: ``i`` (``h * 0.9 * err^-exponent``) or ``pi`` (Gustafsson's PI control:
            the previous step's error too; :func:`pantomime.numerics.dopri5.advance`).
        jump: ``jump(t, q, y) -> changed`` after each accepted step and its check (a Python
            right-hand side only): it may change y in place where the state jumps at an event
            within the step (the sensitivities' jumps, :mod:`pantomime.sensitivity.analytic`);
            True re-evaluates the derivative there.

    Returns:
        The work done (evaluations, accepted and rejected steps).

    Raises:
        StepFailure: ``check`` (or the compiled check) rejected a state, or the step size underflowed.
    """
    compiled_cache.prepare()  # the compiled method loads from numba's cache: first check the cache is current
    breakpoints = np.empty(0) if breakpoints is None else np.asarray(breakpoints, dtype=float)
    run = _Run(model, q0, y0, t_eval, breakpoints, tol, weights, first_step, on_sample, samples, on_samples, method)
    run.counters[dopri5.SEGMENT_TIMES] = segment_times
    if step_control not in ("i", "pi"):
        raise ValueError(f"step control {step_control!r} unknown; choose from ('i', 'pi')")
    run.clock[dopri5.BETA] = dopri5.PI_BETA * run.clock[dopri5.EXPONENT] if step_control == "pi" else 0.0
    status = _drive(model, rhs, run, check, jump)
    run.emit()
    if status != DONE:  # UNDERFLOW
        t, h = float(run.clock[dopri5.T]), float(run.clock[dopri5.H])
        raise StepFailure(
            f"t = {t:.6f} s: step size underflow (h = {h:.3g} s); the equations are too stiff or singular here", t
        )
    counters = run.counters
    return Stats(int(counters[dopri5.EVALUATIONS]), int(counters[dopri5.N_ACCEPTED]), int(counters[dopri5.N_REJECTED]))


def stepper_state_type(model: pin.Model):
    """The numba type of the compiled method's state that :func:`integrate` builds for ``model``."""
    compiled_cache.prepare()
    t_eval = np.linspace(0.0, 1.0, 3)  # [s] (the type depends on no size)
    run = _Run(
        model, pin.neutral(model), np.zeros(model.nv + 2), t_eval, t_eval, 1e-6, None, None, None, None, None, "dopri5"
    )
    return numba.typeof(run.state)


class _Run:
    """The compiled method's state and the numpy arrays the driver shares with it (no copies)."""

    def __init__(
        self, model, q0, y0, t_eval, breakpoints, tol, weights, first_step, on_sample, samples, on_samples, method
    ):
        t_eval = np.array(t_eval, dtype=float)  # writable and C-ordered: one compiled state type for every caller
        t0, t1 = float(t_eval[0]), float(t_eval[-1])
        inside = breakpoints[(breakpoints > t0) & (breakpoints < t1)]
        cuts = _merge_close(np.unique(np.concatenate([[t0, t1], inside])))
        nv, nq = model.nv, model.nq
        y0 = np.asarray(y0, dtype=float)
        n = nv + y0.size
        w_err = np.ones(n)
        if weights is not None:
            w_err[nv if np.size(weights) == n - nv else 0 :] = weights  # y's alone, or the chart's and y's
        n_err = max(1, int(np.count_nonzero(w_err)))
        w_err = w_err / (tol * math.sqrt(n_err))  # err = |w_err * e / (1 + |z|)|_2, an RMS
        rk_a, rk_c, rk_e, rk_p, last, exponent = dopri5.tableau(method)
        self.clock = np.zeros(dopri5.CLOCK_SLOTS)
        self.clock[dopri5.PROPOSAL] = first_step or 1e-3 * tol**0.2  # [s]
        self.clock[dopri5.EXPONENT] = exponent
        self.clock[dopri5.ERR_OLD] = dopri5.ERR_FLOOR
        self.counters = np.zeros(12, dtype=np.int64)
        self.counters[dopri5.LAST] = last
        self.counters[dopri5.SEGMENT_TIMES] = 1
        # the fast path hands samples on in twentieths of the run (progress, partial files), not at every step
        self.counters[dopri5.REPORT_EVERY] = max(1, t_eval.size // REPORTS_PER_RUN)
        self.nv, self.t_eval, self.on_sample, self.on_samples, self.emitted = nv, t_eval, on_sample, on_samples, 0
        self.z0 = np.zeros(n)
        self.z0[nv:] = y0
        self.z_req, self.q_req = np.zeros(n), np.zeros(nq)
        self.v_in, self.ydot_in = np.zeros(nv), np.zeros(n - nv)
        if samples is None:
            self.out_q, self.out_y = np.zeros((t_eval.size, nq)), np.zeros((t_eval.size, n - nv))
        else:
            self.out_q, self.out_y = samples
            if self.out_q.shape != (t_eval.size, nq) or self.out_y.shape != (t_eval.size, n - nv):
                raise ValueError(f"samples must be arrays of shapes {(t_eval.size, nq)} and {(t_eval.size, n - nv)}")
        self.q = np.array(q0, dtype=float)
        self.state = dopri5.new_state(
            chart_layout(model),
            nv,
            cuts,
            t_eval,
            w_err,
            np.zeros((dopri5.MAX_STAGES, n)),
            self.z0,
            self.z_req,
            np.zeros(n),
            self.q,
            self.q_req,
            self.v_in,
            self.ydot_in,
            self.out_q,
            self.out_y,
            self.clock,
            self.counters,
            rk_a,
            rk_c,
            rk_e,
            rk_p,
        )

    def emit(self) -> None:
        """Hand on the output samples the method has written since the last call."""
        written = int(self.counters[dopri5.NEXT_SAMPLE])
        if self.on_sample is not None:
            for row in range(self.emitted, written):
                self.on_sample(float(self.t_eval[row]), self.out_q[row].copy(), self.out_y[row].copy())
        self.emitted = written
        if self.on_samples is not None:
            self.on_samples(written)

    def accepted(self, check: Callable | None) -> None:
        """Run the check on the state just accepted, then hand on its samples."""
        if check is not None:
            message = check(float(self.clock[dopri5.T]), self.q, self.z0[self.nv :])
            if message:
                raise StepFailure(message, float(self.clock[dopri5.T]))
        self.emit()


def _drive(model: pin.Model, rhs: Callable | CompiledForces, run: _Run, check, jump) -> int:
    """The run on the path ``rhs`` takes (:func:`integrate`'s arguments); returns the final status."""
    if not isinstance(rhs, CompiledForces):
        return _drive_python(rhs, run, check, jump)
    if jump is not None:
        raise ValueError("jump needs a Python right-hand side (the compiled path has no hook per step)")
    if check is not None and check != rhs.check:
        raise ValueError(
            "with CompiledForces the state check is compiled (kernels.state_check): "
            "pass check=None or the right-hand side's own check"
        )
    if rhs.model.nq != model.nq or rhs.model.nv != model.nv:
        raise ValueError(
            f"the model given has nq, nv = {model.nq}, {model.nv} and the forces' {rhs.model.nq}, {rhs.model.nv}: "
            "pass the model of the same arm (the dynamics' own, ArmDynamics.model)"
        )
    return _drive_compiled(rhs, run)


def _drive_compiled(rhs: CompiledForces, run: _Run) -> int:
    """The arm's fast path: the method and the forces compiled, ``pin.aba`` here; returns the final status.

    ABA runs on the forces' own model (never the caller's, which may be shared: the gravity
    of each instant is set on it).
    """
    state, kernel, model, data, tau, gravity = run.state, rhs.kernel, rhs.model, rhs.data, rhs.tau, rhs.gravity
    acceleration = np.zeros(run.nv)  # (ignored but for ADVANCE)
    step = _entry(dopri5.step_arm, state, kernel, acceleration, dopri5.START)
    q_req, v_req = run.q_req, run.z_req[run.nv : 2 * run.nv]
    status = step(state, kernel, acceleration, dopri5.START)
    run.emit()
    constant_gravity, gravity_set = rhs.constant_gravity, False
    while True:
        if status == NEED:
            if not gravity_set:  # the kernel filled it at this request
                model.gravity.linear = gravity
                gravity_set = constant_gravity
            status = step(state, kernel, pin.aba(model, data, q_req, v_req, tau), ADVANCE)
        elif status == SAMPLES:  # checked in the compiled loop
            run.emit()
            status = step(state, kernel, acceleration, RESUME)
        elif status == ACCEPTED:  # a limit broken: the check names it
            run.accepted(rhs.check)
            status = step(state, kernel, acceleration, RESUME)
        else:
            return status


def _drive_python(rhs: Callable, run: _Run, check: Callable | None, jump: Callable | None) -> int:
    """Any model: the method compiled, the right-hand side a Python callable; returns the final status."""
    state, clock, v_in, ydot_in = run.state, run.clock, run.v_in, run.ydot_in
    step = _entry(dopri5.step, state, dopri5.START)
    q_req, y_req = run.q_req, run.z_req[run.nv :]
    status = step(state, dopri5.START)
    run.emit()
    while True:
        if status == NEED:
            mid = float(clock[dopri5.SEG_MID])
            v, ydot = rhs(float(clock[dopri5.T_REQ]), q_req, y_req, None if math.isnan(mid) else mid)
            v_in[:] = v
            ydot_in[:] = ydot
            status = step(state, ADVANCE)
        elif status == ACCEPTED:
            run.accepted(check)
            changed = jump is not None and jump(float(clock[dopri5.T]), run.q, run.z0[run.nv :])
            status = step(state, dopri5.REFRESH if changed else RESUME)
        else:
            return status
