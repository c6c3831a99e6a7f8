"""The seed's equations of motion (Appendix A and B) in Euler coordinates, without Pinocchio.

Coordinates q = (phi, theta1, psi, theta2) [rad], rates qdot [rad/s]. Everything here is
written from the seed's own definitions, with the corrections listed in
``docs/appendix-a-errata.md`` (each marked ``erratum`` below):

- angular velocities of the upper arm in u (A8) and of the forearm in f (A10);
- elbow and forearm centre-of-mass velocities (A11-A13);
- kinetic energy (A7, A9) combined as in (A14) with the primed inertias (A15);
- gravitational energies (A19, A22), x_i up, gravity g [m/s^2] along -x_i;
- elastic energy (A16, (1)) and its torques ((2)), tension-only as the tubing is;
- Lagrange's equations (A24) in the form (A25) = (A26), with the derivatives of
  Appendix B (B1-B19) and the forearm derivatives B omits.

Lagrange's equations are affine in the accelerations, so the mass matrix is read off
(A25) column by column and the bias (Coriolis and centrifugal) terms are (A25) at zero
acceleration minus the kinetic part of (A26). Frames: ``docs/frames.md``; inertial i
(x_i up, y_i right, z_i forward), upper arm u (x_u along the humerus), forearm f.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SEED_TOLERANCE = 1e-9  # [m] and [kg m^2]: rounding slack when checking the seed's assumptions


class SeedAssumptionError(ValueError):
    """A model departs from the seed's idealisation (principal axes along u/f, COMs on x)."""


@dataclass(frozen=True)
class SegmentParameters:
    """The seed's segment parameters (SI units).

    Attributes:
        M_u: upper-arm mass [kg].
        I_1u, I_2u, I_3u: upper-arm principal moments about the shoulder pivot, along
            x_u, y_u, z_u [kg m^2] (A7).
        R_ucm: shoulder to upper-arm centre of mass along x_u [m] (A17).
        l1: shoulder to elbow along x_u [m] (A5).
        M_f: forearm mass [kg].
        I_1f, I_2f, I_3f: forearm principal moments about its centre of mass, along x_f,
            y_f, z_f [kg m^2] (A9).
        R_fcm: elbow to forearm centre of mass along x_f [m] (A13).
        g: gravity [m/s^2] along -x_i (0 in weightlessness).
        l_hand: elbow to the hand point along x_f [m] (not a seed symbol; for hand paths).
    """

    M_u: float
    I_1u: float
    I_2u: float
    I_3u: float
    R_ucm: float
    l1: float
    M_f: float
    I_1f: float
    I_2f: float
    I_3f: float
    R_fcm: float
    g: float = 9.81
    l_hand: float = 0.0

    def __post_init__(self):
        for name in ("M_u", "M_f", "l1"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} must be > 0")
        for name in ("I_1u", "I_2u", "I_3u", "I_1f", "I_2f", "I_3f"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} = {getattr(self, name)} kg m^2 must be >= 0")

    @property
    def c(self) -> float:
        """The coupling constant of (A14), which the seed never defines: M_f l1 R_fcm [kg m^2]."""
        return self.M_f * self.l1 * self.R_fcm  # erratum A14

    def primed(self) -> tuple[np.ndarray, np.ndarray]:
        """The primed inertias (I'_1u, I'_2u, I'_3u), (I'_1f, I'_2f, I'_3f) [kg m^2] of (A15).

        Corrected: the parallel-axis terms carry no factor 1/2 (erratum A15).
        """
        Iu = np.array([self.I_1u, self.I_2u + self.M_f * self.l1**2, self.I_3u + self.M_f * self.l1**2])
        If = np.array([self.I_1f, self.I_2f + self.M_f * self.R_fcm**2, self.I_3f + self.M_f * self.R_fcm**2])
        return Iu, If


# ---------------------------------------------------------------------- kinematics
def rotation_i_u(phi: float, theta1: float, psi: float) -> np.ndarray:
    """Columns = u axes in the inertial frame: (Lambda_tu Lambda_psi Lambda_theta1 Lambda_phi)^T."""
    cf, sf, c1, s1, cp, sp = (
        np.cos(phi),
        np.sin(phi),
        np.cos(theta1),
        np.sin(theta1),
        np.cos(psi),
        np.sin(psi),
    )
    lam_phi = np.array([[cf, sf, 0.0], [-sf, cf, 0.0], [0.0, 0.0, 1.0]])  # (A1)
    lam_theta1 = np.array([[1.0, 0.0, 0.0], [0.0, c1, s1], [0.0, -s1, c1]])  # (A2)
    lam_psi = np.array([[cp, sp, 0.0], [-sp, cp, 0.0], [0.0, 0.0, 1.0]])  # (A3)
    lam_tu = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # (A4)
    return (lam_tu @ lam_psi @ lam_theta1 @ lam_phi).T


def lambda_theta2(theta2: float) -> np.ndarray:
    """(A6) passive rotation about z_u: u components -> f components."""
    c2, s2 = np.cos(theta2), np.sin(theta2)
    return np.array([[c2, s2, 0.0], [-s2, c2, 0.0], [0.0, 0.0, 1.0]])


def omega_u(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(A8) angular velocity of the upper arm [rad/s] in the u frame."""
    _, t1, psi, _ = q
    fd, t1d, pd, _ = qd
    return np.array(
        [
            fd * np.cos(t1) + pd,
            -fd * np.cos(psi) * np.sin(t1) + t1d * np.sin(psi),
            fd * np.sin(psi) * np.sin(t1) + t1d * np.cos(psi),
        ]
    )


def omega_f(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(A10) forearm angular velocity [rad/s] in f: Lambda_theta2 omega_u + theta2_dot z_f."""
    return lambda_theta2(q[3]) @ omega_u(q, qd) + np.array([0.0, 0.0, qd[3]])


def jacobian_u(q: np.ndarray) -> np.ndarray:
    """(B3-B5) d omega_iu / d qdot (rows i = 1..3, columns phi, theta1, psi, theta2)."""
    _, t1, psi, _ = q
    return np.array(
        [
            [np.cos(t1), 0.0, 1.0, 0.0],
            [-np.cos(psi) * np.sin(t1), np.sin(psi), 0.0, 0.0],
            [np.sin(psi) * np.sin(t1), np.cos(psi), 0.0, 0.0],
        ]
    )


def jacobian_f(q: np.ndarray) -> np.ndarray:
    """(B6-B8) d omega_if / d qdot: Lambda_theta2 (B3-B5) plus theta2_dot along z_f."""
    J = lambda_theta2(q[3]) @ jacobian_u(q)
    J[2, 3] = 1.0
    return J


def jacobian_u_rate(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(B9-B11) d/dt (d omega_iu / d qdot) (erratum B9: theta1_dot, not theta_dot)."""
    _, t1, psi, _ = q
    _, t1d, pd, _ = qd
    s1, c1, sp, cp = np.sin(t1), np.cos(t1), np.sin(psi), np.cos(psi)
    return np.array(
        [
            [-t1d * s1, 0.0, 0.0, 0.0],  # (B9)
            [-t1d * c1 * cp + pd * s1 * sp, pd * cp, 0.0, 0.0],  # (B10)
            [t1d * c1 * sp + pd * s1 * cp, -pd * sp, 0.0, 0.0],  # (B11)
        ]
    )


def _lambda_theta2_prime(theta2: float) -> np.ndarray:
    """D Lambda_theta2 / d theta2."""
    c2, s2 = np.cos(theta2), np.sin(theta2)
    return np.array([[-s2, c2, 0.0], [-c2, -s2, 0.0], [0.0, 0.0, 0.0]])


def jacobian_f_rate(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(B12-B14) d/dt (d omega_if / d qdot), by the product rule on Lambda_theta2 (B3-B5)."""
    return lambda_theta2(q[3]) @ jacobian_u_rate(q, qd) + qd[3] * _lambda_theta2_prime(q[3]) @ jacobian_u(q)


def omega_u_partials(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(B15-B17) d omega_iu / d q (rows i, columns phi, theta1, psi, theta2)."""
    _, t1, psi, _ = q
    fd, t1d, _, _ = qd
    s1, c1, sp, cp = np.sin(t1), np.cos(t1), np.sin(psi), np.cos(psi)
    return np.array(
        [
            [0.0, -fd * s1, 0.0, 0.0],  # (B15)
            [0.0, -fd * c1 * cp, fd * s1 * sp + t1d * cp, 0.0],  # (B16)
            [0.0, fd * c1 * sp, fd * s1 * cp - t1d * sp, 0.0],  # (B17)
        ]
    )


def omega_f_partials(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """D omega_if / d q, which (A26) needs and Appendix B omits (erratum B15-B17)."""
    P = lambda_theta2(q[3]) @ omega_u_partials(q, qd)
    P[:, 3] = _lambda_theta2_prime(q[3]) @ omega_u(q, qd)  # = (omega_2f, -omega_1f, 0)
    return P


def elbow_velocity_f(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(A12) elbow velocity [m/s] in the f frame: Lambda_theta2 (omega_u x l1 x_u)."""
    w = omega_u(q, qd)
    return p.l1 * np.array([w[2] * np.sin(q[3]), w[2] * np.cos(q[3]), -w[1]])


def forearm_com_velocity_f(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """(A11, A13) forearm centre-of-mass velocity [m/s] in the f frame."""
    return elbow_velocity_f(p, q, qd) + np.cross(omega_f(q, qd), [p.R_fcm, 0.0, 0.0])


# ---------------------------------------------------------------------- energies
def kinetic_energy_definition(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> float:
    """T_u + T_f [J] straight from (A7) and (A9) with (A11-A13)."""
    wu, wf = omega_u(q, qd), omega_f(q, qd)
    T_u = 0.5 * (p.I_1u * wu[0] ** 2 + p.I_2u * wu[1] ** 2 + p.I_3u * wu[2] ** 2)  # (A7)
    v = forearm_com_velocity_f(p, q, qd)
    T_f = 0.5 * p.M_f * v @ v + 0.5 * (p.I_1f * wf[0] ** 2 + p.I_2f * wf[1] ** 2 + p.I_3f * wf[2] ** 2)  # (A9)
    return float(T_u + T_f)


def kinetic_energy(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> float:
    """(A14) T_total [J], corrected: c = M_f l1 R_fcm; the omega_3 product has cos(theta2)."""
    wu, wf = omega_u(q, qd), omega_f(q, qd)
    Iu, If = p.primed()  # (A15)
    coupling = p.c * (wu[1] * wf[1] + np.cos(q[3]) * wu[2] * wf[2])  # erratum A14
    return float(0.5 * Iu @ wu**2 + 0.5 * If @ wf**2 + coupling)


def gravitational_energy(p: SegmentParameters, q: np.ndarray) -> float:
    """U_gu + U_gf [J] of (A19) and (A22); x_i is up."""
    phi, t1, psi, t2 = q
    U_gu = p.M_u * p.g * p.R_ucm * np.sin(t1) * np.sin(phi)  # (A19)
    U_gf = (
        p.M_f
        * p.g
        * (  # (A22)
            p.l1 * np.sin(t1) * np.sin(phi)
            + p.R_fcm
            * (
                np.cos(phi) * np.sin(psi) * np.sin(t2)
                + np.sin(phi) * (np.cos(psi) * np.cos(t1) * np.sin(t2) + np.sin(t1) * np.cos(t2))
            )
        )
    )
    return float(U_gu + U_gf)


def gravity_torques(p: SegmentParameters, q: np.ndarray) -> np.ndarray:
    """dU_gu/dq + dU_gf/dq [N m] (B18, B19; erratum B19 for d/d theta2)."""
    phi, t1, psi, t2 = q
    cf, sf, c1, s1, cp, sp, c2, s2 = (
        np.cos(phi),
        np.sin(phi),
        np.cos(t1),
        np.sin(t1),
        np.cos(psi),
        np.sin(psi),
        np.cos(t2),
        np.sin(t2),
    )
    a = p.M_u * p.g * p.R_ucm
    dU_gu = np.array([a * cf * s1, a * sf * c1, 0.0, 0.0])  # (B18)
    b = p.M_f * p.g
    R = p.R_fcm
    dU_gf = b * np.array(
        [  # (B19)
            p.l1 * s1 * cf + R * (-sf * s2 * sp + cf * (c1 * s2 * cp + s1 * c2)),
            p.l1 * c1 * sf + R * sf * (-s1 * s2 * cp + c1 * c2),
            R * (cf * s2 * cp - sf * c1 * s2 * sp),
            R * (cf * c2 * sp + sf * (c1 * c2 * cp - s1 * s2)),  # erratum: sin(psi), printed cos(psi)
        ]
    )
    return dU_gu + dU_gf


# ---------------------------------------------------------------------- Lagrange
def _omega_rates(q, qd, qdd):
    """(B1, B2) d omega_u/dt, d omega_f/dt = J qdd + Jdot qd (errata B1, B2)."""
    wu_dot = jacobian_u(q) @ qdd + jacobian_u_rate(q, qd) @ qd
    wf_dot = jacobian_f(q) @ qdd + jacobian_f_rate(q, qd) @ qd
    return wu_dot, wf_dot


def lagrange_lhs(p: SegmentParameters, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """(A25) d/dt (dL/d qdot) [N m] for each coordinate, with the corrected coupling."""
    Iu, If = p.primed()
    wu, wf = omega_u(q, qd), omega_f(q, qd)
    wu_dot, wf_dot = _omega_rates(q, qd, qdd)
    Ju, Jf = jacobian_u(q), jacobian_f(q)
    Ju_dot, Jf_dot = jacobian_u_rate(q, qd), jacobian_f_rate(q, qd)
    lhs = (Iu * wu_dot) @ Ju + (Iu * wu) @ Ju_dot + (If * wf_dot) @ Jf + (If * wf) @ Jf_dot
    # coupling c [w2u w2f + cos(theta2) w3u w3f] (erratum A14, A25): weights per component
    c2, s2 = np.cos(q[3]), np.sin(q[3])
    k = np.array([0.0, 1.0, c2])
    k_dot = np.array([0.0, 0.0, -s2 * qd[3]])
    lhs += p.c * (
        (k * wu_dot) @ Jf
        + (k * wu) @ Jf_dot
        + (k * wf_dot) @ Ju
        + (k * wf) @ Ju_dot
        + (k_dot * wu) @ Jf
        + (k_dot * wf) @ Ju
    )
    return lhs


def kinetic_partials(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The kinetic part of (A26), dT/dq [N m], with the corrected coupling."""
    Iu, If = p.primed()
    wu, wf = omega_u(q, qd), omega_f(q, qd)
    Pu, Pf = omega_u_partials(q, qd), omega_f_partials(q, qd)
    k = np.array([0.0, 1.0, np.cos(q[3])])
    out = (Iu * wu) @ Pu + (If * wf) @ Pf + p.c * ((k * wu) @ Pf + (k * wf) @ Pu)
    out[3] -= p.c * np.sin(q[3]) * wu[2] * wf[2]  # d cos(theta2) / d theta2
    return out


def mass_matrix(p: SegmentParameters, q: np.ndarray) -> np.ndarray:
    """M(q) [kg m^2]: the coefficients of the accelerations in (A25)."""
    zero = np.zeros(4)
    base = lagrange_lhs(p, q, zero, zero)
    return np.column_stack([lagrange_lhs(p, q, zero, e) - base for e in np.eye(4)])


def bias(p: SegmentParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Coriolis and centrifugal terms [N m]: (A25) at zero acceleration minus dT/dq of (A26)."""
    return lagrange_lhs(p, q, qd, np.zeros(4)) - kinetic_partials(p, q, qd)


def accelerations(p: SegmentParameters, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Qddot [rad/s^2] from (A24): M qddot + bias + dU_g/dq = tau (tau = -dU_e/dq + others)."""
    q, qd, tau = (np.asarray(x, dtype=float) for x in (q, qd, tau))
    return np.linalg.solve(mass_matrix(p, q), tau - bias(p, q, qd) - gravity_torques(p, q))


def hand_position(p: SegmentParameters, q: np.ndarray) -> np.ndarray:
    """Hand point [m] in the inertial frame: R_i_u (l1 x_u + Lambda_theta2^T l_hand x_f)."""
    local_u = np.array([p.l1, 0.0, 0.0]) + lambda_theta2(q[3]).T @ np.array([p.l_hand, 0.0, 0.0])
    return rotation_i_u(*q[:3]) @ local_u


# ---------------------------------------------------------------------- muscles
LINK_FRAMES = ("torso", "upper_arm", "forearm")  # i, u, f
FD_STEP = 1e-3  # [rad] step of the 5-point stencil: truncation ~h^4 and rounding ~eps/h both ~1e-13


@dataclass(frozen=True)
class MusclePaths:
    """Straight-segment muscle paths through points fixed in i, u or f (independent of the core).

    Attributes:
        names: muscle names.
        links: per muscle, the frame index (0 = i, 1 = u, 2 = f) of every path point.
        points: per muscle, (n, 3) point coordinates [m] in those frames.
        k: stiffness k_j [N/m]. slack: cord + tubing rest length [m]. r: horn radius [m].
    """

    names: tuple[str, ...]
    links: tuple[np.ndarray, ...]
    points: tuple[np.ndarray, ...]
    k: np.ndarray
    slack: np.ndarray
    r: np.ndarray

    @classmethod
    def from_muscles(cls, muscles) -> MusclePaths:
        """From :class:`pantomime.model.muscle_file.Muscle` records with points on torso/upper_arm/forearm."""
        links, points = [], []
        for m in muscles:
            bad = [pt.link for pt in m.path if pt.link not in LINK_FRAMES]
            if bad:
                raise SeedAssumptionError(f"muscle '{m.name}' has points on {bad}; the seed knows only {LINK_FRAMES}")
            if m.curve.law != "linear":
                raise SeedAssumptionError(
                    f"muscle '{m.name}' has a nonlinear tubing curve; the seed's (1)-(2) are Hooke's law"
                )
            links.append(np.array([LINK_FRAMES.index(pt.link) for pt in m.path]))
            points.append(np.array([pt.xyz for pt in m.path], dtype=float))
        return cls(
            tuple(m.name for m in muscles),
            tuple(links),
            tuple(points),
            np.array([m.curve.k / m.tubing_rest_length for m in muscles]),  # k [N/m] of each piece
            np.array([m.cord_length + m.tubing_rest_length for m in muscles]),
            np.array([m.servo.horn_radius for m in muscles]),
        )

    def lengths(self, p: SegmentParameters, q: np.ndarray) -> np.ndarray:
        """Path lengths l_j(q) [m], the sum of straight segments (Pythagoras, as the seed says).

        ``q`` may be a batch (..., 4); the result is then (..., muscles).
        """
        q = np.asarray(q, dtype=float)
        batch = q.reshape(-1, 4)
        out = np.empty((batch.shape[0], len(self.names)))
        link = np.concatenate(self.links)
        pts = np.concatenate(self.points)
        ends = np.cumsum([len(x) for x in self.links])
        starts = ends - np.array([len(x) for x in self.links])
        for n, qq in enumerate(batch):
            R_iu = rotation_i_u(*qq[:3])
            R_if = R_iu @ lambda_theta2(qq[3]).T
            x = np.where((link == 0)[:, None], pts, 0.0)
            x = x + np.where((link == 1)[:, None], pts @ R_iu.T, 0.0)
            x = x + np.where((link == 2)[:, None], pts @ R_if.T + R_iu[:, 0] * p.l1, 0.0)
            seg = np.linalg.norm(np.diff(x, axis=0), axis=1)
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            out[n] = cum[ends - 1] - cum[starts]  # segments inside each muscle only
        return out.reshape(q.shape[:-1] + (len(self.names),))

    def length_gradient(self, p: SegmentParameters, q: np.ndarray, h: float = FD_STEP) -> np.ndarray:
        """d(Delta l_j)/dq (muscles x 4) [m/rad]: 5-point central difference of :meth:`lengths`."""
        q = np.asarray(q, dtype=float)
        offsets = np.array([2.0, 1.0, -1.0, -2.0])[:, None, None] * h * np.eye(4)[None]  # (4, 4, 4)
        L = self.lengths(p, q + offsets)  # (stencil, coordinate, muscles)
        grad = (-L[0] + 8 * L[1] - 8 * L[2] + L[3]) / (12 * h)
        return grad.T

    def stretch(self, p: SegmentParameters, q: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Delta l_j [m]: path length minus the unstretched length cord + tubing - r lambda."""
        return self.lengths(p, q) - (self.slack - self.r * np.asarray(lam, dtype=float))

    def elastic_energy(self, p: SegmentParameters, q: np.ndarray, lam: np.ndarray) -> float:
        """(A16, (1)) U_e [J], tension-only: a slack cord stores nothing."""
        dl = np.maximum(self.stretch(p, q, lam), 0.0)
        return float(0.5 * np.sum(self.k * dl**2))

    def torques(self, p: SegmentParameters, q: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """-dU_e/dq [N m] by (2): -sum_j k_j Delta l_j d(Delta l_j)/dq, slack muscles excluded."""
        dl = np.maximum(self.stretch(p, q, lam), 0.0)
        return -(self.k * dl) @ self.length_gradient(p, q)


# ---------------------------------------------------------------------- from a model
def parameters_from_model(model, g: float = 9.81, hand_frame: str = "hand", strict: bool = True) -> SegmentParameters:
    """The seed's parameters of a Pinocchio Euler-form model (``load_arm(..., shoulder="euler")``).

    Args:
        model: Pinocchio model with joints shoulder_phi, shoulder_theta1, shoulder_psi,
            elbow and frames upper_arm (the seed's u) and hand.
        g: gravity [m/s^2] along -x_i.
        hand_frame: frame whose origin is the hand point.
        strict: raise :class:`SeedAssumptionError` unless the model meets the seed's
            assumptions; with False, project onto them (COMs onto the x axes, inertias
            onto their diagonals in u and f), which is the seed's idealisation of it.
    """
    import pinocchio as pin

    problems = []
    upper = model.frames[model.getFrameId("upper_arm", pin.BODY)]
    psi_joint, elbow_joint = upper.parentJoint, model.getJointId("elbow")
    R_tu = upper.placement.rotation
    inertia_u = upper.placement.actInv(model.inertias[psi_joint])  # about the shoulder, u axes
    elbow = upper.placement.actInv(model.jointPlacements[elbow_joint])
    if model.joints[elbow_joint].shortname() != "JointModelRZ":
        problems.append("the elbow must turn about z of its frame (A6)")
    if (
        not np.allclose(elbow.rotation, np.eye(3), atol=SEED_TOLERANCE)
        or np.linalg.norm(elbow.translation[1:]) > SEED_TOLERANCE
    ):
        problems.append(f"the elbow frame must be u shifted along x_u (A5); it is at {elbow.translation} m")
    if not np.allclose(upper.placement.translation, 0.0, atol=SEED_TOLERANCE) or not np.allclose(
        R_tu, [[0, 0, 1], [0, -1, 0], [1, 0, 0]], atol=SEED_TOLERANCE
    ):
        problems.append("the upper_arm frame must be Lambda_tu of the t frame at the shoulder (A4)")
    parts = []
    for name, inertia in (
        ("upper arm (u)", inertia_u),
        ("forearm (f)", model.inertias[elbow_joint]),
    ):
        com = inertia.lever
        I_com = inertia.inertia
        if np.linalg.norm(com[1:]) > SEED_TOLERANCE:
            problems.append(f"{name}: centre of mass {com} m is off the x axis")
        off = I_com - np.diag(np.diag(I_com))
        if np.max(np.abs(off)) > SEED_TOLERANCE:
            problems.append(f"{name}: products of inertia {off[[0, 0, 1], [1, 2, 2]]} kg m^2 are not zero")
        parts.append((float(inertia.mass), float(com[0]), np.diag(I_com).astype(float)))
    hand = model.frames[model.getFrameId(hand_frame)]
    if hand.parentJoint != elbow_joint or np.linalg.norm(hand.placement.translation[1:]) > SEED_TOLERANCE:
        problems.append(f"the hand point must lie on x_f; it is at {hand.placement.translation} m")
    if strict and problems:
        raise SeedAssumptionError(
            "the model departs from the seed's idealisation: "
            + "; ".join(problems)
            + ". Use a model with principal axes along u and f and centres of mass on x_u and"
            " x_f, or pass strict=False to project onto the idealisation"
        )
    (M_u, R_ucm, Iu), (M_f, R_fcm, If) = parts
    Iu_pivot = Iu + M_u * R_ucm**2 * np.array([0.0, 1.0, 1.0])  # (A7) about the pivot
    return SegmentParameters(
        M_u=M_u,
        I_1u=float(Iu_pivot[0]),
        I_2u=float(Iu_pivot[1]),
        I_3u=float(Iu_pivot[2]),
        R_ucm=R_ucm,
        l1=float(elbow.translation[0]),
        M_f=M_f,
        I_1f=float(If[0]),
        I_2f=float(If[1]),
        I_3f=float(If[2]),
        R_fcm=R_fcm,
        g=g,
        l_hand=float(hand.placement.translation[0]),
    )
