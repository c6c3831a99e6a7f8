"""Compiled bone stops: same formulas as :meth:`pantomime.physics.bone_stops.Stops.evaluate` (SI units).

``out`` (9,) of every function here: shoulder torque (world, 3) [N m], elbow torque [N m],
penetrations of the elbow, cone and twist stops [rad], stored energy [J], dissipated power [W].
"""

from __future__ import annotations

import math

from .jit_options import internal


@internal
def one_sided(k, c, penetration, rate, out):
    """Magnitude [N m] of one touching stop; its energy and dissipation are added to ``out[7:9]``."""
    magnitude = k * penetration + c * rate
    if magnitude < 0.0:
        magnitude = 0.0
    out[7] += 0.5 * k * penetration * penetration
    out[8] += (magnitude - k * penetration) * rate
    return magnitude


@internal
def elbow_stop(theta2, theta2_dot, k, c, lo, hi, out):
    """The elbow's two stops at ``lo`` and ``hi`` [rad]: torque on theta2 into ``out[3]``."""
    pen = theta2 - hi
    if pen > 0.0:
        out[3] -= one_sided(k, c, pen, theta2_dot, out)
        out[4] = pen
    pen = lo - theta2
    if pen > 0.0:
        out[3] += one_sided(k, c, pen, -theta2_dot, out)
        out[4] = pen


@internal
def cone_stop(R_i_u, omega_world, cone_axis, k, c, half_angle, out):
    """The humerus (x_u) kept within ``half_angle`` [rad] of ``cone_axis`` (world): torque into ``out[0:3]``."""
    cos_alpha = 0.0
    for r in range(3):
        cos_alpha += cone_axis[r] * R_i_u[r, 0]
    cos_alpha = 1.0 if cos_alpha > 1.0 else (-1.0 if cos_alpha < -1.0 else cos_alpha)
    pen = math.acos(cos_alpha) - half_angle
    if pen <= 0.0:
        return
    a0, a1, a2 = cone_axis[0], cone_axis[1], cone_axis[2]
    x0, x1, x2 = R_i_u[0, 0], R_i_u[1, 0], R_i_u[2, 0]
    n0, n1, n2 = a1 * x2 - a2 * x1, a2 * x0 - a0 * x2, a0 * x1 - a1 * x0  # cone axis x humerus
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
    magnitude = one_sided(k, c, pen, omega_world[0] * n0 + omega_world[1] * n1 + omega_world[2] * n2, out)
    out[0] -= magnitude * n0
    out[1] -= magnitude * n1
    out[2] -= magnitude * n2
    out[5] = pen


@internal
def rest_quaternion(R_rest, R_i_u):
    """Unit quaternion (w, x, y, z), w >= 0, of ``R_rest^T R_i_u`` (Shepperd's method)."""
    # every element read once: numba types and lowers each array read on its own (compile time)
    a00, a01, a02 = R_rest[0, 0], R_rest[0, 1], R_rest[0, 2]
    a10, a11, a12 = R_rest[1, 0], R_rest[1, 1], R_rest[1, 2]
    a20, a21, a22 = R_rest[2, 0], R_rest[2, 1], R_rest[2, 2]
    b00, b01, b02 = R_i_u[0, 0], R_i_u[0, 1], R_i_u[0, 2]
    b10, b11, b12 = R_i_u[1, 0], R_i_u[1, 1], R_i_u[1, 2]
    b20, b21, b22 = R_i_u[2, 0], R_i_u[2, 1], R_i_u[2, 2]
    r00 = a00 * b00 + a10 * b10 + a20 * b20
    r11 = a01 * b01 + a11 * b11 + a21 * b21
    r22 = a02 * b02 + a12 * b12 + a22 * b22
    r01 = a00 * b01 + a10 * b11 + a20 * b21
    r02 = a00 * b02 + a10 * b12 + a20 * b22
    r10 = a01 * b00 + a11 * b10 + a21 * b20
    r12 = a01 * b02 + a11 * b12 + a21 * b22
    r20 = a02 * b00 + a12 * b10 + a22 * b20
    r21 = a02 * b01 + a12 * b11 + a22 * b21
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = math.sqrt(1.0 + r00 - r11 - r22) * 2.0
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = math.sqrt(1.0 + r11 - r00 - r22) * 2.0
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = math.sqrt(1.0 + r22 - r00 - r11) * 2.0
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    if w < 0.0:
        return -w, -x, -y, -z
    return w, x, y, z


@internal
def twist_stop(R_i_u, omega_world, R_rest, k, c, lo, hi, out):
    """Twist about the humerus from the rest pose (swing-twist) kept in [lo, hi] [rad]: torque into ``out[0:3]``."""
    w, x, y, z = rest_quaternion(R_rest, R_i_u)
    nrm = w * w + x * x
    if nrm < 1e-12:
        return  # a half turn of swing: the twist is undefined there
    twist = 2.0 * math.atan2(x, w)
    g1, g2 = (x * y - w * z) / nrm, (w * y + x * z) / nrm  # d(twist)/d(omega, upper-arm frame); g0 = 1
    rate = 0.0
    for r in range(3):  # g . (R_i_u^T omega_world)
        rate += (R_i_u[r, 0] + g1 * R_i_u[r, 1] + g2 * R_i_u[r, 2]) * omega_world[r]
    magnitude = 0.0  # about the humerus, signed
    pen = twist - hi
    if pen > 0.0:
        magnitude -= one_sided(k, c, pen, rate, out)
        out[6] = pen
    pen = lo - twist
    if pen > 0.0:
        magnitude += one_sided(k, c, pen, -rate, out)
        out[6] = pen
    if magnitude != 0.0:
        for r in range(3):
            out[r] += R_i_u[r, 0] * magnitude + R_i_u[r, 1] * (magnitude * g1) + R_i_u[r, 2] * (magnitude * g2)


@internal
def stops_pass(R_i_u, omega_world, theta2, theta2_dot, R_rest, cone_axis, params, out):
    """Bone-stop torques; same formulas as :meth:`pantomime.physics.bone_stops.Stops.evaluate`.

    R_i_u: upper-arm body frame in the world; omega_world [rad/s]; theta2 [rad] and its
    rate [rad/s]; params = (k, c, cone_half_angle, twist_lo, twist_hi, elbow_lo, elbow_hi).
    out (9,): as the module docstring.
    """
    k, c = params[0], params[1]
    for i in range(9):
        out[i] = 0.0
    elbow_stop(theta2, theta2_dot, k, c, params[5], params[6], out)
    cone_stop(R_i_u, omega_world, cone_axis, k, c, params[2], out)
    twist_stop(R_i_u, omega_world, R_rest, k, c, params[3], params[4], out)
