"""Static holds: the pose a set of servo angles holds the arm still in, and its derivatives.

With the servos held at lambda, the arm comes to rest where the generalised force of the
muscles (at rest, no damping) and gravity vanishes, ``Q(q; lambda, theta) = A(q) f - g(q)
= 0`` (:func:`pantomime.physics.statics.restoring_force`). :func:`equilibrium` finds that
pose by Newton's method with Levenberg's damping in the configuration's tangent space (from a start pose near it:
the observed pose, or the pose a hold was designed for), and the markers' derivatives
with respect to theta follow from the implicit function theorem without any prediction::

    dq/dtheta = K^-1 dQ/dtheta,   K = -dQ/dq   (the stiffness, positive at a stable hold)

with dQ/dtheta by central differences of Q at the held pose (no integrator in it, so steps
of ``STATIC_STEP`` of a parameter's scale are exact to rounding). The bone stops are not
part of Q: a planned hold keeps clear of them, and :func:`equilibrium` refuses a pose past one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import StaticsError
from .markers import marker_positions

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

NEWTON_TOLERANCE = (
    1e-10  # [N m] largest generalised force left at an equilibrium (K >= 1 N m/rad: < 0.1 um at the hand)
)
NEWTON_ITERATIONS = 100  # Levenberg-Newton steps (far starts need tens)
STIFFNESS_STEP = 1e-6  # [rad] central differences of Q in the tangent space
STATIC_STEP = 1e-4  # [-] of each direction's step, relative (parameters' scale 1 sigma in whitened coordinates)


@dataclass(frozen=True)
class Hold:
    """Servo angles held still under a constant gravity, and where the arm is expected to rest.

    Attributes:
        lam: horn angles [rad], (m,), in the arm's muscle order.
        gravity: gravity vector [m/s^2], inertial frame, (3,).
        q_start: a pose near the equilibrium (Newton's start), the arm's form.
        label: a name for reports.
    """

    lam: np.ndarray
    gravity: np.ndarray
    q_start: np.ndarray
    label: str = ""


def _force(arm: Arm, q, lam, g) -> np.ndarray:
    from ..physics.statics import restoring_force

    return restoring_force(arm, q, lam, g)


def stiffness(arm: Arm, q, lam, g) -> np.ndarray:
    """K = -dQ/dq [N m/rad] (not symmetrised: Newton's Jacobian), by central differences."""
    import pinocchio as pin

    K = np.empty((arm.nv, arm.nv))
    for k in range(arm.nv):
        dq = np.zeros(arm.nv)
        dq[k] = STIFFNESS_STEP
        plus = _force(arm, pin.integrate(arm.model, q, dq), lam, g)
        minus = _force(arm, pin.integrate(arm.model, q, -dq), lam, g)
        K[:, k] = -(plus - minus) / (2 * STIFFNESS_STEP)
    return K


def equilibrium(arm: Arm, hold: Hold) -> tuple[np.ndarray, np.ndarray]:
    """(q*, K): the pose where ``hold`` rests on ``arm`` and its stiffness there.

    Raises:
        StaticsError: Newton's method does not converge from ``hold.q_start`` (no rest
            pose near it), the pose found is unstable (K not positive definite), or it lies
            past a bone stop.
    """
    import pinocchio as pin

    q = np.array(hold.q_start, dtype=float)
    g = np.asarray(hold.gravity, dtype=float)
    Q = _force(arm, q, hold.lam, g)
    mu = 0.0  # Levenberg's damping [N m/rad]: 0 is Newton; large is a small step downhill (Q = -dV/dq)
    for _ in range(NEWTON_ITERATIONS):
        if np.max(np.abs(Q)) < NEWTON_TOLERANCE:
            break
        K = stiffness(arm, q, hold.lam, g)
        Ks = 0.5 * (K + K.T)
        scale = max(float(np.abs(np.diag(Ks)).max()), 1e-6)
        for _ in range(30):  # raise mu until the residual falls
            step = np.linalg.solve(Ks + mu * np.eye(arm.nv), Q) if mu else np.linalg.lstsq(K, Q, rcond=None)[0]
            trial = pin.integrate(arm.model, q, step)
            Q_trial = _force(arm, trial, hold.lam, g)
            if np.linalg.norm(Q_trial) < np.linalg.norm(Q):
                mu = mu / 10.0 if mu > 1e-6 * scale else 0.0
                break
            mu = max(10.0 * mu, 1e-3 * scale)
        else:
            break
        q, Q = trial, Q_trial
    if np.max(np.abs(Q)) >= 1e2 * NEWTON_TOLERANCE:
        raise StaticsError(f"hold {hold.label}: no rest pose found near the start (generalised force left {Q})")
    K = stiffness(arm, q, hold.lam, g)
    if np.linalg.eigvalsh(0.5 * (K + K.T)).min() <= 0:
        raise StaticsError(f"hold {hold.label}: the rest pose is unstable (stiffness not positive definite)")
    _check_stops(arm, q, hold.label)
    return q, K


def _check_stops(arm: Arm, q, label: str) -> None:
    from ..physics.bone_stops import STOP_NAMES, Stops

    R_i_u = arm.upper_arm_rotation(_data_at(arm, q))
    clearance = Stops(arm).clearance(R_i_u[None], np.array([q[-1]]))[0]
    if clearance.min() < 0:
        stop = STOP_NAMES[int(np.argmin(clearance))]
        raise StaticsError(
            f"hold {label}: the rest pose lies {np.degrees(-clearance.min()):.1f} deg past the {stop} stop"
        )


def _data_at(arm: Arm, q):
    import pinocchio as pin

    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, q)
    return data


def marker_jacobian_at(arm: Arm, q: np.ndarray) -> np.ndarray:
    """d(markers)/dq (2, 3, nv) [m per unit tangent] of hand and elbow, inertial frame, at ``q``."""
    import pinocchio as pin

    data = arm.model.createData()
    pin.computeJointJacobians(arm.model, data, q)
    pin.framesForwardKinematics(arm.model, data, q)
    hand = pin.getFrameJacobian(arm.model, data, arm.hand_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    elbow = pin.getJointJacobian(arm.model, data, arm.elbow_joint, pin.LOCAL_WORLD_ALIGNED)[:3]
    return np.stack([hand, elbow])


@dataclass(frozen=True)
class HoldJacobian:
    """The markers of holds and their derivatives along directions in theta.

    Attributes:
        q: rest poses, (H, nq). markers: (H, 2, 3) [m]. jacobian: (H, 2, 3, r).
    """

    q: np.ndarray
    markers: np.ndarray
    jacobian: np.ndarray


def force_derivatives(
    arm: Arm, space, theta, holds, q: np.ndarray, directions: np.ndarray, steps: np.ndarray
) -> np.ndarray:
    """dQ/d(coordinate) (H, nv, r) [N m per unit] of each hold's generalised force at its pose ``q[i]``.

    Central differences along ``directions`` (n, r) of ``STATIC_STEP x steps``: the compiled
    force's inputs of each column's theta (:class:`~pantomime.parameters.static_inputs.StaticInputs`),
    evaluated at every hold's pose in one call.
    """
    from ..parameters.static_inputs import StaticInputs
    from ..physics.statics import restoring_forces

    D = np.asarray(directions, dtype=float)
    dQ = np.zeros((len(holds), arm.nv, D.shape[1]))
    lam = np.array([hold.lam for hold in holds], dtype=float).reshape(len(holds), -1)
    g = np.array([hold.gravity for hold in holds], dtype=float).reshape(len(holds), 3)
    inputs = StaticInputs(space, arm)  # Q's inputs of each theta, without building its arm
    for c in range(D.shape[1]):
        h = STATIC_STEP * steps[c]
        plus, minus = inputs(theta + h * D[:, c]), inputs(theta - h * D[:, c])
        dQ[:, :, c] = (restoring_forces(arm, q, lam, g, plus) - restoring_forces(arm, q, lam, g, minus)) / (2 * h)
    return dQ


def hold_jacobians(arm: Arm, space, theta, holds, directions: np.ndarray, steps: np.ndarray, *, skip_failed=False):
    """Rest poses of ``holds`` on the arm of ``theta`` and d(markers)/d(coordinate) along ``directions``.

    Args:
        arm: the nominal arm (``space`` was made of it).
        theta: where to differentiate.
        holds: :class:`Hold` list.
        directions: (n, r) directions in theta (a belief's factor L gives whitened coordinates).
        steps: (r,) a scale of each direction's coordinate; the central differences use
            ``STATIC_STEP`` of it.
        skip_failed: a hold without a rest pose gets NaN markers and derivatives (and its
            start as its pose) instead of an error.

    Raises:
        StaticsError: a hold has no stable rest pose clear of the stops near its start.
    """
    at = space.apply(arm, theta)
    poses: list[tuple[np.ndarray, np.ndarray | None]] = []
    for h in holds:
        try:
            poses.append(equilibrium(at, h))
        except StaticsError:
            if not skip_failed:
                raise
            poses.append((np.asarray(h.q_start, dtype=float), None))
    q = np.array([p[0] for p in poses])
    dQ = force_derivatives(arm, space, theta, holds, q, directions, steps)
    J = np.full((len(holds), 2, 3, dQ.shape[2]), np.nan)
    markers = marker_positions(at, q)
    for i, (qi, K) in enumerate(poses):
        if K is None:
            markers[i] = np.nan
            continue
        dq = np.linalg.solve(K, dQ[i])  # dq/dcoordinate in the tangent space
        J[i] = np.einsum("mav,vr->mar", marker_jacobian_at(at, qi), dq)
    return HoldJacobian(q, markers, J)


def one_step_jacobians(
    arm: Arm, space, theta, holds, q_seen: np.ndarray, directions, steps, *, stiffness_theta=None
) -> HoldJacobian:
    """The rest poses one Newton step from the poses seen, ``q_seen + K^-1 Q``, and their derivatives.

    Defined for any theta (no equilibrium to find, only K invertible at the poses seen),
    and equal to :func:`hold_jacobians` to first order in the distance from the seen pose
    to the rest pose: at the true theta, where that distance is the markers' noise, the
    two agree. The fit starts with it from the prior, far from the truth, where rest poses
    near the seen ones may not exist (:mod:`pantomime.identify.fit`).

    ``stiffness_theta``: K taken at this theta instead (held fixed while theta moves):
    the step is then ``K0^-1 Q(theta)``, whose derivative is exactly ``K0^-1 dQ/dtheta``
    (with K at theta the derivative would miss ``dK^-1/dtheta Q``, large far from the
    truth, and a trust-region solver stalls on the inconsistent Jacobian).
    """
    at = space.apply(arm, theta)
    stiff_at = at if stiffness_theta is None else space.apply(arm, stiffness_theta)
    dQ = force_derivatives(arm, space, theta, holds, q_seen, directions, steps)
    markers = np.zeros((len(holds), 2, 3))
    J = np.zeros((len(holds), 2, 3, dQ.shape[2]))
    for i, hold in enumerate(holds):
        g = np.asarray(hold.gravity, dtype=float)
        K = stiffness(stiff_at, q_seen[i], hold.lam, g)
        M = marker_jacobian_at(at, q_seen[i])
        dq = np.linalg.lstsq(K, _force(at, q_seen[i], hold.lam, g), rcond=None)[0]
        markers[i] = marker_positions(at, q_seen[i][None])[0] + M @ dq
        J[i] = np.einsum("mav,vr->mar", M, np.linalg.lstsq(K, dQ[i], rcond=None)[0])
    return HoldJacobian(q_seen, markers, J)
