"""The seed's Appendix A quantities derived with sympy from their own definitions.

Nothing here is copied from the printed A8-A15, A18-A22 or Appendix B: angular
velocities come from the rotation matrices (A1-A6) as R^T dR/dt, the forearm centre of
mass velocity is the time derivative of its inertial position, the kinetic energy is
sum(1/2 I w^2) + 1/2 M v^2, the potential is M g x_i. Expressions are compiled with
``lambdify`` into functions of (q, qd, qdd, params); params in ``PARAMS`` order.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import sympy as sp

phi, t1, psi, t2 = Q = sp.symbols("phi theta1 psi theta2", real=True)
QD = sp.symbols("phi_d theta1_d psi_d theta2_d", real=True)
QDD = sp.symbols("phi_dd theta1_dd psi_dd theta2_dd", real=True)
PARAMS = sp.symbols("M_u I_1u I_2u I_3u R_ucm l1 M_f I_1f I_2f I_3f R_fcm g", real=True)
M_u, I_1u, I_2u, I_3u, R_ucm, l1, M_f, I_1f, I_2f, I_3f, R_fcm, g = PARAMS


def time_derivative(expr):
    """d/dt of an expression in q and qd (chain rule)."""
    return sum(sp.diff(expr, q) * qd for q, qd in zip(Q, QD, strict=True)) + sum(
        sp.diff(expr, qd) * qdd for qd, qdd in zip(QD, QDD, strict=True)
    )


def passive_z(a):
    """(A1), (A3), (A6): passive rotation about z."""
    return sp.Matrix([[sp.cos(a), sp.sin(a), 0], [-sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def passive_x(a):
    """(A2): passive rotation about x."""
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), sp.sin(a)], [0, -sp.sin(a), sp.cos(a)]])


LAMBDA_TU = sp.Matrix([[0, 0, 1], [0, -1, 0], [1, 0, 0]])  # (A4)
LAMBDA_U = LAMBDA_TU * passive_z(psi) * passive_x(t1) * passive_z(phi)  # inertial -> u
LAMBDA_F = passive_z(t2) * LAMBDA_U  # inertial -> f (A6)


def body_omega(passive):
    """Body-frame angular velocity of a passive matrix L (body = L inertial): skew = L dL^T/dt."""
    L = passive
    W = L * L.T.applyfunc(time_derivative)
    return sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])


OMEGA_U = body_omega(LAMBDA_U)
OMEGA_F = body_omega(LAMBDA_F)
X_ELBOW_I = LAMBDA_U.T * sp.Matrix([l1, 0, 0])
X_FCM_I = X_ELBOW_I + LAMBDA_F.T * sp.Matrix([R_fcm, 0, 0])
X_UCM_I = LAMBDA_U.T * sp.Matrix([R_ucm, 0, 0])
V_FCM_F = LAMBDA_F * X_FCM_I.applyfunc(time_derivative)  # forearm COM velocity, f components
T_DEF = (
    sp.Rational(1, 2) * (I_1u * OMEGA_U[0] ** 2 + I_2u * OMEGA_U[1] ** 2 + I_3u * OMEGA_U[2] ** 2)
    + sp.Rational(1, 2) * M_f * (V_FCM_F.T * V_FCM_F)[0]
    + sp.Rational(1, 2) * (I_1f * OMEGA_F[0] ** 2 + I_2f * OMEGA_F[1] ** 2 + I_3f * OMEGA_F[2] ** 2)
)
U_GU_DEF = M_u * g * X_UCM_I[0]  # x_i is up
U_GF_DEF = M_f * g * X_FCM_I[0]


def compile_expr(expr):
    """A numpy function f(q, qd, qdd, params) of a sympy expression (scalar or matrix)."""
    f = sp.lambdify((Q, QD, QDD, PARAMS), expr, modules="numpy", cse=True)
    zero = np.zeros(4)
    return lambda q, qd=zero, qdd=zero, params=None: np.array(f(q, qd, qdd, params), dtype=float).squeeze()


@cache
def euler_lagrange():
    """d/dt dL/dqd - dL/dq (kinetic and gravity parts) from the definitions, compiled."""
    L = T_DEF - U_GU_DEF - U_GF_DEF
    eqs = [time_derivative(sp.diff(L, qd)) - sp.diff(L, q) for q, qd in zip(Q, QD, strict=True)]
    return compile_expr(sp.Matrix(eqs))


def random_states(n: int, seed: int):
    """n seeded random (q, qd, qdd, params) tuples away from theta1 = 0 (SI units)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.array(
            [
                rng.uniform(-np.pi, np.pi),
                rng.uniform(0.2, np.pi - 0.2),
                rng.uniform(-np.pi, np.pi),
                rng.uniform(0.0, 2.5),
            ]
        )
        params = np.array([0.3, 4e-5, 6e-3, 6e-3, 0.13, 0.29, 0.2, 4e-5, 2.8e-3, 2.8e-3, 0.17, 9.81])
        params = params * rng.uniform(0.5, 1.5, params.size)
        yield q, rng.normal(0.0, 2.0, 4), rng.normal(0.0, 5.0, 4), params
