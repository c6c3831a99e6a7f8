"""Compiled (numba) kernels of the hot path: one call evaluates the arm's forces.

These compute exactly what the readable numpy reference computes
(:meth:`~pantomime.muscle_layer.MuscleLayer.state`, ``point_forces``, ``joint_wrenches``,
:meth:`~pantomime.stops.Stops.evaluate`, the external wrenches ``fext`` of
:class:`~pantomime.dynamics.ArmDynamics` with ``reference=True``), tested equal to
1e-12 in ``tests/test_kernels.py``. Why compiled: a numpy expression on 3-vectors costs
about 2 us of interpreter overhead on the target machine and one evaluation of the
equations of motion needs about a hundred of them; the whole pass below takes ~2 us.

Layout shared by the kernels (all SI units):

- ``tree`` (njoints, 4) int64: joint kind (:data:`REVOLUTE`, :data:`SPHERICAL`), parent
  joint, idx_q, idx_v; row 0 is the fixed torso (the universe).
- ``axes`` (njoints, 3): revolute axis in the joint frame; ``lp_R``/``lp_p``: the joint
  placement in its parent's frame (Pinocchio's ``model.jointPlacements``).
- ``R``, ``p``: world orientation and position of every joint frame (``data.oMi``);
  ``w``, ``vl``: angular and linear velocity of every joint frame in its own frame
  (``data.v``, Pinocchio's LOCAL convention).

The equations of motion then need only ``pin.aba(model, data, q, v, tau)``: the external
wrenches are turned into generalised forces here, ``tau = sum_j J_j^T f_j`` (the same
identity ABA applies to ``fext``).

Speed notes. The hot functions allocate nothing (scratch lives in :func:`work_buffers`) and
run without numba's runtime, ``_nrt=False`` (numba's switch for it; it has no public name):
with the runtime, numba counts references to every array a function holds, an atomic
increment and decrement of ~7 ns each, and its pruning pass keeps them in any function that
calls another one; ``arm_forces`` alone held ~40 arrays, ~0.6 us per call. Without the
runtime an allocation or an array copy (``a[:] = b``) does not compile: write loops.
:func:`arm_forces_packed` needs the runtime to read :class:`ArmKernelData`, so each of its
array fields still costs ~15 ns a call: prefer few, larger arrays there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.experimental import structref

REVOLUTE, SPHERICAL = 0, 1
LINEAR, PREVIOUS = 0, 1  # command interpolation (pchip is evaluated in Python)


# ---------------------------------------------------------------------- kinematics
@njit(cache=True)
def forward_kinematics(q, v, tree, axes, lp_R, lp_p, R, p, w, vl):
    """Fill R, p (world placement) and w, vl (LOCAL velocity) of every joint from q, v."""
    # the joint's rotation Rj and its placement in the parent's frame lp_R Rj are scalars:
    # two 3x3 arrays cost two allocations per call, and their stores could alias R for the compiler
    for j in range(1, tree.shape[0]):
        kind, parent, iq, iv = tree[j, 0], tree[j, 1], tree[j, 2], tree[j, 3]
        if kind == REVOLUTE:  # Rodrigues' formula about the unit axis
            e0, e1, e2 = axes[j, 0], axes[j, 1], axes[j, 2]
            c, s = math.cos(q[iq]), math.sin(q[iq])
            t = 1.0 - c
            j00, j01, j02 = c + t * e0 * e0, t * e0 * e1 - s * e2, t * e0 * e2 + s * e1
            j10, j11, j12 = t * e0 * e1 + s * e2, c + t * e1 * e1, t * e1 * e2 - s * e0
            j20, j21, j22 = t * e0 * e2 - s * e1, t * e1 * e2 + s * e0, c + t * e2 * e2
        else:  # unit quaternion (x, y, z, w), Pinocchio's order
            x, y, z, qw = q[iq], q[iq + 1], q[iq + 2], q[iq + 3]
            j00, j01, j02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * qw), 2 * (x * z + y * qw)
            j10, j11, j12 = 2 * (x * y + z * qw), 1 - 2 * (x * x + z * z), 2 * (y * z - x * qw)
            j20, j21, j22 = 2 * (x * z - y * qw), 2 * (y * z + x * qw), 1 - 2 * (x * x + y * y)
        # parent -> joint: (lp_R Rj, lp_p); the joint's motion is a pure rotation
        a0, a1, a2 = lp_R[j, 0, 0], lp_R[j, 0, 1], lp_R[j, 0, 2]
        l00, l01, l02 = a0 * j00 + a1 * j10 + a2 * j20, a0 * j01 + a1 * j11 + a2 * j21, a0 * j02 + a1 * j12 + a2 * j22
        a0, a1, a2 = lp_R[j, 1, 0], lp_R[j, 1, 1], lp_R[j, 1, 2]
        l10, l11, l12 = a0 * j00 + a1 * j10 + a2 * j20, a0 * j01 + a1 * j11 + a2 * j21, a0 * j02 + a1 * j12 + a2 * j22
        a0, a1, a2 = lp_R[j, 2, 0], lp_R[j, 2, 1], lp_R[j, 2, 2]
        l20, l21, l22 = a0 * j00 + a1 * j10 + a2 * j20, a0 * j01 + a1 * j11 + a2 * j21, a0 * j02 + a1 * j12 + a2 * j22
        o0, o1, o2 = lp_p[j, 0], lp_p[j, 1], lp_p[j, 2]
        for r in range(3):
            a0, a1, a2 = R[parent, r, 0], R[parent, r, 1], R[parent, r, 2]
            p[j, r] = p[parent, r] + a0 * o0 + a1 * o1 + a2 * o2
            R[j, r, 0] = a0 * l00 + a1 * l10 + a2 * l20
            R[j, r, 1] = a0 * l01 + a1 * l11 + a2 * l21
            R[j, r, 2] = a0 * l02 + a1 * l12 + a2 * l22
        # velocity: the parent's, carried to the joint frame, plus the joint's own motion
        pw0, pw1, pw2 = w[parent, 0], w[parent, 1], w[parent, 2]
        a0 = vl[parent, 0] + pw1 * o2 - pw2 * o1
        a1 = vl[parent, 1] + pw2 * o0 - pw0 * o2
        a2 = vl[parent, 2] + pw0 * o1 - pw1 * o0
        w0 = l00 * pw0 + l10 * pw1 + l20 * pw2
        w1 = l01 * pw0 + l11 * pw1 + l21 * pw2
        w2 = l02 * pw0 + l12 * pw1 + l22 * pw2
        vl[j, 0] = l00 * a0 + l10 * a1 + l20 * a2
        vl[j, 1] = l01 * a0 + l11 * a1 + l21 * a2
        vl[j, 2] = l02 * a0 + l12 * a1 + l22 * a2
        if kind == REVOLUTE:
            w[j, 0], w[j, 1], w[j, 2] = w0 + axes[j, 0] * v[iv], w1 + axes[j, 1] * v[iv], w2 + axes[j, 2] * v[iv]
        else:
            w[j, 0], w[j, 1], w[j, 2] = w0 + v[iv], w1 + v[iv + 1], w2 + v[iv + 2]


@njit(cache=True)
def joint_kinematics(q, v, tree, axes, lp_R, lp_p):
    """Fresh buffers filled by :func:`forward_kinematics`: (R, p, w, vl) of every joint, universe included."""
    nj = tree.shape[0]
    R = np.zeros((nj, 3, 3))
    for r in range(3):
        R[0, r, r] = 1.0
    p = np.zeros((nj, 3))
    w = np.zeros((nj, 3))
    vl = np.zeros((nj, 3))
    forward_kinematics(q, v, tree, axes, lp_R, lp_p, R, p, w, vl)
    return R, p, w, vl


@njit(cache=True)
def add_generalized_force(j, f_local, m_local, tree, axes, R, p, tau):
    """Tau += J_j^T (f, m): a wrench on joint j's link (LOCAL frame, about its origin)."""
    f0 = R[j, 0, 0] * f_local[0] + R[j, 0, 1] * f_local[1] + R[j, 0, 2] * f_local[2]
    f1 = R[j, 1, 0] * f_local[0] + R[j, 1, 1] * f_local[1] + R[j, 1, 2] * f_local[2]
    f2 = R[j, 2, 0] * f_local[0] + R[j, 2, 1] * f_local[1] + R[j, 2, 2] * f_local[2]
    m0 = R[j, 0, 0] * m_local[0] + R[j, 0, 1] * m_local[1] + R[j, 0, 2] * m_local[2]
    m1 = R[j, 1, 0] * m_local[0] + R[j, 1, 1] * m_local[1] + R[j, 1, 2] * m_local[2]
    m2 = R[j, 2, 0] * m_local[0] + R[j, 2, 1] * m_local[1] + R[j, 2, 2] * m_local[2]
    a = j
    while a > 0:  # every joint between the link and the torso feels the wrench
        d0, d1, d2 = p[j, 0] - p[a, 0], p[j, 1] - p[a, 1], p[j, 2] - p[a, 2]
        n0 = m0 + d1 * f2 - d2 * f1  # moment about joint a's origin, world frame
        n1 = m1 + d2 * f0 - d0 * f2
        n2 = m2 + d0 * f1 - d1 * f0
        iv = tree[a, 3]
        if tree[a, 0] == REVOLUTE:
            e0 = R[a, 0, 0] * axes[a, 0] + R[a, 0, 1] * axes[a, 1] + R[a, 0, 2] * axes[a, 2]
            e1 = R[a, 1, 0] * axes[a, 0] + R[a, 1, 1] * axes[a, 1] + R[a, 1, 2] * axes[a, 2]
            e2 = R[a, 2, 0] * axes[a, 0] + R[a, 2, 1] * axes[a, 1] + R[a, 2, 2] * axes[a, 2]
            tau[iv] += e0 * n0 + e1 * n1 + e2 * n2
        else:  # spherical: v is the angular velocity in the joint frame
            for c_ in range(3):
                tau[iv + c_] += R[a, 0, c_] * n0 + R[a, 1, c_] * n1 + R[a, 2, c_] * n2
        a = tree[a, 1]


# ---------------------------------------------------------------------- muscles
@njit(cache=True)
def muscle_forces(R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle,
                  slack, horn, stiffness, damping, lam, lam_rate, out_muscle, out_wrench):
    """Muscle state and the wrench of the cords on every joint's link.

    Args:
        R, p, w, vl: joint kinematics (module docstring); joint 0 is the fixed torso.
        point_local: (P, 3) path points in their joint's frame [m]; point_joint (P,).
        seg_a, seg_b, seg_muscle: segment endpoints and muscle index.
        slack, horn, stiffness, damping, lam, lam_rate: per-muscle arrays (SI).
        out_muscle: (>= 5, m); rows 0-4 filled with length [m], length rate [m/s],
            stretch [m], stretch rate [m/s], tension [N].
        out_wrench: (njoints, 6) filled with (force, moment) per joint, LOCAL frame, about
            the joint origin [N, N m].
    """
    n_points, n_seg = point_local.shape[0], seg_a.shape[0]
    unit, force = np.empty((n_seg, 3)), np.empty((n_points, 3))
    _muscle_paths(R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle, out_muscle,
                  np.empty((n_points, 3)), np.empty((n_points, 3)), unit)
    _muscle_tension(R, point_local, point_joint, seg_a, seg_b, seg_muscle, slack, horn, stiffness, damping,
                    lam, lam_rate, out_muscle, out_wrench, unit, force)


# The two halves of muscle_forces, in the caller's scratch (allocating it costs ~0.03 us an
# array): the servo model needs the tension twice for one geometry.
@njit(cache=True, _nrt=False)
def _muscle_paths(R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle, out_muscle, x, xd, unit):
    """Rows 0-1 of :func:`muscle_forces`'s ``out_muscle`` (length [m], its rate [m/s]) and ``unit``.

    x, xd: (P, 3) scratch, world position [m] and velocity [m/s] of every point; unit:
    (segments, 3) filled with the unit vector of every segment (from a to b).
    """
    n_points = point_local.shape[0]
    for i in range(n_points):  # (a helper call with array arguments costs ~0.25 us: inlined)
        j = point_joint[i]
        pl0, pl1, pl2 = point_local[i, 0], point_local[i, 1], point_local[i, 2]
        if j == 0:  # on the fixed torso
            x[i, 0], x[i, 1], x[i, 2] = pl0, pl1, pl2
            xd[i, 0], xd[i, 1], xd[i, 2] = 0.0, 0.0, 0.0
            continue
        # scalars, not array reads in the sums: the stores to x could alias R for the compiler
        w0, w1, w2 = w[j, 0], w[j, 1], w[j, 2]
        lv0 = vl[j, 0] + w1 * pl2 - w2 * pl1  # point velocity, joint frame
        lv1 = vl[j, 1] + w2 * pl0 - w0 * pl2
        lv2 = vl[j, 2] + w0 * pl1 - w1 * pl0
        for r in range(3):
            r0, r1, r2 = R[j, r, 0], R[j, r, 1], R[j, r, 2]
            x[i, r] = r0 * pl0 + r1 * pl1 + r2 * pl2 + p[j, r]
            xd[i, r] = r0 * lv0 + r1 * lv1 + r2 * lv2
    out_muscle[0, :] = 0.0
    out_muscle[1, :] = 0.0
    for s in range(seg_a.shape[0]):
        a, b = seg_a[s], seg_b[s]
        d0, d1, d2 = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        u0, u1, u2 = d0 / length, d1 / length, d2 / length
        unit[s, 0], unit[s, 1], unit[s, 2] = u0, u1, u2
        out_muscle[0, seg_muscle[s]] += length
        rate = u0 * (xd[b, 0] - xd[a, 0]) + u1 * (xd[b, 1] - xd[a, 1]) + u2 * (xd[b, 2] - xd[a, 2])
        out_muscle[1, seg_muscle[s]] += rate


@njit(cache=True, _nrt=False)
def _muscle_tension(R, point_local, point_joint, seg_a, seg_b, seg_muscle, slack, horn, stiffness, damping,
                    lam, lam_rate, out_muscle, out_wrench, unit, force):
    """Rows 2-4 of :func:`muscle_forces`'s ``out_muscle`` and ``out_wrench``, from rows 0-1 and ``unit``.

    force: (P, 3) scratch, world force [N] of the cords on every point.
    """
    for j in range(slack.shape[0]):
        stretch = out_muscle[0, j] - slack[j] + horn[j] * lam[j]
        stretch_rate = out_muscle[1, j] + horn[j] * lam_rate[j]
        out_muscle[2, j] = stretch
        out_muscle[3, j] = stretch_rate
        out_muscle[4, j] = tension_of(stretch, stretch_rate, stiffness[j], damping[j])
    force[:, :] = 0.0
    for s in range(seg_a.shape[0]):
        f = out_muscle[4, seg_muscle[s]]
        a, b = seg_a[s], seg_b[s]
        f0, f1, f2 = f * unit[s, 0], f * unit[s, 1], f * unit[s, 2]
        # all loads of a point before its stores: a store to force[a] could alias force[b] for the
        # compiler, which then serialised every += through memory
        force[a, 0], force[a, 1], force[a, 2] = force[a, 0] + f0, force[a, 1] + f1, force[a, 2] + f2
        force[b, 0], force[b, 1], force[b, 2] = force[b, 0] - f0, force[b, 1] - f1, force[b, 2] - f2
    out_wrench[:, :] = 0.0
    for i in range(point_local.shape[0]):
        j = point_joint[i]
        if j == 0:
            continue
        f0 = R[j, 0, 0] * force[i, 0] + R[j, 1, 0] * force[i, 1] + R[j, 2, 0] * force[i, 2]
        f1 = R[j, 0, 1] * force[i, 0] + R[j, 1, 1] * force[i, 1] + R[j, 2, 1] * force[i, 2]
        f2 = R[j, 0, 2] * force[i, 0] + R[j, 1, 2] * force[i, 1] + R[j, 2, 2] * force[i, 2]
        pl0, pl1, pl2 = point_local[i, 0], point_local[i, 1], point_local[i, 2]
        out_wrench[j, 0] += f0
        out_wrench[j, 1] += f1
        out_wrench[j, 2] += f2
        out_wrench[j, 3] += pl1 * f2 - pl2 * f1
        out_wrench[j, 4] += pl2 * f0 - pl0 * f2
        out_wrench[j, 5] += pl0 * f1 - pl1 * f0


@njit(cache=True)
def tension_of(stretch, stretch_rate, k, c):
    """Cord tension [N]: tension only, and nothing while slack."""
    if stretch <= 0.0:
        return 0.0
    return max(0.0, k * stretch + c * stretch_rate)


@njit(cache=True, _nrt=False)
def servo_rates(command, lam, tension, horn, gain, speed, stall_torque, out):
    """Horn rates [rad/s] of the 'servo' model (same formula as :func:`pantomime.servo.servo_rate`)."""
    for j in range(lam.shape[0]):
        rate = min(speed[j], max(-speed[j], gain[j] * (command[j] - lam[j])))
        if rate > 0.0:
            rate *= min(1.0, max(0.0, 1.0 - tension[j] * horn[j] / stall_torque[j]))
        out[j] = rate


# ---------------------------------------------------------------------- commands, gravity
@njit(cache=True, _nrt=False)
def commands(time, segment_time, t, values, mode, out, row):
    """Commanded horn angles [rad] into ``out[row]``, their rates [rad/s] into ``out[row + 1]``.

    Same rules as InstructionSet.value_and_rate. ``segment_time`` NaN means "the interval
    containing ``time``"; mode LINEAR or PREVIOUS.
    """
    n = t.shape[0]
    hold = -1  # the sample held (rate 0), or -1: linear in interval i
    i = 0
    if not math.isnan(segment_time) and n > 1:
        if segment_time < t[0] or segment_time > t[n - 1]:
            hold = 0 if segment_time <= t[0] else n - 1
        else:
            i = min(np.searchsorted(t, segment_time, side="right") - 1, n - 2)
    elif n == 1 or time <= t[0]:
        hold = 0
    elif time >= t[n - 1]:
        hold = n - 1
    else:
        i = np.searchsorted(t, time, side="right") - 1
    if hold < 0 and mode == PREVIOUS:
        hold = i
    if hold >= 0:
        for j in range(values.shape[1]):
            out[row, j] = values[hold, j]
            out[row + 1, j] = 0.0
    else:
        dt = t[i + 1] - t[i]
        for j in range(values.shape[1]):
            rate = (values[i + 1, j] - values[i, j]) / dt
            out[row + 1, j] = rate
            out[row, j] = values[i, j] + rate * (time - t[i])


@njit(cache=True, _nrt=False)
def gravity_at(time, t, g, out):
    """Gravity [m/s^2] at ``time``; same rule as GravityProfile.__call__ (piecewise linear)."""
    n = t.shape[0]
    if n == 1:
        for r in range(3):
            out[r] = g[0, r]
        return
    i = min(max(np.searchsorted(t, time, side="right") - 1, 0), n - 2)
    s = min(1.0, max(0.0, (time - t[i]) / (t[i + 1] - t[i])))
    for r in range(3):
        out[r] = (1.0 - s) * g[i, r] + s * g[i + 1, r]


# ---------------------------------------------------------------------- stops
@njit(cache=True)
def _one_sided(k, c, penetration, rate):
    magnitude = k * penetration + c * rate
    if magnitude < 0.0:
        magnitude = 0.0
    return magnitude, 0.5 * k * penetration * penetration, (magnitude - k * penetration) * rate


@njit(cache=True, _nrt=False)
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


# ---------------------------------------------------------------------- limits of a physical state
STATE_OK, NOT_FINITE, TOO_FAST, OVERSTRETCHED = 0, 1, 2, 3


@njit(cache=True)
def state_check(q, y, nv, stretch, inv_tubing, limits):
    """Which limit the state breaks, :data:`STATE_OK` if none.

    NOT_FINITE: NaN or inf in q or y; TOO_FAST: a velocity ``|y[:nv]|`` beyond limits[0]
    [rad/s]; OVERSTRETCHED: a muscle's stretch [m] times ``inv_tubing`` [1/m] (elongation
    of its tubing) beyond limits[1].
    """
    total = 0.0
    for i in range(q.shape[0]):
        total += q[i]
    for i in range(y.shape[0]):
        total += y[i]
    if not math.isfinite(total):
        return NOT_FINITE
    for i in range(nv):
        if abs(y[i]) > limits[0]:
            return TOO_FAST
    for j in range(stretch.shape[0]):
        if stretch[j] * inv_tubing[j] > limits[1]:
            return OVERSTRETCHED
    return STATE_OK


# ---------------------------------------------------------------------- the whole pass
PCHIP = 2  # command mode: the caller filled the command rows itself


@njit(cache=True, _nrt=False)
def arm_forces(time, segment_time, q, y, out_ydot, tree, axes, lp_R, lp_p,
               point_local, point_joint, seg_a, seg_b, seg_muscle, muscle_params,
               command_t, command_values, command_mode, servo_model, gravity_t, gravity_g,
               stop_R_rest, stop_cone_axis, stop_params, upper_arm_R, shoulder, damping,
               out_tau, out_muscle, out_stops, out_g, work):
    """Everything of one evaluation of the equations of motion except ABA itself.

    Same physics as ``ArmDynamics(reference=True)``: commands -> horn angles (and, for the
    servo model, their slew rate) -> muscle state and cord wrenches -> bone stops and
    bursa friction -> generalised forces ``tau`` and the energy-quadrature rates.

    Args:
        time, segment_time: [s]; segment_time NaN = the interval containing ``time``.
        q, y: configuration and extra state (``y[:nv]`` = v).
        out_ydot: d(y)/dt; the entries from nv on are filled (ABA gives the first nv).
        tree, axes, lp_R, lp_p: the kinematic tree (module docstring).
        point_local, point_joint, seg_a, seg_b, seg_muscle: muscle paths.
        muscle_params: (7, m) cord slack length [m], horn radius [m], stiffness [N/m],
            damping [N s/m], servo gain [1/s], speed [rad/s], stall torque [N m].
        command_t, command_values, command_mode: the instruction set (LINEAR, PREVIOUS
            or PCHIP: then rows 7 and 8 of ``out_muscle`` are already filled).
        servo_model: False = ideal (lambda = command), True = servo (lambda in y).
        gravity_t, gravity_g: gravity profile samples [s], [m/s^2].
        stop_R_rest, stop_cone_axis, stop_params: bone stops (:func:`stops_pass`).
        upper_arm_R: upper-arm body frame in the shoulder joint frame; shoulder: its joint.
        damping: (shoulder bursa, elbow) friction [N m s/rad].
        out_tau: (nv,) generalised forces [N m].
        out_muscle: (9, m) rows of :func:`muscle_forces`, then lambda [rad], its rate
            [rad/s], command [rad], command rate [rad/s].
        out_stops: (9,) as :func:`stops_pass`. out_g: (3,) gravity [m/s^2].
        work: scratch buffers from :func:`work_buffers` (overwritten).
    """
    nj = tree.shape[0]
    nv = out_tau.shape[0]
    m = muscle_params.shape[1]
    v = y[:nv]
    # scratch held by the caller (a dozen small allocations cost ~0.4 us per call); the
    # 3-vectors share one array: every array argument costs ~15 ns in arm_forces_packed
    R, rows, wrench = work
    n_points, n_seg = point_local.shape[0], seg_a.shape[0]
    p, w, vl = rows[0:nj], rows[nj:2 * nj], rows[2 * nj:3 * nj]
    a = 3 * nj
    x, xd, force = rows[a:a + n_points], rows[a + n_points:a + 2 * n_points], rows[a + 2 * n_points:a + 3 * n_points]
    a += 3 * n_points
    unit, R_i_u, omega_world = rows[a:a + n_seg], rows[a + n_seg:a + n_seg + 3], rows[a + n_seg + 3]
    forward_kinematics(q, v, tree, axes, lp_R, lp_p, R, p, w, vl)
    gravity_at(time, gravity_t, gravity_g, out_g)
    if command_mode != PCHIP:
        commands(time, segment_time, command_t, command_values, command_mode, out_muscle, 7)
    slack, horn, k, c = muscle_params[0], muscle_params[1], muscle_params[2], muscle_params[3]
    _muscle_paths(R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle, out_muscle, x, xd, unit)
    lam, lam_rate = out_muscle[5], out_muscle[6]
    if servo_model:  # the slew rate depends on the tension (taken at zero horn rate)
        for j in range(m):  # (loops: array copies need numba's runtime)
            lam[j] = y[nv + j]
            lam_rate[j] = 0.0
        _muscle_tension(R, point_local, point_joint, seg_a, seg_b, seg_muscle, slack, horn, k, c,
                        lam, lam_rate, out_muscle, wrench, unit, force)
        servo_rates(out_muscle[7], lam, out_muscle[4], horn, muscle_params[4], muscle_params[5],
                    muscle_params[6], lam_rate)
    else:
        for j in range(m):
            lam[j] = out_muscle[7, j]
            lam_rate[j] = out_muscle[8, j]
    _muscle_tension(R, point_local, point_joint, seg_a, seg_b, seg_muscle, slack, horn, k, c,
                    lam, lam_rate, out_muscle, wrench, unit, force)
    # bone stops and bursa friction act on the upper arm as a torque
    Rs = R[shoulder]
    # R_i_u: upper-arm body frame in the world (explicit: BLAS calls cost ~1 us)
    for r in range(3):
        omega_world[r] = Rs[r, 0] * w[shoulder, 0] + Rs[r, 1] * w[shoulder, 1] + Rs[r, 2] * w[shoulder, 2]
        for c_ in range(3):
            R_i_u[r, c_] = Rs[r, 0] * upper_arm_R[0, c_] + Rs[r, 1] * upper_arm_R[1, c_] + Rs[r, 2] * upper_arm_R[2, c_]
    stops_pass(R_i_u, omega_world, q[q.shape[0] - 1], v[nv - 1], stop_R_rest, stop_cone_axis,
               stop_params, out_stops)
    for r in range(3):
        torque = out_stops[r] - damping[0] * omega_world[r]
        wrench[shoulder, 3] += Rs[r, 0] * torque
        wrench[shoulder, 4] += Rs[r, 1] * torque
        wrench[shoulder, 5] += Rs[r, 2] * torque
    out_tau[:] = 0.0
    for j in range(1, nj):
        add_generalized_force(j, wrench[j, :3], wrench[j, 3:], tree, axes, R, p, out_tau)
    out_tau[nv - 1] += out_stops[3] - damping[1] * v[nv - 1]
    # energy quadratures: servo work, and the damper share of the tension (the elastic
    # share k*stretch is stored, not lost), bursa and elbow friction, stop dampers
    servo_power = 0.0
    muscle_loss = 0.0
    for j in range(m):
        tension = out_muscle[4, j]
        servo_power += tension * horn[j] * lam_rate[j]
        muscle_loss += (tension - k[j] * max(out_muscle[2, j], 0.0)) * out_muscle[3, j]
    ws = w[shoulder]
    friction_loss = damping[1] * v[nv - 1] ** 2 + damping[0] * (ws[0] ** 2 + ws[1] ** 2 + ws[2] ** 2)
    if servo_model:
        for j in range(m):
            out_ydot[nv + j] = lam_rate[j]
    n = out_ydot.shape[0]
    out_ydot[n - 2] = servo_power
    out_ydot[n - 1] = muscle_loss + friction_loss + out_stops[8]


#: fields of :class:`ArmKernelData`, in the order of :func:`arm_forces`'s arguments after out_ydot
ARM_FIELDS = (
    "tree", "axes", "lp_R", "lp_p", "point_local", "point_joint", "seg_a", "seg_b", "seg_muscle",
    "muscle_params", "command_t", "command_values", "command_mode", "servo_model", "gravity_t",
    "gravity_g", "stop_R_rest", "stop_cone_axis", "stop_params", "upper_arm_R", "shoulder", "damping",
    "out_tau", "out_muscle", "out_stops", "out_g", "work", "inv_tubing", "limits",
)


def work_buffers(njoints, n_points, n_segments):
    """Scratch buffers of :func:`arm_forces` (its ``work``), allocated once per arm.

    (R, rows, wrench): R (njoints, 3, 3) joint orientations (row 0, the universe, is set
    here and never written), wrench (njoints, 6), and rows of 3-vectors, one after the
    other: p, w, vl (njoints each, module docstring), x, xd, force (n_points each, see
    :func:`_muscle_paths`), unit (n_segments), R_i_u (3), omega_world (1).
    """
    R = np.zeros((njoints, 3, 3))
    R[0] = np.eye(3)
    return R, np.zeros((3 * njoints + 3 * n_points + n_segments + 4, 3)), np.zeros((njoints, 6))


@structref.register
class ArmKernelDataType(types.StructRef):
    """Numba type of :class:`ArmKernelData`."""

    def preprocess_fields(self, fields):
        """Plain (non-literal) field types, so every arm shares one compiled type."""
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class ArmKernelData(structref.StructRefProxy):
    """The constant inputs and the output and scratch buffers of :func:`arm_forces`, as one object.

    Why: the numba dispatcher costs about 0.15 us per argument here; passing these
    arrays one by one cost 4-5 us per evaluation, one object costs one argument. Fields
    are :data:`ARM_FIELDS` (documented at :func:`arm_forces`), then ``inv_tubing`` and
    ``limits`` of :func:`state_check`.
    """


structref.define_proxy(ArmKernelData, ArmKernelDataType, list(ARM_FIELDS))


@njit(cache=True)
def new_kernel_data(tree, axes, lp_R, lp_p, point_local, point_joint, seg_a, seg_b, seg_muscle,
                    muscle_params, command_t, command_values, command_mode, servo_model, gravity_t,
                    gravity_g, stop_R_rest, stop_cone_axis, stop_params, upper_arm_R, shoulder, damping,
                    out_tau, out_muscle, out_stops, out_g, work, inv_tubing, limits):
    """An :class:`ArmKernelData` (fields :data:`ARM_FIELDS`), built by a cached compiled function.

    Why: ``ArmKernelData(...)`` compiles its constructor in every process (~0.7 s; numba
    does not cache it); this one is compiled once and loaded from numba's cache.
    """
    return ArmKernelData(tree, axes, lp_R, lp_p, point_local, point_joint, seg_a, seg_b, seg_muscle,
                         muscle_params, command_t, command_values, command_mode, servo_model, gravity_t,
                         gravity_g, stop_R_rest, stop_cone_axis, stop_params, upper_arm_R, shoulder, damping,
                         out_tau, out_muscle, out_stops, out_g, work, inv_tubing, limits)


@njit(cache=True)
def arm_forces_packed(time, segment_time, q, y, out_ydot, k):
    """:func:`arm_forces` with its constant inputs and buffers in one :class:`ArmKernelData`."""
    arm_forces(time, segment_time, q, y, out_ydot, k.tree, k.axes, k.lp_R, k.lp_p, k.point_local,
               k.point_joint, k.seg_a, k.seg_b, k.seg_muscle, k.muscle_params, k.command_t,
               k.command_values, k.command_mode, k.servo_model, k.gravity_t, k.gravity_g,
               k.stop_R_rest, k.stop_cone_axis, k.stop_params, k.upper_arm_R, k.shoulder, k.damping,
               k.out_tau, k.out_muscle, k.out_stops, k.out_g, k.work)


@njit(cache=True)
def body_observables(q, v, tree, axes, lp_R, lp_p, mass, com, inertia, gravity, hand_joint, hand_local, out):
    """Hand position [m] (world), kinetic energy [J] and gravitational energy [J] into out (5,).

    mass (nj,) [kg], com (nj, 3) [m] in the joint frame, inertia (nj, 3, 3) [kg m^2] about
    the centre of mass in the joint frame (Pinocchio's ``model.inertias``).
    """
    nj = tree.shape[0]
    R, p, w, vl = joint_kinematics(q, v, tree, axes, lp_R, lp_p)
    for r in range(3):
        out[r] = R[hand_joint, r, 0] * hand_local[0] + R[hand_joint, r, 1] * hand_local[1] + \
            R[hand_joint, r, 2] * hand_local[2] + p[hand_joint, r]
    kinetic = 0.0
    gravitational = 0.0
    for j in range(1, nj):
        c = com[j]
        wj = w[j]
        vc0 = vl[j, 0] + wj[1] * c[2] - wj[2] * c[1]
        vc1 = vl[j, 1] + wj[2] * c[0] - wj[0] * c[2]
        vc2 = vl[j, 2] + wj[0] * c[1] - wj[1] * c[0]
        rotational = 0.0
        for r in range(3):
            rotational += wj[r] * (inertia[j, r, 0] * wj[0] + inertia[j, r, 1] * wj[1] + inertia[j, r, 2] * wj[2])
        kinetic += 0.5 * (mass[j] * (vc0 * vc0 + vc1 * vc1 + vc2 * vc2) + rotational)
        for r in range(3):
            x_com = p[j, r] + R[j, r, 0] * c[0] + R[j, r, 1] * c[1] + R[j, r, 2] * c[2]
            gravitational -= mass[j] * gravity[r] * x_com
    out[3] = kinetic
    out[4] = gravitational


@njit(cache=True)
def observe_batch(t, q, y, k, mass, com, inertia, hand_joint, hand_local, out_muscle, out_stops, out_body):
    """:func:`arm_forces` and :func:`body_observables` at N samples (no segment time).

    out_muscle (N, 4, m): lambda [rad], tension [N], stretch [m], length [m];
    out_stops (N, 9) as :func:`stops_pass`; out_body (N, 5) as :func:`body_observables`.
    """
    nv = k.out_tau.shape[0]
    ydot = np.empty(y.shape[1])
    for i in range(t.shape[0]):
        arm_forces_packed(t[i], np.nan, q[i], y[i], ydot, k)
        body_observables(q[i], y[i, :nv], k.tree, k.axes, k.lp_R, k.lp_p, mass, com, inertia, k.out_g,
                         hand_joint, hand_local, out_body[i])
        for r, row in enumerate((5, 4, 2, 0)):
            out_muscle[i, r] = k.out_muscle[row]
        out_stops[i] = k.out_stops


def kinematic_tree(model):
    """(tree, axes, lp_R, lp_p) arrays of a Pinocchio model, for the kernels.

    Raises:
        NotImplementedError: a joint other than revolute (RX, RY, RZ, unaligned) or
            spherical; use ``ArmDynamics(reference=True)`` for such a model.
    """
    nj = model.njoints
    tree = np.zeros((nj, 4), dtype=np.int64)
    axes = np.zeros((nj, 3))
    lp_R = np.zeros((nj, 3, 3))
    lp_p = np.zeros((nj, 3))
    lp_R[0] = np.eye(3)
    fixed_axes = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}
    for j in range(1, nj):
        joint = model.joints[j]
        name = joint.shortname()
        if name in fixed_axes:
            tree[j, 0], axes[j] = REVOLUTE, fixed_axes[name]
        elif name == "JointModelRevoluteUnaligned":
            tree[j, 0], axes[j] = REVOLUTE, np.asarray(joint.extract().axis, dtype=float)
        elif name == "JointModelSpherical":
            tree[j, 0] = SPHERICAL
        else:
            raise NotImplementedError(
                f"joint {j} ({model.names[j]}) is a {name}; the compiled kernels handle revolute and "
                "spherical joints (use reference=True for other models)"
            )
        tree[j, 1:] = model.parents[j], joint.idx_q, joint.idx_v
        lp_R[j] = model.jointPlacements[j].rotation
        lp_p[j] = model.jointPlacements[j].translation
    return tree, axes, lp_R, lp_p
