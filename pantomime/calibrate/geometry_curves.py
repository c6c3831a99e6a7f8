"""The geometry fit of one tubing colour: its muscles' points and cords with the colour's force curve.

The muscles of one colour share its force law F(e) = k e + toe_force (1 - exp(-e /
toe_strain)) (:mod:`pantomime.model.tubing`), and the piece in the arm differs from the
chart or the Hooke sample by about 10 % (``urdf/muscles.toml``). Held at the file's
values, that error goes into every cord and leaves the fit at a normalized RMS of 6-11
on such an arm (docs/identify.md). So the curve is fitted with the points and cords of
all its muscles, under its own prior: the file's covariance of (k, toe_force,
toe_strain) (the bundled [E] one, or a Hooke fit's), else ``DEFAULT_K_REL`` on the force
scale. The curve's unknowns are its whitened coordinates z, curve = curve_file + L z with
L L^T that covariance, and the prior's rows are z itself; a direction the tensions do not
determine (most of toe_strain) keeps its prior.

Residuals are in force, (F(stretch_model) - F) / sigma_F per taut row (a stretch
residual would carry a sigma that moves with the curve); least squares
(``scipy.optimize.least_squares``, trust-region reflective, the Jacobian's sparsity
given: a muscle's rows depend on its own points and cord and on the curve). Covariance
s^2 (J^T J)^-1 (s the Birge scale) of (points, cords, z), carried to (points, cords,
curve) through L: the block the records keep, every muscle of the colour correlated
through the curve (:func:`pantomime.parameters.prior.from_records`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import least_squares

from ..model.tubing import TubingCurve, TubingLaws
from ..parameters.space import CURVE_PARAMETERS, MIN_FACTOR, free_points
from .errors import CalibrationFitError
from .stats import birge

DEFAULT_K_REL = 0.10  # [-] 1 sigma of the force scale of a curve without a covariance, [E] (as the prior's)
CURVE_BOUND = 5.0  # [prior sigma] box half-width of the curve's whitened coordinates
RANK_TOLERANCE = 1e-10  # [-] eigenvalues of the curve's covariance below this x the largest are no direction


def curve_factor(curve) -> np.ndarray:
    """L (3, r): the curve's prior covariance L L^T over (k, toe_force, toe_strain); Hooke's law: k only."""
    n = 1 if curve.law == "linear" else 3
    if curve.covariance is not None:
        cov = np.zeros((3, 3))
        cov[:n, :n] = np.asarray(curve.covariance, dtype=float)[:n, :n]
    else:  # a common force scale: k and toe_force together, the toe's strain scale alone
        scale = curve.params.copy()
        scale[2] = 0.0
        cov = DEFAULT_K_REL**2 * np.outer(scale, scale)
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    keep = w > RANK_TOLERANCE * max(float(w.max()), 0.0)
    return V[:, keep] * np.sqrt(w[keep])


def trial_curve(curve, L: np.ndarray, z: np.ndarray):
    """The curve at whitened coordinates ``z``, each parameter kept >= MIN_FACTOR x the file's (a valid law)."""
    base = curve.params
    params = np.maximum(base + L @ z, MIN_FACTOR * base)
    return curve.with_params(params, None, curve.source)


@dataclasses.dataclass(frozen=True)
class ColourFit:
    """One colour's fitted curve, and the least-squares solution over its muscles.

    Attributes:
        key: the colour. curve: the file's curve. L: its prior factor (3, r).
        names: the fitted quantities (the muscles' points and cords, then the curve), as
            :mod:`pantomime.parameters` names them. x: the fitted (points, cords, z).
        cov: covariance of (points, cords, curve) [SI units] in ``names`` order.
        slices: per muscle, its slice of x. fitted_curve: the curve at the optimum.
        chi2, dof, birge, condition, nfev: the group's.
        normalized: per muscle, (F_model - F) / sigma_F of its taut rows.
        stretch_residual: per muscle, model stretch minus the fitted curve's inverse of each tension [m].
    """

    key: str
    curve: TubingCurve
    L: np.ndarray
    names: list[str]
    x: np.ndarray
    cov: np.ndarray
    slices: list[slice]
    fitted_curve: TubingCurve
    chi2: float
    dof: int
    birge: float
    condition: float
    nfev: int
    normalized: list[np.ndarray]
    stretch_residual: list[np.ndarray]

    @property
    def curve_names(self) -> list[str]:
        """The curve's names in theta: ``curve.COLOUR.k|toe_force|toe_strain``."""
        return [f"curve.{self.key}.{p}" for p in CURVE_PARAMETERS]

    @property
    def curve_cov(self) -> np.ndarray:
        """The fitted curve's covariance (3, 3) [N^2, N^2, N, -]."""
        return self.cov[-3:, -3:]

    def update(self) -> dict:
        """The muscle file's ``tubing_curve`` update for ``calibrate apply`` (as a Hooke fit writes it)."""
        c = self.fitted_curve
        return {
            "file": "muscles",
            "colour": self.key,
            "field": "tubing_curve",
            "value": {"law": c.law, "k": c.k, "toe_force": c.toe_force, "toe_strain": c.toe_strain},
            "sigma": np.sqrt(np.maximum(np.diag(self.curve_cov), 0.0)).tolist(),
            "covariance": self.curve_cov.tolist(),
            "unit": ["N", "N", "-"],
        }


def _x0(muscle) -> np.ndarray:
    return np.concatenate([*(np.array(muscle.path[i].xyz) for i in free_points(muscle)), [muscle.cord_length]])


def _with_x(muscle, x: np.ndarray, curve):
    idx = free_points(muscle)
    path = list(muscle.path)
    for n, k in enumerate(idx):
        path[k] = dataclasses.replace(path[k], xyz=tuple(float(v) for v in x[3 * n : 3 * n + 3]))
    return dataclasses.replace(muscle, path=tuple(path), cord_length=float(x[-1]), curve=curve)


def fit_colour(table, kin, muscles, rows, key: str, bound: float, prior: float) -> ColourFit:
    """Fit the muscles ``muscles`` (of colour ``key``, taut ``rows`` each) and their shared curve.

    Args:
        table: the geometry CSV. kin: :class:`~.geometry.PoseKinematics` of its poses.
        bound: box half-width of the points and cords [m]. prior: their weak prior's 1 sigma [m].
    """
    curve = muscles[0].curve
    L = curve_factor(curve)
    x0s = [_x0(m) for m in muscles]
    sizes = [len(x) for x in x0s]
    starts = np.cumsum([0, *sizes])
    slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:], strict=True)]
    n_geo, r = int(starts[-1]), L.shape[1]
    x0 = np.concatenate([*x0s, np.zeros(r)])
    F = [table.columns["tension"][rw] for rw in rows]
    sF = [table.columns["tension_sigma"][rw] for rw in rows]
    lam = [table.columns["lambda"][rw] for rw in rows]
    rests = [m.tubing_rest_length for m in muscles]

    def residual(x):
        c = trial_curve(curve, L, x[n_geo:])
        out = []
        for m, sl, rw, f, sf, la, rest in zip(muscles, slices, rows, F, sF, lam, rests, strict=True):
            stretch = kin.stretch(_with_x(m, x[sl], c), rw, la)
            out.append((TubingLaws.from_curves([c], [rest]).force(stretch) - f) / sf)
        return np.concatenate([*out, (x[:n_geo] - x0[:n_geo]) / prior, x[n_geo:]])

    n_rows = sum(len(rw) for rw in rows)
    sparsity = np.zeros((n_rows + n_geo + r, n_geo + r), bool)
    at = 0
    for sl, rw in zip(slices, rows, strict=True):
        sparsity[at : at + len(rw), sl] = True
        sparsity[at : at + len(rw), n_geo:] = True
        at += len(rw)
    sparsity[n_rows:, :] = np.eye(n_geo + r, dtype=bool)
    low = np.concatenate([x0[:n_geo] - bound, np.full(r, -CURVE_BOUND)])
    high = np.concatenate([x0[:n_geo] + bound, np.full(r, CURVE_BOUND)])
    try:
        fit = least_squares(residual, x0, bounds=(low, high), method="trf", x_scale=np.r_[np.full(n_geo, bound),
                            np.ones(r)], diff_step=1e-6, jac_sparsity=sparsity, max_nfev=200 * (n_geo + r))  # fmt: skip
    except (ValueError, np.linalg.LinAlgError) as e:
        raise CalibrationFitError(f"{table.path}: fit of the {key} muscles and their curve failed ({e})") from e
    if fit.status <= 0:
        raise CalibrationFitError(
            f"{table.path}: the fit of the {key} muscles and their curve did not converge ({fit.message}); "
            "check the horn angles, the pose angles and the tubing colours in the muscle file"
        )
    fitted = trial_curve(curve, L, fit.x[n_geo:])
    stretch_residual = []  # model stretch - the fitted curve's inverse of each tension [m]
    for m, sl, rw, f, la, rest in zip(muscles, slices, rows, F, lam, rests, strict=True):
        stretch = kin.stretch(_with_x(m, fit.x[sl], fitted), rw, la)
        stretch_residual.append(stretch - TubingLaws.from_curves([fitted], [rest]).stretch_for_force(f))
    return _solution(fit, key, curve, L, fitted, muscles, rows, slices, n_geo, prior, stretch_residual)


def _solution(fit, key, curve, L, fitted, muscles, rows, slices, n_geo, prior, stretch_residual) -> ColourFit:
    """The fit's covariance in (points, cords, curve) and the per-muscle residuals."""
    n_rows = sum(len(rw) for rw in rows)
    data = fit.fun[:n_rows]
    r = L.shape[1]
    chi2, dof = float(data @ data), n_rows - n_geo - r
    s = birge(chi2, dof)
    J = fit.jac.toarray() if hasattr(fit.jac, "toarray") else np.asarray(fit.jac)
    JTJ = J.T @ J
    P = np.linalg.pinv(JTJ) * s**2
    D = np.r_[np.full(n_geo, prior), np.ones(r)]  # in prior sigmas: the condition number does not mix units
    condition = float(np.linalg.cond(JTJ * np.outer(D, D)))
    T = np.zeros((n_geo + 3, n_geo + r))  # (points, cords, z) -> (points, cords, curve)
    T[:n_geo, :n_geo] = np.eye(n_geo)
    T[n_geo:, n_geo:] = L
    cov = T @ P @ T.T
    names = []
    for m in muscles:
        names += [f"{m.name}.path[{i}].{a}" for i in free_points(m) for a in "xyz"] + [f"{m.name}.cord_length"]
    names += [f"curve.{key}.{p}" for p in CURVE_PARAMETERS]
    bounds = np.cumsum([0, *(len(rw) for rw in rows)])
    normalized = [data[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return ColourFit(key, curve, L, names, fit.x, 0.5 * (cov + cov.T), slices, fitted, chi2, dof, s,
                     condition, int(fit.nfev), normalized, stretch_residual)  # fmt: skip
