"""Each printed Appendix A/B expression checked against its own definitions.

For every erratum the printed form is transcribed (``printed_*``), evaluated, shown to
disagree with the definitions (``seed_sympy``), and the corrected form that
``pantomime.derivations.appendix_a`` uses is shown to agree. Printed expressions that are right are
checked too, so that the errata list (docs/appendix-a-errata.md) is complete.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.derivations import appendix_a as aa
from tests.appendix_a import seed_sympy as S

N_STATES = 25  # seeded random states per check
AGREE = 1e-12  # relative: rounding of O(10) terms of size O(1) in double precision
DISAGREE = 1e-3  # relative: a wrong term changes the value at the per-cent level or more

sin, cos = np.sin, np.cos


def params_of(p: np.ndarray) -> aa.SegmentParameters:
    names = (
        "M_u",
        "I_1u",
        "I_2u",
        "I_3u",
        "R_ucm",
        "l1",
        "M_f",
        "I_1f",
        "I_2f",
        "I_3f",
        "R_fcm",
        "g",
    )
    return aa.SegmentParameters(**dict(zip(names, map(float, p), strict=True)))


def states(seed=1):
    return list(S.random_states(N_STATES, seed))


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def worst(f, ref, seed=1):
    """Largest relative difference of f(q, qd, qdd, params) from ref(...) over the states."""
    return max(rel(f(*s), ref(*s)) for s in states(seed))


# ------------------------------------------------------------------ frames and text
def test_A5_elbow_is_along_x_u_not_z_u():
    """A5's text puts l1 along z_u; its vector (l1, 0, 0) and the humerus (A4, A17) lie on x_u."""
    q = np.array([0.4, 1.1, -0.7, 0.0])
    R_iu = aa.rotation_i_u(*q[:3])
    humerus_axis = R_iu[:, 0]  # A4: "the upper arm is directed along the x-axis"; A17: COM on x_u
    l1 = 0.29
    printed_text = R_iu @ np.array([0.0, 0.0, l1])  # "translation ... along the z_u-axis"
    vector_A5 = R_iu @ np.array([l1, 0.0, 0.0])
    assert np.linalg.norm(np.cross(humerus_axis, vector_A5)) < AGREE
    assert abs(humerus_axis @ printed_text) < AGREE  # perpendicular: the elbow would be off the bone


def test_theta2_turns_about_z_u_not_x_u():
    """The text says theta2 rotates about x_u; theta2 is 'the angle of the forearm's long axis
    relative to that of the upper arm', which a rotation about x_u (the long axis) never changes."""
    for theta2 in (0.3, 1.0, 2.0):
        x_f_in_u_A6 = aa.lambda_theta2(theta2).T @ [1.0, 0.0, 0.0]  # (A6), about z_u
        c, s = cos(theta2), sin(theta2)
        about_x_u = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ [1.0, 0.0, 0.0]
        assert np.arccos(np.clip(x_f_in_u_A6[0], -1, 1)) == pytest.approx(theta2, abs=AGREE)
        assert np.arccos(np.clip(about_x_u[0], -1, 1)) == pytest.approx(0.0, abs=AGREE)


def test_long_axis_moment_is_the_small_one():
    """The text says the 2nd and 3rd principal moments are 'tremendously smaller than the first'
    because the segments are long; with x along the segment (A4) it is the 1st that is small."""
    m, r, L = 0.2, 0.015, 0.29  # [kg], [m], [m] a thin rod along x
    I1 = 0.5 * m * r**2
    I2 = I3 = m * (3 * r**2 + L**2) / 12
    assert I1 < 0.02 * I2 and I1 < 0.02 * I3
    from pantomime import load_arm

    p = aa.parameters_from_model(load_arm(shoulder="euler").model, strict=False)
    assert p.I_1u < 0.02 * p.I_2u and p.I_1f < 0.02 * p.I_2f


# ------------------------------------------------------------------ angular velocities
def test_A8_A10_angular_velocities_are_right():
    assert worst(lambda q, qd, qdd, p: aa.omega_u(q, qd), S.compile_expr(S.OMEGA_U)) < AGREE
    assert worst(lambda q, qd, qdd, p: aa.omega_f(q, qd), S.compile_expr(S.OMEGA_F)) < AGREE


def test_A11_A12_A13_forearm_com_velocity_is_right():
    ref = S.compile_expr(S.V_FCM_F)
    assert worst(lambda q, qd, qdd, p: aa.forearm_com_velocity_f(params_of(p), q, qd), ref) < AGREE

    def printed_A12(q, qd, qdd, p):
        w = aa.omega_u(q, qd)
        return p[5] * np.array([w[2] * sin(q[3]), w[2] * cos(q[3]), -w[1]])

    elbow_ref = S.compile_expr(S.LAMBDA_F * S.X_ELBOW_I.applyfunc(S.time_derivative))
    assert worst(printed_A12, elbow_ref) < AGREE


# ------------------------------------------------------------------ B1, B2 (printed)
def printed_B1_omega3u_dot(q, qd, qdd):
    _, t1, psi, _ = q
    fd, t1d, pd, _ = qd
    fdd, t1dd, _, _ = qdd
    return (
        -fdd * sin(t1) * sin(psi)
        + t1dd * cos(psi)
        + fd * t1d * cos(t1) * sin(psi)
        + fd * pd * sin(t1) * cos(psi)
        - t1d * pd * sin(psi)
    )


def printed_B1_rest(q, qd, qdd):
    _, t1, psi, _ = q
    fd, t1d, pd, _ = qd
    fdd, t1dd, pdd, _ = qdd
    w1 = fdd * cos(t1) + pdd - fd * t1d * sin(t1)
    w2 = (
        -fdd * sin(t1) * cos(psi)
        + t1dd * sin(psi)
        - fd * t1d * cos(t1) * cos(psi)
        + fd * pd * sin(t1) * sin(psi)
        + t1d * pd * cos(psi)
    )
    return np.array([w1, w2])


def printed_B2(q, qd, qdd, theta_dd):
    """B2 as printed; ``theta_dd`` is the reading of its unsubscripted theta-double-dot."""
    _, t1, psi, t2 = q
    fd, t1d, pd, t2d = qd
    fdd, t1dd, pdd, _ = qdd
    s1, c1, sp_, cp, s2, c2 = sin(t1), cos(t1), sin(psi), cos(psi), sin(t2), cos(t2)
    w1 = (
        fdd * (c1 * c2 - s1 * s2 * cp)
        + t1dd * sp_ * s2
        + pdd * c2
        - fd * t1d * (s1 * c2 + c1 * s2 * cp)
        + fd * pd * s1 * s2 * sp_
        - fd * t2d * (c1 * s2 + s1 * c2 * cp)
        + t1d * pd * cp * s2
        + t1d * t2d * sp_ * c2
        - pd * t2d * s2
    )
    w2 = (
        fdd * (-c1 * s2 - s1 * c2 * cp)
        + t1dd * sp_ * c2
        - pdd * s2
        - fd * t1d * (s1 * s2 - c1 * c2 * cp)
        + fd * pd * s1 * c2 * sp_
        + fd * t2d * (-c1 * c2 + s1 * s2 * cp)
        + t1d * pd * cp * c2
        - t1d * t2d * sp_ * s2
        - pd * t2d * c2
    )
    w3 = fdd * s1 * sp_ + t1dd * cp + theta_dd + fd * t1d * c1 * sp_ + fd * pd * s1 * cp - t1d * pd * sp_
    return np.array([w1, w2, w3])


def omega_dot_refs():
    return (
        S.compile_expr(S.OMEGA_U.applyfunc(S.time_derivative)),
        S.compile_expr(S.OMEGA_F.applyfunc(S.time_derivative)),
    )


def test_B1_sign_of_phi_ddot_in_omega3u_dot():
    ref_u, _ = omega_dot_refs()
    assert worst(lambda q, qd, qdd, p: printed_B1_rest(q, qd, qdd), lambda *s: ref_u(*s)[:2]) < AGREE
    assert worst(lambda q, qd, qdd, p: printed_B1_omega3u_dot(q, qd, qdd), lambda *s: ref_u(*s)[2]) > DISAGREE
    ours = lambda q, qd, qdd, p: aa._omega_rates(q, qd, qdd)[0]  # noqa: E731
    assert worst(ours, ref_u) < AGREE


def test_B2_sign_of_phi_dot_theta1_dot_in_omega2f_dot_and_theta2_ddot():
    _, ref_f = omega_dot_refs()
    # omega_1f_dot is right as printed
    assert worst(lambda q, qd, qdd, p: printed_B2(q, qd, qdd, qdd[3])[0], lambda *s: ref_f(*s)[0]) < AGREE
    # omega_2f_dot: the phi_dot theta1_dot term has the wrong sign
    assert worst(lambda q, qd, qdd, p: printed_B2(q, qd, qdd, qdd[3])[1], lambda *s: ref_f(*s)[1]) > DISAGREE
    # omega_3f_dot: the unsubscripted theta-double-dot must be theta2_ddot, not theta1_ddot
    assert worst(lambda q, qd, qdd, p: printed_B2(q, qd, qdd, qdd[1])[2], lambda *s: ref_f(*s)[2]) > DISAGREE
    assert worst(lambda q, qd, qdd, p: printed_B2(q, qd, qdd, qdd[3])[2], lambda *s: ref_f(*s)[2]) < AGREE
    ours = lambda q, qd, qdd, p: aa._omega_rates(q, qd, qdd)[1]  # noqa: E731
    assert worst(ours, ref_f) < AGREE


# ------------------------------------------------------------------ B3-B17
def jac(expr_vec):
    import sympy as sp

    return sp.Matrix(expr_vec).jacobian(sp.Matrix(S.QD))


def test_B3_to_B8_velocity_jacobians_are_right():
    assert worst(lambda q, qd, qdd, p: aa.jacobian_u(q), S.compile_expr(jac(S.OMEGA_U))) < AGREE
    assert worst(lambda q, qd, qdd, p: aa.jacobian_f(q), S.compile_expr(jac(S.OMEGA_F))) < AGREE


def test_B9_needs_theta1_dot():
    """B9 prints d/dt(d omega_1u / d phi_dot) = -theta_dot sin(theta1): the rate is theta1_dot."""
    ref = S.compile_expr(S.time_derivative(jac(S.OMEGA_U)[0, 0]))
    assert worst(lambda q, qd, qdd, p: -qd[3] * sin(q[1]), ref) > DISAGREE  # theta_dot read as theta2_dot
    assert worst(lambda q, qd, qdd, p: -qd[1] * sin(q[1]), ref) < AGREE
    assert worst(lambda q, qd, qdd, p: aa.jacobian_u_rate(q, qd)[0, 0], ref) < AGREE


def test_B10_to_B14_jacobian_rates_are_right():
    ref_u = S.compile_expr(jac(S.OMEGA_U).applyfunc(S.time_derivative))
    ref_f = S.compile_expr(jac(S.OMEGA_F).applyfunc(S.time_derivative))
    assert worst(lambda q, qd, qdd, p: aa.jacobian_u_rate(q, qd), ref_u) < AGREE
    assert worst(lambda q, qd, qdd, p: aa.jacobian_f_rate(q, qd), ref_f) < AGREE


def test_B15_to_B17_right_but_forearm_partials_missing():
    """A26 needs d omega_if / dq too; Appendix B gives only the upper arm's. They are not zero."""
    import sympy as sp

    ref_u = S.compile_expr(S.OMEGA_U.jacobian(sp.Matrix(S.Q)))
    ref_f = S.compile_expr(S.OMEGA_F.jacobian(sp.Matrix(S.Q)))
    assert worst(lambda q, qd, qdd, p: aa.omega_u_partials(q, qd), ref_u) < AGREE
    assert worst(lambda q, qd, qdd, p: np.zeros((3, 4)), ref_f) > DISAGREE  # omitting them
    assert worst(lambda q, qd, qdd, p: aa.omega_f_partials(q, qd), ref_f) < AGREE


# ------------------------------------------------------------------ A14, A15
def printed_A14(q, qd, p, c, half=True):
    """(A14) with the primed inertias of (A15) (``half``: its 1/2 factors) and a constant c."""
    M_f, l1, R = p[6], p[5], p[10]
    f = 0.5 if half else 1.0
    Iu = np.array([p[1], p[2] + f * M_f * l1**2, p[3] + f * M_f * l1**2])
    If = np.array([p[7], p[8] + f * M_f * R**2, p[9] + f * M_f * R**2])
    wu, wf = aa.omega_u(q, qd), aa.omega_f(q, qd)
    return 0.5 * Iu @ wu**2 + 0.5 * If @ wf**2 + c * (wu[1] * wf[1] + wu[2] * wf[2])


def test_A14_A15_kinetic_energy():
    ref = S.compile_expr(S.T_DEF)
    # A7 + A9 + A11-A13 as written are right
    assert worst(lambda q, qd, qdd, p: aa.kinetic_energy_definition(params_of(p), q, qd), ref) < AGREE

    # printed A14 with A15 as printed: wrong for the best constant c (fitted state by state)
    def best_c(q, qd, qdd, p, half):
        wu, wf = aa.omega_u(q, qd), aa.omega_f(q, qd)
        rest = printed_A14(q, qd, p, 0.0, half)
        return (ref(q, qd, qdd, p) - rest) / (wu[1] * wf[1] + wu[2] * wf[2])

    cs = np.array([best_c(*s, half=True) for s in states()]) / np.array(
        [s[3][6] * s[3][5] * s[3][10] for s in states()]
    )
    assert np.ptp(cs) > DISAGREE  # no single c = k M_f l1 R_fcm makes printed A14/A15 right
    cs = np.array([best_c(*s, half=False) for s in states()]) / np.array(
        [s[3][6] * s[3][5] * s[3][10] for s in states()]
    )
    assert np.ptp(cs) > DISAGREE  # even with A15's halves removed: the omega_3 product needs cos(theta2)
    # printed with halves removed and c = M_f l1 R_fcm: still wrong (the cos(theta2))
    assert worst(lambda q, qd, qdd, p: printed_A14(q, qd, p, p[6] * p[5] * p[10], half=False), ref) > DISAGREE
    # corrected
    assert worst(lambda q, qd, qdd, p: aa.kinetic_energy(params_of(p), q, qd), ref) < AGREE


# ------------------------------------------------------------------ potential
def test_A18_to_A22_and_B18_are_right():
    ref_ucm, ref_fcm = S.compile_expr(S.X_UCM_I), S.compile_expr(S.X_FCM_I)

    def printed_A18(q, qd, qdd, p):
        phi, t1 = q[0], q[1]
        return p[4] * np.array([sin(t1) * sin(phi), -sin(t1) * cos(phi), cos(t1)])

    def printed_A21(q, qd, qdd, p):
        phi, t1, psi, t2 = q
        return p[5] * np.array([sin(t1) * sin(phi), -sin(t1) * cos(phi), cos(t1)]) + p[10] * np.array(
            [
                cos(phi) * sin(psi) * sin(t2) + sin(phi) * (cos(psi) * cos(t1) * sin(t2) + sin(t1) * cos(t2)),
                sin(phi) * sin(psi) * sin(t2) - cos(phi) * (cos(psi) * cos(t1) * sin(t2) + sin(t1) * cos(t2)),
                -cos(psi) * sin(t1) * sin(t2) + cos(t1) * cos(t2),
            ]
        )

    def printed_A20(q, qd, qdd, p):  # in u, then the inverse rotations of A18
        l1, R, t2 = p[5], p[10], q[3]
        return aa.rotation_i_u(*q[:3]) @ np.array([l1 + R * cos(t2), R * sin(t2), 0.0])

    assert worst(printed_A18, ref_ucm) < AGREE
    assert worst(printed_A20, ref_fcm) < AGREE
    assert worst(printed_A21, ref_fcm) < AGREE
    U = S.compile_expr(S.U_GU_DEF + S.U_GF_DEF)
    assert worst(lambda q, qd, qdd, p: aa.gravitational_energy(params_of(p), q), U) < AGREE
    import sympy as sp

    dU_gu = S.compile_expr(sp.Matrix([S.U_GU_DEF]).jacobian(sp.Matrix(S.Q)))
    assert worst(lambda q, qd, qdd, p: printed_B18(q, p), dU_gu) < AGREE


def printed_B18(q, p):
    phi, t1 = q[0], q[1]
    a = p[0] * p[11] * p[4]
    return np.array([a * cos(phi) * sin(t1), a * sin(phi) * cos(t1), 0.0, 0.0])


def printed_B19(q, p):
    phi, t1, psi, t2 = q
    b, l1, R = p[6] * p[11], p[5], p[10]
    sf, cf, s1, c1, sp_, cp, s2, c2 = (
        sin(phi),
        cos(phi),
        sin(t1),
        cos(t1),
        sin(psi),
        cos(psi),
        sin(t2),
        cos(t2),
    )
    return b * np.array(
        [
            l1 * s1 * cf + R * (-sf * s2 * sp_ + cf * (c1 * s2 * cp + s1 * c2)),
            l1 * c1 * sf + R * sf * (-s1 * s2 * cp + c1 * c2),
            R * (cf * s2 * cp - sf * c1 * s2 * sp_),
            R * (cf * c2 * cp + sf * (c1 * c2 * cp - s1 * s2)),
        ]
    )


def test_B19_theta2_derivative_needs_sin_psi():
    import sympy as sp

    ref = S.compile_expr(sp.Matrix([S.U_GF_DEF]).jacobian(sp.Matrix(S.Q)))
    assert worst(lambda q, qd, qdd, p: printed_B19(q, p)[:3], lambda *s: ref(*s)[:3]) < AGREE
    assert worst(lambda q, qd, qdd, p: printed_B19(q, p)[3], lambda *s: ref(*s)[3]) > DISAGREE
    dU_gu = S.compile_expr(sp.Matrix([S.U_GU_DEF]).jacobian(sp.Matrix(S.Q)))
    both = lambda *s: ref(*s) + dU_gu(*s)  # noqa: E731
    assert worst(lambda q, qd, qdd, p: aa.gravity_torques(params_of(p), q), both) < AGREE


# ------------------------------------------------------------------ A24-A26
def printed_A25_minus_A26(q, qd, qdd, p):
    """(A25) - (A26) as printed: primed inertias of (A15) as printed, a constant coupling
    c = M_f l1 R_fcm (the only dimensionally possible reading), no cos(theta2)."""
    M_f, l1, R = p[6], p[5], p[10]
    c = M_f * l1 * R
    Iu = np.array([p[1], p[2] + M_f * l1**2 / 2, p[3] + M_f * l1**2 / 2])
    If = np.array([p[7], p[8] + M_f * R**2 / 2, p[9] + M_f * R**2 / 2])
    wu, wf = aa.omega_u(q, qd), aa.omega_f(q, qd)
    wu_dot, wf_dot = aa._omega_rates(q, qd, qdd)
    Ju, Jf, Jud, Jfd = (
        aa.jacobian_u(q),
        aa.jacobian_f(q),
        aa.jacobian_u_rate(q, qd),
        aa.jacobian_f_rate(q, qd),
    )
    Pu, Pf = aa.omega_u_partials(q, qd), aa.omega_f_partials(q, qd)
    k = np.array([0.0, 1.0, 1.0])  # sum over i = 2, 3
    lhs = (
        (Iu * wu_dot) @ Ju
        + (Iu * wu) @ Jud
        + (If * wf_dot) @ Jf
        + (If * wf) @ Jfd
        + c * ((k * wu_dot) @ Jf + (k * wu) @ Jfd)
        + c * ((k * wf_dot) @ Ju + (k * wf) @ Jud)
    )
    rhs = (Iu * wu) @ Pu + (If * wf) @ Pf + c * ((k * wu) @ Pf + (k * wf) @ Pu)
    prm = params_of(p)
    return lhs - rhs + aa.gravity_torques(prm, q)


def test_A25_A26_lagrange_equations():
    ref = S.euler_lagrange()
    assert worst(printed_A25_minus_A26, ref) > DISAGREE

    def ours(q, qd, qdd, p):
        prm = params_of(p)
        return aa.lagrange_lhs(prm, q, qd, qdd) - aa.kinetic_partials(prm, q, qd) + aa.gravity_torques(prm, q)

    assert worst(ours, ref) < AGREE

    def via_matrices(q, qd, qdd, p):
        prm = params_of(p)
        return aa.mass_matrix(prm, q) @ qdd + aa.bias(prm, q, qd) + aa.gravity_torques(prm, q)

    assert worst(via_matrices, ref) < AGREE
