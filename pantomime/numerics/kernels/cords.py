"""Compiled muscle-tendon cords: path lengths and rates, Kelvin-Voigt tensions, wrenches, servo slew.

Same formulas as :class:`~pantomime.physics.muscle_layer.MuscleLayer`, :mod:`pantomime.model.tubing`
and :func:`pantomime.physics.servo.servo_rate` (tested equal to 1e-12). All SI units. The tubing law
of each muscle is three numbers: stiffness k [N/m], toe force [N] and the inverse toe stretch [1/m]
(toe force 0 is Hooke's law k * stretch, evaluated without the exponential).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit_options import ENTRY, internal


@njit(**ENTRY)
def muscle_forces(
    R,
    p,
    w,
    vl,
    point_local,
    point_joint,
    seg_a,
    seg_b,
    seg_muscle,
    slack,
    horn,
    stiffness,
    damping,
    toe_force,
    inv_toe_stretch,
    lam,
    lam_rate,
    out_muscle,
    out_wrench,
):
    """Muscle state and the wrench of the cords on every joint's link.

    Args:
        R, p, w, vl: joint kinematics (module docstring); joint 0 is the fixed torso.
        point_local: (P, 3) path points in their joint's frame [m]; point_joint (P,).
        seg_a, seg_b, seg_muscle: segment endpoints and muscle index.
        slack, horn, stiffness, damping, toe_force, inv_toe_stretch, lam, lam_rate: per-muscle
            arrays (SI; the tubing law as in :func:`elastic_force`).
        out_muscle: (>= 5, m); rows 0-4 filled with length [m], length rate [m/s],
            stretch [m], stretch rate [m/s], tension [N].
        out_wrench: (njoints, 6) filled with (force, moment) per joint, LOCAL frame, about
            the joint origin [N, N m].
    """
    n_points, n_seg = point_local.shape[0], seg_a.shape[0]
    unit, force = np.empty((n_seg, 3)), np.empty((n_points, 3))
    muscle_paths(
        R,
        p,
        w,
        vl,
        point_local,
        point_joint,
        seg_a,
        seg_b,
        seg_muscle,
        out_muscle,
        np.empty((n_points, 3)),
        np.empty((n_points, 3)),
        unit,
    )
    muscle_tension(
        R,
        point_local,
        point_joint,
        seg_a,
        seg_b,
        seg_muscle,
        slack,
        horn,
        stiffness,
        damping,
        toe_force,
        inv_toe_stretch,
        lam,
        lam_rate,
        out_muscle,
        out_wrench,
        unit,
        force,
    )


# The two halves of muscle_forces, in the caller's scratch (allocating it costs ~0.03 us an
# array): the servo model needs the tension twice for one geometry.
@internal
def muscle_paths(R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle, out_muscle, x, xd, unit):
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


@internal
def muscle_tension(
    R,
    point_local,
    point_joint,
    seg_a,
    seg_b,
    seg_muscle,
    slack,
    horn,
    stiffness,
    damping,
    toe_force,
    inv_toe_stretch,
    lam,
    lam_rate,
    out_muscle,
    out_wrench,
    unit,
    force,
):
    """Rows 2-4 of :func:`muscle_forces`'s ``out_muscle`` and ``out_wrench``, from rows 0-1 and ``unit``.

    force: (P, 3) scratch, world force [N] of the cords on every point.
    """
    for j in range(slack.shape[0]):
        stretch = out_muscle[0, j] - slack[j] + horn[j] * lam[j]
        stretch_rate = out_muscle[1, j] + horn[j] * lam_rate[j]
        out_muscle[2, j] = stretch
        out_muscle[3, j] = stretch_rate
        out_muscle[4, j] = tension_of(stretch, stretch_rate, stiffness[j], damping[j], toe_force[j], inv_toe_stretch[j])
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
        # (each element read once: compile time)
        add_force_at(out_wrench, R, j, force[i, 0], force[i, 1], force[i, 2], point_local[i, 0], point_local[i, 1],
                     point_local[i, 2])  # fmt: skip


@njit(**ENTRY, inline="always")
def add_force_at(wrench, R, j, g0, g1, g2, p0, p1, p2):
    """``wrench[j] += (f, p x f)``: the world force (g0, g1, g2) [N] at the point p [m] of joint j's frame.

    f = R[j]^T g is the force in the joint's frame (LOCAL), the moment about its origin.
    """
    f0 = R[j, 0, 0] * g0 + R[j, 1, 0] * g1 + R[j, 2, 0] * g2
    f1 = R[j, 0, 1] * g0 + R[j, 1, 1] * g1 + R[j, 2, 1] * g2
    f2 = R[j, 0, 2] * g0 + R[j, 1, 2] * g1 + R[j, 2, 2] * g2
    wrench[j, 0] += f0
    wrench[j, 1] += f1
    wrench[j, 2] += f2
    wrench[j, 3] += p1 * f2 - p2 * f1
    wrench[j, 4] += p2 * f0 - p0 * f2
    wrench[j, 5] += p0 * f1 - p1 * f0


@njit(**ENTRY, inline="always")
def elastic_force(stretch, k, toe_force, inv_toe_stretch):
    """Elastic force [N] of the tubing law (:func:`pantomime.model.tubing.laws_force`); 0 while slack."""
    if stretch <= 0.0:
        return 0.0
    return elastic_extension(stretch, k, toe_force, inv_toe_stretch)


@njit(**ENTRY, inline="always")
def elastic_extension(stretch, k, toe_force, inv_toe_stretch):
    """The tubing law's taut branch [N] at any stretch [m], negative ones too (the law is 0 there)."""
    f = k * stretch
    if toe_force != 0.0:  # Hooke's law skips the exponential
        f += toe_force * -math.expm1(-stretch * inv_toe_stretch)
    return f


@njit(**ENTRY, inline="always")
def tension_of(stretch, stretch_rate, k, c, toe_force, inv_toe_stretch):
    """Cord tension [N]: elastic force plus damping, tension only, and nothing while slack."""
    if stretch <= 0.0:
        return 0.0
    tension = elastic_force(stretch, k, toe_force, inv_toe_stretch) + c * stretch_rate
    return tension if tension > 0.0 else 0.0  # (no builtin max: each use compiles an overload)


@internal
def servo_rates(command, lam, tension, horn, gain, speed, stall_torque, out):
    """Horn rates [rad/s] of the 'servo' model (same formula as :func:`pantomime.physics.servo.servo_rate`)."""
    for j in range(lam.shape[0]):
        rate = gain[j] * (command[j] - lam[j])
        rate = speed[j] if rate > speed[j] else (-speed[j] if rate < -speed[j] else rate)
        if rate > 0.0:
            load = 1.0 - tension[j] * horn[j] / stall_torque[j]
            rate *= 1.0 if load > 1.0 else (0.0 if load < 0.0 else load)
        out[j] = rate
