"""Compiled forward kinematics of a revolute/spherical tree, generalised forces, energies.

Layout: see :mod:`pantomime.numerics.kernels`. All SI units; world = the inertial frame.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit_options import ENTRY, internal

REVOLUTE, SPHERICAL = 0, 1


@internal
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


@njit(**ENTRY)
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


@internal
def add_generalized_force(j, f_local, m_local, tree, axes, R, p, tau):
    """Tau += J_j^T (f, m): a wrench on joint j's link (LOCAL frame, about its origin)."""
    # every element read once: numba types and lowers each array read on its own (compile time)
    fl0, fl1, fl2 = f_local[0], f_local[1], f_local[2]
    ml0, ml1, ml2 = m_local[0], m_local[1], m_local[2]
    r00, r01, r02 = R[j, 0, 0], R[j, 0, 1], R[j, 0, 2]
    r10, r11, r12 = R[j, 1, 0], R[j, 1, 1], R[j, 1, 2]
    r20, r21, r22 = R[j, 2, 0], R[j, 2, 1], R[j, 2, 2]
    f0 = r00 * fl0 + r01 * fl1 + r02 * fl2  # the wrench in the world frame
    f1 = r10 * fl0 + r11 * fl1 + r12 * fl2
    f2 = r20 * fl0 + r21 * fl1 + r22 * fl2
    m0 = r00 * ml0 + r01 * ml1 + r02 * ml2
    m1 = r10 * ml0 + r11 * ml1 + r12 * ml2
    m2 = r20 * ml0 + r21 * ml1 + r22 * ml2
    pj0, pj1, pj2 = p[j, 0], p[j, 1], p[j, 2]
    a = j
    while a > 0:  # every joint between the link and the torso feels the wrench
        d0, d1, d2 = pj0 - p[a, 0], pj1 - p[a, 1], pj2 - p[a, 2]
        n0 = m0 + d1 * f2 - d2 * f1  # moment about joint a's origin, world frame
        n1 = m1 + d2 * f0 - d0 * f2
        n2 = m2 + d0 * f1 - d1 * f0
        iv = tree[a, 3]
        if tree[a, 0] == REVOLUTE:
            x0, x1, x2 = axes[a, 0], axes[a, 1], axes[a, 2]
            e0 = R[a, 0, 0] * x0 + R[a, 0, 1] * x1 + R[a, 0, 2] * x2
            e1 = R[a, 1, 0] * x0 + R[a, 1, 1] * x1 + R[a, 1, 2] * x2
            e2 = R[a, 2, 0] * x0 + R[a, 2, 1] * x1 + R[a, 2, 2] * x2
            tau[iv] += e0 * n0 + e1 * n1 + e2 * n2
        else:  # spherical: v is the angular velocity in the joint frame
            for c_ in range(3):
                tau[iv + c_] += R[a, 0, c_] * n0 + R[a, 1, c_] * n1 + R[a, 2, c_] * n2
        a = tree[a, 1]


@njit(**ENTRY)
def body_observables(q, v, tree, axes, lp_R, lp_p, mass, com, inertia, gravity, hand_joint, hand_local, out):
    """Hand position [m] (world), kinetic energy [J] and gravitational energy [J] into out (5,).

    mass (nj,) [kg], com (nj, 3) [m] in the joint frame, inertia (nj, 3, 3) [kg m^2] about
    the centre of mass in the joint frame (Pinocchio's ``model.inertias``).
    """
    R, p, w, vl = joint_kinematics(q, v, tree, axes, lp_R, lp_p)
    body_energies(R, p, w, vl, mass, com, inertia, gravity, hand_joint, hand_local, out)


@internal
def body_energies(R, p, w, vl, mass, com, inertia, gravity, hand_joint, hand_local, out):
    """:func:`body_observables` from the joint kinematics (R, p, w, vl) of :func:`forward_kinematics`."""
    h0, h1, h2 = hand_local[0], hand_local[1], hand_local[2]
    for r in range(3):
        out[r] = R[hand_joint, r, 0] * h0 + R[hand_joint, r, 1] * h1 + R[hand_joint, r, 2] * h2 + p[hand_joint, r]
    kinetic = 0.0
    gravitational = 0.0
    for j in range(1, mass.shape[0]):
        c0, c1, c2 = com[j, 0], com[j, 1], com[j, 2]
        w0, w1, w2 = w[j, 0], w[j, 1], w[j, 2]
        vc0 = vl[j, 0] + w1 * c2 - w2 * c1
        vc1 = vl[j, 1] + w2 * c0 - w0 * c2
        vc2 = vl[j, 2] + w0 * c1 - w1 * c0
        rotational = 0.0
        for r in range(3):
            rotational += w[j, r] * (inertia[j, r, 0] * w0 + inertia[j, r, 1] * w1 + inertia[j, r, 2] * w2)
        kinetic += 0.5 * (mass[j] * (vc0 * vc0 + vc1 * vc1 + vc2 * vc2) + rotational)
        for r in range(3):
            x_com = p[j, r] + R[j, r, 0] * c0 + R[j, r, 1] * c1 + R[j, r, 2] * c2
            gravitational -= mass[j] * gravity[r] * x_com
    out[3] = kinetic
    out[4] = gravitational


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
