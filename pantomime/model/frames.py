"""Rotations of the seed's Appendix A and conversions between the two shoulder forms.

Frames (see ``docs/frames.md``):

- ``i`` inertial (= world): x_i up, y_i to the skeleton's right, z_i forward, origin at
  the shoulder centre.
- ``t`` the standard Euler body frame reached by the passive rotations phi about z_i,
  theta1 about x', psi about z'' (A1-A3).
- ``u`` the upper-arm frame, x_u along the humerus towards the elbow (A4).
- ``f`` the forearm frame, x_f along the forearm towards the hand, reached from ``u`` by
  theta2 about z_u at the elbow (A5, A6).

The seed writes *passive* matrices (Lambda maps inertial components to body
components). Here ``R_a_b`` is the *active* rotation whose columns are the axes of frame
``b`` expressed in frame ``a``, so ``R_i_t = Lambda_t^T = Rz(phi) Rx(theta1) Rz(psi)``.
All angles in radians.
"""

from __future__ import annotations

import numpy as np

#: A4: x_u = z_t, y_u = -y_t, z_u = x_t (symmetric, its own inverse, det +1).
LAMBDA_TU = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
LAMBDA_TU.setflags(write=False)


def rot_x(angle: float) -> np.ndarray:
    """Active rotation about x by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> np.ndarray:
    """Active rotation about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def lambda_phi(phi: float) -> np.ndarray:
    """(A1) passive rotation about z_i by phi."""
    return rot_z(phi).T


def lambda_theta1(theta1: float) -> np.ndarray:
    """(A2) passive rotation about x' by theta1."""
    return rot_x(theta1).T


def lambda_psi(psi: float) -> np.ndarray:
    """(A3) passive rotation about z'' by psi."""
    return rot_z(psi).T


def lambda_theta2(theta2: float) -> np.ndarray:
    """(A6) passive rotation about z_u by theta2 (upper-arm to forearm components)."""
    return rot_z(theta2).T


def R_i_t(phi: float, theta1: float, psi: float) -> np.ndarray:
    """Rotation whose columns are the t axes in the inertial frame: Rz(phi) Rx(theta1) Rz(psi)."""
    return rot_z(phi) @ rot_x(theta1) @ rot_z(psi)


def R_i_u(phi: float, theta1: float, psi: float) -> np.ndarray:
    """Upper-arm axes in the inertial frame: (Lambda_tu Lambda_psi Lambda_theta1 Lambda_phi)^T."""
    return R_i_t(phi, theta1, psi) @ LAMBDA_TU


def euler_from_rotation(R_it: np.ndarray) -> np.ndarray:
    """Seed Euler angles (phi, theta1, psi) [rad] of the shoulder rotation R_i_t.

    Returns phi, psi in (-pi, pi] and theta1 in [0, pi]. At theta1 = 0 or pi (the upper
    arm pointing along +/- z_i, gimbal lock) only phi + psi (or phi - psi) is defined;
    psi = 0 is returned there.
    """
    R = np.asarray(R_it, dtype=float)
    theta1 = float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    s1 = np.sin(theta1)
    if s1 > 1e-12:
        # R[:,2] = (sin(phi) s1, -cos(phi) s1, c1); R[2,:] = (s1 sin(psi), s1 cos(psi), c1)
        phi = np.arctan2(R[0, 2], -R[1, 2])
        psi = np.arctan2(R[2, 0], R[2, 1])
    else:
        psi = 0.0
        # Rz(phi) Rx(0 or pi): first column = (cos phi, sin phi, 0)
        phi = np.arctan2(R[1, 0], R[0, 0])
    return np.array([phi, theta1, psi])


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w), Pinocchio's storage order, of a rotation matrix, w >= 0."""
    import pinocchio as pin

    quat = pin.Quaternion(np.asarray(R, dtype=float))
    quat.normalize()
    xyzw = np.array([quat.x, quat.y, quat.z, quat.w])
    return xyzw if xyzw[3] >= 0 else -xyzw


def rotation_from_quaternion(xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion stored (x, y, z, w); the quaternion need not be unit."""
    x, y, z, w = np.asarray(xyzw, dtype=float) / np.linalg.norm(xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def euler_rates_from_body_omega(euler: np.ndarray, omega_t: np.ndarray) -> np.ndarray:
    """Euler-angle rates (phi_dot, theta1_dot, psi_dot) [rad/s] from the t-frame angular velocity.

    Inverts omega_t = (phi_dot s1 s_psi + theta1_dot c_psi,
    phi_dot s1 c_psi - theta1_dot s_psi, phi_dot c1 + psi_dot), the body-frame angular
    velocity of Rz(phi) Rx(theta1) Rz(psi). Singular at sin(theta1) = 0.
    """
    _, theta1, psi = euler
    s1, c1 = np.sin(theta1), np.cos(theta1)
    if abs(s1) < 1e-9:
        raise ValueError("Euler rates are undefined at theta1 = 0 or pi (gimbal lock)")
    wx, wy, wz = omega_t
    sp, cp = np.sin(psi), np.cos(psi)
    phi_dot = (wx * sp + wy * cp) / s1
    theta1_dot = wx * cp - wy * sp
    psi_dot = wz - phi_dot * c1
    return np.array([phi_dot, theta1_dot, psi_dot])


def body_omega_from_euler_rates(euler: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """t-frame angular velocity [rad/s] of Rz(phi) Rx(theta1) Rz(psi) from the Euler rates."""
    _, theta1, psi = euler
    phi_dot, theta1_dot, psi_dot = rates
    s1, c1 = np.sin(theta1), np.cos(theta1)
    sp, cp = np.sin(psi), np.cos(psi)
    return np.array(
        [
            phi_dot * s1 * sp + theta1_dot * cp,
            phi_dot * s1 * cp - theta1_dot * sp,
            phi_dot * c1 + psi_dot,
        ]
    )
