"""Equations of motion of the arm: muscle forces, stops, friction and gravity -> ABA.

State: configuration q (Pinocchio form), velocity v, and the extra variables
``y = (v, lambda if the servo model is 'servo', servo work [J], dissipated energy [J])``.
The two energies are integrated alongside so that the energy balance
``T + U_gravity + U_elastic + U_stops = E0 + W_servo - E_dissipated`` can be checked
(constant gravity).

Two implementations of the same equations: the fast path (default) does everything but
ABA in one compiled kernel (:func:`pantomime.numerics.kernels.arm_forces`) and hands ABA the
generalised forces ``tau``; ``reference=True`` is the plain numpy/Pinocchio version
(muscle layer, stops, external wrenches ``fext``), kept readable and tested equal to the
fast path (``tests/test_kernels.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..instructions import InstructionSet
from ..model.muscle_file import MAX_ELONGATION
from ..numerics import compiled_cache, kernels
from ..numerics.integrator import CompiledForces
from .bone_stops import Stops
from .gravity import GravityProfile, as_gravity
from .servo import SERVO_MODELS, servo_rate

if TYPE_CHECKING:
    from .arm import Arm

MAX_SPEED = 200.0  # [rad/s] a joint turning faster than this has blown up (~32 rev/s)


def _kernel_array(a) -> np.ndarray:
    """A writable C-ordered copy of ``a``, its dtype kept: the kernels' input types, whatever the source.

    Why: numba compiles the whole kernel again for every new combination of array layouts
    and read-only flags (seconds each): an instruction set read from a CSV holds Fortran-ordered
    read-only values, a cubic set's slopes are C-ordered, a linear set's Fortran-ordered.
    """
    return np.array(a, order="C")


def joint_damping(arm: Arm) -> tuple[float, float]:
    """Bursa friction (shoulder, elbow) [N m s/rad]: an isotropic -d omega on the upper arm, -d theta2_dot.

    Read from the URDF's ``<dynamics damping>`` of ``shoulder_psi`` and ``elbow``.
    """
    damping = arm.model.damping
    return float(damping[arm.model.nv - 2]), float(damping[-1])


@dataclass(frozen=True)
class Sample:
    """Everything observable at one instant (SI units, inertial frame).

    From :meth:`ArmDynamics.observe_many` every field gains a leading axis N, so the
    energies [J] are (N,) arrays there and floats for one instant.
    """

    hand: np.ndarray
    lam: np.ndarray
    tension: np.ndarray
    stretch: np.ndarray
    length: np.ndarray
    kinetic: float | np.ndarray
    gravitational: float | np.ndarray
    elastic: float | np.ndarray
    stop_energy: float | np.ndarray
    stop_penetration: np.ndarray
    servo_stalled: np.ndarray


class ArmDynamics:
    """Right-hand side of the equations of motion for one instruction set and gravity.

    Args:
        arm: the :class:`~pantomime.physics.arm.Arm`.
        instructions: commands, columns in any order (reordered to the arm's muscles).
        gravity: any gravity setting (:func:`pantomime.physics.gravity.as_gravity`).
        servo: 'ideal' or 'servo' (:mod:`pantomime.physics.servo`).
        reference: use the plain numpy muscle layer and stops instead of the compiled
            kernels (slower; the kernels are tested equal to it).
    """

    def __init__(
        self, arm: Arm, instructions: InstructionSet, gravity=9.81, servo: str = "ideal", reference: bool = False
    ):
        if servo not in SERVO_MODELS:
            raise ValueError(f"servo model '{servo}' unknown; choose from {SERVO_MODELS}")
        self.arm = arm
        # its own copy: the gravity of the moment is set on it at every evaluation, and the arm's
        # model must keep its own (a parabola used to leave the caller's arm at 1.8 g)
        self.model = arm.model.copy()
        self.data = self.model.createData()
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
        self.shoulder_damping, self.elbow_damping = joint_damping(arm)  # isotropic bursa friction
        self.upper_arm_rotation = arm.model.frames[arm.upper_arm_frame].placement.rotation
        self.fext = pin.StdVec_Force()
        for _ in range(arm.model.njoints):
            self.fext.append(pin.Force.Zero())
        self.y_size = self.nv + (self.m if servo == "servo" else 0) + 2
        self.reference = reference
        st = self.stops
        self._stop_params = np.array(
            [st.k, st.c, st.cone_half_angle, st.twist_lo, st.twist_hi, st.elbow_lo, st.elbow_hi]
        )
        self._zero6 = np.zeros(6)
        self._inv_tubing = 1.0 / self.layer.tubing_rest_length  # [1/m]
        self._limits = np.array([MAX_SPEED, MAX_ELONGATION])  # what check() allows
        self._last_muscle = np.zeros((5, self.m))
        if not reference:
            compiled_cache.prepare()  # the kernels load from numba's cache: first check the cache is current
            self._build_kernel_inputs()

    def _build_kernel_inputs(self) -> None:
        """Constant inputs and output buffers of the compiled pass (kernels.arm_forces), built once."""
        layer, st, model = self.layer, self.stops, self.model
        self._tree = kernels.kinematic_tree(model)
        self._muscle_params = np.array(
            [
                layer.slack_length,
                layer.horn_radius,
                layer.tubing.stiffness,
                layer.damping,
                self.servo_gain,
                self.servo_speed,
                self.stall_torque,
                layer.tubing.toe_force,
                layer.tubing.inv_toe_stretch,
            ]
        )
        modes = {"linear": kernels.LINEAR, "previous": kernels.PREVIOUS}
        self._command_mode = modes.get(self.instructions.interpolation, kernels.HERMITE)  # pchip, cubic
        self._damping = np.array([self.shoulder_damping, self.elbow_damping])  # [N m s/rad]
        self._tau = np.zeros(self.nv)
        self._muscle = np.zeros((9, self.m))  # see arm_forces: muscle rows, lambda, rate, command, rate
        self._stop_out = np.zeros(9)
        self._g = np.zeros(3)
        self._last_muscle = self._muscle
        c = _kernel_array
        tree, axes, lp_R, lp_p = (c(a) for a in self._tree)
        #: the kernel's constant inputs and buffers by field name (kernels.ARM_FIELDS; see arm_forces)
        self.kernel_inputs: dict[str, object] = {
            "tree": tree,
            "axes": axes,
            "lp_R": lp_R,
            "lp_p": lp_p,
            "point_local": c(layer.point_local),
            "point_joint": c(layer.point_joint),
            "seg_a": c(layer.seg_a),
            "seg_b": c(layer.seg_b),
            "seg_muscle": c(layer.seg_muscle),
            "muscle_params": self._muscle_params,
            "command_t": c(self.instructions.t),
            "command_values": c(self.instructions.values),
            "command_slopes": c(self.instructions.slopes),
            "command_mode": self._command_mode,
            "servo_model": self.servo == "servo",
            "gravity_t": c(self.gravity.t),
            "gravity_g": c(self.gravity.g),
            "stop_R_rest": c(st.R_rest),
            "stop_cone_axis": c(st.cone_axis),
            "stop_params": self._stop_params,
            "upper_arm_R": c(self.upper_arm_rotation),
            "shoulder": self.shoulder,
            "damping": self._damping,
            "out_tau": self._tau,
            "out_muscle": self._muscle,
            "out_stops": self._stop_out,
            "out_g": self._g,
            "work": kernels.work_buffers(model.njoints, len(layer.point_joint), len(layer.seg_a)),
            "inv_tubing": self._inv_tubing,
            "limits": self._limits,
        }
        self._packed = kernels.pack_kernel_data(self.kernel_inputs)
        frame = model.frames[self.arm.hand_frame]
        self._hand = (int(frame.parentJoint), np.array(frame.placement.translation))
        inertias = [model.inertias[j] for j in range(model.njoints)]
        self._mass = np.array([i.mass for i in inertias])  # [kg]
        self._com = np.array([i.lever for i in inertias])  # [m], joint frames
        self._inertia = np.array([i.inertia for i in inertias])  # [kg m^2] about the centre of mass

    def compiled_forces(self) -> CompiledForces | None:
        """The fast path as the integrator's right-hand side; None on the reference path."""
        if self.reference:
            return None
        return CompiledForces(
            self._packed, self.model, self.data, self._tau, self._g, self.gravity.is_constant, self.check
        )

    @property
    def last_stretch(self) -> np.ndarray:
        """Muscle stretch [m] at the most recent evaluation (what :meth:`check` tests).

        A view into the fast path's buffer: the next evaluation overwrites it (copy to keep).
        """
        return self._last_muscle[2]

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
    def _kernel(self, t, q, y, segment_time, ydot):
        """Fast path: fill ``self._tau``, ``self._muscle``, ``self._stop_out``, ``self._g`` and ydot[nv:]."""
        kernels.arm_forces(t, np.nan if segment_time is None else segment_time, q, y, ydot, self._packed)

    def _forces(self, t, q, v, y, segment_time):
        """Reference path: muscle state, horn angles and rates, joint torque; fills ``self.fext``."""
        model, data, layer = self.model, self.data, self.layer
        pin.forwardKinematics(model, data, q, v)
        lam, lam_rate, command = self.horn_angles(t, y, segment_time)
        if lam_rate is None:  # servo model: the slew rate depends on the tension
            state0, _, _ = layer.state(data, lam, np.zeros(self.m))
            lam_rate = servo_rate(
                command,
                lam,
                state0.tension,
                horn_radius=layer.horn_radius,
                gain=self.servo_gain,
                speed=self.servo_speed,
                stall_torque=self.stall_torque,
            )
        state, _, unit = layer.state(data, lam, lam_rate)
        wrench_by_joint = layer.joint_wrenches(data, layer.point_forces(state.tension, unit))
        muscle = np.vstack([state.length, state.length_rate, state.stretch, state.stretch_rate, state.tension])
        # bone stops and bursa friction act on the upper arm as a torque
        oMs = data.oMi[self.shoulder]
        R_s = oMs.rotation
        R_i_u = R_s @ self.upper_arm_rotation
        omega_world = R_s @ data.v[self.shoulder].angular
        stops = self.stops.evaluate(R_i_u, omega_world, float(q[-1]), float(v[-1]))
        stop_out = np.concatenate(
            [stops.shoulder_torque_world, [stops.elbow_torque], stops.penetration, [stops.energy, stops.dissipation]]
        )
        shoulder_torque = R_s.T @ (stop_out[:3] - self.shoulder_damping * omega_world)
        for jid in range(1, model.njoints):
            force = wrench_by_joint.get(jid, self._zero6).copy()
            if jid == self.shoulder:
                force[3:] += shoulder_torque
            self.fext[jid] = pin.Force(force)
        tau = np.zeros(self.nv)
        tau[-1] = stop_out[3] - self.elbow_damping * v[-1]
        self._last_muscle = muscle
        return muscle, lam, lam_rate, tau, stop_out

    def derivative(self, t: float, q: np.ndarray, y: np.ndarray, segment_time: float | None = None):
        """Time derivative of (q as a tangent vector, y) at time t [s]."""
        v = y[: self.nv]
        ydot = np.empty(self.y_size)
        if not self.reference:
            self._kernel(t, q, y, segment_time, ydot)
            self.model.gravity.linear = self._g
            ydot[: self.nv] = pin.aba(self.model, self.data, q, v, self._tau)
            return v, ydot
        self.model.gravity.linear = self.gravity(t)
        muscle, lam, lam_rate, tau, stop_out = self._forces(t, q, v, y, segment_time)
        a = pin.aba(self.model, self.data, q, v, tau, self.fext)
        layer = self.layer
        stretch, stretch_rate, tension = muscle[2], muscle[3], muscle[4]
        servo_power = float(np.dot(tension * layer.horn_radius, lam_rate))
        # damper share of the tension (the elastic share F(stretch) is stored, not lost)
        muscle_loss = float(np.dot(tension - layer.elastic_force(stretch), stretch_rate))
        omega = self.data.v[self.shoulder].angular
        friction_loss = self.elbow_damping * v[-1] ** 2 + self.shoulder_damping * float(omega @ omega)
        ydot[: self.nv] = a
        if self.servo == "servo":
            ydot[self.nv : self.nv + self.m] = lam_rate
        ydot[-2] = servo_power
        ydot[-1] = muscle_loss + friction_loss + stop_out[8]
        return v, ydot

    def check(self, t: float, q: np.ndarray, y: np.ndarray) -> str | None:
        """A message if the state is not physical (after an accepted step), else None."""
        code = kernels.state_check(q, y, self.nv, self.last_stretch, self._inv_tubing, self._limits)
        if code == kernels.STATE_OK:
            return None
        if code == kernels.NOT_FINITE:
            return f"t = {t:.6f} s: the state is not finite (NaN or inf); the integration blew up"
        if code == kernels.TOO_FAST:
            v = y[: self.nv]
            k = int(np.argmax(np.abs(v)))
            return (
                f"t = {t:.6f} s: velocity component {k} is {v[k]:.4g} rad/s, beyond {MAX_SPEED} rad/s; "
                "the motion ran away (check stiffnesses, damping and the instruction set)"
            )
        elongation = self.last_stretch * self._inv_tubing
        j = int(np.argmax(elongation))
        return (
            f"t = {t:.6f} s: muscle '{self.layer.names[j]}' is stretched {100 * elongation[j]:.0f} % "
            f"(stretch {self.last_stretch[j]:.4f} m on {self.layer.tubing_rest_length[j]:.3f} m of tubing), "
            f"past the tubing's safe {100 * MAX_ELONGATION:.0f} %"
        )

    def observe(self, t: float, q: np.ndarray, y: np.ndarray) -> Sample:
        """Observable quantities at one state (hand, muscles, energies)."""
        if not self.reference:
            s = self.observe_many(np.array([t]), np.asarray(q)[None, :], np.asarray(y)[None, :])
            return Sample(
                s.hand[0],
                s.lam[0],
                s.tension[0],
                s.stretch[0],
                s.length[0],
                float(np.asarray(s.kinetic)[0]),
                float(np.asarray(s.gravitational)[0]),
                float(np.asarray(s.elastic)[0]),
                float(np.asarray(s.stop_energy)[0]),
                s.stop_penetration[0],
                s.servo_stalled[0],
            )
        model, data = self.model, self.data
        v = y[: self.nv]
        g = self.gravity(t)
        muscle, lam, lam_rate, tau, stop_out = self._forces(t, q, v, y, None)
        pin.updateFramePlacements(model, data)
        hand = data.oMf[self.arm.hand_frame].translation.copy()
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        com = pin.centerOfMass(model, data, q)
        mass = sum(model.inertias[i].mass for i in range(1, model.njoints))
        gravitational = -mass * float(g @ com)
        elastic = float(np.sum(self.layer.elastic_energy(muscle[2])))
        stalled = muscle[4] * self.layer.horn_radius >= self.stall_torque
        return Sample(
            hand,
            lam.copy(),
            muscle[4].copy(),
            muscle[2].copy(),
            muscle[0].copy(),
            kinetic,
            gravitational,
            elastic,
            float(stop_out[7]),
            stop_out[4:7].copy(),
            stalled,
        )

    def observe_many(self, t: np.ndarray, q: np.ndarray, y: np.ndarray) -> Sample:
        """:meth:`observe` at N states at once: a :class:`Sample` whose fields gain a leading axis N.

        Args:
            t: (N,) times [s]; q: (N, nq) configurations; y: (N, y_size) extra states.
        """
        if self.reference:
            obs = [self.observe(ti, qi, yi) for ti, qi, yi in zip(t, q, y)]
            return Sample(**{f: np.array([getattr(o, f) for o in obs]) for f in Sample.__dataclass_fields__})
        n, m = len(t), self.m
        muscle = np.empty((n, 4, m))  # lambda, tension, stretch, length
        stops = np.empty((n, 9))
        body = np.empty((n, 5))  # hand (3), kinetic, gravitational
        hand_joint, hand_local = self._hand
        t, q, y = (np.ascontiguousarray(a, dtype=float) for a in (t, q, y))
        kernels.observe_batch(  # one compiled pass over all samples
            t, q, y, self._packed, self._mass, self._com, self._inertia, hand_joint, hand_local, np.empty(self.y_size),
            muscle, stops, body,
        )  # fmt: skip
        tension, stretch = muscle[:, 1], muscle[:, 2]
        elastic = np.sum(self.layer.elastic_energy(stretch), axis=1)
        stalled = tension * self.layer.horn_radius >= self.stall_torque
        return Sample(
            body[:, :3],
            muscle[:, 0],
            tension,
            stretch,
            muscle[:, 3],
            body[:, 3],
            body[:, 4],
            elastic,
            stops[:, 7],
            stops[:, 4:7],
            stalled,
        )
