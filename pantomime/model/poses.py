"""Named ways of writing arm poses: humerus elevation, plane of elevation and twist.

The seed's Euler angles are exact but hard to picture (the rest pose is phi = -90 deg,
theta1 = 90 deg, psi = 180 deg). This module writes a shoulder orientation the way an
anatomist does, starting from the rest pose (humerus hanging, x_u = -x_i):

- ``elevation`` [rad]: angle the humerus is raised from hanging;
- ``plane`` [rad]: plane of elevation, 0 = forward (flexion, about +y_i), pi/2 = sideways
  (abduction, about -z_i);
- ``twist`` [rad]: rotation about the humerus long axis from the rest pose, positive =
  internal rotation (about +x_u).
"""

from __future__ import annotations

import numpy as np

from . import frames


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Active rotation by ``angle`` [rad] about the unit ``axis``."""
    import pinocchio as pin

    axis = np.asarray(axis, dtype=float)
    return pin.exp3(axis / np.linalg.norm(axis) * angle)


def shoulder_rotation(rest_R_i_u: np.ndarray, elevation: float, plane: float, twist: float) -> np.ndarray:
    """R_i_u of the humerus raised by ``elevation`` in ``plane`` and twisted by ``twist`` [rad]."""
    axis = np.array([0.0, np.cos(plane), -np.sin(plane)])  # inertial frame
    # Internal rotation of a right arm turns its front (+y_u at rest) towards the body:
    # about -x_u for this frame, so the sign flips here.
    return axis_angle(axis, elevation) @ rest_R_i_u @ frames.rot_x(-twist)


def euler_from_anatomical(
    rest_euler: np.ndarray, elevation: float, plane: float, twist: float, theta2: float
) -> np.ndarray:
    """Seed angles (phi, theta1, psi, theta2) [rad] of an anatomically described pose."""
    rest_R_i_u = frames.R_i_u(*rest_euler[:3])
    R_i_u = shoulder_rotation(rest_R_i_u, elevation, plane, twist)
    R_i_t = R_i_u @ frames.LAMBDA_TU  # LAMBDA_TU is its own inverse
    return np.concatenate([frames.euler_from_rotation(R_i_t), [theta2]])
