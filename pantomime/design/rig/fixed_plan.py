"""The quasi-static linear spread of a designed plan, re-scored for other tubing without redesigning.

:func:`pantomime.design.robust.static_spread` scores a set at holds every 0.1 s: the arm
held by the set's horn angles at the planned pose q_i answers a parameter error by
``dq = K^-1 dQ``, the hand by ``M dq``. With the plan's hold tensions f_i kept (the
designer's tensions depend on the rig only through its limits), every part of that
figure but the tubing's is the same on another rig, so it is split once per plan into

    K = Kg + A diag(k) A^T            Kg: gravity and the cords' geometric part
    dQ = geo + A diag(k) ds + A dF    geo = dA f - dg, ds the stretch error (path, cord),
                                      dF the force error of the curves at the strain

(``ds = df / k`` on the plan's rig: a path or cord error moves the stretch by the same
millimetres whatever the tubing). Another rig changes only k (the slope of its colour's
curve at the strain that carries f_i, over its rest length) and dF (its colour's curve
gradient there, with the colour's covariance; muscles of one colour share it). So a
candidate is scored in milliseconds, exactly as :func:`~pantomime.design.robust.static_spread`
would score the same tensions on it (a test checks the two on the plan's own rig).

The non-curve parameters' factor is built here from the belief's covariance, which must
not couple the curves to the rest (the documented prior does not).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import DesignError


@dataclass(frozen=True)
class PlanData:
    """What a plan's spread is made of, tubing apart (module docstring). Holds i, muscles j, columns c.

    Attributes:
        label: the set's name. A: moment arms (H, nv, m) [m]. M: hand Jacobian (H, 3, nv) [m].
        Kg: stiffness without the tubing's part (H, nv, nv) [N m/rad]. geo: (H, nv, r) [N m].
        ds: stretch errors (H, m, r) [m]. f: hold tensions (H, m) [N], per whitened column c.
        t, length, length_rate, tension: the plan's samples [s], path lengths [m] and rates
            [m/s], planned tensions [N] (N, m): for the servo limits.
    """

    label: str
    A: np.ndarray
    M: np.ndarray
    Kg: np.ndarray
    geo: np.ndarray
    ds: np.ndarray
    f: np.ndarray
    t: np.ndarray
    length: np.ndarray
    length_rate: np.ndarray
    tension: np.ndarray


def non_curve_factor(belief) -> np.ndarray:
    """L (n, r) with L L^T the belief's covariance of every parameter but the curves' (those rows zero)."""
    kinds = np.asarray(belief.space.kinds)
    curve = kinds == "curve"
    C = np.array(belief.covariance, dtype=float)
    if np.any(C[np.ix_(curve, ~curve)] != 0):
        raise DesignError(
            "rig-design needs the tubing curves' uncertainty uncoupled from the other parameters' (the documented "
            "uncertainties are); this belief couples them"
        )
    C[curve, :] = 0.0
    C[:, curve] = 0.0
    s = np.sqrt(np.clip(np.diag(C), 0.0, None))
    scale = np.where(s > 0, s, 1.0)
    w, V = np.linalg.eigh((C / np.outer(scale, scale) + (C / np.outer(scale, scale)).T) / 2)
    keep = w > 1e-12 * max(float(w.max()), 0.0)
    return scale[:, None] * V[:, keep] * np.sqrt(w[keep])


def plan_data(design, belief, label: str, L: np.ndarray | None = None, stride: float | None = None) -> PlanData:
    """Split ``design``'s quasi-static spread (module docstring); ``L`` the non-curve factor (default: built).

    ``stride`` [s]: the holds' spacing (default static_spread's).
    """
    from ...sensitivity.holds import STATIC_STEP, force_derivatives, marker_jacobian_at, stiffness
    from ..robust import STEP, STRIDE, _holds_of, _tension_derivatives, _tensions_and_arms
    from ..servo_commands import path_lengths

    arm, space = design.arm, belief.space
    L = non_curve_factor(belief) if L is None else L
    idx, holds = _holds_of(design, STRIDE if stride is None else stride)
    q = design.q[idx]
    dQ = force_derivatives(arm, space, belief.mean, holds, q, L, np.full(L.shape[1], STEP / STATIC_STEP))
    df = _tension_derivatives(arm, space, belief.mean, holds, L)
    A, M, Kg, geo, ds, f = [], [], [], [], [], []
    for i, h in enumerate(holds):
        fi, Ai, k = _tensions_and_arms(arm, q[i], h.lam)
        A.append(Ai)
        M.append(marker_jacobian_at(arm, q[i])[0])
        Kg.append(stiffness(arm, q[i], h.lam, h.gravity) - (Ai * k) @ Ai.T)
        geo.append(dQ[i] - Ai @ df[i])
        ds.append(np.divide(df[i], k[:, None], out=np.zeros_like(df[i]), where=k[:, None] > 0))
        f.append(fi)
    length, rate = path_lengths(arm, design.q, design.v)
    return PlanData(
        label, np.array(A), np.array(M), np.array(Kg), np.array(geo), np.array(ds), np.array(f), design.t, length,
        rate, design.tensions.tension,
    )  # fmt: skip


@dataclass(frozen=True)
class MuscleTubing:
    """One muscle's tubing at a plan's holds: slope k (H,) [N/m] and curve gradient (H, 3) [N per parameter].

    ``key``: its curve's group (a colour: the muscles of one colour share their curve's error).
    """

    key: str
    slope: np.ndarray
    gradient: np.ndarray


def muscle_tubing(data: PlanData, j: int, key: str, curve, rest_length: float) -> MuscleTubing:
    """Muscle ``j``'s tubing (``curve``, of group ``key``) cut to ``rest_length`` [m], at ``data``'s hold tensions."""
    f = data.f[:, j]
    strain = curve.strain_for_force(np.maximum(f, 0.0))
    taut = f > 0
    slope = np.where(taut, curve.stiffness(strain) / rest_length, 0.0)
    gradient = np.where(taut[:, None], curve.gradient(strain), 0.0)
    return MuscleTubing(key, slope, gradient)


def spread_of(data: PlanData, tubing: list[MuscleTubing], curve_factors: dict) -> tuple[float, np.ndarray]:
    """(spread [m], per-hold spread (H,) [m]) of the plan on a rig with ``tubing`` per muscle.

    ``curve_factors``: group key -> 3x3 factor of its curve's covariance (L L^T = covariance).
    """
    k = np.stack([t.slope for t in tubing], axis=1)  # (H, m)
    K = data.Kg + np.einsum("hvm,hm,hwm->hvw", data.A, k, data.A)
    columns = [data.geo + np.einsum("hvm,hm,hmr->hvr", data.A, k, data.ds)]
    for key in dict.fromkeys(t.key for t in tubing):
        dF = np.zeros(data.f.shape + (3,))
        for j, t in enumerate(tubing):
            if t.key == key:
                dF[:, j] = t.gradient @ curve_factors[key]
        columns.append(np.einsum("hvm,hmc->hvc", data.A, dF))
    X = np.concatenate(columns, axis=2)
    J = np.einsum("hxv,hvr->hxr", data.M, np.linalg.solve(K, X))
    per_hold = np.sqrt(np.sum(J**2, axis=(1, 2)))
    return float(np.sqrt(np.mean(per_hold**2))), per_hold


def curve_factor(curve) -> np.ndarray:
    """A 3x3 factor of ``curve``'s covariance (zero without one)."""
    if curve.covariance is None:
        return np.zeros((3, 3))
    w, V = np.linalg.eigh(np.array(curve.covariance))
    return V * np.sqrt(np.clip(w, 0.0, None))


__all__ = ["MuscleTubing", "PlanData", "curve_factor", "muscle_tubing", "non_curve_factor", "plan_data", "spread_of"]
