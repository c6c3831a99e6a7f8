"""Dormand-Prince 5(4), compiled, as a state machine that asks its driver for derivatives.

Why a state machine: the right-hand side ends in ``pin.aba``, a Python call, so the
method cannot run wholly compiled. Instead :func:`advance` runs the method until it needs
the derivative at a new stage point, and returns. The driver
(:func:`pantomime.numerics.integrator.integrate`) evaluates the derivative there and calls
:func:`advance` again. One compiled call per evaluation replaces the dozen Python
operations of a step written in Python (the stage sums, the chart, the error norm, the
dense output).

The method (all times [s]):

- the state is ``z = (delta, y)``: chart coordinates delta (size nv) around the step's
  starting configuration q (see :mod:`pantomime.numerics.manifold_chart`) and the extra state y;
- Dormand & Prince's 5(4) pair with SciPy's ``RK45`` tableau and Shampine's dense output
  at the output times;
- error norm: RMS of ``w_err * e / (1 + |z|)`` (Hairer's), accepted when <= 1;
- step control: ``h_new = h * 0.9 * err^(-1/5)``, within [0.2, 5] times h, not growing
  right after a rejection; inside each interval between breakpoints the steps are then
  made equal (``ceil(remaining / proposal)`` of them), so no interval ends with a sliver
  of a step and the proposal survives the restart at the next breakpoint;
- the integration restarts at every breakpoint, where the slope may jump: the first
  stage there is evaluated afresh, with that interval's ``segment time``.

The driver talks to the state through numpy arrays it shares with it (no copies):
``request`` (the stage point's time and segment time), ``q_req``, ``z_req``, ``v_in``,
``ydot_in``, ``clock``, ``counters``, and the output arrays ``out_q``, ``out_y``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.experimental import structref

from . import kernels
from .kernels.jit_options import ENTRY, WITHOUT_WRAPPERS
from .manifold_chart import chart_point, chart_rate

# Dormand & Prince's 5(4) tableau and Shampine's dense output, as SciPy's RK45 writes them
# (tests/test_integrator.py checks they equal scipy.integrate.RK45's: importing SciPy's
# integrate package here would cost a third of a second at every start).
A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)  # (6, 5) stage weights
B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])  # (6,) fifth-order weights
C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1.0])  # (7,) stage times in units of h
E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])  # (7,) error weights
P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)  # (7, 4) dense-output polynomial
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 5.0

# what advance() returns to the driver
NEED = 0  # evaluate the derivative at the requested point, then call advance()
ACCEPTED = 1  # a step was accepted (samples may have been written); check it, then call resume()
DONE = 2  # the last output time is reached
UNDERFLOW = 3  # the step size fell below rounding (clock[H] holds it)
SAMPLES = 4  # (arm's fast path) a step passed the state check and completed samples; call resume()

# slots of ``clock`` (float64)
T, H, PROPOSAL, SEG_END, T_REQ, SEG_MID = range(6)
# slots of ``counters`` (int64)
STAGE, SEGMENT, NEXT_SAMPLE, EVALUATIONS, N_ACCEPTED, N_REJECTED, REJECTED_LAST, LAST_STEP, REPORTED = range(9)

FIELDS = (
    "layout",
    "nv",
    "cuts",
    "t_eval",
    "w_err",
    "K",
    "z0",
    "z_req",
    "z_dense",
    "q",
    "q_req",
    "v_in",
    "ydot_in",
    "out_q",
    "out_y",
    "clock",
    "counters",
)


@structref.register
class StepperStateType(types.StructRef):
    """Numba type of :class:`StepperState`."""

    def preprocess_fields(self, fields):
        """Plain (non-literal) field types, so every model shares one compiled type."""
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class StepperState(structref.StructRefProxy):
    """Everything the compiled method keeps between calls (fields: :data:`FIELDS`).

    ``K`` (7, n) stage derivatives of z; ``z0`` the step's start (delta = 0, y); ``z_req``
    and ``q_req`` the requested stage point; ``v_in`` (nv) and ``ydot_in`` (n - nv) the
    derivative the driver puts there; ``out_q``, ``out_y`` one row per output time.
    """


structref.define_proxy(StepperState, StepperStateType, list(FIELDS))


@njit(**ENTRY)
def new_state(
    layout, nv, cuts, t_eval, w_err, K, z0, z_req, z_dense, q, q_req, v_in, ydot_in, out_q, out_y, clock, counters
):
    """A :class:`StepperState` (fields :data:`FIELDS`), built by a cached compiled function.

    Why: ``StepperState(...)`` compiles its constructor in every process (~0.6 s; numba
    does not cache it); this one is compiled once and loaded from numba's cache.
    """
    return StepperState(
        layout, nv, cuts, t_eval, w_err, K, z0, z_req, z_dense, q, q_req, v_in, ydot_in, out_q, out_y, clock, counters
    )


# ---------------------------------------------------------------------- the method
# Compile time (docs/performance.md): the helpers used once are inlined by numba
# (inline="always": no compiled function of their own), and nothing copies arrays with
# ``a[:] = b`` (that compiles numba's shape-error message, seconds).
START, RESUME, ADVANCE = 0, 1, 2  # what step() and step_arm() are asked to do


@njit(**WITHOUT_WRAPPERS)
def _request(S, s):
    """Set up stage s of the current step: z_req, q_req and the request time."""
    h = S.clock[H]
    n_terms = 6 if s == 6 else s  # stage 6 is the new state (weights B)
    n = S.z0.shape[0]
    for i in range(n):
        S.z_req[i] = S.z0[i]
    for k in range(n_terms):
        a = h * (B[k] if s == 6 else A[s, k])
        if a != 0.0:
            for i in range(n):
                S.z_req[i] += a * S.K[k, i]
    chart_point(S.q, S.z_req[: S.nv], S.layout, S.q_req)
    S.clock[T_REQ] = S.clock[T] + C[s] * h
    S.counters[STAGE] = s


@njit(**ENTRY, inline="always")
def _request_first_stage(S):
    """Stage 0 at the step's start (the interval's first point, or after FSAL is unusable)."""
    for i in range(S.z0.shape[0]):
        S.z_req[i] = S.z0[i]
    for i in range(S.q.shape[0]):
        S.q_req[i] = S.q[i]
    S.clock[T_REQ] = S.clock[T]
    S.counters[STAGE] = 0


@njit(**ENTRY, inline="always")
def _write_samples(S, t_new):
    """Dense output at every output time up to t_new, from the step just accepted."""
    t, h, nv = S.clock[T], S.clock[H], S.nv
    n = S.z0.shape[0]
    while S.counters[NEXT_SAMPLE] < S.t_eval.shape[0] and S.t_eval[S.counters[NEXT_SAMPLE]] <= t_new:
        row = S.counters[NEXT_SAMPLE]
        theta = (S.t_eval[row] - t) / h
        for i in range(n):
            S.z_dense[i] = S.z0[i]
        for k in range(7):
            b = P[k, 0] * theta + P[k, 1] * theta**2 + P[k, 2] * theta**3 + P[k, 3] * theta**4
            for i in range(n):
                S.z_dense[i] += h * b * S.K[k, i]
        chart_point(S.q, S.z_dense[:nv], S.layout, S.out_q[row])
        for i in range(n - nv):
            S.out_y[row, i] = S.z_dense[nv + i]
        S.counters[NEXT_SAMPLE] += 1


@njit(**ENTRY, inline="always")
def _error_norm(S):
    """RMS of the weighted local error estimate h * E.K relative to 1 + |z| (Hairer's norm)."""
    total = 0.0
    for i in range(S.z0.shape[0]):
        e = 0.0
        for k in range(7):
            e += E[k] * S.K[k, i]
        a, b = abs(S.z0[i]), abs(S.z_req[i])
        e *= S.clock[H] * S.w_err[i] / (1.0 + (a if a > b else b))
        total += e * e
    return math.sqrt(total)


@njit(**WITHOUT_WRAPPERS)
def start(S):
    """Write the output rows at the start time, then request the first stage."""
    t0 = S.cuts[0]
    nv, n = S.nv, S.z0.shape[0]
    while S.counters[NEXT_SAMPLE] < S.t_eval.shape[0] and S.t_eval[S.counters[NEXT_SAMPLE]] <= t0:
        row = S.counters[NEXT_SAMPLE]
        for i in range(S.q.shape[0]):
            S.out_q[row, i] = S.q[i]
        for i in range(n - nv):
            S.out_y[row, i] = S.z0[nv + i]
        S.counters[NEXT_SAMPLE] += 1
    S.clock[T] = t0
    S.clock[SEG_END] = t0
    S.counters[SEGMENT] = -1
    return resume(S)


@njit(**WITHOUT_WRAPPERS)
def resume(S):
    """Begin the next step: move to the next interval if this one is done, size the step, request."""
    t = S.clock[T]
    if t >= S.clock[SEG_END]:
        S.counters[SEGMENT] += 1
        seg = S.counters[SEGMENT]
        if seg >= S.cuts.shape[0] - 1:
            return DONE
        S.clock[SEG_END] = S.cuts[seg + 1]
        S.clock[SEG_MID] = 0.5 * (S.cuts[seg] + S.cuts[seg + 1])
        S.counters[REJECTED_LAST] = 0
        _request_first_stage(S)
        return NEED
    # equal steps to the end of the interval, none longer than the proposal
    remaining = S.clock[SEG_END] - t
    n_left = math.ceil(remaining / S.clock[PROPOSAL] - 1e-9)
    n_left = 1 if n_left < 1 else n_left
    h = remaining / n_left
    S.clock[H] = h
    S.counters[LAST_STEP] = n_left == 1
    if h < 1e-12 * (1.0 if abs(t) < 1.0 else abs(t)):
        return UNDERFLOW
    _request(S, np.int64(1))  # not a literal 1: numba would compile _request again for Literal[int](1)
    return NEED


@njit(**WITHOUT_WRAPPERS)
def advance(S):
    """Take the derivative in (v_in, ydot_in) at the requested stage and go on to the next request."""
    nv, s = S.nv, S.counters[STAGE]
    n = S.z0.shape[0]
    S.counters[EVALUATIONS] += 1
    chart_rate(S.z_req[:nv], S.v_in, S.layout, S.K[s, :nv])
    for i in range(n - nv):
        S.K[s, nv + i] = S.ydot_in[i]
    if s == 0:
        return resume(S)
    if s < 6:
        _request(S, s + 1)
        return NEED
    h = S.clock[H]
    err = _error_norm(S)
    if not math.isfinite(err):
        err = 1e10  # a stage blew up: retry with a smaller step
    if err > 1.0:
        S.counters[N_REJECTED] += 1
        S.counters[REJECTED_LAST] = 1
        shrink = SAFETY * err**-0.2
        S.clock[PROPOSAL] = h * (shrink if shrink > MIN_FACTOR else MIN_FACTOR)
        return resume(S)
    t_new = S.clock[SEG_END] if S.counters[LAST_STEP] else S.clock[T] + h
    _write_samples(S, t_new)
    S.counters[N_ACCEPTED] += 1
    factor = MAX_FACTOR
    if err != 0.0 and SAFETY * err**-0.2 < MAX_FACTOR:
        factor = SAFETY * err**-0.2
    if S.counters[REJECTED_LAST] and factor > 1.0:
        factor = 1.0
    S.counters[REJECTED_LAST] = 0
    S.clock[PROPOSAL] = h * factor
    # the new state, and first-same-as-last: in the new chart (delta = 0, Jr = I) the
    # last stage's raw derivative is the new first stage
    S.clock[T] = t_new
    for i in range(S.q.shape[0]):
        S.q[i] = S.q_req[i]
    for i in range(n):
        S.z0[i] = 0.0 if i < nv else S.z_req[i]
        S.K[0, i] = S.v_in[i] if i < nv else S.K[6, i]
    return ACCEPTED


@njit(**ENTRY)
def step(S, action):
    """Driver's entry for a Python right-hand side: ``action`` START, RESUME or ADVANCE.

    Returns NEED (evaluate at the request, then ADVANCE), ACCEPTED (check, then RESUME),
    DONE or UNDERFLOW.
    """
    if action == ADVANCE:
        return advance(S)
    if action == RESUME:
        return resume(S)
    return start(S)


# ---------------------------------------------------------------------- the arm's fast path
@njit(**ENTRY, inline="always")
def _arm_forces(S, kernel):
    """Everything of the requested derivative but ABA, by the compiled arm kernel.

    Fills ydot_in from nv on, v_in (the velocity in the stage state), and the kernel's
    ``out_tau`` and ``out_g`` for the driver's ``pin.aba``.
    """
    y = S.z_req[S.nv :]
    kernels.arm_forces(S.clock[T_REQ], S.clock[SEG_MID], S.q_req, y, S.ydot_in, kernel)
    for i in range(S.nv):
        S.v_in[i] = y[i]


@njit(**ENTRY)
def step_arm(S, kernel, acceleration, action):
    """Driver's entry on the arm's fast path: START, RESUME, or ADVANCE with the accelerations [rad/s^2] from ABA.

    Goes on past accepted steps that pass the state check and complete no sample, and
    evaluates the kernel at every request. Returns NEED (call ABA, then ADVANCE),
    SAMPLES (a step completed output samples: RESUME), ACCEPTED only for a state that
    breaks a limit (the driver's check names it), DONE or UNDERFLOW.
    """
    nv = S.nv
    if action == ADVANCE:
        for i in range(nv):
            S.ydot_in[i] = acceleration[i]
        status = advance(S)
    elif action == RESUME:
        status = resume(S)
    else:
        S.counters[REPORTED] = S.counters[NEXT_SAMPLE]
        status = start(S)
    while status == ACCEPTED:
        y = S.z0[nv:]
        if kernels.state_check(S.q, y, nv, kernel.out_muscle[2], kernel.inv_tubing, kernel.limits) != kernels.STATE_OK:
            S.counters[REPORTED] = S.counters[NEXT_SAMPLE]  # the driver hands on what passes its check
            return ACCEPTED
        if S.counters[NEXT_SAMPLE] > S.counters[REPORTED]:
            S.counters[REPORTED] = S.counters[NEXT_SAMPLE]
            return SAMPLES
        status = resume(S)
    if status == NEED:
        _arm_forces(S, kernel)
    return status
