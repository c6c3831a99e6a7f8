"""Compiled restoring force of a held arm: ``Q(q; lambda) = A(q) f - g(q)`` in one call.

The same formula as :func:`pantomime.physics.statics.restoring_force_reference` (the numpy
and Pinocchio path, tested equal to 1e-12 in ``tests/test_kernels.py``): the cords at rest
(no velocity, so no damping) pulling on their links, plus each segment's weight at its
centre of mass, turned into generalised forces ``sum_j J_j^T w_j``. No bone stops: a hold
keeps clear of them. Identification evaluates it about a million times per fit (the finite
differences of Q in theta at every hold), where the numpy path costs ~140 us a call.
All SI units; layout of :mod:`pantomime.numerics.kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..manifold_chart import chart_point
from .cords import add_force_at, muscle_forces
from .jit_options import ENTRY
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
