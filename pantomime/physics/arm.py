"""The arm: Pinocchio model, muscles and stops loaded from the model files.

``load_arm()`` with no arguments loads the bundled default arm (``urdf/``). Both
shoulder forms are offered:

- ``shoulder="spherical"`` (default): one ``JointModelSpherical``; q = (quaternion x, y,
  z, w of R_i_t, theta2) [-, rad], v = (angular velocity of the upper arm in its t frame
  [rad/s], theta2_dot [rad/s]). No gimbal lock.
- ``shoulder="euler"``: the seed's q = (phi, theta1, psi, theta2) [rad] and v = their
  rates [rad/s]; singular at theta1 = 0 or pi (arm along +/- z_i).

Servos' masses (from the muscle file) are added to the link that carries each one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError
from ..model import frames
from ..model.muscle_file import MuscleFile, load_muscle_file
from ..model.urdf import (
    ELBOW_JOINT,
    HAND_FRAME,
    UPPER_ARM_LINK,
    load_euler_model,
    spherical_from_euler,
)
from .muscle_layer import MuscleLayer

SERVO_BOX = (0.040, 0.020, 0.037)  # [m] the seed's servo case, for its rotational inertia
SHOULDER_FORMS = ("spherical", "euler")


def bundled_model_dir() -> Path:
    """Directory of the bundled default arm (``urdf/`` of the source tree or the wheel's copy)."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "_bundled_urdf", package.parent / "urdf"):
        if (candidate / "pantomime_arm.urdf").is_file():
            return candidate
    raise ModelFileError(
        "the bundled arm (urdf/pantomime_arm.urdf) is missing from this installation; "
        "reinstall pantomime or pass urdf= and muscles= explicitly"
    )


@dataclass
class Arm:
    """A loaded arm. Use :func:`load_arm` to make one.

    Attributes:
        model: the Pinocchio model; ``model.gravity`` is -9.81 m/s^2 along x_i by default.
        data: a Pinocchio data buffer for it.
        shoulder: 'spherical' or 'euler'.
        muscle_file: everything read from the muscle file.
        muscles: the muscle layer (kinematics and forces of all muscles).
        urdf_path, muscles_path: the files read.
    """

    model: pin.Model
    data: pin.Data
    shoulder: str
    muscle_file: MuscleFile
    muscles: MuscleLayer
    urdf_path: Path
    muscles_path: Path
    hand_frame: int = field(init=False)
    upper_arm_frame: int = field(init=False)
    shoulder_joint: int = field(init=False)
    elbow_joint: int = field(init=False)

    def __post_init__(self):
        self.hand_frame = self.model.getFrameId(HAND_FRAME)
        self.upper_arm_frame = self.model.getFrameId(UPPER_ARM_LINK, pin.BODY)
        self.shoulder_joint = self.model.frames[self.upper_arm_frame].parentJoint
        self.elbow_joint = self.model.getJointId(ELBOW_JOINT)

    @cached_property
    def static_inputs(self) -> tuple:
        """The constant inputs of the compiled restoring force (:func:`~.statics.restoring_force`), packed once.

        (tree, axes, lp_R, lp_p, mass [kg], com [m], paths, muscle parameters): read from the
        model and the muscle layer at first use, so an arm is not changed in place after
        it is used for statics (:meth:`~pantomime.parameters.ParameterSpace.apply` makes a new arm).
        """
        from ..numerics import compiled_cache
        from ..numerics.kernels import kinematic_tree

        compiled_cache.prepare()
        layer = self.muscles
        inertias = self.model.inertias
        mass = np.array([i.mass for i in inertias])
        com = np.ascontiguousarray([i.lever for i in inertias], dtype=float)
        paths = (layer.point_local, layer.point_joint, layer.seg_a, layer.seg_b, layer.seg_muscle)
        tubing = layer.tubing
        params = (layer.slack_length, layer.horn_radius, tubing.stiffness, tubing.toe_force, tubing.inv_toe_stretch)
        c = np.ascontiguousarray
        return (
            *kinematic_tree(self.model),
            mass,
            com,
            tuple(c(a) for a in paths),
            tuple(c(a, dtype=float) for a in params),
        )

    # ------------------------------------------------------------------ names
    @property
    def muscle_names(self) -> tuple[str, ...]:
        """Muscle names in model order (instruction-set columns)."""
        return self.muscles.names

    @property
    def nq(self) -> int:
        """Configuration size (5 spherical, 4 Euler)."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (4)."""
        return self.model.nv

    @property
    def rest_euler(self) -> np.ndarray:
        """Rest pose, seed Euler angles (phi, theta1, psi, theta2) [rad]."""
        return np.array(self.muscle_file.rest_pose)

    def rest_q(self) -> np.ndarray:
        """Rest pose configuration in this arm's form."""
        return self.q_from_euler(self.rest_euler)

    # ------------------------------------------------------------------ conversions
    def q_from_euler(self, euler: np.ndarray) -> np.ndarray:
        """Configuration from seed angles (phi, theta1, psi, theta2) [rad]."""
        euler = np.asarray(euler, dtype=float)
        if self.shoulder == "euler":
            return euler.copy()
        return np.concatenate([frames.quaternion_from_rotation(frames.R_i_t(*euler[:3])), euler[3:]])

    def euler_from_q(self, q: np.ndarray) -> np.ndarray:
        """Seed angles (phi, theta1, psi, theta2) [rad] of a configuration."""
        q = np.asarray(q, dtype=float)
        if self.shoulder == "euler":
            return q.copy()
        return np.concatenate([frames.euler_from_rotation(frames.rotation_from_quaternion(q[:4])), q[4:]])

    def v_from_euler_rates(self, euler: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Velocity from seed angles [rad] and their rates [rad/s]."""
        rates = np.asarray(rates, dtype=float)
        if self.shoulder == "euler":
            return rates.copy()
        return np.concatenate([frames.body_omega_from_euler_rates(euler[:3], rates[:3]), rates[3:]])

    def euler_rates_from_v(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Seed angle rates [rad/s] from a state; singular at theta1 = 0 or pi."""
        v = np.asarray(v, dtype=float)
        if self.shoulder == "euler":
            return v.copy()
        euler = self.euler_from_q(q)
        return np.concatenate([frames.euler_rates_from_body_omega(euler[:3], v[:3]), v[3:]])

    # ------------------------------------------------------------------ kinematics
    def hand_position(self, q: np.ndarray) -> np.ndarray:
        """Hand point [m] in the inertial frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.hand_frame].translation.copy()

    def upper_arm_rotation(self, data: pin.Data | None = None) -> np.ndarray:
        """R_i_u (columns = upper-arm axes in the inertial frame); needs data.oMi."""
        data = data or self.data
        return data.oMi[self.shoulder_joint].rotation @ self.model.frames[self.upper_arm_frame].placement.rotation

    def with_shoulder(self, shoulder: str) -> Arm:
        """The same model files loaded with the other shoulder form."""
        return load_arm(self.urdf_path, self.muscles_path, shoulder=shoulder)


def _add_servo_masses(model: pin.Model, muscle_file: MuscleFile, source: Path) -> None:
    for muscle in muscle_file.muscles:
        servo = muscle.servo
        if not model.existFrame(servo.link, pin.BODY):
            raise ModelFileError(
                f"{source}: muscle '{muscle.name}' servo is on link '{servo.link}', which the URDF does not have"
            )
        if servo.mass == 0:
            continue
        frame = model.frames[model.getFrameId(servo.link, pin.BODY)]
        placement = frame.placement * pin.SE3(np.eye(3), np.array(servo.xyz))
        box = pin.Inertia.FromBox(servo.mass, *SERVO_BOX)
        model.inertias[frame.parentJoint] += placement.act(box)


def load_arm(
    urdf: str | Path | None = None,
    muscles: str | Path | None = None,
    shoulder: str = "spherical",
) -> Arm:
    """Load an arm from a URDF and a muscle file (default: the bundled arm).

    Args:
        urdf: URDF path; default ``urdf/pantomime_arm.urdf``.
        muscles: muscle file path; default ``muscles.toml`` beside the URDF.
        shoulder: 'spherical' (one quaternion joint) or 'euler' (the seed's angles).
    """
    if shoulder not in SHOULDER_FORMS:
        raise ValueError(f"shoulder='{shoulder}' unknown; choose from {SHOULDER_FORMS}")
    urdf_path = Path(urdf) if urdf is not None else bundled_model_dir() / "pantomime_arm.urdf"
    muscles_path = Path(muscles) if muscles is not None else urdf_path.parent / "muscles.toml"
    model = load_euler_model(urdf_path)  # first: a missing --urdf is reported as such, not as its muscles.toml
    muscle_file = load_muscle_file(muscles_path)
    _add_servo_masses(model, muscle_file, muscles_path)
    if shoulder == "spherical":
        model = spherical_from_euler(model)
    layer = MuscleLayer(model, muscle_file.muscles, source=str(muscles_path))
    return Arm(model, model.createData(), shoulder, muscle_file, layer, urdf_path, muscles_path)
