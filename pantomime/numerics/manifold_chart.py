"""Local coordinates on the configuration manifold, for the integrator (compiled).

Each integration step works in a chart around its starting configuration q_base:
``q = integrate(q_base, delta)`` with ``delta`` in R^nv, and ``delta_dot = Jr(delta)^-1 v``
(Jr: the right Jacobian of the exponential, Pinocchio's ``dIntegrate``). For a vector
joint (revolute, prismatic: nq == nv) the chart is ``q_base + delta``; for a spherical
joint (unit quaternion x, y, z, w) it is ``q_base * exp(delta)``, so the quaternion stays
unit to rounding without renormalisation. Both are Pinocchio's own maps, written out
here so that a whole Runge-Kutta step can run compiled; ``tests/test_kernels.py`` checks
them against ``pin.integrate`` and ``pin.dIntegrate``.

``layout`` (njoints - 1, 4) int64: per moving joint its kind (:data:`VECTOR`,
:data:`QUATERNION`), idx_q, idx_v and nv.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numba import njit

VECTOR, QUATERNION = 0, 1


def chart_layout(model: pin.Model) -> np.ndarray:
    """The ``layout`` array of a Pinocchio model.

    Raises:
        NotImplementedError: a joint whose configuration is neither a vector nor a unit
            quaternion (free-flyer, planar, unbounded revolute).
    """
    rows = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == joint.nv:
            kind = VECTOR
        elif joint.shortname() == "JointModelSpherical":
            kind = QUATERNION
        else:
            raise NotImplementedError(
                f"joint {j} ({model.names[j]}) is a {joint.shortname()}; the integrator's chart handles "
                "joints whose configuration is a vector (revolute, prismatic) or a unit quaternion (spherical)"
            )
        rows.append((kind, joint.idx_q, joint.idx_v, joint.nv))
    return np.array(rows, dtype=np.int64).reshape(-1, 4)


@njit(cache=True, error_model="numpy", _nrt=False)
def chart_point(q_base, delta, layout, out):
    """Out = integrate(q_base, delta): vector q + delta, quaternion q * exp(delta) (x, y, z, w)."""
    for j in range(layout.shape[0]):
        kind, iq, iv = layout[j, 0], layout[j, 1], layout[j, 2]
        if kind == VECTOR:
            for i in range(layout[j, 3]):
                out[iq + i] = q_base[iq + i] + delta[iv + i]
            continue
        d0, d1, d2 = delta[iv], delta[iv + 1], delta[iv + 2]
        theta = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        s = 0.5 - theta * theta / 48.0 if theta < 1e-4 else math.sin(0.5 * theta) / theta  # sin(t/2)/t
        ex, ey, ez, ew = s * d0, s * d1, s * d2, math.cos(0.5 * theta)
        x, y, z, w = q_base[iq], q_base[iq + 1], q_base[iq + 2], q_base[iq + 3]
        out[iq] = w * ex + x * ew + y * ez - z * ey
        out[iq + 1] = w * ey - x * ez + y * ew + z * ex
        out[iq + 2] = w * ez + x * ey - y * ex + z * ew
        out[iq + 3] = w * ew - x * ex - y * ey - z * ez


@njit(cache=True, error_model="numpy", _nrt=False)
def chart_points(q_base, delta, layout, out):
    """:func:`chart_point` of each row: ``q_base`` (N, nq), ``delta`` (N, nv), ``out`` (N, nq)."""
    for i in range(q_base.shape[0]):
        chart_point(q_base[i], delta[i], layout, out[i])


@njit(cache=True, error_model="numpy", _nrt=False)
def chart_rate(delta, v, layout, out):
    """Out = d(delta)/dt = Jr(delta)^-1 v per quaternion joint, v for vector joints."""
    for i in range(v.shape[0]):  # (no ``out[:] = v``: see dopri5's note on compile time)
        out[i] = v[i]
    for j in range(layout.shape[0]):
        if layout[j, 0] == VECTOR:
            continue
        iv = layout[j, 2]
        d0, d1, d2 = delta[iv], delta[iv + 1], delta[iv + 2]
        theta2 = d0 * d0 + d1 * d1 + d2 * d2
        if theta2 < 1e-8:
            c = 1.0 / 12.0 + theta2 / 720.0
        else:
            theta = math.sqrt(theta2)
            c = 1.0 / theta2 - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
        w0, w1, w2 = v[iv], v[iv + 1], v[iv + 2]
        a0, a1, a2 = d1 * w2 - d2 * w1, d2 * w0 - d0 * w2, d0 * w1 - d1 * w0  # delta x v
        b0, b1, b2 = d1 * a2 - d2 * a1, d2 * a0 - d0 * a2, d0 * a1 - d1 * a0  # delta x (delta x v)
        out[iv] = w0 + 0.5 * a0 + c * b0
        out[iv + 1] = w1 + 0.5 * a1 + c * b1
        out[iv + 2] = w2 + 0.5 * a2 + c * b2
