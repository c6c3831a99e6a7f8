"""From planned cord tensions to servo horn angles, by inverting the model's own tension law.

A taut muscle's tension is ``f = F(s) + c s_dot`` (Kelvin-Voigt: the tubing law F of the
stretch s plus the sheath damping c) with ``s = L - (cord + tubing rest - r lambda)``
(:mod:`pantomime.physics.muscle_layer`). Along a planned path the length L(t) is known, so:

1. the stretch that carries the planned tension solves the first-order equation
   ``c s_dot = f(t) - F(s)`` from the quasi-static start ``F(s(t0)) = f(t0)``: the damping
   is not dropped but taken into account exactly (time constant c / F', ~5 ms on the
   bundled arm); with c = 0 it is ``s = F^-1(f)``;
2. ``lambda = (s - L + cord + tubing rest) / r`` and ``lambda_dot = (s_dot - L_dot) / r``;
3. for the ``servo`` model (a position loop of gain G slewing at most ``speed``, slowed by
   the load when spooling in, :mod:`pantomime.physics.servo`), the command that makes the
   horn move at lambda_dot is ``lambda + lambda_dot / (G load)``.

Every horn angle and command is checked against the servo's range and slew rate;
violations are reported by muscle and time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from .timeline import time_ranges

SERVO_MODELS = ("ideal", "servo")
ODE_TOLERANCE = 1e-10  # relative tolerance of the stretch equation (absolute: this x 1 m)


@dataclass(frozen=True)
class ServoPlan:
    """Horn angles along a path.

    Attributes:
        t: times [s] (N,). lam: horn angles lambda [rad] (N, m); lam_rate [rad/s].
        command: what to send the servos [rad] (= lam for the ideal model).
        stretch: tubing stretch s [m] (N, m). length, length_rate: path length [m], its rate [m/s].
        violations: one line per muscle and limit broken (empty when every limit holds).
    """

    t: np.ndarray
    lam: np.ndarray
    lam_rate: np.ndarray
    command: np.ndarray
    stretch: np.ndarray
    length: np.ndarray
    length_rate: np.ndarray
    violations: tuple[str, ...]


def path_lengths(arm, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Muscle path lengths L [m] and their rates [m/s] along states q (N, nq), v (N, nv)."""
    import pinocchio as pin

    m = len(arm.muscle_names)
    data = arm.model.createData()
    L, Ld = np.empty((len(q), m)), np.empty((len(q), m))
    zero = np.zeros(m)
    for k in range(len(q)):
        pin.forwardKinematics(arm.model, data, q[k], v[k])
        state = arm.muscles.state(data, zero, zero)[0]
        L[k], Ld[k] = state.length, state.length_rate
    return L, Ld


def stretch_carrying(layer, t: np.ndarray, tension: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stretch s [m] and its rate [m/s] with ``F(s) + c s_dot = f(t)`` (f interpolated by a cubic spline)."""
    t, tension = np.asarray(t, dtype=float), np.asarray(tension, dtype=float)
    s0 = layer.stretch_for_force(tension[0])
    damped = layer.damping > 0
    s = np.empty_like(tension)
    s_rate = np.empty_like(tension)
    static = ~damped
    if static.any():  # no damper: the stretch follows the tension at once
        s[:, static] = np.array([layer.stretch_for_force(f) for f in tension])[:, static]
        s_rate[:, static] = CubicSpline(t, s[:, static], axis=0)(t, 1)
    if damped.any():
        f_of_t = CubicSpline(t, tension, axis=0)
        c = layer.damping[damped]

        def rate(time, x):
            full = np.zeros(len(layer.damping))
            full[damped] = x
            return (f_of_t(time)[damped] - layer.elastic_force(full)[damped]) / c

        solution = solve_ivp(
            rate, (t[0], t[-1]), s0[damped], method="Radau", t_eval=t, rtol=ODE_TOLERANCE, atol=ODE_TOLERANCE
        )
        if not solution.success:
            raise RuntimeError(f"the stretch equation failed: {solution.message}")
        s[:, damped] = solution.y.T
        s_rate[:, damped] = np.array([rate(time, x) for time, x in zip(t, solution.y.T)])
    return s, s_rate


def servo_plan(arm, t, q, v, tension, servo: str = "ideal") -> ServoPlan:
    """Horn angles and commands that produce ``tension`` (N, m) [N] along the states (q, v)."""
    if servo not in SERVO_MODELS:
        raise ValueError(f"servo model {servo!r} unknown: choose from {SERVO_MODELS}")
    layer = arm.muscles
    L, Ld = path_lengths(arm, q, v)
    s, s_rate = stretch_carrying(layer, t, tension)
    lam = (s - L + layer.slack_length) / layer.horn_radius
    lam_rate = (s_rate - Ld) / layer.horn_radius
    command = lam.copy()
    servos = [mu.servo for mu in arm.muscle_file.muscles]
    load = np.ones_like(lam)
    if servo == "servo":
        gain = np.array([sv.gain for sv in servos])
        stall = np.array([sv.stall_torque for sv in servos])
        # the servo loop judges its load at zero horn rate (pantomime.physics.servo)
        held = tension - layer.damping * layer.horn_radius * lam_rate
        load = np.where(lam_rate > 0, np.clip(1.0 - held * layer.horn_radius / stall, 0.0, 1.0), 1.0)
        with np.errstate(divide="ignore"):
            command = lam + np.where(lam_rate != 0, lam_rate / (gain * np.maximum(load, 1e-12)), 0.0)
    violations = _violations(arm, t, lam, lam_rate, command, load)
    return ServoPlan(t, lam, lam_rate, command, s, L, Ld, tuple(violations))


def _violations(arm, t, lam, lam_rate, command, load) -> list[str]:
    lines = []
    for j, mu in enumerate(arm.muscle_file.muscles):
        lo, hi = mu.servo.range
        speed = mu.servo.speed
        checks = (
            ((lam[:, j] < lo) | (lam[:, j] > hi), f"horn angle outside its range [{lo:.3f}, {hi:.3f}] rad",
             lam[:, j]),
            ((command[:, j] < lo) | (command[:, j] > hi), f"command outside the range [{lo:.3f}, {hi:.3f}] rad",
             command[:, j]),
            (np.abs(lam_rate[:, j]) > speed * load[:, j] + 1e-12,
             f"horn faster than the servo can slew ({speed:.2f} rad/s, less under load)", lam_rate[:, j]),
        )  # fmt: skip
        for bad, what, values in checks:
            if bad.any():
                worst = values[bad][np.argmax(np.abs(values[bad]))]
                lines.append(f"{mu.name}: {what} at t = {time_ranges(t, bad)} s (worst {worst:.3f})")
    return lines


__all__ = ["SERVO_MODELS", "ServoPlan", "path_lengths", "servo_plan", "stretch_carrying"]
