"""Compiled bone stops: same formulas as :meth:`pantomime.physics.bone_stops.Stops.evaluate` (SI units)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def _one_sided(k, c, penetration, rate):
    magnitude = k * penetration + c * rate
    if magnitude < 0.0:
        magnitude = 0.0
    return magnitude, 0.5 * k * penetration * penetration, (magnitude - k * penetration) * rate


@njit(cache=True, _nrt=False, inline="always")
def stops_pass(R_i_u, omega_world, theta2, theta2_dot, R_rest, cone_axis, params, out):
    """Bone-stop torques; same formulas as :meth:`pantomime.physics.bone_stops.Stops.evaluate`.

    params = (k, c, cone_half_angle, twist_lo, twist_hi, elbow_lo, elbow_hi).
    out (9,): shoulder torque (world, 3), elbow torque, penetrations (3), energy, dissipation.
    """
    k, c, half_angle, twist_lo, twist_hi, elbow_lo, elbow_hi = (
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
    )
    for i in range(9):
        out[i] = 0.0
    # elbow
    pen = theta2 - elbow_hi
    if pen > 0.0:
        mag, e, d = _one_sided(k, c, pen, theta2_dot)
        out[3] -= mag
        out[4] = pen
        out[7] += e
        out[8] += d
    pen = elbow_lo - theta2
    if pen > 0.0:
        mag, e, d = _one_sided(k, c, pen, -theta2_dot)
        out[3] += mag
        out[4] = pen
        out[7] += e
        out[8] += d
    # cone
    x0, x1, x2 = R_i_u[0, 0], R_i_u[1, 0], R_i_u[2, 0]
    a0, a1, a2 = cone_axis[0], cone_axis[1], cone_axis[2]
    cos_alpha = a0 * x0 + a1 * x1 + a2 * x2
    cos_alpha = 1.0 if cos_alpha > 1.0 else (-1.0 if cos_alpha < -1.0 else cos_alpha)
    pen = math.acos(cos_alpha) - half_angle
    if pen > 0.0:
        n0, n1, n2 = a1 * x2 - a2 * x1, a2 * x0 - a0 * x2, a0 * x1 - a1 * x0
        norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        n0, n1, n2 = n0 / norm, n1 / norm, n2 / norm
        mag, e, d = _one_sided(k, c, pen, omega_world[0] * n0 + omega_world[1] * n1 + omega_world[2] * n2)
        out[0] -= mag * n0
        out[1] -= mag * n1
        out[2] -= mag * n2
        out[5] = pen
        out[7] += e
        out[8] += d
    # twist: quaternion of Rr = R_rest^T R_i_u (Shepperd's method); Rr in scalars (an array costs an allocation)
    a0, a1, a2 = R_rest[0, 0], R_rest[1, 0], R_rest[2, 0]
    r00 = a0 * R_i_u[0, 0] + a1 * R_i_u[1, 0] + a2 * R_i_u[2, 0]
    r01 = a0 * R_i_u[0, 1] + a1 * R_i_u[1, 1] + a2 * R_i_u[2, 1]
    r02 = a0 * R_i_u[0, 2] + a1 * R_i_u[1, 2] + a2 * R_i_u[2, 2]
    a0, a1, a2 = R_rest[0, 1], R_rest[1, 1], R_rest[2, 1]
    r10 = a0 * R_i_u[0, 0] + a1 * R_i_u[1, 0] + a2 * R_i_u[2, 0]
    r11 = a0 * R_i_u[0, 1] + a1 * R_i_u[1, 1] + a2 * R_i_u[2, 1]
    r12 = a0 * R_i_u[0, 2] + a1 * R_i_u[1, 2] + a2 * R_i_u[2, 2]
    a0, a1, a2 = R_rest[0, 2], R_rest[1, 2], R_rest[2, 2]
    r20 = a0 * R_i_u[0, 0] + a1 * R_i_u[1, 0] + a2 * R_i_u[2, 0]
    r21 = a0 * R_i_u[0, 1] + a1 * R_i_u[1, 1] + a2 * R_i_u[2, 1]
    r22 = a0 * R_i_u[0, 2] + a1 * R_i_u[1, 2] + a2 * R_i_u[2, 2]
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
        w, x, y, z = -w, -x, -y, -z
    nrm = w * w + x * x
    if nrm < 1e-12:
        return
    twist = 2.0 * math.atan2(x, w)
    g0, g1, g2 = 1.0, (x * y - w * z) / nrm, (w * y + x * z) / nrm
    ou0 = R_i_u[0, 0] * omega_world[0] + R_i_u[1, 0] * omega_world[1] + R_i_u[2, 0] * omega_world[2]
    ou1 = R_i_u[0, 1] * omega_world[0] + R_i_u[1, 1] * omega_world[1] + R_i_u[2, 1] * omega_world[2]
    ou2 = R_i_u[0, 2] * omega_world[0] + R_i_u[1, 2] * omega_world[1] + R_i_u[2, 2] * omega_world[2]
    rate = g0 * ou0 + g1 * ou1 + g2 * ou2
    for pen, pen_rate, sign in ((twist - twist_hi, rate, -1.0), (twist_lo - twist, -rate, 1.0)):
        if pen > 0.0:
            mag, e, d = _one_sided(k, c, pen, pen_rate)
            b0, b1, b2 = sign * mag * g0, sign * mag * g1, sign * mag * g2
            for r in range(3):
                out[r] += R_i_u[r, 0] * b0 + R_i_u[r, 1] * b1 + R_i_u[r, 2] * b2
            out[6] = pen
            out[7] += e
            out[8] += d
