"""Embedded Runge-Kutta pairs (Dormand-Prince 5(4), Bogacki-Shampine 3(2)), compiled, as a state machine.

Why a state machine: a right-hand side may be Python (the reference physics, the Appendix A
equations), so :func:`advance` runs the method until it needs the derivative at a new stage
point, and returns. The driver (:func:`pantomime.numerics.integrator.integrate`) evaluates
the derivative there and calls :func:`advance` again. One compiled call per evaluation
replaces the dozen Python operations of a step written in Python (the stage sums, the
chart, the error norm, the dense output). Every right-hand side needs this: the arm's ends in
``pin.aba``, a Python call; the arm's fast path (:func:`step_arm`) computes the rest of the
derivative compiled and returns to the driver for ``pin.aba`` alone.

The method (all times [s]):

- the state is ``z = (delta, y)``: chart coordinates delta (size nv) around the step's
  starting configuration q (see :mod:`pantomime.numerics.manifold_chart`) and the extra state y;
- Dormand & Prince's 5(4) pair with SciPy's ``RK45`` tableau and Shampine's dense output
  at the output times (``dopri5``: 6 new evaluations per step); or Bogacki & Shampine's
  3(2) pair, SciPy's ``RK23``, with its cubic Hermite dense output (``bs3``: 3 new
  evaluations per step, cheaper where the tolerance is loose). Both are first-same-as-last;
  the tableau is part of the state (:func:`tableau`), so one compiled method runs either;
- error norm: RMS of ``w_err * e / (1 + |z|)`` (Hairer's), accepted when <= 1;
- step control: ``h_new = h * 0.9 * err^(-1/(q+1))`` (q the error estimate's order: 4 or
  2), or the PI control (the driver's choice: ``clock[BETA]`` > 0), ``h * 0.9 * err^-(a) *
  err_old^b`` with ``b = 0.3 / (q + 1)``, ``a = 1 / (q + 1) - 0.75 b`` (err_old the previous
  accepted step's); within [0.2, 5] times h, not growing right after a rejection; a
  rejected step shrinks by ``0.9 * err^(-1/(q+1))``; inside each interval
  between breakpoints the steps are then made equal (``ceil(remaining / proposal)`` of
  them), so no interval ends with a sliver of a step and the proposal survives the
  restart at the next breakpoint;
- the integration restarts at every breakpoint, where the slope may jump: the first
  stage there is evaluated afresh, with that interval's ``segment time`` (or NaN, when the
  driver says the right-hand side finds its own interval by the time: steps then cross
  kinks that are not breakpoints, and the error control alone answers for them).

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
# Bogacki & Shampine's 3(2) pair (FSAL: 3 new evaluations per step) and its cubic Hermite
# dense output, as SciPy's RK23 writes them (tests/test_integrator_pairs.py checks they are equal)
BS_A = np.array([[0, 0, 0], [1 / 2, 0, 0], [0, 3 / 4, 0]])  # (3, 3) stage weights
BS_B = np.array([2 / 9, 1 / 3, 4 / 9])  # (3,) third-order weights
BS_C = np.array([0, 1 / 2, 3 / 4, 1.0])  # (4,) stage times in units of h
BS_E = np.array([5 / 72, -1 / 12, -1 / 9, 1 / 8])  # (4,) error weights
BS_P = np.array([[1, -4 / 3, 5 / 9], [0, 1, -2 / 3], [0, 4 / 3, -8 / 9], [0, -1, 1]])  # (4, 3) dense output
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 5.0
#: PI step control: beta = PI_BETA * exponent, between Hairer's DOPRI5 (0.2) and Gustafsson's 0.4 (Hairer & Wanner,
#: Solving ODEs II, IV.2): on benchmarks/sets/smooth20_linear_k.csv 0.3 and 0.4 cut the rejections alike (56 of 283
#: steps to 16-20 and 4-5 at 0.1 mm), 0.3 reaches 0.01 mm on the kinked linear reading in fewer evaluations (3811
#: against 5137), 0.5 and up stall the step's growth; the errors it remembers are at least ERR_FLOOR (Hairer's DOPRI5)
PI_BETA, ERR_FLOOR = 0.3, 1e-4
#: the embedded pairs by name (:func:`tableau`)
METHODS = {"dopri5": "Dormand-Prince 5(4)", "bs3": "Bogacki-Shampine 3(2)"}
MAX_STAGES = 7  # rows of the stage arrays: Dormand-Prince's 6 stages and the new state's


def tableau(method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The pair's arrays in the state's common shape, its last stage's index and its step-control exponent.

    (rk_a (7, 6): row s the weights of stage s, the last row used being the solution's; rk_c (7,)
    stage times [h]; rk_e (7,) error weights; rk_p (7, 4) dense-output polynomial, powers 1-4 of
    theta; last: index of the stage at the new state (first-same-as-last); exponent 1 / (q + 1)
    for the error estimate's order q.) Unused rows and columns are zero.

    Raises:
        ValueError: an unknown method.
    """
    rk_a, rk_c, rk_e, rk_p = np.zeros((MAX_STAGES, 6)), np.zeros(MAX_STAGES), np.zeros(MAX_STAGES), np.zeros((7, 4))
    if method == "dopri5":
        rk_a[:6, :5], rk_a[6] = A, B
        rk_c[:], rk_e[:], rk_p[:] = C, E, P
        return rk_a, rk_c, rk_e, rk_p, 6, 1.0 / 5.0
    if method == "bs3":
        rk_a[:3, :3], rk_a[3, :3] = BS_A, BS_B
        rk_c[:4], rk_e[:4], rk_p[:4, :3] = BS_C, BS_E, BS_P
        return rk_a, rk_c, rk_e, rk_p, 3, 1.0 / 3.0
    raise ValueError(f"integration method {method!r} unknown; choose from {tuple(METHODS)}")


# what advance() returns to the driver
NEED = 0  # evaluate the derivative at the requested point, then call advance()
ACCEPTED = 1  # a step was accepted (samples may have been written); check it, then call resume()
DONE = 2  # the last output time is reached
UNDERFLOW = 3  # the step size fell below rounding (clock[H] holds it)
SAMPLES = 4  # (arm's fast path) a step passed the state check and completed samples; call resume()

# slots of ``clock`` (float64)
T, H, PROPOSAL, SEG_END, T_REQ, SEG_MID, EXPONENT, BETA, ERR_OLD = range(9)
CLOCK_SLOTS = 9
# slots of ``counters`` (int64)
STAGE, SEGMENT, NEXT_SAMPLE, EVALUATIONS, N_ACCEPTED, N_REJECTED, REJECTED_LAST, LAST_STEP, REPORTED, LAST = range(10)
SEGMENT_TIMES = 10  # 1: tell the right-hand side its interval's midpoint; 0: NaN (it finds its interval by the time)
REPORT_EVERY = 11  # step_arm returns SAMPLES once this many rows are final since the last return (or all are)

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
    "rk_a",
    "rk_c",
    "rk_e",
    "rk_p",
)


@structref.register
class StepperStateType(types.StructRef):
    """Numba type of :class:`StepperState`."""

    def preprocess_fields(self, fields):
        """Plain (non-literal) field types, so every model shares one compiled type."""
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class StepperState(structref.StructRefProxy):
    """Everything the compiled method keeps between calls (fields: :data:`FIELDS`).

    ``K`` (7, n) stage derivatives of z; ``rk_a``, ``rk_c``, ``rk_e``, ``rk_p`` the pair's
    tableau (:func:`tableau`: its last stage's index is ``counters[LAST]``, its step-control
    exponent ``clock[EXPONENT]``); ``z0`` the step's start (delta = 0, y); ``z_req``
    and ``q_req`` the requested stage point; ``v_in`` (nv) and ``ydot_in`` (n - nv) the
    derivative the driver puts there; ``out_q``, ``out_y`` one row per output time.
    """


structref.define_proxy(StepperState, StepperStateType, list(FIELDS))


@njit(**ENTRY)
def new_state(
    layout, nv, cuts, t_eval, w_err, K, z0, z_req, z_dense, q, q_req, v_in, ydot_in, out_q, out_y, clock, counters,
    rk_a, rk_c, rk_e, rk_p,
):  # fmt: skip
    """A :class:`StepperState` (fields :data:`FIELDS`), built by a cached compiled function.

    Why: ``StepperState(...)`` compiles its constructor in every process (~0.6 s; numba
    does not cache it); this one is compiled once and loaded from numba's cache.
    """
    return StepperState(
        layout, nv, cuts, t_eval, w_err, K, z0, z_req, z_dense, q, q_req, v_in, ydot_in, out_q, out_y, clock, counters,
        rk_a, rk_c, rk_e, rk_p,
    )  # fmt: skip


# ---------------------------------------------------------------------- the method
# Compile time (docs/performance.md): the helpers used once are inlined by numba
# (inline="always": no compiled function of their own), and nothing copies arrays with
# ``a[:] = b`` (that compiles numba's shape-error message, seconds).
START, RESUME, ADVANCE = 0, 1, 2  # what step() and step_arm() are asked to do
REFRESH = 3  # step() only: the accepted state was changed (a jump): evaluate its derivative again


@njit(**WITHOUT_WRAPPERS)
def _request(S, s):
    """Set up stage s of the current step: z_req, q_req and the request time."""
    h = S.clock[H]
    n = S.z0.shape[0]
    for i in range(n):
        S.z_req[i] = S.z0[i]
    for k in range(s):  # the last stage is the new state (the solution's weights)
        a = h * S.rk_a[s, k]
        if a != 0.0:
            for i in range(n):
                S.z_req[i] += a * S.K[k, i]
    chart_point(S.q, S.z_req[: S.nv], S.layout, S.q_req)
    S.clock[T_REQ] = S.clock[T] + S.rk_c[s] * h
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
        for k in range(S.counters[LAST] + 1):
            P_k = S.rk_p[k]
            b = P_k[0] * theta + P_k[1] * theta**2 + P_k[2] * theta**3 + P_k[3] * theta**4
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
    n_stages = S.counters[LAST] + 1
    for i in range(S.z0.shape[0]):
        e = 0.0
        for k in range(n_stages):
            e += S.rk_e[k] * S.K[k, i]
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
        S.clock[SEG_MID] = 0.5 * (S.cuts[seg] + S.cuts[seg + 1]) if S.counters[SEGMENT_TIMES] else np.nan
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


@njit(**ENTRY, inline="always")
def _next_proposal(clock, counters, h, err, exponent):
    """The proposal [s] after a step of h [s] accepted with error ``err`` (<= 1); remembers err.

    ``h * SAFETY * err^-(exponent - 0.75 beta) * err_old^beta``, err_old the last accepted
    step's error, beta = ``clock[BETA]``: 0 is the plain (I) control ``h * SAFETY *
    err^-exponent``, bit for bit; beta > 0 the PI control (Gustafsson's, as in Hairer's
    DOPRI5), which damps the step-size oscillation where stability, not accuracy, bounds
    the step (on the arm a rejected step every fourth or fifth under I control). A step a
    breakpoint cut short of the proposal keeps the I control: its error does not measure
    the proposal. No growth right after a rejection.
    """
    err = err if err > ERR_FLOOR else ERR_FLOOR
    beta = 0.0 if counters[LAST_STEP] and h < clock[PROPOSAL] else clock[BETA]
    factor = SAFETY * err ** (-exponent + 0.75 * beta) * clock[ERR_OLD] ** beta
    factor = MAX_FACTOR if factor > MAX_FACTOR else (MIN_FACTOR if factor < MIN_FACTOR else factor)
    clock[ERR_OLD] = err
    if counters[REJECTED_LAST] and factor > 1.0:
        factor = 1.0
    counters[REJECTED_LAST] = 0
    return h * factor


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
    last = S.counters[LAST]
    if s < last:
        _request(S, s + 1)
        return NEED
    h, exponent = S.clock[H], S.clock[EXPONENT]
    err = _error_norm(S)
    if not math.isfinite(err):
        err = 1e10  # a stage blew up: retry with a smaller step
    if err > 1.0:
        S.counters[N_REJECTED] += 1
        S.counters[REJECTED_LAST] = 1
        shrink = SAFETY * err**-exponent
        S.clock[PROPOSAL] = h * (shrink if shrink > MIN_FACTOR else MIN_FACTOR)
        return resume(S)
    t_new = S.clock[SEG_END] if S.counters[LAST_STEP] else S.clock[T] + h
    _write_samples(S, t_new)
    S.counters[N_ACCEPTED] += 1
    S.clock[PROPOSAL] = _next_proposal(S.clock, S.counters, h, err, exponent)
    # the new state, and first-same-as-last: in the new chart (delta = 0, Jr = I) the
    # last stage's raw derivative is the new first stage
    S.clock[T] = t_new
    for i in range(S.q.shape[0]):
        S.q[i] = S.q_req[i]
    for i in range(n):
        S.z0[i] = 0.0 if i < nv else S.z_req[i]
        S.K[0, i] = S.v_in[i] if i < nv else S.K[last, i]
    return ACCEPTED


@njit(**ENTRY)
def step(S, action):
    """Driver's entry for a Python right-hand side: ``action`` START, RESUME or ADVANCE.

    Returns NEED (evaluate at the request, then ADVANCE), ACCEPTED (check, then RESUME,
    or REFRESH after changing the accepted state: its first-same-as-last derivative is
    stale, and NEED asks for it), DONE or UNDERFLOW.
    """
    if action == ADVANCE:
        return advance(S)
    if action == RESUME:
        return resume(S)
    if action == REFRESH:
        _request_first_stage(S)
        return NEED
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

    Goes on past accepted steps that pass the state check until ``counters[REPORT_EVERY]``
    more output samples are final (each return to Python costs about a microsecond), and
    evaluates the kernel at every request. Returns NEED (call ABA, then ADVANCE),
    SAMPLES (that many samples final: RESUME), ACCEPTED only for a state that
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
        done = S.counters[NEXT_SAMPLE]
        if done >= S.counters[REPORTED] + S.counters[REPORT_EVERY] or (
            done == S.t_eval.shape[0] and done > S.counters[REPORTED]
        ):
            S.counters[REPORTED] = done
            return SAMPLES
        status = resume(S)
    if status == NEED:
        _arm_forces(S, kernel)
    return status
