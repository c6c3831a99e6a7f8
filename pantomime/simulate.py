"""Forward prediction: integrate the arm's equations of motion for an instruction set."""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .dynamics import ArmDynamics
from .errors import SimulationError
from .instructions import InstructionSet
from .integrator import StepFailure, integrate
from .trajectory import Trajectory

DEFAULT_TOLERANCE = 1e-7  # relative local error per step; see docs/prediction.md
DEFAULT_SAMPLE_RATE = 100.0  # [Hz] output samples (a 100 fps camera)


def simulate(
    arm,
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
) -> Trajectory:
    """Predict the arm's motion under ``instructions``.

    Args:
        arm: a loaded :class:`~pantomime.arm.Arm` (either shoulder form).
        instructions: servo commands; columns matched to the arm's muscles by name.
        gravity: any gravity setting (9.81, 0, a 3-vector, 'parabola', a CSV path).
        duration: simulated time [s] from the first command sample; default the set's span.
        tol: integrator tolerance (relative local error per step).
        servo: 'ideal' (lambda = command) or 'servo' (speed- and torque-limited).
        sample_rate: output samples per second [Hz].
        q0, v0: initial state; default the rest pose, at rest.
        progress: ``progress(t_simulated, t_end)`` called as the integration advances.
        partial_csv: if given, the trajectory so far is written there every
            ``partial_interval`` seconds of wall time (a long run keeps what it has).

    Returns:
        The trajectory. Raises :class:`~pantomime.errors.SimulationError` (with
        ``.trajectory`` holding the motion up to the failure) on a non-physical state.
    """
    dynamics = ArmDynamics(arm, instructions, gravity, servo)
    t0 = float(dynamics.instructions.t[0])
    t1 = t0 + (dynamics.instructions.duration - t0 if duration is None else float(duration))
    if not t1 > t0:
        raise ValueError(f"duration must be > 0 s (got {t1 - t0} s)")
    n = int(np.floor((t1 - t0) * sample_rate + 1e-9)) + 1
    t_eval = t0 + np.arange(n) / sample_rate
    if t_eval[-1] < t1 - 1e-12:
        t_eval = np.append(t_eval, t1)
    q = arm.rest_q() if q0 is None else np.asarray(q0, dtype=float)
    v = np.zeros(arm.nv) if v0 is None else np.asarray(v0, dtype=float)
    y0 = dynamics.initial_y(v, dynamics.instructions(t0))
    breakpoints = np.concatenate([dynamics.instructions.breakpoints, dynamics.gravity.breakpoints])

    samples: list[tuple[float, np.ndarray, np.ndarray]] = []
    last_write = [wallclock.monotonic()]
    metadata = {
        "urdf": str(arm.urdf_path),
        "muscles": str(arm.muscles_path),
        "shoulder": arm.shoulder,
        "instructions": str(instructions.source or "<python>"),
        "gravity": dynamics.gravity.label,
        "servo_model": servo,
        "tolerance": f"{tol:g}",
    }

    def on_sample(t, q_s, y_s):
        samples.append((t, q_s, y_s))
        if progress is not None:
            progress(t, t1)
        if partial_csv is not None and wallclock.monotonic() - last_write[0] > partial_interval:
            build_trajectory(dynamics, samples, {**metadata, "status": f"running, reached {t:.3f} s"}).to_csv(partial_csv)
            last_write[0] = wallclock.monotonic()

    def rhs(t, q_s, y_s, segment_time):
        return dynamics.derivative(t, q_s, y_s, segment_time)

    started = wallclock.perf_counter()
    try:
        stats = integrate(
            arm.model, rhs, q, y0, t_eval, breakpoints, tol,
            weights=dynamics.error_weights(), check=dynamics.check, on_sample=on_sample,
        )
    except StepFailure as failure:
        metadata["status"] = f"failed: {failure}"
        trajectory = build_trajectory(dynamics, samples, metadata)
        if partial_csv is not None:
            trajectory.to_csv(partial_csv)
        raise SimulationError(f"prediction stopped: {failure}", trajectory, failure.time) from None
    metadata["status"] = "completed"
    metadata["evaluations"] = str(stats.evaluations)
    metadata["steps"] = f"{stats.accepted} accepted, {stats.rejected} rejected"
    metadata["wall_time_s"] = f"{wallclock.perf_counter() - started:.3f}"
    return build_trajectory(dynamics, samples, metadata)


def build_trajectory(dynamics: ArmDynamics, samples, metadata) -> Trajectory:
    """Evaluate the observables at every sample and assemble a :class:`Trajectory`."""
    arm = dynamics.arm
    m, nv = dynamics.m, dynamics.nv
    n = len(samples)
    t = np.array([s[0] for s in samples])
    q = np.array([s[1] for s in samples]).reshape(n, arm.nq)
    y = np.array([s[2] for s in samples]).reshape(n, dynamics.y_size)
    obs = [dynamics.observe(ti, qi, yi) for ti, qi, yi in samples]
    euler = np.array([arm.euler_from_q(qi) for qi in q]).reshape(n, 4)
    if n:
        euler = np.unwrap(euler, axis=0)
    stack = lambda name, width: np.array([getattr(o, name) for o in obs]).reshape(n, width)  # noqa: E731
    tension = stack("tension", m)
    energy = {
        "kinetic": np.array([o.kinetic for o in obs]),
        "gravitational": np.array([o.gravitational for o in obs]),
        "elastic": np.array([o.elastic for o in obs]),
        "stops": np.array([o.stop_energy for o in obs]),
        "servo_work": y[:, -2].copy(),
        "dissipated": y[:, -1].copy(),
    }
    return Trajectory(
        t=t, q=q, v=y[:, :nv].copy(), euler=euler, hand=stack("hand", 3),
        muscle_names=arm.muscle_names, lam=stack("lam", m), tension=tension,
        stretch=stack("stretch", m), length=stack("length", m),
        servo_torque=tension * dynamics.layer.horn_radius, energy=energy,
        stop_penetration=stack("stop_penetration", 3), servo_stalled=stack("servo_stalled", m).astype(bool),
        metadata=dict(metadata),
    )
