"""Compiled restoring force of a held arm: ``Q(q; lambda) = A(q) f - g(q)`` in one call.

The same formula as :func:`pantomime.physics.statics.restoring_force_reference` (the numpy
and Pinocchio path, tested equal to 1e-12 in ``tests/test_kernels.py``): the cords at rest
(no velocity, so no damping) pulling on their links, plus each segment's weight at its
centre of mass, turned into generalised forces ``sum_j J_j^T w_j``. No bone stops: a hold
keeps clear of them. Identification evaluates it about a million times per fit (every
Newton step of every hold's rest pose, and its stiffness), where the numpy path costs
~140 us a call; its derivatives in theta evaluate only the muscles a direction moves
(:func:`static_force_differences`). All SI units; layout of :mod:`pantomime.numerics.kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..manifold_chart import chart_point
from .cords import add_force_at, elastic_force, muscle_forces
from .jit_options import ENTRY, internal
from .kinematics import add_generalized_force, joint_kinematics


@njit(**ENTRY)
def static_force(q, lam, gravity, tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, out_tau):
    """Fill ``out_tau`` (nv,) with the restoring generalised force Q [N m] of the arm held at horn angles ``lam``.

    Args:
        q: configuration (Pinocchio's form). lam: (m,) horn angles [rad].
        gravity: (3,) [m/s^2], inertial frame.
        tree, axes, lp_R, lp_p: :func:`.kinematics.kinematic_tree`.
        mass: (nj,) [kg]; com: (nj, 3) [m] centre of mass in each joint's frame.
        paths: (point_local, point_joint, seg_a, seg_b, seg_muscle) of the muscle layer.
        muscle_params: (slack [m], horn radius [m], stiffness [N/m], toe force [N],
            inverse toe stretch [1/m]), each (m,).
    """
    nv, m = out_tau.shape[0], lam.shape[0]
    R, p, w, vl = joint_kinematics(q, np.zeros(nv), tree, axes, lp_R, lp_p)
    point_local, point_joint, seg_a, seg_b, seg_muscle = paths
    slack, horn, k, toe, inv_toe = muscle_params
    wrench = np.empty((tree.shape[0], 6))
    zeros = np.zeros(m)  # at rest: no stretch rate, so the damping does not act
    muscle_forces(
        R, p, w, vl, point_local, point_joint, seg_a, seg_b, seg_muscle, slack, horn, k, zeros, toe, inv_toe, lam,
        zeros, np.empty((5, m)), wrench,
    )  # fmt: skip
    for j in range(1, tree.shape[0]):  # the segment's weight: a force at its centre of mass
        add_force_at(wrench, R, j, mass[j] * gravity[0], mass[j] * gravity[1], mass[j] * gravity[2], com[j, 0],
                     com[j, 1], com[j, 2])  # fmt: skip
    out_tau[:] = 0.0
    for j in range(1, tree.shape[0]):
        add_generalized_force(j, wrench[j, :3], wrench[j, 3:], tree, axes, R, p, out_tau)


@njit(**ENTRY)
def static_forces(q, lam, gravity, tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, out_tau):
    """:func:`static_force` of many holds: the rows of ``q`` (H, nq), ``lam`` (H, m), ``gravity`` (H, 3).

    ``out_tau``: (H, nv) [N m].

    One call for all the holds of a fit: a Python call of the kernel costs more than its work.
    """
    for i in range(q.shape[0]):
        static_force(q[i], lam[i], gravity[i], tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, out_tau[i])


@njit(**ENTRY)
def static_stiffnesses(q, lam, gravity, layout, step, tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, out_K):
    """The stiffness ``K = -dQ/dq`` [N m/rad] of many holds by central differences of :func:`static_force`.

    ``out_K`` (H, nv, nv): column k is ``-(Q(q (+) step e_k) - Q(q (-) step e_k)) / (2 step)``, the
    poses moved in the configuration's tangent space (``layout``:
    :func:`~pantomime.numerics.manifold_chart.chart_layout`; ``step`` [rad]); the other
    arguments as :func:`static_forces`.
    """
    nv = out_K.shape[1]
    delta = np.zeros(nv)
    moved = np.empty(q.shape[1])
    plus, minus = np.empty(nv), np.empty(nv)
    for i in range(q.shape[0]):
        for k in range(nv):
            delta[k] = step
            chart_point(q[i], delta, layout, moved)
            static_force(moved, lam[i], gravity[i], tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, plus)
            delta[k] = -step
            chart_point(q[i], delta, layout, moved)
            static_force(moved, lam[i], gravity[i], tree, axes, lp_R, lp_p, mass, com, paths, muscle_params, minus)
            delta[k] = 0.0
            for r in range(nv):
                out_K[i, r, k] = -(plus[r] - minus[r]) / (2.0 * step)


@njit(**ENTRY)
def static_force_differences(
    q, lam, tree, axes, lp_R, lp_p, paths, horn, seg_start, plus_points, plus_params, minus_points, minus_params,
    changed, inv_step, out_dQ,
):  # fmt: skip
    """Central differences of :func:`static_force` in theta at many holds: one column per pair of inputs.

    Column c of ``out_dQ`` (H, nv, C) is ``(Q(plus c) - Q(minus c)) * inv_step[c]`` [N m per unit
    of the column's coordinate], with Q evaluated for the muscles ``changed[c]`` (C, m) only: the
    others, and gravity, have the same inputs on both sides and cancel exactly (a column moves
    one or a few muscles, so this is ~m times less work than two whole forces).

    Args:
        q: (H, nq) poses. lam: (H, m) horn angles [rad]. tree, axes, lp_R, lp_p, paths: as
            :func:`static_force` (the paths' point_local is replaced by the columns').
        horn: (m,) horn radii [m]. seg_start: (m + 1,) each muscle's first segment, then the count.
        plus_points, minus_points: (C, P, 3) path points in their joint's frame [m].
        plus_params, minus_params: (C, 4, m) slack [m], stiffness [N/m], toe force [N],
            inverse toe stretch [1/m].
        changed: (C, m) bool. inv_step: (C,) 1 / (the column's two steps) [1 / unit].
    """
    nv, n_col, nj = out_dQ.shape[1], out_dQ.shape[2], tree.shape[0]
    _, point_joint, seg_a, seg_b, _ = paths
    zeros = np.zeros(nv)
    wrench = np.empty((nj, 6))
    tau = np.empty(nv)
    unit = np.empty((seg_a.shape[0], 3))
    for i in range(q.shape[0]):
        R, p, _, _ = joint_kinematics(q[i], zeros, tree, axes, lp_R, lp_p)
        for c in range(n_col):
            wrench[:, :] = 0.0
            moved = False
            for j in range(lam.shape[1]):
                if changed[c, j]:
                    moved = True
                    _add_cord_wrench(j, 1.0, R, p, plus_points[c], plus_params[c], point_joint, seg_a, seg_b,
                                     seg_start, horn[j] * lam[i, j], unit, wrench)  # fmt: skip
                    _add_cord_wrench(j, -1.0, R, p, minus_points[c], minus_params[c], point_joint, seg_a, seg_b,
                                     seg_start, horn[j] * lam[i, j], unit, wrench)  # fmt: skip
            tau[:] = 0.0
            if moved:
                for jj in range(1, nj):
                    add_generalized_force(jj, wrench[jj, :3], wrench[jj, 3:], tree, axes, R, p, tau)
            for r in range(nv):
                out_dQ[i, r, c] = tau[r] * inv_step[c]


@internal
def _add_cord_wrench(j, sign, R, p, point_local, params, point_joint, seg_a, seg_b, seg_start, spooled, unit, wrench):
    """``wrench += sign x`` the wrench of muscle j's cord at rest (as :func:`.cords.muscle_forces` with no rates).

    ``params`` (4, m) as :func:`static_force_differences`; ``spooled`` [m] the horn's take-up,
    radius x angle; ``unit`` (segments, 3) scratch.
    """
    length = 0.0
    for s in range(seg_start[j], seg_start[j + 1]):
        a, b = seg_a[s], seg_b[s]
        xa0, xa1, xa2 = _world(R, p, point_joint[a], point_local[a, 0], point_local[a, 1], point_local[a, 2])
        xb0, xb1, xb2 = _world(R, p, point_joint[b], point_local[b, 0], point_local[b, 1], point_local[b, 2])
        d0, d1, d2 = xb0 - xa0, xb1 - xa1, xb2 - xa2
        segment = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        unit[s, 0], unit[s, 1], unit[s, 2] = d0 / segment, d1 / segment, d2 / segment
        length += segment
    tension = elastic_force(length - params[0, j] + spooled, params[1, j], params[2, j], params[3, j])
    if tension == 0.0:  # slack on this side
        return
    f = sign * tension
    for s in range(seg_start[j], seg_start[j + 1]):
        a, b = seg_a[s], seg_b[s]
        f0, f1, f2 = f * unit[s, 0], f * unit[s, 1], f * unit[s, 2]
        if point_joint[a] != 0:  # the cord pulls point a towards b, and b towards a
            add_force_at(wrench, R, point_joint[a], f0, f1, f2, point_local[a, 0], point_local[a, 1], point_local[a, 2])
        if point_joint[b] != 0:
            add_force_at(wrench, R, point_joint[b], -f0, -f1, -f2, point_local[b, 0], point_local[b, 1],
                         point_local[b, 2])  # fmt: skip


@njit(**ENTRY, inline="always")
def _world(R, p, j, l0, l1, l2):
    """The world position [m] of the point (l0, l1, l2) [m] of joint j's frame (the torso's, 0, is the world's)."""
    if j == 0:
        return l0, l1, l2
    return (
        R[j, 0, 0] * l0 + R[j, 0, 1] * l1 + R[j, 0, 2] * l2 + p[j, 0],
        R[j, 1, 0] * l0 + R[j, 1, 1] * l1 + R[j, 1, 2] * l2 + p[j, 1],
        R[j, 2, 0] * l0 + R[j, 2, 1] * l1 + R[j, 2, 2] * l2 + p[j, 2],
    )
