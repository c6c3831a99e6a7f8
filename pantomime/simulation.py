"""Forward prediction: integrate the arm's equations of motion for an instruction set."""

from __future__ import annotations

import logging
import time as wallclock
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import InstructionSetError, OptionError, SimulationError, StepFailure
from .instructions import InstructionSet
from .numerics.compiled_cache import compile_seconds
from .numerics.dopri5 import METHODS
from .numerics.integrator import integrate
from .physics.dynamics import ArmDynamics
from .trajectory import Trajectory
from .warmup import Warmup

if TYPE_CHECKING:
    from .physics.arm import Arm

DEFAULT_TOLERANCE = 1e-7  # relative local error per step; see docs/prediction.md
#: method "auto" uses Bogacki-Shampine 3(2) on a set restarting at every sample from this tolerance up (cheaper per
#: hand error there: one step per 10 ms interval either way, 4 evaluations instead of 7), Dormand-Prince below
BS3_FROM_TOLERANCE = 1e-5
KINKS = ("restart", "step-over")  # what a prediction does at a linear set's samples
STEP_CONTROLS = ("i", "pi")  # the step-size controllers (numerics.dopri5)
#: tolerances accepted: below 1e-12 the steps shrink to rounding error, above 1e-2 the motion is not worth plotting
TOLERANCE_RANGE = (1e-12, 1e-2)
DEFAULT_SAMPLE_RATE = 100.0  # [Hz] output samples (a 100 fps camera)
#: [m/s^2] a set starting at rest whose first commands accelerate the hand more than this is
#: not at equilibrium on the arm: from rest the hand would drift 1 mm in the first second
START_ACCELERATION_LIMIT = 2e-3

log = logging.getLogger(__name__)


def start_acceleration(arm: Arm, dynamics: ArmDynamics, t0: float, q: np.ndarray, y0: np.ndarray) -> float:
    """Hand acceleration [m/s^2] at the start, the set's first commands held: 0 at an equilibrium."""
    import pinocchio as pin

    _, ydot = dynamics.derivative(t0, q, y0)
    data = arm.model.createData()
    J = pin.computeFrameJacobian(arm.model, data, q, arm.hand_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    return float(np.linalg.norm(J @ ydot[: arm.nv]))


def warn_if_not_at_equilibrium(arm: Arm, dynamics: ArmDynamics, t0: float, q: np.ndarray, y0: np.ndarray) -> None:
    """Log a warning when a set that starts at rest does not hold its start pose on this arm."""
    accel = start_acceleration(arm, dynamics, t0, q, y0)
    if accel > START_ACCELERATION_LIMIT:
        log.warning(
            "%s does not start at equilibrium on this arm (%s) under gravity %s: with the servos at its first "
            "angles the hand accelerates at %.3g m/s^2 from rest (%.0f mm in the first 0.1 s); design a set for "
            "this arm and gravity: pantomime design ... --gravity ... --urdf %s --muscles %s",
            dynamics.instructions.source or "the instruction set", arm.muscles_path, dynamics.gravity.label,
            accel, 1e3 * 0.5 * accel * 0.1**2, arm.urdf_path, arm.muscles_path,
        )  # fmt: skip


def integration_method(tol: float, method: str = "auto", restart_bound: bool = False) -> str:
    """The Runge-Kutta pair a prediction at tolerance ``tol`` uses: ``method`` itself, or by the rule for ``auto``.

    ``auto``: Bogacki-Shampine 3(2) (4 evaluations per interval between restarts, 3 per
    further step) where the restarts, not the tolerance, bound the steps: a set that
    restarts at every sample (``restart_bound``: linear or previous, its kinks not stepped
    over) at tolerances of at least :data:`BS3_FROM_TOLERANCE`. Dormand-Prince 5(4) (7 and
    6) everywhere else: on smooth sets its higher order takes steps long enough to win at
    every tolerance measured (docs/prediction.md, "Integration method";
    ``benchmarks/bench_mujoco_cost.py``).

    Raises:
        OptionError: an unknown method.
    """
    if method == "auto":
        return "bs3" if restart_bound and tol >= BS3_FROM_TOLERANCE else "dopri5"
    if method not in METHODS:
        raise OptionError(f"integration method {method!r} unknown; choose from {('auto', *METHODS)}")
    return method


def _check_settings(instructions: InstructionSet, duration: float | None, tol: float, sample_rate: float) -> None:
    """Refuse settings that cannot give a prediction (each would divide by zero, hang or say nothing).

    Raises:
        InstructionSetError: a set that spans no time (one row) and no ``duration``.
        OptionError: a duration, tolerance or sample rate out of range.
    """
    if duration is None and not instructions.duration > instructions.t[0]:
        raise InstructionSetError(
            f"the set spans {instructions.duration - instructions.t[0]:g} s ({len(instructions.t)} row(s)): "
            "nothing to predict",
            instructions.source,
            fix="add a row at the time the motion should end (e.g. the same angles 1 s later)",
        )
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise OptionError(f"duration {duration} s must be a finite number > 0")
    low, high = TOLERANCE_RANGE
    if not low <= tol <= high:
        raise OptionError(f"tolerance {tol:g} must be in [{low:g}, {high:g}] (relative local error per step)")
    if not (np.isfinite(sample_rate) and sample_rate > 0):
        raise OptionError(f"sample rate {sample_rate} Hz must be a finite number > 0")


def _check_choices(kinks: str, step_control: str) -> None:
    """Refuse an unknown kink rule or step control (OptionError naming the choices)."""
    if kinks not in KINKS:
        raise OptionError(f"kinks {kinks!r} unknown; choose from {KINKS}")
    if step_control not in STEP_CONTROLS:
        raise OptionError(f"step control {step_control!r} unknown; choose from {STEP_CONTROLS}")


def simulate(
    arm: Arm,
    instructions: InstructionSet,
    gravity=9.81,
    *,
    duration: float | None = None,
    tol: float = DEFAULT_TOLERANCE,
    servo: str = "ideal",
    sample_rate: float = DEFAULT_SAMPLE_RATE,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    progress: Callable[[float, float], None] | None = None,
    partial_csv: str | Path | None = None,
    partial_interval: float = 2.0,
    check_start: bool = True,
    method: str = "auto",
    kinks: str = "restart",
    step_control: str = "i",
) -> Trajectory:
    """Predict the arm's motion under ``instructions``.

    Args:
        arm: a loaded :class:`~pantomime.physics.arm.Arm` (either shoulder form).
        instructions: servo commands; columns matched to the arm's muscles by name.
        gravity: any gravity setting (9.81, 0, a 3-vector, 'parabola', a CSV path).
        duration: simulated time [s] from the first command sample; default the set's span.
        tol: integrator tolerance (relative local error per step).
        servo: 'ideal' (lambda = command) or 'servo' (speed- and torque-limited).
        sample_rate: output samples per second [Hz].
        q0, v0: initial state; default the rest pose, at rest.
        progress: ``progress(simulated, total)`` [s] called as the integration advances, both
            counted from the first sample (a flight set starting at -24 s: 0 to 70 s).
        partial_csv: if given, the trajectory so far is written there every
            ``partial_interval`` seconds of wall time (a long run keeps what it has).
        check_start: warn (``logging``) when a set that starts at rest does not hold the
            start pose on this arm under this gravity (:func:`warn_if_not_at_equilibrium`).
        method: the Runge-Kutta pair: ``dopri5``, ``bs3``, or ``auto``
            (:func:`integration_method`: by the tolerance and the set's kind).
        kinks: at the samples of a ``linear`` set, where the command's slope jumps:
            ``restart`` the integration there (exact: the default), or ``step-over`` them and
            let the error control answer for them (many fewer evaluations on a densely sampled
            smooth motion; its hand error stops falling near 1e-5 m on the benchmark's set:
            for loose tolerances; docs/prediction.md).
        step_control: ``i`` (the default) or ``pi``, the PI controller: fewer rejected steps
            where stability bounds them; for a given hand error cheaper on some sets, dearer
            on others (docs/performance.md, "The integrator").

    Returns:
        The trajectory. Raises :class:`~pantomime.errors.SimulationError` (with
        ``.trajectory`` holding the motion up to the failure) on a non-physical state.
    """
    _check_settings(instructions, duration, tol, sample_rate)
    _check_choices(kinks, step_control)
    step_over = kinks == "step-over" and instructions.interpolation == "linear"
    method = integration_method(tol, method, restart_bound=not step_over and instructions.breakpoints.size > 2)
    compiled_before = compile_seconds()  # the first prediction after install compiles (reported apart)
    with Warmup() as warmup:
        warmup.start()  # only on a first run after install: a second process compiles part of the hot path
        dynamics = ArmDynamics(arm, instructions, gravity, servo)
        t0 = float(dynamics.instructions.t[0])
        t1 = t0 + (dynamics.instructions.duration - t0 if duration is None else float(duration))
        q = arm.rest_q() if q0 is None else np.asarray(q0, dtype=float)
        v = np.zeros(arm.nv) if v0 is None else np.asarray(v0, dtype=float)
        y0 = dynamics.initial_y(v, dynamics.instructions(t0))
        if check_start and not np.any(v):
            warn_if_not_at_equilibrium(arm, dynamics, t0, q, y0)
        metadata = _metadata(arm, instructions, dynamics, servo, tol)
        metadata["method"] = method
        metadata["kinks"] = "step-over" if step_over else "restart"
        metadata["step_control"] = step_control
        t_eval = sample_times(t0, t1, sample_rate)
        recorder = _Recorder(dynamics, metadata, t_eval, progress, partial_csv, partial_interval, warmup)
        warmup.kernel_compiled()  # the helper may compile the observation pass while this process compiles on
        warmup.wait("stepper")
        metadata.update(_integrate(arm, dynamics, q, y0, recorder, tol, partial_csv, (method, step_over, step_control)))
        recorder.done = recorder.t_eval.size
        trajectory = recorder.so_far(metadata)
    if compile_seconds() > compiled_before:
        trajectory.metadata["compile_time_s"] = f"{compile_seconds() - compiled_before:.3f}"
    return trajectory


def _integrate(
    arm: Arm, dynamics: ArmDynamics, q, y0, recorder: _Recorder, tol: float, partial_csv, how: tuple[str, bool, str]
) -> dict[str, str]:
    """Run the integrator into ``recorder``; the header fields it measured.

    ``how``: (method, whether the kinks are stepped over, step control), as :func:`simulate` resolved them.

    Raises:
        SimulationError: a step failed; its ``.trajectory`` is the motion so far (also
            written to ``partial_csv`` when given).
    """
    method, step_over, step_control = how
    commands = dynamics.instructions.breakpoints
    commands = commands[[0, -1]] if step_over else commands  # the command's kinks: restarts, or stepped over
    breakpoints = np.concatenate([commands, dynamics.gravity.breakpoints])
    started, cpu_started, compiled_started = wallclock.perf_counter(), wallclock.process_time(), compile_seconds()
    try:
        stats = integrate(
            dynamics.model,  # its own copy: the gravity of each moment is set on it
            dynamics.compiled_forces() or dynamics.derivative,
            q,
            y0,
            recorder.t_eval,
            tol=tol,
            breakpoints=breakpoints,
            weights=dynamics.error_weights(),
            check=dynamics.check,
            samples=(recorder.q, recorder.y),
            on_samples=recorder,
            method=method,
            segment_times=not step_over,
            step_control=step_control,
        )
    except StepFailure as failure:
        recorder.metadata["status"] = f"failed: {failure}"
        trajectory = recorder.so_far(recorder.metadata)
        if partial_csv is not None:
            trajectory.to_csv(partial_csv)
        raise SimulationError(f"prediction stopped: {failure}", trajectory, failure.time) from None
    # the prediction's own time: numba compiling the hot path (once per installation) is not part of it
    wall = wallclock.perf_counter() - started - (compile_seconds() - compiled_started)
    # the process's CPU time: what the integration cost, whatever else runs on a shared machine
    cpu = wallclock.process_time() - cpu_started - (compile_seconds() - compiled_started)
    return {
        "status": "completed",
        "evaluations": str(stats.evaluations),
        "steps": f"{stats.accepted} accepted, {stats.rejected} rejected",
        "wall_time_s": f"{wall:.6f}",
        "cpu_time_s": f"{cpu:.6f}",
    }


def _metadata(arm: Arm, instructions: InstructionSet, dynamics: ArmDynamics, servo: str, tol: float) -> dict[str, str]:
    """The trajectory file's header fields known before the integration starts."""
    return {
        "urdf": str(arm.urdf_path),
        "muscles": str(arm.muscles_path),
        "shoulder": arm.shoulder,
        "instructions": str(instructions.source or "<python>"),
        "gravity": dynamics.gravity.label,
        "servo_model": servo,
        "tolerance": f"{tol:g}",
    }


def sample_times(t0: float, t1: float, sample_rate: float) -> np.ndarray:
    """Output times [s]: every 1 / ``sample_rate`` from ``t0``, and ``t1`` itself."""
    n = int(np.floor((t1 - t0) * sample_rate + 1e-9)) + 1
    t_eval = t0 + np.arange(n) / sample_rate
    return np.append(t_eval, t1) if t_eval[-1] < t1 - 1e-12 else t_eval


class _Recorder:
    """The output arrays the method writes row by row; reports progress and writes the partial CSV.

    ``on_samples(n)`` of :func:`~pantomime.numerics.integrator.integrate`: rows up to n are
    final. No call per sample (a Python call and two copies per sample cost ~3 ms per 1000).
    """

    def __init__(self, dynamics, metadata, t_eval, progress, partial_csv, interval, warmup: Warmup):
        self.dynamics, self.metadata, self.t_eval, self.warmup = dynamics, metadata, t_eval, warmup
        self.progress, self.partial_csv, self.interval = progress, partial_csv, interval
        self.q = np.zeros((t_eval.size, dynamics.arm.nq))
        self.y = np.zeros((t_eval.size, dynamics.y_size))
        self.done = 0  # rows final so far
        self.last_write = wallclock.monotonic()

    def so_far(self, metadata) -> Trajectory:
        """The trajectory of the rows final so far."""
        n = self.done
        self.warmup.wait("observe")  # on a first run, the observation pass compiles in the helper
        return _trajectory_from_arrays(self.dynamics, self.t_eval[:n], self.q[:n], self.y[:n], metadata)

    def __call__(self, n: int) -> None:
        self.done = n
        if n == 0:
            return
        t = float(self.t_eval[n - 1])
        if self.progress is not None:  # the seconds simulated, as the summary counts them (from the first sample)
            start = float(self.t_eval[0])
            self.progress(t - start, float(self.t_eval[-1]) - start)
        if self.partial_csv is not None and wallclock.monotonic() - self.last_write > self.interval:
            self.so_far({**self.metadata, "status": f"running, reached {t:.3f} s"}).to_csv(self.partial_csv)
            self.last_write = wallclock.monotonic()


def build_trajectory(dynamics: ArmDynamics, samples, metadata) -> Trajectory:
    """Evaluate the observables at every sample (one vectorised pass) and assemble a :class:`Trajectory`."""
    n = len(samples)
    t = np.array([s[0] for s in samples], dtype=float)
    q = np.array([s[1] for s in samples], dtype=float).reshape(n, dynamics.arm.nq)
    y = np.array([s[2] for s in samples], dtype=float).reshape(n, dynamics.y_size)
    return _trajectory_from_arrays(dynamics, t, q, y, metadata)


def _trajectory_from_arrays(dynamics: ArmDynamics, t: np.ndarray, q: np.ndarray, y: np.ndarray, metadata) -> Trajectory:
    """:func:`build_trajectory` from the sample arrays t (N,) [s], q (N, nq), y (N, y size)."""
    arm = dynamics.arm
    m, nv = dynamics.m, dynamics.nv
    n = t.shape[0]
    obs = dynamics.observe_many(t, q, y)
    euler = _euler_many(arm, q)
    if n:
        euler = np.unwrap(euler, axis=0)
    energy = {
        "kinetic": np.asarray(obs.kinetic, dtype=float).reshape(n),
        "gravitational": np.asarray(obs.gravitational, dtype=float).reshape(n),
        "elastic": np.asarray(obs.elastic, dtype=float).reshape(n),
        "stops": np.asarray(obs.stop_energy, dtype=float).reshape(n),
        "servo_work": y[:, -2].copy(),
        "dissipated": y[:, -1].copy(),
    }
    tension = obs.tension.reshape(n, m)
    return Trajectory(
        t=t,
        q=q,
        v=y[:, :nv].copy(),
        euler=euler,
        hand=obs.hand.reshape(n, 3),
        muscle_names=arm.muscle_names,
        lam=obs.lam.reshape(n, m),
        tension=tension,
        stretch=obs.stretch.reshape(n, m),
        length=obs.length.reshape(n, m),
        servo_torque=tension * dynamics.layer.horn_radius,
        energy=energy,
        stop_penetration=obs.stop_penetration.reshape(n, 3),
        servo_stalled=obs.servo_stalled.reshape(n, m).astype(bool),
        metadata=dict(metadata),
    )


def _euler_many(arm: Arm, q: np.ndarray) -> np.ndarray:
    """``arm.euler_from_q`` for N configurations at once (same formulas, vectorised), (N, 4) [rad]."""
    n = q.shape[0]
    if arm.shoulder == "euler" or n == 0:
        return np.array(q, dtype=float).reshape(n, 4)
    # frames.rotation_from_quaternion then frames.euler_from_rotation, row by row
    x, y, z, w = (q[:, :4] / np.linalg.norm(q[:, :4], axis=1, keepdims=True)).T
    R02, R12 = 2 * (x * z + y * w), 2 * (y * z - x * w)
    R20, R21, R22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    R00, R10 = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w)
    theta1 = np.arccos(np.clip(R22, -1.0, 1.0))
    regular = np.sin(theta1) > 1e-12
    phi = np.where(regular, np.arctan2(R02, -R12), np.arctan2(R10, R00))
    psi = np.where(regular, np.arctan2(R20, R21), 0.0)
    return np.column_stack([phi, theta1, psi, q[:, 4:]])
