"""Muscle path points, cord lengths and tubing curves from tensions measured at many poses.

Seed: in-line force sensors. At each pose (seed angles phi, theta1, psi, theta2 [rad])
and horn angle lambda [rad] an in-line sensor reads the tension F [N] of a muscle. The
model stretch comes from pantomime's own muscle layer (path through the points, minus
cord and tubing rest length, plus r lambda), so the fit is of exactly the model the
simulator uses. The free parameters are the coordinates of the path points that move
relative to each other (endpoints of a segment that crosses a joint) and the muscle's
cord length, bounded to +/- ``bound`` [m] around the nominal ones; points joined only to
points on their own link change the length by a constant, as the cord does, and are
held fixed. The nominal values also enter as a weak prior (1 sigma = ``PRIOR``), so a
direction the poses cannot determine (for a muscle crossing only the elbow, the two
points' common offset along the elbow axis) keeps its nominal value with an honest
uncertainty instead of a singular covariance. Rows with F below ``SLACK_SIGMAS`` sigma
are slack (a slack cord only says stretch <= 0) and are left out.

The tubing curves (``curves``):

- ``"fit"`` (default): the muscles of one colour share its force curve, and the piece in
  the arm differs from the chart or a Hooke sample by about 10 %; so each colour's curve
  is fitted together with the points and cords of all its muscles, the muscle file's
  covariance of the curve as its prior (:mod:`.geometry_curves`; residuals in force).
  A muscle with its own curve is fitted with it held, as below.
- ``"hold"``: each muscle alone, the curve held at the muscle file's values: the measured
  stretch is the curve's inverse of F, and the cord absorbs the curve's error. The
  result says how the points and cords would move with the curve and what the data say
  of it (:mod:`.geometry_covariance`).

Fitted by ``scipy.optimize.least_squares``; uncertainty cov = s^2 (J^T J)^-1 with J the
Jacobian of the normalized residuals and s^2 = max(1, chi2 / dof). The data pin each
muscle's length (cord plus path) over the poses far better than any one coordinate (the
points slide along the cord): ``extra["covariance"]`` keeps the full covariance of
everything fitted; ``calibrate apply`` copies it into the record (and a fitted curve into
the muscle file), and :func:`pantomime.parameters.prior.from_records` makes the
ensembles' and the identification's prior from it, points, cords and curves correlated.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from ..model.muscle_file import Muscle
from ..parameters.space import curve_key, free_points
from . import limits
from .errors import CalibrationDataError, CalibrationFitError
from .estimate import Estimate
from .geometry_covariance import held_curve, joined, measured_stretch
from .geometry_curves import ColourFit, fit_colour
from .results import CalibrationResult, utc_now
from .stats import birge
from .table import Table, read_table

BOUND = 0.02  # [m] default box half-width around each nominal coordinate
SLACK_SIGMAS = 3.0  # rows with tension < this many sigma are treated as slack
BAD_POSE_SIGMAS = 3.0  # |normalized residual| above this: reported as a bad pose
PRIOR = 0.01  # [m] 1-sigma trust in the nominal (anatomical) point: a weak prior
CONDITION_LIMIT = 1e8  # J^T J condition number above which parameters are not identified
CURVES = ("fit", "hold")  # what the fit does with the tubing curves (fit_geometry's ``curves``)


def _replace_points(muscle, indices, flat):
    path = list(muscle.path)
    for n, k in enumerate(indices):
        path[k] = dataclasses.replace(path[k], xyz=tuple(float(v) for v in flat[3 * n : 3 * n + 3]))
    return dataclasses.replace(muscle, path=tuple(path))


def model_stretch(model, muscle, datas, lam) -> np.ndarray:
    """Stretch [m] of ``muscle`` at each pose (``datas`` after forwardKinematics) and lambda."""
    from ..physics.muscle_layer import MuscleLayer

    layer = MuscleLayer(model, (muscle,), source="geometry fit")
    zero = np.zeros(1)
    return np.array([layer.state(d, np.array([l_]), zero)[0].stretch[0] for d, l_ in zip(datas, lam, strict=True)])


class PoseKinematics:
    """Joint placements of every pose, so a muscle's stretch is evaluated for all poses at once.

    Uses the real :class:`~pantomime.physics.muscle_layer.MuscleLayer` of each trial muscle for its
    point-to-joint mapping, local coordinates and rest lengths; equal to
    :func:`model_stretch` (tested), about 50x faster inside the fit.
    """

    def __init__(self, model, q: np.ndarray):
        self.model = model
        self.datas = []
        n = model.njoints
        self.R = np.zeros((len(q), n, 3, 3))  # [-] oMi rotations per pose and joint
        self.t = np.zeros((len(q), n, 3))  # [m] oMi translations
        for p, qi in enumerate(q):
            d = model.createData()
            pin.forwardKinematics(model, d, qi, np.zeros(model.nv))
            self.datas.append(d)
            for j in range(n):
                self.R[p, j] = d.oMi[j].rotation
                self.t[p, j] = d.oMi[j].translation

    def stretch(self, muscle, rows: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """Stretch [m] of ``muscle`` at the poses ``rows`` with horn angles ``lam`` [rad]."""
        from ..physics.muscle_layer import MuscleLayer

        layer = MuscleLayer(self.model, (muscle,), source="geometry fit")
        jid = layer.point_joint
        R, t = self.R[rows][:, jid], self.t[rows][:, jid]  # (rows, points, ...)
        world = np.einsum("rpij,pj->rpi", R, layer.point_local) + t
        seg = np.linalg.norm(world[:, layer.seg_b] - world[:, layer.seg_a], axis=2)
        return seg.sum(axis=1) - layer.slack_length[0] + layer.horn_radius[0] * lam


#: the columns of a geometry CSV and their units (None: text)
COLUMNS = {
    "pose": None,
    "phi": "rad",
    "theta1": "rad",
    "psi": "rad",
    "theta2": "rad",
    "muscle": None,
    "lambda": "rad",
    "tension": "N",
    "tension_sigma": "N",
}


def fit_geometry(
    path,
    urdf=None,
    muscles=None,
    plot: str | None = None,
    only=None,
    bound: float = BOUND,
    prior: float = PRIOR,
    curves: str = "fit",
) -> CalibrationResult:
    """Fit path points of every muscle in the CSV (or those named in ``only``).

    Args:
        path: CSV with ``pose``, ``phi [rad]``, ``theta1 [rad]``, ``psi [rad]``,
            ``theta2 [rad]``, ``muscle``, ``lambda [rad]``, ``tension [N]``,
            ``tension_sigma [N]``.
        urdf: URDF (default: the bundled arm).
        muscles: muscle file (default: ``muscles.toml`` beside the URDF).
        plot: PNG path or None.
        only: muscle names to fit (default: all in the file).
        bound: box half-width around the nominal coordinates [m].
        prior: 1-sigma of the nominal coordinates as a weak prior [m].
        curves: ``"fit"``: each tubing colour's force curve is fitted with the points and
            cords of its muscles, under the muscle file's covariance as its prior
            (:mod:`.geometry_curves`); ``"hold"``: every curve is held at the file's
            values (a muscle's own curve always is), the result saying how the points
            and cords move with it.

    Returns:
        The result: fitted path-point coordinates and cord lengths [m] (and curves) with
        1-sigma, residual per row, badly fitting poses, the full covariance.
    """
    from ..physics.arm import load_arm

    table = read_geometry_table(path)
    arm = load_arm(urdf, muscles, shoulder="euler")
    by_name = {m.name: m for m in arm.muscle_file.muscles}
    names = _muscles_to_fit(table, by_name, arm.muscles_path, only)
    kin = PoseKinematics(arm.model, np.column_stack([table.columns[c] for c in ("phi", "theta1", "psi", "theta2")]))
    if curves not in CURVES:
        raise ValueError(f"curves must be one of {CURVES}, not {curves!r}")
    estimates, updates, per_row, notes, fits, blocks = _fit_groups(table, kin, arm.muscle_file, names, bound, prior,
                                                                   curves)  # fmt: skip
    fits = {n: fits[n] for n in names}  # the file's order (a colour's muscles were fitted together)
    per_row.sort(key=lambda e: e["line"])
    bad = [e for e in per_row if abs(e["normalized"]) > BAD_POSE_SIGMAS]
    notes += [
        f"line {b['line']}: pose {b['pose']} fits '{b['muscle']}' badly ({b['normalized']:+.1f} sigma)" for b in bad
    ]
    all_r = np.array([e["normalized"] for e in per_row]) if per_row else np.zeros(1)
    residuals = {
        "rms_normalized": float(np.sqrt(np.mean(all_r**2))),
        "max_abs_normalized": float(np.max(np.abs(all_r))),
        "per_muscle": fits,
        "per_row": per_row,
        "bad_poses": bad,
    }
    result = CalibrationResult(
        "geometry",
        str(table.path),
        utc_now(),
        estimates,
        tuple(updates),
        residuals,
        tuple(notes),
        {"muscle_file": str(arm.muscles_path), "bound_m": bound, "curves": curves, "covariance": joined(blocks)},
    )
    if plot:
        _plot(names, per_row, plot)
    return result


def _fit_groups(table: Table, kin: PoseKinematics, muscle_file, names: list[str], bound: float, prior: float,
                curves: str):  # fmt: skip
    """Every muscle fitted, a colour's together with its curve: (estimates, updates, rows, notes, fits, blocks)."""
    by_name = {m.name: m for m in muscle_file.muscles}
    estimates, updates, per_row, notes, fits, blocks = {}, [], [], [], {}, []
    taut = {}
    for name in names:
        taut[name], note = _taut_rows(table, name, by_name[name])
        notes += note
    for key, group in _by_curve(names, by_name, muscle_file, curves).items():
        if curves == "fit" and key in muscle_file.curves:
            colour = fit_colour(table, kin, [by_name[n] for n in group], [taut[n] for n in group], key, bound, prior)
            muscle_fits = _muscle_fits(colour, [by_name[n] for n in group], [taut[n] for n in group])
            estimates.update(_curve_estimates(colour))
            updates.append(colour.update())
            notes.append(_curve_note(colour))
            blocks.append(_colour_block(colour))
        else:
            muscle_fits = [
                _fit_muscle(table, kin, by_name[n], taut[n], bound, prior, curve_key(by_name[n], muscle_file))
                for n in group
            ]
            blocks += [fit.covariance_block() for fit in muscle_fits]
        for fit in muscle_fits:
            notes += fit.notes(bound)
            estimates.update(fit.estimates())
            updates += fit.updates()
            per_row += fit.row_residuals(table)
            fits[fit.muscle.name] = fit.summary()
    return estimates, updates, per_row, notes, fits, blocks


# ---------------------------------------------------------------------- parse and validate
def read_geometry_table(path) -> Table:
    """The geometry CSV (:data:`COLUMNS`), angles, tensions and their sigmas checked against plausible ranges."""
    table = read_table(path, COLUMNS, min_rows=1)
    for col in ("phi", "theta1", "psi", "theta2", "lambda"):
        table.check_range(col, *limits.ANGLE, limits.DEG_HINT, low_inclusive=True)
    table.check_range(
        "tension",
        -limits.FORCE[1] * 1e-3,
        limits.FORCE[1],
        "give newtons [N] (a tension is >= 0)",
        low_inclusive=True,
    )
    table.check_range("tension_sigma", 0.0, 50.0, "give each tension's 1-sigma error (> 0 N)")
    return table


def _muscles_to_fit(table: Table, by_name: dict, muscles_path, only) -> list[str]:
    """The muscles named in the file (in file order), those in ``only`` if given; an unknown name is refused."""
    for i, n in enumerate(table.columns["muscle"]):
        if n not in by_name:
            raise CalibrationDataError(
                f"unknown muscle {n!r}",
                table.path,
                int(table.lines[i]),
                fix=f"muscles of {muscles_path} are {sorted(by_name)}",
            )
    names = list(dict.fromkeys(table.columns["muscle"]))
    return [n for n in names if n in set(only)] if only else names


def _taut_rows(table: Table, name: str, muscle) -> tuple[np.ndarray, list[str]]:
    """The rows of ``name`` with the cord taut, and a note on the slack ones left out; refuses too few."""
    rows = np.nonzero(table.columns["muscle"] == name)[0]
    taut = table.columns["tension"][rows] >= SLACK_SIGMAS * table.columns["tension_sigma"][rows]
    notes = []
    if np.any(~taut):
        notes.append(f"{name}: {int(np.sum(~taut))} slack rows left out (tension < {SLACK_SIGMAS:g} sigma)")
    rows = rows[taut]
    n_par = 3 * len(free_points(muscle))
    if len(rows) <= n_par:
        raise CalibrationDataError(
            f"too few taut rows for '{name}': {len(rows)} for {n_par} coordinates",
            table.path,
            int(table.lines[rows[-1]]) if len(rows) else None,
            fix=f"measure at more than {n_par} poses with the muscle taut (3x that recommended)",
        )
    return rows, notes


# ---------------------------------------------------------------------- fit and result
@dataclasses.dataclass(frozen=True)
class _MuscleFit:
    """One muscle's fitted free points and cord length, and what the result reports of them.

    ``x`` is the free points' coordinates (3 per point, in ``indices`` order) then the
    cord length, all [m].
    """

    muscle: Muscle
    indices: list[int]  # the free path points
    table_rows: np.ndarray  # the table rows fitted
    x0: np.ndarray  # nominal coordinates and cord length [m]
    x: np.ndarray  # fitted coordinates and cord length [m]
    cov: np.ndarray  # their covariance [m^2]
    normalized: np.ndarray  # (model - measured stretch) / sigma per row
    sigma: np.ndarray  # stretch sigma per row [m] (NaN: the residual was a force's, a curve fitted)
    chi2: float
    dof: int
    birge: float
    condition: float
    nfev: int
    held: dict = dataclasses.field(default_factory=dict)  # the curve held fixed: names, values, G, information
    stretch_residual: np.ndarray | None = None  # [m] per row when not normalized * sigma (a fitted curve's)

    def notes(self, bound: float) -> list[str]:
        """Ill-conditioning and coordinates stopped at the bound."""
        name, out = self.muscle.name, []
        if self.condition > CONDITION_LIMIT:
            out.append(
                f"{name}: J^T J is ill-conditioned ({self.condition:.2g}) even with the prior: "
                "some coordinates are not determined by these poses: add poses"
            )
        tol = 1e-6 * bound
        at_bound = np.isclose(self.x, self.x0 - bound, atol=tol) | np.isclose(self.x, self.x0 + bound, atol=tol)
        if np.any(at_bound):
            out.append(
                f"{name}: {int(np.sum(at_bound))} coordinates at the +/- {bound:g} m bound; "
                "the nominal point may be wrong by more, or the data are inconsistent"
            )
        return out

    @property
    def _sd(self) -> np.ndarray:
        return np.sqrt(np.maximum(np.diag(self.cov), 0.0))

    def _points(self):
        sd = self._sd
        for n, i in enumerate(self.indices):
            yield i, self.x[3 * n : 3 * n + 3], sd[3 * n : 3 * n + 3]

    def estimates(self) -> dict[str, Estimate]:
        """Each fitted coordinate [m] and the cord length [m] with its 1-sigma."""
        out = {
            f"{self.muscle.name}.path[{i}].{axis}": Estimate(float(xyz[a]), float(sxyz[a]), "m")
            for i, xyz, sxyz in self._points()
            for a, axis in enumerate("xyz")
        }
        out[f"{self.muscle.name}.cord_length"] = Estimate(float(self.x[-1]), float(self._sd[-1]), "m")
        return out

    def updates(self) -> list[dict]:
        """The muscle-file updates: one per free point, and the cord length."""
        points = [
            {
                "file": "muscles",
                "muscle": self.muscle.name,
                "field": f"path[{i}].xyz",
                "value": xyz.tolist(),
                "sigma": sxyz.tolist(),
                "unit": "m",
                "link": self.muscle.path[i].link,
            }
            for i, xyz, sxyz in self._points()
        ]
        cord = {
            "file": "muscles",
            "muscle": self.muscle.name,
            "field": "cord_length",
            "value": float(self.x[-1]),
            "sigma": float(self._sd[-1]),
            "unit": "m",
        }
        return [*points, cord]

    def row_residuals(self, table: Table) -> list[dict]:
        """The residual of each row fitted."""
        return [
            {
                "line": int(table.lines[row]),
                "pose": str(table.columns["pose"][row]),
                "muscle": self.muscle.name,
                "normalized": float(rr),
                "stretch_residual_m": float(ds),
            }
            for rr, row, ds in zip(self.normalized, self.table_rows, self._stretch_residual(), strict=True)
        ]

    def _stretch_residual(self) -> np.ndarray:
        return self.normalized * self.sigma if self.stretch_residual is None else self.stretch_residual

    def names(self) -> list[str]:
        """The fitted quantities' names, as :mod:`pantomime.parameters` names them."""
        points = [f"{self.muscle.name}.path[{i}].{axis}" for i in self.indices for axis in "xyz"]
        return [*points, f"{self.muscle.name}.cord_length"]

    def covariance_block(self) -> dict:
        """The full covariance of what was fitted, and how it moves with the curve held (JSON-ready)."""
        return {"names": self.names(), "covariance": self.cov.tolist(), "given": self.held}

    def summary(self) -> dict:
        """chi^2, degrees of freedom, Birge ratio, conditioning, RMS, evaluations."""
        return {
            "chi2": self.chi2,
            "dof": self.dof,
            "birge_scale": self.birge,
            "condition": self.condition,
            "rms_normalized": float(math.sqrt(self.chi2 / len(self.normalized))),
            "nfev": self.nfev,
        }


def _fit_muscle(
    table: Table, kin: PoseKinematics, muscle, rows: np.ndarray, bound: float, prior: float, key: str
) -> _MuscleFit:
    """Least squares of the model stretch against the measured one (tubing law inverted), with the prior.

    ``key`` names the muscle's force law (its colour, or its own name) in the held quantities.
    """
    F, sF = table.columns["tension"][rows], table.columns["tension_sigma"][rows]
    idx = free_points(muscle)
    n_par = 3 * len(idx) + 1
    # measured stretch from the tubing law's inverse; its sigma through the law's slope there
    meas, sig = measured_stretch(muscle, F, sF)
    lam = table.columns["lambda"][rows]
    x0 = np.concatenate([*(np.array(muscle.path[i].xyz) for i in idx), [muscle.cord_length]])

    def residual(x, held=muscle, measured=meas):
        trial = dataclasses.replace(_replace_points(held, idx, x), cord_length=float(x[-1]))
        data = (kin.stretch(trial, rows, lam) - measured) / sig
        return np.concatenate([data, (x - x0) / prior])

    try:
        fit = least_squares(
            residual,
            x0,
            bounds=(x0 - bound, x0 + bound),
            method="trf",
            x_scale=bound,
            diff_step=1e-6,
            max_nfev=200 * n_par,
        )
    except (ValueError, np.linalg.LinAlgError) as e:
        raise CalibrationFitError(f"{table.path}: fit of '{muscle.name}' failed ({e})") from e
    if fit.status <= 0:
        raise CalibrationFitError(
            f"{table.path}: the path fit of '{muscle.name}' did not converge ({fit.message}); "
            "check the tubing curve in the muscle file, the horn angles and the pose angles"
        )
    r = fit.fun[: len(rows)]
    chi2, dof = float(r @ r), len(r) - n_par
    s = birge(chi2, dof)
    JTJ = fit.jac.T @ fit.jac
    cov = np.linalg.pinv(JTJ) * s**2
    held = held_curve(muscle, key, F, sF, fit.x, fit.jac, residual, s)
    return _MuscleFit(
        muscle, idx, rows, x0, fit.x, cov, r, sig, chi2, dof, s, float(np.linalg.cond(JTJ)), int(fit.nfev), held
    )


# ---------------------------------------------------------------------- a colour's fit, per muscle
def _by_curve(names: list[str], by_name: dict, muscle_file, curves: str) -> dict[str, list[str]]:
    """The muscles to fit grouped by their force law's key, in the order they first appear."""
    groups: dict[str, list[str]] = {}
    for n in names:
        key = curve_key(by_name[n], muscle_file)
        groups.setdefault(key if curves == "fit" else n, []).append(n)
    return groups


def _muscle_fits(colour: ColourFit, muscles, rows) -> list[_MuscleFit]:
    """Each muscle's share of a colour's fit (its points and cord, their marginal covariance)."""
    out = []
    pieces = zip(muscles, colour.slices, rows, colour.normalized, colour.stretch_residual, strict=True)
    for m, sl, rw, r, ds in pieces:
        x0 = np.concatenate([*(np.array(m.path[i].xyz) for i in free_points(m)), [m.cord_length]])
        out.append(_MuscleFit(m, free_points(m), rw, x0, colour.x[sl], colour.cov[sl, sl], r, np.full(len(r), np.nan),
                              float(r @ r), len(r) - len(x0), colour.birge, colour.condition, colour.nfev,
                              stretch_residual=ds))  # fmt: skip
    return out


def _curve_estimates(colour: ColourFit) -> dict[str, Estimate]:
    sd = np.sqrt(np.maximum(np.diag(colour.curve_cov), 0.0))
    values = colour.fitted_curve.params
    units = ("N", "N", "-")
    return {n: Estimate(float(v), float(s), u) for n, v, s, u in zip(colour.curve_names, values, sd, units)}


def _curve_note(colour: ColourFit) -> str:
    """The fitted curve's force at 50 % strain against the file's: the force scale the data found."""
    f0, f1 = float(colour.curve.force(0.5)), float(colour.fitted_curve.force(0.5))
    g = np.array([float(v) for v in colour.fitted_curve.gradient(0.5)])
    sigma = float(np.sqrt(max(g @ colour.curve_cov @ g, 0.0)))
    return (f"{colour.key} curve fitted with its muscles: F(50 %) = {f1:.2f} +/- {sigma:.2f} N "
            f"({f1 / f0:.3f} x the file's {f0:.2f} N)")  # fmt: skip


def _colour_block(colour: ColourFit) -> dict:
    """A colour's covariance block as the records keep it (nothing held)."""
    n = len(colour.names)
    given = {"names": [], "values": [], "sensitivity": np.zeros((n, 0)).tolist(), "information": []}
    return {"names": colour.names, "covariance": colour.cov.tolist(), "given": given}


# ---------------------------------------------------------------------- plot
def _plot(names: list[str], per_row: list[dict], path) -> None:
    from ..plots import muscle_colour
    from .plotting import new_figure, save_figure

    fig, axes = new_figure(size=(8, 4.5))
    ax = axes[0, 0]
    for i, name in enumerate(names):
        rr = [e["normalized"] for e in per_row if e["muscle"] == name]
        ax.plot(
            np.full(len(rr), i) + np.linspace(-0.2, 0.2, len(rr)), rr, "o", ms=3, color=muscle_colour(i), label=name
        )
    ax.axhline(BAD_POSE_SIGMAS, color="r", lw=0.5)
    ax.axhline(-BAD_POSE_SIGMAS, color="r", lw=0.5)
    ax.set_xticks(range(len(names)), names, rotation=45, fontsize=7)
    ax.set_ylabel("stretch residual / sigma (per pose)")
    ax.set_title("geometry fit: residual per pose and muscle", fontsize=9)
    save_figure(fig, path)
