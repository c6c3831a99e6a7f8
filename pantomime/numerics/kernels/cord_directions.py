"""Compiled derivatives of the cords' tensions and generalised forces along directions in theta.

At a state the force pass (:func:`.arm_pass.arm_forces`) has just evaluated, with its
kinematics still in the kernel's scratch, this gives for r directions in theta (their
effect on the kernel's inputs: :class:`pantomime.parameters.kernel_directions.KernelDirections`)
the derivatives of every cord's tension T_j [N], of the generalised force of the cords
tau [N m] and, for the servo model, of the horn rates [rad/s]. All analytical (SI units,
world = inertial frame), from the virtual work of the cords::

    tau = -sum_j T_j G_j^T,   G_j = dl_j/dq = sum_{s in j} (J_b - J_a)^T u_s

(l_j the path length, s = (a, b) its segments with unit vector u_s from a to b and
length L_s, J_i = dx_i/dq the world point Jacobian, columns e_k x (x_i - o_k) for the
joint axes e_k above point i). Along a direction, with the stretch s_j = l_j - slack_j +
r_j lambda_j and its rate sd_j = G_j v + r_j lambda_dot_j:

- a path point i of muscle j moved by dp in its joint frame (dx_i = R dp) changes
  ``dl_j = sum_s sigma u_s . dx_i`` (sigma = +1 where i ends s, -1 where it starts it),
  ``d(u_s . (xd_b - xd_a)) = sigma ((P_s dv_s) / L_s + u_s x omega_i) . dx_i`` (P_s = I -
  u_s u_s^T, dv_s = xd_b - xd_a, omega_i the world angular velocity of i's link), and
  ``d g_s[k] = sigma ((P_s (J_b - J_a)[:, k]) / L_s + [k above i] u_s x e_k) . dx_i``;
- the tension law T = F(s; k, toe, inv) + c sd (0 while slack or pushing) has the
  partials T_s = F', T_sd = c, T_k = s, T_c = sd, T_toe = 1 - exp(-s inv),
  T_inv = toe s exp(-s inv); the slack length enters as -T_s;
- the servo model's horn rate depends on the tension at zero horn rate T0 (the load
  factor 1 - T0 r / stall), so ``d lambda_dot = lambda_dot_T0 dT0`` and the final
  tension's rate sees ``r d lambda_dot``.

``tests/sensitivity/test_cord_directions.py`` checks these against central differences
of the force pass with the inputs moved.
"""

from __future__ import annotations

import math

from numba import njit

from .cords import tension_of
from .jit_options import ENTRY, INTERNAL, WITHOUT_WRAPPERS, internal
from .kinematics import REVOLUTE


@njit(**INTERNAL, inline="always")
def joint_axis(R, axes, a, c, n_axes):
    """World direction of joint ``a``'s tangent coordinate ``c`` (the frame of ``R``).

    A revolute joint's axis; a spherical joint's (v its angular velocity in the joint frame)
    c-th axis of the joint frame.
    """
    if n_axes == 1:
        return (
            R[a, 0, 0] * axes[a, 0] + R[a, 0, 1] * axes[a, 1] + R[a, 0, 2] * axes[a, 2],
            R[a, 1, 0] * axes[a, 0] + R[a, 1, 1] * axes[a, 1] + R[a, 1, 2] * axes[a, 2],
            R[a, 2, 0] * axes[a, 0] + R[a, 2, 1] * axes[a, 1] + R[a, 2, 2] * axes[a, 2],
        )
    return R[a, 0, c], R[a, 1, c], R[a, 2, c]


@internal
def point_jacobians(tree, axes, R, p, x, point_joint, out_J):
    """``out_J`` (P, 3, nv): the world velocity [m/s] of every path point per tangent coordinate of q."""
    for i in range(x.shape[0]):
        for r in range(3):
            for k in range(out_J.shape[2]):
                out_J[i, r, k] = 0.0
        x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
        a = point_joint[i]
        while a > 0:
            d0, d1, d2 = x0 - p[a, 0], x1 - p[a, 1], x2 - p[a, 2]
            iv, n_axes = tree[a, 3], (1 if tree[a, 0] == REVOLUTE else 3)
            for c in range(n_axes):
                e0, e1, e2 = joint_axis(R, axes, a, c, n_axes)
                out_J[i, 0, iv + c] = e1 * d2 - e2 * d1
                out_J[i, 1, iv + c] = e2 * d0 - e0 * d2
                out_J[i, 2, iv + c] = e0 * d1 - e1 * d0
            a = tree[a, 1]


@internal
def tension_partials(s, sd, k, c, toe, inv):
    """(active, T_s [N/m], T_sd [N s/m], T_toe [-], T_inv [N m]) of the tension law at stretch s, rate sd.

    ``active`` is 1 where the cord pulls (then T_k = s, T_c = sd), 0 where it is slack or
    its damper would push (the tension is clipped to 0 there: every partial is 0).
    """
    if s <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    decay = math.exp(-s * inv) if toe != 0.0 else 1.0
    elastic = k * s + (toe * (1.0 - decay) if toe != 0.0 else 0.0)
    if elastic + c * sd <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    return 1.0, k + toe * inv * decay, c, 1.0 - decay, toe * s * decay


@internal
def servo_load_slope(command, lam, tension0, horn, gain, speed, stall):
    """d(horn rate)/d(T0) [rad/s per N] of :func:`.cords.servo_rates` (0 where the load factor is clipped)."""
    rate = gain * (command - lam)
    rate = speed if rate > speed else (-speed if rate < -speed else rate)
    load = 1.0 - tension0 * horn / stall
    if rate > 0.0 and 0.0 < load < 1.0:
        return -rate * horn / stall
    return 0.0


@internal
def add_axis_rows(jnt, sigma, u0, u1, u2, tree, axes, R, out):
    """Adds ``sigma (u x e_k)`` to ``out[k]`` for every tangent coordinate k of the joints from ``jnt`` to the torso."""
    a = jnt
    while a > 0:
        iv, n_axes = tree[a, 3], (1 if tree[a, 0] == REVOLUTE else 3)
        for c in range(n_axes):
            e0, e1, e2 = joint_axis(R, axes, a, c, n_axes)
            out[iv + c, 0] += sigma * (u1 * e2 - u2 * e1)
            out[iv + c, 1] += sigma * (u2 * e0 - u0 * e2)
            out[iv + c, 2] += sigma * (u0 * e1 - u1 * e0)
        a = tree[a, 1]


@internal
def point_rows(i, jnt, tree, axes, R, w, x, xd, J, seg_a, seg_b, point_segments, out):
    """``out`` (nv + 2, 3): d(G [nv], l [m], l rate [m/s]) of point i's muscle / d(x_i), x_i world [m].

    Rows 0..nv-1 the muscle's moment arms G, row nv its path length, nv + 1 its length
    rate (the module docstring's formulas, summed over the point's one or two segments);
    ``jnt`` the point's joint.
    """
    nv = J.shape[2]
    for r in range(nv + 2):
        for c in range(3):
            out[r, c] = 0.0
    # world angular velocity of the point's link (the torso's is zero)
    om0 = R[jnt, 0, 0] * w[jnt, 0] + R[jnt, 0, 1] * w[jnt, 1] + R[jnt, 0, 2] * w[jnt, 2]
    om1 = R[jnt, 1, 0] * w[jnt, 0] + R[jnt, 1, 1] * w[jnt, 1] + R[jnt, 1, 2] * w[jnt, 2]
    om2 = R[jnt, 2, 0] * w[jnt, 0] + R[jnt, 2, 1] * w[jnt, 1] + R[jnt, 2, 2] * w[jnt, 2]
    for side in range(2):
        s = point_segments[i, side]
        if s < 0:
            continue
        sigma = 1.0 if side == 0 else -1.0  # side 0: the segment ending at i
        a, b = seg_a[s], seg_b[s]
        d0, d1, d2 = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u0, u1, u2 = d0 / length, d1 / length, d2 / length
        v0, v1, v2 = xd[b, 0] - xd[a, 0], xd[b, 1] - xd[a, 1], xd[b, 2] - xd[a, 2]
        uv = u0 * v0 + u1 * v1 + u2 * v2
        out[nv, 0] += sigma * u0
        out[nv, 1] += sigma * u1
        out[nv, 2] += sigma * u2
        # the unit vector turns (P_s dv / L_s) and the point's velocity turns with its link (u x omega)
        out[nv + 1, 0] += sigma * ((v0 - u0 * uv) / length + u1 * om2 - u2 * om1)
        out[nv + 1, 1] += sigma * ((v1 - u1 * uv) / length + u2 * om0 - u0 * om2)
        out[nv + 1, 2] += sigma * ((v2 - u2 * uv) / length + u0 * om1 - u1 * om0)
        for k in range(nv):
            g0, g1, g2 = J[b, 0, k] - J[a, 0, k], J[b, 1, k] - J[a, 1, k], J[b, 2, k] - J[a, 2, k]
            ug = u0 * g0 + u1 * g1 + u2 * g2
            out[k, 0] += sigma * (g0 - u0 * ug) / length
            out[k, 1] += sigma * (g1 - u1 * ug) / length
            out[k, 2] += sigma * (g2 - u2 * ug) / length
        add_axis_rows(jnt, sigma, u0, u1, u2, tree, axes, R, out)


@internal
def moment_arms(x, J, seg_a, seg_b, seg_muscle, out_G):
    """``out_G`` (m, nv) [m per unit tangent]: G_j = dl_j/dq = sum over j's segments of (J_b - J_a)^T u_s."""
    for j in range(out_G.shape[0]):
        for k in range(out_G.shape[1]):
            out_G[j, k] = 0.0
    for s in range(seg_a.shape[0]):
        a, b, j = seg_a[s], seg_b[s], seg_muscle[s]
        d0, d1, d2 = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u0, u1, u2 = d0 / length, d1 / length, d2 / length
        for k in range(out_G.shape[1]):
            out_G[j, k] += (
                u0 * (J[b, 0, k] - J[a, 0, k]) + u1 * (J[b, 1, k] - J[a, 1, k]) + u2 * (J[b, 2, k] - J[a, 2, k])
            )


@njit(**WITHOUT_WRAPPERS)  # reads the kernel's structref: numba's runtime
def current_moment_arms(k, J, out_G):
    """``out_G`` (m, nv): every cord's G_j = dl_j/dq at the state whose kinematics the kernel's scratch holds.

    ``J`` (P, 3, nv) scratch. For a state :func:`.arm_pass.arm_forces` has just evaluated.
    """
    tree = k.tree
    R, kin, _ = k.work
    nj, n_points = tree.shape[0], J.shape[0]
    x = kin[3 * nj + 4 : 3 * nj + 4 + n_points]
    point_jacobians(tree, k.axes, R, kin[0:nj], x, k.point_joint, J)
    moment_arms(x, J, k.seg_a, k.seg_b, k.seg_muscle, out_G)


@internal
def point_directions(muscle_of, point_joint, moving, points, tension, R, rows, dl, dsd, out_dtau):
    """The moving points' share: ``dl``, ``dsd`` (m, r) and the geometric ``-T_j dG_j`` into ``out_dtau`` (nv, r).

    ``rows`` (P, nv + 2, 3): :func:`point_rows` of every moving point (world), turned here into
    its joint frame (dx = R dp) and contracted with ``points`` (P, 3, r).
    """
    nv, r = out_dtau.shape[0], out_dtau.shape[1]
    for n in range(moving.shape[0]):
        i = moving[n]
        j, jnt = muscle_of[i], point_joint[i]
        T = tension[j]
        for row in range(nv + 2):
            l0, l1, l2 = rows[i, row, 0], rows[i, row, 1], rows[i, row, 2]
            c0 = l0 * R[jnt, 0, 0] + l1 * R[jnt, 1, 0] + l2 * R[jnt, 2, 0]  # d/dp = d/dx R
            c1 = l0 * R[jnt, 0, 1] + l1 * R[jnt, 1, 1] + l2 * R[jnt, 2, 1]
            c2 = l0 * R[jnt, 0, 2] + l1 * R[jnt, 1, 2] + l2 * R[jnt, 2, 2]
            if row < nv:
                for c in range(r):
                    out_dtau[row, c] -= T * (c0 * points[i, 0, c] + c1 * points[i, 1, c] + c2 * points[i, 2, c])
            elif row == nv:
                for c in range(r):
                    dl[j, c] += c0 * points[i, 0, c] + c1 * points[i, 1, c] + c2 * points[i, 2, c]
            else:
                for c in range(r):
                    dsd[j, c] += c0 * points[i, 0, c] + c1 * points[i, 1, c] + c2 * points[i, 2, c]


@internal
def tension_directions(j, s, sd, params, muscle, dl, dsd, dlam_rate, horn_gain, out_dtension):
    """``out_dtension[j]`` (r,) [N per unit]: the law's partials at (s, sd) times the input and geometry changes.

    ``params`` = (k, c, toe, inv) of muscle j; ``muscle`` (5, m, r) the input directions;
    ``horn_gain`` r_j times ``dlam_rate[j]`` enters the stretch rate (0 for ideal servos).
    """
    k, c, toe, inv = params
    active, Ts, Tsd, Ttoe, Tinv = tension_partials(s, sd, k, c, toe, inv)
    if active == 0.0:
        for col in range(out_dtension.shape[1]):
            out_dtension[j, col] = 0.0
        return
    for col in range(out_dtension.shape[1]):
        out_dtension[j, col] = (
            Ts * (dl[j, col] - muscle[0, j, col])
            + Tsd * (dsd[j, col] + horn_gain * dlam_rate[j, col])
            + s * muscle[1, j, col]
            + sd * muscle[2, j, col]
            + Ttoe * muscle[3, j, col]
            + Tinv * muscle[4, j, col]
        )


@njit(**ENTRY)
def cord_directions(k, y, directions, point_segments, scratch, out_dtension, out_dtau, out_dlam_rate):
    """Derivatives along r directions of the cords' tensions, generalised forces and (servo model) horn rates.

    Call right after :func:`.arm_pass.arm_forces` at the state: its scratch holds the
    kinematics and its ``out_muscle`` the cords' state there.

    Args:
        k: the arm's :class:`~.arm_pass.ArmKernelData`.
        y: the state's extra variables (v [rad/s], then lambda [rad] for the servo model).
        directions: (muscle (5, m, r), points (P, 3, r), moving point indices (int64)) of
            :class:`~pantomime.parameters.kernel_directions.KernelDirections`.
        point_segments: (P, 2) int64, the segment ending and the one starting at each point
            (-1: none); its muscle is ``seg_muscle`` of either.
        scratch: (J (P, 3, nv), rows (P, nv + 2, 3), G (m, nv), dl (m, r), dsd (m, r), muscle_of (P,) int64).
        out_dtension: (m, r) [N]; out_dtau: (nv, r) [N m]; out_dlam_rate: (m, r) [rad/s] (zeros for
            ideal servos), per unit of each direction.
    """
    muscle, points, moving = directions
    J, rows, G, dl, dsd, muscle_of = scratch
    tree, axes, seg_a, seg_b = k.tree, k.axes, k.seg_a, k.seg_b
    R, kin, _ = k.work
    out_muscle, params = k.out_muscle, k.muscle_params
    nj, n_points = tree.shape[0], J.shape[0]
    p, w = kin[0:nj], kin[nj : 2 * nj]
    x, xd = kin[3 * nj + 4 : 3 * nj + 4 + n_points], kin[3 * nj + 4 + n_points : 3 * nj + 4 + 2 * n_points]
    point_jacobians(tree, axes, R, p, x, k.point_joint, J)
    moment_arms(x, J, seg_a, seg_b, k.seg_muscle, G)
    dl[:, :] = 0.0
    dsd[:, :] = 0.0
    out_dtau[:, :] = 0.0
    out_dlam_rate[:, :] = 0.0
    for n in range(moving.shape[0]):
        i = moving[n]
        point_rows(i, k.point_joint[i], tree, axes, R, w, x, xd, J, seg_a, seg_b, point_segments, rows[i])
    point_directions(muscle_of, k.point_joint, moving, points, out_muscle[4], R, rows, dl, dsd, out_dtau)
    nv = out_dtau.shape[0]
    for j in range(G.shape[0]):
        s, horn = out_muscle[2, j], params[1, j]
        law = (params[2, j], params[3, j], params[7, j], params[8, j])
        if k.servo_model:  # the horn rate's share first: it follows the tension at zero horn rate
            tension0 = tension_of(s, out_muscle[1, j], law[0], law[1], law[2], law[3])
            tension_directions(j, s, out_muscle[1, j], law, muscle, dl, dsd, out_dlam_rate, 0.0, out_dtension)
            slope = servo_load_slope(out_muscle[7, j], y[nv + j], tension0, horn, params[4, j], params[5, j],
                                     params[6, j])  # fmt: skip
            for c in range(out_dtension.shape[1]):
                out_dlam_rate[j, c] = slope * out_dtension[j, c]
        tension_directions(j, s, out_muscle[3, j], law, muscle, dl, dsd, out_dlam_rate, horn, out_dtension)
        for kk in range(nv):
            g = G[j, kk]
            for c in range(out_dtension.shape[1]):
                out_dtau[kk, c] -= g * out_dtension[j, c]
