"""Static holds: the pose a set of servo angles holds the arm still in, and its derivatives.

With the servos held at lambda, the arm comes to rest where the generalised force of the
muscles (at rest, no damping) and gravity vanishes, ``Q(q; lambda, theta) = A(q) f - g(q)
= 0`` (:func:`pantomime.physics.statics.restoring_force`). :func:`equilibrium` finds that
pose by Newton's method with Levenberg's damping in the configuration's tangent space (from a start pose near it:
the observed pose, or the pose a hold was designed for), and the markers' derivatives
with respect to theta follow from the implicit function theorem without any prediction::

    dq/dtheta = K^-1 dQ/dtheta,   K = -dQ/dq   (the stiffness, positive at a stable hold)

with dQ/dtheta by central differences of Q at the held pose (no integrator in it, so steps
of ``STATIC_STEP`` of a parameter's scale are exact to rounding), of the muscles each direction
moves only (the rest cancel). The bone stops are not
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


def _settings(holds) -> tuple[np.ndarray, np.ndarray]:
    """The holds' horn angles [rad] (H, m) and gravities [m/s^2] (H, 3), stacked for the compiled calls."""
    n = len(holds)
    lam = np.array([h.lam for h in holds], dtype=float).reshape(n, -1)
    return lam, np.array([h.gravity for h in holds], dtype=float).reshape(n, 3)


def stiffnesses(arm: Arm, q: np.ndarray, lam: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """K = -dQ/dq [N m/rad] of many holds (not symmetrised: Newton's Jacobian), by central differences.

    ``q`` (H, nq) poses, ``lam`` (H, m) horn angles [rad], ``gravity`` (H, 3) [m/s^2] inertial
    frame; (H, nv, nv). One compiled call (:func:`~pantomime.numerics.kernels.statics.static_stiffnesses`):
    steps of ``STIFFNESS_STEP`` in the configuration's tangent space, as ``pin.integrate`` takes them.
    """
    from ..numerics.kernels.statics import static_stiffnesses
    from ..numerics.manifold_chart import chart_layout

    c = np.ascontiguousarray
    q = c(q, dtype=float).reshape(-1, arm.nq)
    out = np.empty((len(q), arm.nv, arm.nv))
    if len(q):
        lam = c(lam, dtype=float).reshape(len(q), -1)
        g = c(gravity, dtype=float).reshape(len(q), 3)
        static_stiffnesses(q, lam, g, chart_layout(arm.model), STIFFNESS_STEP, *arm.static_inputs, out)
    return out


def stiffness(arm: Arm, q, lam, g) -> np.ndarray:
    """K = -dQ/dq [N m/rad] of one hold: :func:`stiffnesses`."""
    return stiffnesses(arm, np.asarray(q)[None], np.asarray(lam)[None], np.asarray(g)[None])[0]


def equilibrium(arm: Arm, hold: Hold) -> tuple[np.ndarray, np.ndarray]:
    """(q*, K): the pose where ``hold`` rests on ``arm`` and its stiffness there (:func:`equilibria`).

    Raises:
        StaticsError: Newton's method does not converge from ``hold.q_start`` (no rest
            pose near it), the pose found is unstable (K not positive definite), or it lies
            past a bone stop.
    """
    found = equilibria(arm, [hold])[0]
    if isinstance(found, StaticsError):
        raise found
    return found


def equilibria(arm: Arm, holds) -> list:
    """Per hold, (q*, K) where it rests on ``arm`` and its stiffness there, or the :class:`StaticsError` why not.

    Each hold's Newton's method with Levenberg's damping from its ``q_start``, all holds a
    step at a time: their forces and stiffnesses in one compiled call each (a fit takes
    the rest poses of every hold at every evaluation). A hold fails when Newton does not
    converge from its start (no rest pose near it), the pose found is unstable (K not
    positive definite) or lies past a bone stop; the others are not affected.
    """
    from ..numerics.manifold_chart import chart_layout, chart_points
    from ..physics.statics import restoring_forces

    n = len(holds)
    if n == 0:
        return []
    q = np.array([h.q_start for h in holds], dtype=float).reshape(n, arm.nq)
    lam, g = _settings(holds)
    layout = chart_layout(arm.model)
    Q = restoring_forces(arm, q, lam, g)
    mu = np.zeros(n)  # Levenberg's damping [N m/rad]: 0 is Newton; large is a small step downhill (Q = -dV/dq)
    going = np.ones(n, dtype=bool)  # still stepping
    eye = np.eye(arm.nv)
    for _ in range(NEWTON_ITERATIONS):
        going &= np.max(np.abs(Q), axis=1) >= NEWTON_TOLERANCE
        at = np.flatnonzero(going)
        if at.size == 0:
            break
        K = stiffnesses(arm, q[at], lam[at], g[at])
        Ks = 0.5 * (K + np.swapaxes(K, 1, 2))
        scale = np.maximum(np.abs(np.diagonal(Ks, axis1=1, axis2=2)).max(axis=1), 1e-6)
        trying = np.arange(at.size)  # positions in ``at`` whose trial step has not lowered |Q| yet
        for _ in range(30):  # raise mu until the residual falls
            h = at[trying]
            damped = mu[h] > 0  # Levenberg's symmetric system; Newton's own as least squares (K may be singular)
            step = np.empty((h.size, arm.nv))
            if not damped.all():
                newton = ~damped
                step[newton] = np.einsum("hij,hj->hi", np.linalg.pinv(K[trying[newton]]), Q[h[newton]])
            if damped.any():
                A = Ks[trying[damped]] + mu[h[damped], None, None] * eye
                step[damped] = np.linalg.solve(A, Q[h[damped], :, None])[..., 0]
            trial = np.empty((h.size, arm.nq))
            chart_points(q[h], step, layout, trial)
            Q_trial = restoring_forces(arm, trial, lam[h], g[h])
            lower = np.linalg.norm(Q_trial, axis=1) < np.linalg.norm(Q[h], axis=1)
            s = scale[trying]
            mu[h] = np.where(lower, np.where(mu[h] > 1e-6 * s, mu[h] / 10.0, 0.0), np.maximum(10.0 * mu[h], 1e-3 * s))
            q[h[lower]], Q[h[lower]] = trial[lower], Q_trial[lower]
            trying = trying[~lower]
            if trying.size == 0:
                break
        going[at[trying]] = False  # no step lowered |Q| in 30 tries: Newton has stalled there
    out: list = [None] * n
    rested = np.flatnonzero(np.max(np.abs(Q), axis=1) < 1e2 * NEWTON_TOLERANCE)
    for i in np.setdiff1d(np.arange(n), rested):
        left = f"generalised force left {Q[i]}"
        out[i] = StaticsError(f"hold {holds[i].label}: no rest pose found near the start ({left})")
    K = stiffnesses(arm, q[rested], lam[rested], g[rested])
    stable = np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, 1, 2))).min(axis=1) > 0
    past = _stops_passed(arm, q[rested], [holds[i].label for i in rested])
    for i, Ki, ok, stop in zip(rested, K, stable, past):
        if not ok:
            out[i] = StaticsError(f"hold {holds[i].label}: the rest pose is unstable (stiffness not positive definite)")
        else:
            out[i] = stop if stop is not None else (q[i].copy(), Ki)
    return out


def _stops_passed(arm: Arm, q: np.ndarray, labels) -> list:
    """Per pose of ``q`` (H, nq), the :class:`StaticsError` naming the bone stop it lies past, or None."""
    import pinocchio as pin

    from ..physics.bone_stops import STOP_NAMES, Stops

    if len(q) == 0:
        return []
    data = arm.model.createData()
    R_i_u = []
    for qk in q:
        pin.forwardKinematics(arm.model, data, qk)
        R_i_u.append(arm.upper_arm_rotation(data))
    clearance = Stops(arm).clearance(np.array(R_i_u), q[:, -1])
    out: list[StaticsError | None] = []
    for label, c in zip(labels, clearance):
        if c.min() >= 0:
            out.append(None)
            continue
        stop, past = STOP_NAMES[int(np.argmin(c))], np.degrees(-c.min())
        out.append(StaticsError(f"hold {label}: the rest pose lies {past:.1f} deg past the {stop} stop"))
    return out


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
    every hold and column in one call that evaluates only the muscles whose inputs the column
    moves (:func:`~pantomime.numerics.kernels.statics.static_force_differences`; the others
    cancel exactly, and a column of inertias or damping is 0).
    """
    from ..numerics.kernels.statics import static_force_differences
    from ..parameters.static_inputs import StaticInputs

    D = np.asarray(directions, dtype=float)
    r = D.shape[1]
    lam, _ = _settings(holds)
    h = STATIC_STEP * np.asarray(steps, dtype=float)[:r]
    moves = h[:, None] * D.T  # (r, n): each column's step in theta
    points, params = StaticInputs(space, arm).stacked(np.concatenate([theta + moves, theta - moves]))
    layer = arm.muscles
    point_muscle = np.empty(len(layer.point_local), dtype=int)
    point_muscle[layer.seg_a], point_muscle[layer.seg_b] = layer.seg_muscle, layer.seg_muscle
    moved_points = np.any(points[:r] != points[r:], axis=2)  # (r, P)
    changed = np.any(params[:r] != params[r:], axis=1)  # (r, m)
    changed |= moved_points.astype(int) @ (point_muscle[:, None] == np.arange(changed.shape[1])) > 0
    tree, axes, lp_R, lp_p, _, _, paths, muscle_params = arm.static_inputs
    seg_start = np.append(layer.seg_start, len(layer.seg_a)).astype(np.int64)
    dQ = np.empty((len(holds), arm.nv, r))
    c = np.ascontiguousarray
    static_force_differences(
        c(q, dtype=float).reshape(len(holds), arm.nq), lam, tree, axes, lp_R, lp_p, paths, muscle_params[1], seg_start,
        c(points[:r]), c(params[:r]), c(points[r:]), c(params[r:]), changed, 1.0 / (2.0 * h), dQ,
    )  # fmt: skip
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
    for h, found in zip(holds, equilibria(at, holds)):
        if isinstance(found, StaticsError):
            if not skip_failed:
                raise found
            found = (np.asarray(h.q_start, dtype=float), None)
        poses.append(found)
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
    from ..physics.statics import restoring_forces

    at = space.apply(arm, theta)
    stiff_at = at if stiffness_theta is None else space.apply(arm, stiffness_theta)
    dQ = force_derivatives(arm, space, theta, holds, q_seen, directions, steps)
    lam, g = _settings(holds)
    K = stiffnesses(stiff_at, q_seen, lam, g)
    Q = restoring_forces(at, q_seen, lam, g)
    markers = marker_positions(at, q_seen)
    J = np.zeros((len(holds), 2, 3, dQ.shape[2]))
    for i in range(len(holds)):
        M = marker_jacobian_at(at, q_seen[i])
        markers[i] += M @ np.linalg.lstsq(K[i], Q[i], rcond=None)[0]
        J[i] = np.einsum("mav,vr->mar", M, np.linalg.lstsq(K[i], dQ[i], rcond=None)[0])
    return HoldJacobian(q_seen, markers, J)
