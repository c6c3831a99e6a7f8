"""From planned cord tensions to servo horn angles, by inverting the model's own tension law.

A taut muscle's tension is ``f = F(s) + c s_dot`` (Kelvin-Voigt: the tubing law F of the
stretch s plus the sheath damping c) with ``s = L - (cord + tubing rest - r lambda)``
(:mod:`pantomime.physics.muscle_layer`). Along a planned path the length L(t) is known, so:

1. the stretch that carries the planned tension solves ``c s_dot = f(t) - F(s)``, the
   damping not dropped but taken into account the way the prediction will see it: with
   the set's horn angles linear between samples, the law holds on average over every
   sample interval (:func:`stretch_carrying`; with c = 0 it is ``s = F^-1(f)``);
2. ``lambda = (s - L + cord + tubing rest) / r``;
3. for the ``servo`` model (a position loop of gain G slewing at most ``speed``, slowed by
   the load when spooling in, :mod:`pantomime.physics.servo`), the command that makes the
   horn move at lambda_dot is ``lambda + lambda_dot / (G load)``.

Every horn angle and command is checked against the servo's range and slew rate;
violations are reported by muscle and time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .timeline import time_ranges

SERVO_MODELS = ("ideal", "servo")
NEWTON_ITERATIONS = 30  # at most, per sample of the stretch equation
NEWTON_TOLERANCE = 1e-12  # [N] tension residual at which Newton stops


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


def stretch_carrying(layer, t: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Stretch s [m] per sample whose tension ``F(s) + c s_dot`` follows ``tension`` (N, m) [N].

    The set's horn angles are linear between samples (how ``simulate`` reads a set), so the
    stretch moves at a steady rate across each interval; the law is kept on average over it
    (the trapezoidal rule, second order): ``(F(s_k) + F(s_k+1)) / 2 + c (s_k+1 - s_k) / h =
    (f_k + f_k+1) / 2``, solved for s_k+1 by Newton (monotone in s), from the quasi-static
    start ``F(s_0) = f_0``.
    """
    t, f = np.asarray(t, dtype=float), np.asarray(tension, dtype=float)
    c = layer.damping
    s = np.empty_like(f)
    s[0] = layer.stretch_for_force(f[0])
    for k in range(len(t) - 1):
        h = t[k + 1] - t[k]
        known = 0.5 * (f[k] + f[k + 1]) - 0.5 * layer.elastic_force(s[k]) + c * s[k] / h
        x = layer.stretch_for_force(f[k + 1])  # the quasi-static stretch: a start near the root
        for _ in range(NEWTON_ITERATIONS):
            residual = 0.5 * layer.elastic_force(x) + c * x / h - known
            x = x - residual / (0.5 * layer.elastic_stiffness(x) + c / h)
            if np.max(np.abs(residual)) < NEWTON_TOLERANCE:
                break
        s[k + 1] = x
    return s


def servo_plan(arm, t, q, v, tension, servo: str = "ideal", lengths=None) -> ServoPlan:
    """Horn angles and commands that produce ``tension`` (N, m) [N] along the states (q, v).

    ``lengths``: the (L, L_dot) of :func:`path_lengths` for these states, if already known.
    """
    if servo not in SERVO_MODELS:
        raise ValueError(f"servo model {servo!r} unknown: choose from {SERVO_MODELS}")
    layer = arm.muscles
    L, Ld = lengths if lengths is not None else path_lengths(arm, q, v)
    s = stretch_carrying(layer, t, tension)
    lam = (s - L + layer.slack_length) / layer.horn_radius
    lam_rate = np.gradient(lam, t, axis=0)  # the set's own rate, for the slew checks and the servo model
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
            ((lam[:, j] < lo) | (lam[:, j] > hi), f"horn angle outside its range [{lo:.3f}, {hi:.3f}] rad", lam[:, j]),
            (
                (command[:, j] < lo) | (command[:, j] > hi),
                f"command outside the range [{lo:.3f}, {hi:.3f}] rad",
                command[:, j],
            ),
            (
                np.abs(lam_rate[:, j]) > speed * load[:, j] + 1e-12,
                f"horn faster than the servo can slew ({speed:.2f} rad/s, less under load)",
                lam_rate[:, j],
            ),
        )
        for bad, what, values in checks:
            if bad.any():
                worst = values[bad][np.argmax(np.abs(values[bad]))]
                lines.append(f"{mu.name}: {what} at t = {time_ranges(t, bad)} s (worst {worst:.3f})")
    return lines


__all__ = ["SERVO_MODELS", "ServoPlan", "path_lengths", "servo_plan", "stretch_carrying"]
