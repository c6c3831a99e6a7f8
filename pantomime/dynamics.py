"""Equations of motion of the arm: muscle forces, stops, friction and gravity -> ABA.

State: configuration q (Pinocchio form), velocity v, and the extra variables
``y = (v, lambda if the servo model is 'servo', servo work [J], dissipated energy [J])``.
The two energies are integrated alongside so that the energy balance
``T + U_gravity + U_elastic + U_stops = E0 + W_servo - E_dissipated`` can be checked
(constant gravity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .gravity import GravityProfile, as_gravity
from .instructions import InstructionSet
from .servo import SERVO_MODELS, servo_rate
from .stops import Stops

MAX_SPEED = 200.0  # [rad/s] a joint turning faster than this has blown up (~32 rev/s)


@dataclass(frozen=True)
class Sample:
    """Everything observable at one instant (SI units, inertial frame)."""

    hand: np.ndarray
    lam: np.ndarray
    tension: np.ndarray
    stretch: np.ndarray
    length: np.ndarray
    kinetic: float
    gravitational: float
    elastic: float
    stop_energy: float
    stop_penetration: np.ndarray
    servo_stalled: np.ndarray


class ArmDynamics:
    """Right-hand side of the equations of motion for one instruction set and gravity.

    Args:
        arm: the :class:`~pantomime.arm.Arm`.
        instructions: commands, columns in any order (reordered to the arm's muscles).
        gravity: any gravity setting (:func:`pantomime.gravity.as_gravity`).
        servo: 'ideal' or 'servo' (:mod:`pantomime.servo`).
    """

    def __init__(self, arm, instructions: InstructionSet, gravity=9.81, servo: str = "ideal"):
        if servo not in SERVO_MODELS:
            raise ValueError(f"servo model '{servo}' unknown; choose from {SERVO_MODELS}")
        self.arm = arm
        self.model = arm.model
        self.data = arm.model.createData()
        self.layer = arm.muscles
        self.instructions = instructions.reorder(arm.muscle_names)
        self.instructions.check_range(self.layer.servo_range)
        self.gravity: GravityProfile = as_gravity(gravity)
        self.servo = servo
        self.stops = Stops(arm)
        self.m = len(arm.muscle_names)
        self.nv = arm.model.nv
        muscles = arm.muscle_file.muscles
        self.servo_gain = np.array([mu.servo.gain for mu in muscles])
        self.servo_speed = np.array([mu.servo.speed for mu in muscles])
        self.stall_torque = np.array([mu.servo.stall_torque for mu in muscles])
        self.shoulder = arm.shoulder_joint
        self.elbow_damping = float(arm.model.damping[-1])
        self.shoulder_damping = float(arm.model.damping[self.nv - 2])  # isotropic bursa friction
        self.upper_arm_rotation = arm.model.frames[arm.upper_arm_frame].placement.rotation
        self.fext = pin.StdVec_Force()
        for _ in range(arm.model.njoints):
            self.fext.append(pin.Force.Zero())
        self.y_size = self.nv + (self.m if servo == "servo" else 0) + 2
        self.last_stretch = np.zeros(self.m)

    # ------------------------------------------------------------------ state layout
    def initial_y(self, v0: np.ndarray, lam0: np.ndarray) -> np.ndarray:
        """Extra-state vector from a velocity and the initial horn angles."""
        parts = [np.asarray(v0, dtype=float)]
        if self.servo == "servo":
            parts.append(np.asarray(lam0, dtype=float))
        parts.append(np.zeros(2))
        return np.concatenate(parts)

    def horn_angles(self, t: float, y: np.ndarray, segment_time: float | None = None):
        """Horn angles [rad], their rates [rad/s] and the command, at time t."""
        command, command_rate = self.instructions.value_and_rate(t, segment_time)
        if self.servo == "ideal":
            return command, command_rate, command
        return y[self.nv : self.nv + self.m], None, command

    def error_weights(self) -> np.ndarray:
        """Which entries of y the step-size control watches (the energy quadratures not)."""
        w = np.ones(self.y_size)
        w[-2:] = 0.0
        return w

    # ------------------------------------------------------------------ physics
    def _forces(self, t, q, v, y, segment_time):
        model, data, layer = self.model, self.data, self.layer
        pin.forwardKinematics(model, data, q, v)
        lam, lam_rate, command = self.horn_angles(t, y, segment_time)
        if lam_rate is None:  # servo model: rate depends on the tension, iterate once
            state0, _, _ = layer.state(data, lam, np.zeros(self.m))
            lam_rate = servo_rate(
                command, lam, state0.tension, layer.horn_radius, self.servo_gain, self.servo_speed, self.stall_torque
            )
        state, x_world, unit = layer.state(data, lam, lam_rate)
        point_forces = layer.point_forces(state.tension, unit)
        wrenches = layer.joint_wrenches(data, point_forces)
        # stops and bursa friction on the upper arm, as a torque in its joint frame
        oMs = data.oMi[self.shoulder]
        R_i_u = oMs.rotation @ self.upper_arm_rotation
        omega_world = oMs.rotation @ data.v[self.shoulder].angular
        stops = self.stops.evaluate(R_i_u, omega_world, float(q[-1]), float(v[-1]))
        shoulder_torque = oMs.rotation.T @ (stops.shoulder_torque_world - self.shoulder_damping * omega_world)
        for jid in range(1, model.njoints):
            w = wrenches.get(jid)
            force = np.zeros(6) if w is None else w.copy()
            if jid == self.shoulder:
                force[3:] += shoulder_torque
            self.fext[jid] = pin.Force(force)
        tau = np.zeros(self.nv)
        tau[-1] = stops.elbow_torque - self.elbow_damping * v[-1]
        self.last_stretch = state.stretch
        return state, lam, lam_rate, tau, stops

    def derivative(self, t: float, q: np.ndarray, y: np.ndarray, segment_time: float | None = None):
        """Time derivative of (q as a tangent vector, y) at time t [s]."""
        v = y[: self.nv]
        self.model.gravity.linear = self.gravity(t)
        state, lam, lam_rate, tau, stops = self._forces(t, q, v, y, segment_time)
        a = pin.aba(self.model, self.data, q, v, tau, self.fext)
        layer = self.layer
        servo_power = float(np.sum(state.tension * layer.horn_radius * lam_rate))
        elastic_force = layer.stiffness * np.maximum(state.stretch, 0.0)
        muscle_loss = float(np.sum((state.tension - np.where(state.stretch > 0, elastic_force, 0.0)) * state.stretch_rate))
        friction_loss = self.elbow_damping * v[-1] ** 2
        omega = self.data.v[self.shoulder].angular
        friction_loss += self.shoulder_damping * float(omega @ omega)
        parts = [a]
        if self.servo == "servo":
            parts.append(lam_rate)
        parts.append([servo_power, muscle_loss + friction_loss + stops.dissipation])
        return v, np.concatenate(parts)

    def check(self, t: float, q: np.ndarray, y: np.ndarray) -> str | None:
        """A message if the state is not physical (after an accepted step), else None."""
        v = y[: self.nv]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(y))):
            return f"t = {t:.6f} s: the state is not finite (NaN or inf); the integration blew up"
        if np.max(np.abs(v)) > MAX_SPEED:
            k = int(np.argmax(np.abs(v)))
            return (
                f"t = {t:.6f} s: velocity component {k} is {v[k]:.4g} rad/s, beyond {MAX_SPEED} rad/s; "
                "the motion ran away (check stiffnesses, damping and the instruction set)"
            )
        elongation = self.last_stretch / self.layer.tubing_rest_length
        j = int(np.argmax(elongation))
        if elongation[j] > 2.5:
            return (
                f"t = {t:.6f} s: muscle '{self.layer.names[j]}' is stretched {100 * elongation[j]:.0f} % "
                f"(stretch {self.last_stretch[j]:.4f} m on {self.layer.tubing_rest_length[j]:.3f} m of tubing), "
                "past the tubing's safe 250 %"
            )
        return None

    def observe(self, t: float, q: np.ndarray, y: np.ndarray) -> Sample:
        """Observable quantities at one state (hand, muscles, energies)."""
        model, data = self.model, self.data
        v = y[: self.nv]
        g = self.gravity(t)
        model.gravity.linear = g
        state, lam, lam_rate, tau, stops = self._forces(t, q, v, y, None)
        pin.updateFramePlacements(model, data)
        hand = data.oMf[self.arm.hand_frame].translation.copy()
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        com = pin.centerOfMass(model, data, q)
        mass = sum(model.inertias[i].mass for i in range(1, model.njoints))
        gravitational = -mass * float(g @ com)
        elastic = 0.5 * float(np.sum(self.layer.stiffness * np.maximum(state.stretch, 0.0) ** 2))
        stalled = state.tension * self.layer.horn_radius >= self.stall_torque
        return Sample(
            hand, lam.copy(), state.tension.copy(), state.stretch.copy(), state.length.copy(),
            kinetic, gravitational, elastic, stops.energy, stops.penetration.copy(), stalled,
        )
