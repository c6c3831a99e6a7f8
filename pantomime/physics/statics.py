"""Moment arms, actuation checks and the servo angles that hold a pose still.

With tension-only muscles, generalised torque is ``tau = A f`` with the moment-arm
matrix ``A = -dL/dq^T`` (nv x muscles) [m] and tensions f >= 0 [N]. The muscle set can
drive every degree of freedom both ways at a pose when the columns of A positively span
R^nv: rank nv and a strictly positive f with A f = 0 (then any torque is a non-negative
combination).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from scipy.optimize import linprog, minimize

from ..errors import StaticsError
from ..numerics.model_gravity import model_gravity
from .gravity import as_gravity

if TYPE_CHECKING:
    from .arm import Arm


def moment_arms(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Moment-arm matrix A = -dL/dq^T (nv x muscles) [m]: torque per newton of tension."""
    pin.forwardKinematics(arm.model, arm.data, q)
    pin.computeJointJacobians(arm.model, arm.data, q)
    return -arm.muscles.length_jacobian(arm.data).T


def spanning_margin(A: np.ndarray) -> float:
    """Largest t such that some f with A f = 0 has every f_j >= t and sum f = 1.

    Positive iff the columns of A positively span R^nv (given full row rank); 0 otherwise.
    """
    nv, m = A.shape
    if np.linalg.matrix_rank(A, tol=1e-9) < nv:
        return 0.0
    # variables (f, t): maximise t  s.t.  A f = 0, sum f = 1, f_j - t >= 0
    c = np.zeros(m + 1)
    c[-1] = -1.0
    A_eq = np.zeros((nv + 1, m + 1))
    A_eq[:nv, :m] = A
    A_eq[nv, :m] = 1.0
    b_eq = np.zeros(nv + 1)
    b_eq[-1] = 1.0
    A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(m), A_eq=A_eq, b_eq=b_eq, bounds=[(0, None)] * m + [(None, None)])
    return float(max(0.0, -res.fun)) if res.status == 0 else 0.0


@dataclass(frozen=True)
class Holding:
    """Servo angles that hold a pose in static equilibrium.

    Attributes:
        lam: horn angles [rad] per muscle. tension: tensions [N]. stretch: [m].
        residual: largest torque imbalance [N m] (rounding level when solved).
        stiffness: symmetric stiffness matrix -dQ/dq [N m/rad] of the restoring
            generalised force Q (muscles + gravity) about the pose, nv x nv.
    """

    lam: np.ndarray
    tension: np.ndarray
    stretch: np.ndarray
    residual: float
    stiffness: np.ndarray

    @property
    def stable(self) -> bool:
        """True when every small displacement is pushed back (stiffness positive definite).

        Pretensioned cords crossing a joint add a destabilising geometric stiffness, so an
        equilibrium can exist and still not hold the arm still.
        """
        return bool(np.linalg.eigvalsh(self.stiffness).min() > 0)


def gravity_torque(arm: Arm, q: np.ndarray, gravity) -> np.ndarray:
    """Generalised gravity torque g(q) [N m] (tau needed to hold q) for a gravity setting."""
    with model_gravity(arm.model, as_gravity(gravity)(0.0)):
        return pin.computeGeneralizedGravity(arm.model, arm.data, q).copy()


DEFAULT_PRETENSION = 2.0  # [N] keeps cords taut; pretension adds a destabilising geometric stiffness
STIFFNESS_STEP = 1e-6  # [rad] central differences for the stiffness matrix


def resting_cords(arm: Arm, q: np.ndarray, lam: np.ndarray):
    """The muscles' state at ``q`` held still by the horn angles ``lam`` [rad] (no damping).

    Its ``tension`` [N] and ``stretch`` [m] (negative: slack by that much) are (m,) arrays.
    """
    m = len(arm.muscle_names)
    pin.forwardKinematics(arm.model, arm.data, q, np.zeros(arm.nv))
    return arm.muscles.state(arm.data, np.asarray(lam, dtype=float), np.zeros(m))[0]


def restoring_force(arm: Arm, q: np.ndarray, lam: np.ndarray, gravity=9.81) -> np.ndarray:
    """Generalised force [N m] of the muscles (at rest, no damping) and gravity at ``q``, horn angles ``lam`` [rad].

    One compiled call (:func:`pantomime.numerics.kernels.statics.static_force`, ~2 us);
    :func:`restoring_force_reference` is the same in numpy and Pinocchio. ``gravity``: any
    setting :func:`~.gravity.as_gravity` takes (its value at t = 0), a (3,) array [m/s^2]
    in the inertial frame taken as it is.
    """
    from ..numerics.kernels.statics import static_force

    if isinstance(gravity, np.ndarray) and gravity.shape == (3,) and gravity.dtype == np.float64:
        g = gravity
    else:
        g = np.ascontiguousarray(as_gravity(gravity)(0.0), dtype=float)
    out = np.empty(arm.nv)
    static_force(np.asarray(q, dtype=float), np.asarray(lam, dtype=float), g, *arm.static_inputs, out)
    return out


def restoring_forces(arm: Arm, q: np.ndarray, lam: np.ndarray, gravity: np.ndarray, inputs=None) -> np.ndarray:
    """:func:`restoring_force` [N m] of many holds, (H, nv).

    ``q`` (H, nq) poses, ``lam`` (H, m) horn angles [rad], ``gravity`` (H, 3) [m/s^2] inertial frame.

    ``inputs``: the arm's :attr:`~.arm.Arm.static_inputs` (default), or those of another
    theta of its parameter space (:class:`pantomime.parameters.static_inputs.StaticInputs`).
    """
    from ..numerics.kernels.statics import static_forces

    c = np.ascontiguousarray
    out = np.empty((len(q), arm.nv))
    inputs = arm.static_inputs if inputs is None else inputs
    static_forces(c(q, dtype=float), c(lam, dtype=float), c(gravity, dtype=float), *inputs, out)
    return out


def restoring_force_reference(arm: Arm, q: np.ndarray, lam: np.ndarray, gravity=9.81) -> np.ndarray:
    """:func:`restoring_force` by the readable path: the muscle layer's tensions, ``A(q) f - g(q)``."""
    tension = resting_cords(arm, q, lam).tension
    return moment_arms(arm, q) @ tension - gravity_torque(arm, q, gravity)


def stiffness_matrix(arm: Arm, q: np.ndarray, lam: np.ndarray, gravity=9.81) -> np.ndarray:
    """Symmetrised -dQ/dq [N m/rad] of :func:`restoring_force` at ``q``, horn angles ``lam`` [rad].

    With tau = A f and dL/dq = -A^T, -dQ/dq = A diag(dF/ds) A^T + (the same at fixed tensions):
    the first term is the tubing's own stiffness, the slope of its force law at the
    holding stretch (:meth:`~pantomime.physics.muscle_layer.MuscleLayer.elastic_stiffness`);
    the second, the geometric stiffness of the pretensioned cords plus gravity's, comes from
    central differences of ``A(q) f - g(q)`` with the tensions f held.
    """
    m = len(arm.muscle_names)
    pin.forwardKinematics(arm.model, arm.data, q, np.zeros(arm.nv))
    state = arm.muscles.state(arm.data, np.asarray(lam, dtype=float), np.zeros(m))[0]
    A = moment_arms(arm, q)
    tubing = A @ (arm.muscles.elastic_stiffness(state.stretch)[:, None] * A.T)

    def held(qq):
        return moment_arms(arm, qq) @ state.tension - gravity_torque(arm, qq, gravity)

    K = np.empty((arm.nv, arm.nv))
    for k in range(arm.nv):
        dq = np.zeros(arm.nv)
        dq[k] = STIFFNESS_STEP
        K[:, k] = -(held(pin.integrate(arm.model, q, dq)) - held(pin.integrate(arm.model, q, -dq))) / (
            2 * STIFFNESS_STEP
        )
    return tubing + 0.5 * (K + K.T)


def holding_tensions(arm: Arm, q: np.ndarray, gravity=9.81, pretension: float = DEFAULT_PRETENSION) -> np.ndarray:
    """Least-squares tensions [N] holding ``q``: min sum f^2 s.t. A f = g(q), f >= pretension.

    A linear program finds whether any such tensions exist (and a start point); SLSQP
    then distributes them. Raises :class:`StaticsError` when none exist.
    """
    A = moment_arms(arm, q)
    b = gravity_torque(arm, q, gravity)
    m = A.shape[1]
    lp = linprog(np.ones(m), A_eq=A, b_eq=b, bounds=[(pretension, None)] * m)
    if lp.status != 0:
        raise StaticsError(
            f"no muscle tensions >= {pretension} N hold this pose (gravity {gravity!r}): "
            f"the muscles cannot produce the torque {np.round(b, 4)} N m here; "
            "lower the pretension or move attachment points"
        )
    res = minimize(
        lambda f: 0.5 * f @ f,
        lp.x,
        jac=lambda f: f,
        constraints=[{"type": "eq", "fun": lambda f: A @ f - b, "jac": lambda f: A}],
        bounds=[(pretension, None)] * m,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    f = res.x if res.success and np.max(np.abs(A @ res.x - b)) < 1e-9 else lp.x
    return np.maximum(f, pretension)


def path_lengths(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Muscle path lengths [m] at configuration ``q``."""
    m = len(arm.muscle_names)
    pin.forwardKinematics(arm.model, arm.data, q, np.zeros(arm.nv))
    return arm.muscles.state(arm.data, np.zeros(m), np.zeros(m))[0].length


def holding_angles(arm: Arm, q: np.ndarray, gravity=9.81, pretension: float = DEFAULT_PRETENSION) -> Holding:
    """Servo angles holding ``q`` still under ``gravity``, tensions >= ``pretension`` [N].

    The tensions are :func:`holding_tensions`. Raises :class:`StaticsError` when no such
    tensions exist or when the angles they need lie outside a servo's range.
    """
    f = holding_tensions(arm, q, gravity, pretension)
    residual = float(np.max(np.abs(moment_arms(arm, q) @ f - gravity_torque(arm, q, gravity))))
    layer = arm.muscles
    stretch = layer.stretch_for_force(f)  # the tubing law's inverse (f / k for Hooke's law)
    # stretch = L - slack + r lambda  ->  lambda = (stretch - L + slack) / r
    lam = (stretch - path_lengths(arm, q) + layer.slack_length) / layer.horn_radius
    lo, hi = layer.servo_range.T
    bad = np.nonzero((lam < lo) | (lam > hi))[0]
    if bad.size:
        details = ", ".join(f"{layer.names[j]} needs {lam[j]:.3f} rad (range [{lo[j]:.3f}, {hi[j]:.3f}])" for j in bad)
        raise StaticsError(f"the holding tensions need servo angles outside their range: {details}")
    return Holding(lam, f, stretch, residual, stiffness_matrix(arm, q, lam, gravity))


def cord_lengths_holding(
    arm: Arm, q: np.ndarray, lam: np.ndarray, gravity=9.81, pretension: float = DEFAULT_PRETENSION
) -> np.ndarray:
    """Cord lengths [m] that make ``lam`` [rad] hold ``q`` still with the least-squares tensions.

    A rigging aid: after moving attachment points, pick the horn angles the rest pose
    should need (e.g. the middle of each servo's range) and solve for the cords.
    """
    f = holding_tensions(arm, q, gravity, pretension)
    layer = arm.muscles
    return (
        path_lengths(arm, q)
        + layer.horn_radius * np.asarray(lam)
        - layer.stretch_for_force(f)
        - layer.tubing_rest_length
    )
