"""Compiled (numba) kernels of the hot path: muscle forces and bone stops in one pass.

These compute exactly what :class:`~pantomime.muscle_layer.MuscleLayer` and
:class:`~pantomime.stops.Stops` compute with numpy (the readable reference, tested equal
to 1e-12 in ``tests/test_kernels.py``); a numpy expression on 3-vectors costs about a
microsecond of interpreter overhead, and one evaluation needs about a hundred of them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def muscle_pass(H, V, point_local, point_joint, seg_a, seg_b, seg_muscle,
                slack, horn, stiffness, damping, lam, lam_rate, out_muscle, out_wrench):
    """Muscle state and joint wrenches.

    Args:
        H: (nj, 4, 4) homogeneous joint placements in the inertial frame.
        V: (nj, 6) joint spatial velocities (linear, angular) in their LOCAL frames.
        point_local: (P, 3) path points in their joint's frame [m]; point_joint (P,) index
            into the joint arrays, -1 for the fixed torso.
        seg_a, seg_b, seg_muscle: segment endpoints and muscle index.
        slack, horn, stiffness, damping, lam, lam_rate: per-muscle arrays (SI).
        out_muscle: (5, m) filled with length, length_rate, stretch, stretch_rate, tension.
        out_wrench: (nj, 6) filled with (force, moment) per joint, LOCAL frame, about
            the joint origin [N, N m].
    """
    R = H[:, :3, :3]
    n_points = point_local.shape[0]
    x = np.empty((n_points, 3))
    xd = np.zeros((n_points, 3))
    for i in range(n_points):
        j = point_joint[i]
        pl = point_local[i]
        if j < 0:
            x[i] = pl
            continue
        w0, w1, w2 = V[j, 3], V[j, 4], V[j, 5]
        lv0 = V[j, 0] + w1 * pl[2] - w2 * pl[1]
        lv1 = V[j, 1] + w2 * pl[0] - w0 * pl[2]
        lv2 = V[j, 2] + w0 * pl[1] - w1 * pl[0]
        for r in range(3):
            x[i, r] = R[j, r, 0] * pl[0] + R[j, r, 1] * pl[1] + R[j, r, 2] * pl[2] + H[j, r, 3]
            xd[i, r] = R[j, r, 0] * lv0 + R[j, r, 1] * lv1 + R[j, r, 2] * lv2
    m = slack.shape[0]
    for k in range(5):
        for j in range(m):
            out_muscle[k, j] = 0.0
    n_seg = seg_a.shape[0]
    unit = np.empty((n_seg, 3))
    for s in range(n_seg):
        a, b = seg_a[s], seg_b[s]
        d0, d1, d2 = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u0, u1, u2 = d0 / length, d1 / length, d2 / length
        unit[s, 0], unit[s, 1], unit[s, 2] = u0, u1, u2
        rate = u0 * (xd[b, 0] - xd[a, 0]) + u1 * (xd[b, 1] - xd[a, 1]) + u2 * (xd[b, 2] - xd[a, 2])
        out_muscle[0, seg_muscle[s]] += length
        out_muscle[1, seg_muscle[s]] += rate
    for j in range(m):
        stretch = out_muscle[0, j] - slack[j] + horn[j] * lam[j]
        stretch_rate = out_muscle[1, j] + horn[j] * lam_rate[j]
        out_muscle[2, j] = stretch
        out_muscle[3, j] = stretch_rate
        tension = 0.0
        if stretch > 0.0:
            tension = stiffness[j] * stretch + damping[j] * stretch_rate
            if tension < 0.0:
                tension = 0.0
        out_muscle[4, j] = tension
    force = np.zeros((n_points, 3))
    for s in range(n_seg):
        f = out_muscle[4, seg_muscle[s]]
        for r in range(3):
            force[seg_a[s], r] += f * unit[s, r]
            force[seg_b[s], r] -= f * unit[s, r]
    for j in range(out_wrench.shape[0]):
        for r in range(6):
            out_wrench[j, r] = 0.0
    for i in range(n_points):
        j = point_joint[i]
        if j < 0:
            continue
        f0 = R[j, 0, 0] * force[i, 0] + R[j, 1, 0] * force[i, 1] + R[j, 2, 0] * force[i, 2]
        f1 = R[j, 0, 1] * force[i, 0] + R[j, 1, 1] * force[i, 1] + R[j, 2, 1] * force[i, 2]
        f2 = R[j, 0, 2] * force[i, 0] + R[j, 1, 2] * force[i, 1] + R[j, 2, 2] * force[i, 2]
        pl = point_local[i]
        out_wrench[j, 0] += f0
        out_wrench[j, 1] += f1
        out_wrench[j, 2] += f2
        out_wrench[j, 3] += pl[1] * f2 - pl[2] * f1
        out_wrench[j, 4] += pl[2] * f0 - pl[0] * f2
        out_wrench[j, 5] += pl[0] * f1 - pl[1] * f0


@njit(cache=True)
def _one_sided(k, c, penetration, rate):
    magnitude = k * penetration + c * rate
    if magnitude < 0.0:
        magnitude = 0.0
    return magnitude, 0.5 * k * penetration * penetration, (magnitude - k * penetration) * rate


@njit(cache=True)
def stops_pass(R_i_u, omega_world, theta2, theta2_dot, R_rest, cone_axis, params, out):
    """Bone-stop torques; same formulas as :meth:`pantomime.stops.Stops.evaluate`.

    params = (k, c, cone_half_angle, twist_lo, twist_hi, elbow_lo, elbow_hi).
    out (9,): shoulder torque (world, 3), elbow torque, penetrations (3), energy, dissipation.
    """
    k, c, half_angle, twist_lo, twist_hi, elbow_lo, elbow_hi = (
        params[0], params[1], params[2], params[3], params[4], params[5], params[6])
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
    cos_alpha = min(1.0, max(-1.0, a0 * x0 + a1 * x1 + a2 * x2))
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
    # twist: quaternion of R_rest^T R_i_u (Shepperd's method)
    Rr = R_rest.T @ R_i_u
    tr = Rr[0, 0] + Rr[1, 1] + Rr[2, 2]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        w, x, y, z = 0.25 * s, (Rr[2, 1] - Rr[1, 2]) / s, (Rr[0, 2] - Rr[2, 0]) / s, (Rr[1, 0] - Rr[0, 1]) / s
    elif Rr[0, 0] > Rr[1, 1] and Rr[0, 0] > Rr[2, 2]:
        s = math.sqrt(1.0 + Rr[0, 0] - Rr[1, 1] - Rr[2, 2]) * 2.0
        w, x, y, z = (Rr[2, 1] - Rr[1, 2]) / s, 0.25 * s, (Rr[0, 1] + Rr[1, 0]) / s, (Rr[0, 2] + Rr[2, 0]) / s
    elif Rr[1, 1] > Rr[2, 2]:
        s = math.sqrt(1.0 + Rr[1, 1] - Rr[0, 0] - Rr[2, 2]) * 2.0
        w, x, y, z = (Rr[0, 2] - Rr[2, 0]) / s, (Rr[0, 1] + Rr[1, 0]) / s, 0.25 * s, (Rr[1, 2] + Rr[2, 1]) / s
    else:
        s = math.sqrt(1.0 + Rr[2, 2] - Rr[0, 0] - Rr[1, 1]) * 2.0
        w, x, y, z = (Rr[1, 0] - Rr[0, 1]) / s, (Rr[0, 2] + Rr[2, 0]) / s, (Rr[1, 2] + Rr[2, 1]) / s, 0.25 * s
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
