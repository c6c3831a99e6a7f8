"""The seed's claim: with phi = 0 or pi the equations reduce to the planar two-link arm.

It holds when, besides phi = 0 or pi, psi = 0 (so that z_u, the elbow axis, is along
the theta1 axis x' = +/- x_i, the vertical: the arm moves in the horizontal plane) and
phi_dot = psi_dot = 0. The in-plane rows (theta1, theta2) are then the textbook planar
equations; the out-of-plane rows stay at rest only in 0 g (in 1 g the horizontal arm
sags: something, a table, must carry the weight), and the in-plane rows feel no gravity.
Textbook form (Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, 2006, 7.4;
the same as Uno, Kawato & Suzuki 1989), written here independently of the seed.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantomime.derivations import appendix_a as aa

N_STATES = 50  # seeded random planar states per shoulder direction
AGREE = 1e-12  # relative: double-precision rounding of a few dozen terms


def planar_two_link(m2, l1, lc2, I1_shoulder, I2_com, q2, qd1, qd2):
    """Mass matrix [kg m^2] and Coriolis/centrifugal torques [N m] of the planar two-link arm.

    I1_shoulder: link 1 about the shoulder axis; I2_com: link 2 about its COM; lc2: elbow
    to COM of link 2; q2 the elbow angle relative to link 1.
    """
    c2, s2 = np.cos(q2), np.sin(q2)
    m11 = I1_shoulder + I2_com + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
    m12 = I2_com + m2 * (lc2**2 + l1 * lc2 * c2)
    m22 = I2_com + m2 * lc2**2
    h = -m2 * l1 * lc2 * s2
    coriolis = np.array([h * qd2 * qd1 + h * (qd1 + qd2) * qd2, -h * qd1**2])
    return np.array([[m11, m12], [m12, m22]]), coriolis


@pytest.fixture(scope="module")
def params(seed_arm):
    return aa.parameters_from_model(seed_arm.model, g=0.0)


@pytest.mark.parametrize("phi", [0.0, np.pi])
def test_planar_reduction(params, phi):
    p = params
    rng = np.random.default_rng(3)
    in_plane = [1, 3]
    for _ in range(N_STATES):
        q = np.array([phi, rng.uniform(0.2, np.pi - 0.2), 0.0, rng.uniform(0.0, 2.5)])
        qd = np.array([0.0, rng.normal(0, 3), 0.0, rng.normal(0, 3)])
        M_planar, C_planar = planar_two_link(p.M_f, p.l1, p.R_fcm, p.I_3u, p.I_3f, q[3], qd[1], qd[3])
        M = aa.mass_matrix(p, q)
        np.testing.assert_allclose(M[np.ix_(in_plane, in_plane)], M_planar, rtol=AGREE, atol=AGREE * np.abs(M).max())
        b = aa.bias(p, q, qd)
        np.testing.assert_allclose(b[in_plane], C_planar, rtol=AGREE, atol=AGREE * np.abs(C_planar).max())
        # in 0 g with torques only in the plane, the motion stays in the plane
        tau = np.zeros(4)
        tau[in_plane] = rng.normal(0, 0.1, 2)
        qdd = aa.accelerations(p, q, qd, tau)
        scale = np.abs(qdd).max()
        assert np.abs(qdd[[0, 2]]).max() < AGREE * scale
        expected = np.linalg.solve(M_planar, tau[in_plane] - C_planar)
        np.testing.assert_allclose(qdd[in_plane], expected, rtol=1e-10, atol=1e-10 * scale)


def test_planar_rows_feel_no_gravity_but_the_arm_sags(params):
    """In 1 g the in-plane rows carry no gravity torque (B18, corrected B19); the others do."""
    p = aa.SegmentParameters(**{**params.__dict__, "g": 9.81})
    q = np.array([0.0, 1.0, 0.0, 0.8])
    G = aa.gravity_torques(p, q)
    assert np.abs(G[[1, 3]]).max() < AGREE
    assert np.abs(G[[0, 2]]).max() > 0.1  # [N m]: the weight of the horizontal arm
