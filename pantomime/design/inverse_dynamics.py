"""Inverse dynamics: the joint torques the muscles must supply along a joint path.

``tau = RNEA(q, v, a)`` under the gravity setting at each time (Pinocchio's recursive
Newton-Euler algorithm), plus what the bursa friction takes away: the muscles must
also overcome ``-d omega`` on the upper arm and ``-d theta2_dot`` at the elbow
(:func:`pantomime.physics.dynamics.joint_damping`), so ``tau_muscles = RNEA + D v``.
The path is designed clear of the bone stops, so they contribute nothing.

Torques are generalised forces of the spherical-shoulder model [N m]: the shoulder's in
the t frame (the body frame of the ball joint), then the elbow's about its axis.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..numerics.model_gravity import model_gravity
from ..physics.dynamics import joint_damping

if TYPE_CHECKING:
    from ..physics.arm import Arm


def muscle_torques(arm: Arm, t: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity) -> np.ndarray:
    """Generalised torques [N m] the muscles must produce, (N, nv).

    Args:
        arm: the arm (its model's gravity is restored afterwards).
        t: times [s] (N,), for time-varying gravity.
        q, v, a: states of ``arm.model`` (N, nq), (N, nv), (N, nv) [rad, rad/s, rad/s^2].
        gravity: a :class:`~pantomime.physics.gravity.GravityProfile`.
    """
    import pinocchio as pin

    model, data = arm.model, arm.model.createData()
    shoulder, elbow = joint_damping(arm)
    damping = np.full(model.nv, shoulder)
    damping[-1] = elbow
    tau = np.empty((len(t), model.nv))
    with model_gravity(model):  # set instant by instant below
        for k, time in enumerate(np.asarray(t, dtype=float)):
            model.gravity.linear = gravity(time)
            tau[k] = pin.rnea(model, data, q[k], v[k], a[k]) + damping * v[k]
    return tau


__all__ = ["muscle_torques"]
