"""The arm's static stiffness at a pose, split into parts that are affine in the cord tensions.

With the servos held, the restoring generalised force of muscles and gravity is
``Q(q) = A(q) f(q) - g(q)`` (:func:`pantomime.physics.statics.restoring_force`), and its
stiffness ``K = -dQ/dq`` [N m/rad] at a pose with tensions f is

    K = dg/dq  -  sum_j f_j dA_j/dq  +  sum_j k_j a_j a_j^T

(symmetrised): gravity's part, the *geometric* part that the tension of a cord through
via points adds (often destabilising, and linear in f), and the tubing's own part
(k_j = dF_j/d stretch [N/m], a_j the moment arms of muscle j). With the linear tubing law
k_j is constant and K is affine in f, so "K positive definite with a margin" is a linear
matrix inequality in the tensions (:mod:`.tensions`). With a nonlinear law k_j depends on
f_j; the designer then fixes k_j at the current tensions and re-solves (see
:func:`.tensions.distribute_tensions`).

Derivatives are central differences in the tangent space (``pin.integrate``), with the
step and symmetrisation of :func:`pantomime.physics.statics.stiffness_matrix`, which this
reproduces for the holding tensions (tests).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..numerics.model_gravity import model_gravity
from ..physics.statics import STIFFNESS_STEP, moment_arms

if TYPE_CHECKING:
    from ..physics.arm import Arm


@dataclass(frozen=True)
class StiffnessTerms:
    """The parts of K at one pose.

    Attributes:
        moment_arms: A = -dL/dq^T, (nv, m) [m].
        gravity: symmetrised dg/dq, (nv, nv) [N m/rad].
        geometric: per unit tension, -sym(dA_j/dq), (m, nv, nv) [m/rad].
    """

    moment_arms: np.ndarray
    gravity: np.ndarray
    geometric: np.ndarray

    def matrix(self, tension: np.ndarray, elastic_stiffness: np.ndarray) -> np.ndarray:
        """K [N m/rad] for tensions f [N] and tubing stiffnesses k [N/m], (nv, nv)."""
        A = self.moment_arms
        return self.gravity + np.einsum("j,jab->ab", tension, self.geometric) + (A * elastic_stiffness) @ A.T

    def elastic(self, elastic_stiffness: np.ndarray) -> np.ndarray:
        """Per muscle, k_j a_j a_j^T [N m/rad], (m, nv, nv)."""
        A = self.moment_arms
        return elastic_stiffness[:, None, None] * np.einsum("aj,bj->jab", A, A)


def _sym(M: np.ndarray) -> np.ndarray:
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def stiffness_terms(arm: Arm, q: np.ndarray, gravity_vector: np.ndarray) -> StiffnessTerms:
    """The parts of the stiffness at configuration ``q`` under gravity ``gravity_vector`` [m/s^2]."""
    import pinocchio as pin

    model = arm.model
    nv = model.nv
    data = model.createData()
    with model_gravity(model, gravity_vector):
        dA = np.empty((nv, nv, len(arm.muscle_names)))  # [:, k, :] = dA/dq_k
        dg = np.empty((nv, nv))
        for k in range(nv):
            step = np.zeros(nv)
            step[k] = STIFFNESS_STEP
            plus, minus = pin.integrate(model, q, step), pin.integrate(model, q, -step)
            dA[:, k, :] = (moment_arms(arm, plus) - moment_arms(arm, minus)) / (2 * STIFFNESS_STEP)
            dg[:, k] = (
                pin.computeGeneralizedGravity(model, data, plus) - pin.computeGeneralizedGravity(model, data, minus)
            ) / (2 * STIFFNESS_STEP)
    geometric = -_sym(np.transpose(dA, (2, 0, 1)))  # (m, nv, nv): -sym(dA_j/dq)
    return StiffnessTerms(moment_arms(arm, q), _sym(dg), geometric)


__all__ = ["StiffnessTerms", "stiffness_terms"]
