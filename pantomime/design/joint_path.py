"""A smooth joint path: the humerus orientation and the elbow angle as C2 functions of time.

The shoulder is a ball joint, so the path is not written in the seed's Euler angles (they
are singular with the humerus pointing forward, theta1 = 0, inside the arm's workspace).
Instead the upper-arm frame u follows

    R_i_u(t) = R_anchor exp([r(t)]x)

with r(t) [rad] a rotation vector in the u frame of the anchor pose (the path's first
sample) and ``theta2(t)`` [rad] the elbow, each a quintic spline through the samples
(C4; C2 is what the inverse dynamics needs). A path that starts or ends at rest has zero
velocity and acceleration there. The body angular velocity is ``omega_u = Jr(r) r_dot``
(``Jr`` the right Jacobian of the exponential map, Pinocchio's ``Jexp3``).

:meth:`JointPath.state` gives the Pinocchio state of the spherical-shoulder arm
(q = quaternion of R_i_t and theta2; v, a = t-frame angular velocity and acceleration
[rad/s, rad/s^2] and the elbow rates), the form the designer works in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from ..model import frames

#: largest rotation of the humerus from the path's first pose that the chart allows [rad]
MAX_ROTATION = 0.9 * np.pi
#: step of the central difference that gives d(Jr)/dt along the path [rad]
JACOBIAN_STEP = 1e-5


def quintic_spline(t: np.ndarray, y: np.ndarray, at_rest: tuple[bool, bool]) -> BSpline:
    """Quintic interpolating spline of samples y(t) (axis 0); zero first and second derivatives at an end at rest."""
    if t.size < 6:  # too few samples for a quintic: resample the cubic through them
        dense = np.linspace(t[0], t[-1], 6)
        y = make_interp_spline(t, y, k=min(3, t.size - 1), axis=0)(dense)
        t = dense
    start = [(1, np.zeros(y.shape[1:])), (2, np.zeros(y.shape[1:]))] if at_rest[0] else None
    end = [(1, np.zeros(y.shape[1:])), (2, np.zeros(y.shape[1:]))] if at_rest[1] else None
    if start is None and end is None:
        return make_interp_spline(t, y, k=5, axis=0)
    # make_interp_spline needs both ends given or neither: free ends get zero third and fourth
    # derivatives, the quintic's natural condition
    free = [(3, np.zeros(y.shape[1:])), (4, np.zeros(y.shape[1:]))]
    return make_interp_spline(t, y, k=5, bc_type=(start or free, end or free), axis=0)


@dataclass(frozen=True)
class JointPath:
    """Humerus orientation and elbow angle versus time (see the module docstring).

    Attributes:
        t0, t1: start and end of the path [s].
        anchor: R_i_u of the first sample, (3, 3).
        rotvec: spline of r(t) [rad], u frame of the anchor, 3 components.
        theta2: spline of the elbow angle [rad].
        at_rest: (starts at rest, ends at rest).
    """

    t0: float
    t1: float
    anchor: np.ndarray
    rotvec: BSpline
    theta2: BSpline
    at_rest: tuple[bool, bool]

    @classmethod
    def from_samples(
        cls, t: np.ndarray, R_i_u: np.ndarray, theta2: np.ndarray, at_rest: tuple[bool, bool] = (True, True)
    ) -> JointPath:
        """Interpolate sampled poses: times [s] (N,), R_i_u (N, 3, 3), theta2 [rad] (N,)."""
        import pinocchio as pin

        t = np.asarray(t, dtype=float)
        R_i_u = np.asarray(R_i_u, dtype=float)
        anchor = R_i_u[0].copy()
        rotvec = np.array([pin.log3(anchor.T @ R) for R in R_i_u])
        angle = np.linalg.norm(rotvec, axis=1)
        if angle.max() > MAX_ROTATION:
            k = int(np.argmax(angle))
            raise ValueError(
                f"t = {t[k]:.3f} s: the humerus turns {np.degrees(angle[k]):.0f} deg from its first pose; "
                f"the path chart allows {np.degrees(MAX_ROTATION):.0f} deg: split the target"
            )
        anchor.setflags(write=False)
        return cls(
            float(t[0]),
            float(t[-1]),
            anchor,
            quintic_spline(t, rotvec, at_rest),
            quintic_spline(t, np.asarray(theta2, dtype=float), at_rest),
            at_rest,
        )

    @property
    def duration(self) -> float:
        """Length of the path [s]."""
        return self.t1 - self.t0

    def _clip(self, t) -> np.ndarray:
        return np.clip(np.atleast_1d(np.asarray(t, dtype=float)), self.t0, self.t1)

    def R_i_u(self, t) -> np.ndarray:
        """Upper-arm axes in the inertial frame at times ``t`` [s], (N, 3, 3)."""
        import pinocchio as pin

        r = self.rotvec(self._clip(t))
        return np.array([self.anchor @ pin.exp3(ri) for ri in r])

    def euler(self, t) -> np.ndarray:
        """The seed's angles (phi, theta1, psi, theta2) [rad] at times ``t``, (N, 4), unwrapped."""
        t = self._clip(t)
        shoulder = np.array([frames.euler_from_rotation(R @ frames.LAMBDA_TU) for R in self.R_i_u(t)])
        return np.unwrap(np.column_stack([shoulder, self.theta2(t)]), axis=0)

    def state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Spherical-shoulder state at times ``t`` [s]: q (N, 5), v (N, 4), a (N, 4).

        q = (quaternion x, y, z, w of R_i_t, theta2); v = (omega in the t frame [rad/s],
        theta2_dot); a = their time derivatives [rad/s^2]. Outside [t0, t1] the end pose
        is held (zero rates only if the path is at rest there).
        """
        import pinocchio as pin

        t = np.atleast_1d(np.asarray(t, dtype=float))
        inside = ((t >= self.t0) & (t <= self.t1)).astype(float)[:, None]
        tc = self._clip(t)
        r, rd, rdd = self.rotvec(tc), self.rotvec(tc, 1) * inside, self.rotvec(tc, 2) * inside
        e, ed, edd = self.theta2(tc), self.theta2(tc, 1) * inside[:, 0], self.theta2(tc, 2) * inside[:, 0]
        lam = frames.LAMBDA_TU  # omega_t = Lambda omega_u (A4 is symmetric, det +1)
        q = np.empty((t.size, 5))
        v = np.empty((t.size, 4))
        a = np.empty((t.size, 4))
        for k in range(t.size):
            Jr = pin.Jexp3(r[k])
            speed = np.linalg.norm(rd[k])
            if speed > 0:
                step = JACOBIAN_STEP / speed
                dJr = (pin.Jexp3(r[k] + step * rd[k]) - pin.Jexp3(r[k] - step * rd[k])) / (2 * step)
            else:
                dJr = np.zeros((3, 3))
            omega_u = Jr @ rd[k]
            alpha_u = Jr @ rdd[k] + dJr @ rd[k]
            R_i_t = self.anchor @ pin.exp3(r[k]) @ lam
            q[k, :4] = frames.quaternion_from_rotation(R_i_t)
            q[k, 4] = e[k]
            v[k, :3], v[k, 3] = lam @ omega_u, ed[k]
            a[k, :3], a[k, 3] = lam @ alpha_u, edd[k]
        return q, v, a


__all__ = ["MAX_ROTATION", "JointPath", "quintic_spline"]
