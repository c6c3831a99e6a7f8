"""What is known of theta before the lab observes motion: the documented defaults and the records.

The documented defaults (estimates [E], the uncalibrated bundled arm), 1 sigma:

- path points (``point``): ``DEFAULT_PATH_SIGMA`` = 3 mm per coordinate, independent;
  points placed by eye on the skeleton;
- effective cord lengths (``cord``): ``DEFAULT_CORD_SIGMA`` = 1 mm (the cord cut and tied,
  a horn's zero set with a protractor) plus the 3 mm of every path point joined only to
  points of its own link, which adds its (constant) length: sigma^2 = 1 mm^2 + sum over
  those points of (3 mm)^2 |dL/dp|^2;
- tubing curves (``curve``): the covariance of (k, toe_force, toe_strain) in the muscle
  file (the bundled [E] one, or a Hooke fit's), else ``DEFAULT_K_REL`` = 10 % on the
  whole force curve;
- segment inertias (``inertia``): ``DEFAULT_INERTIA_REL`` = 10 %, one common scale of the
  three moments of a segment (geometric estimates of a plastic bone);
- damping (``damping``): ``DEFAULT_DAMPING_REL`` = 30 %, independent per muscle.

The records of ``pantomime calibrate apply`` (``RECORDS/*-apply.json``, oldest first,
only those for the model files in use) replace these where they measured something:
an inertia's sigma (pendulum, torsion); a path point's per-coordinate sigmas (old
records); a ``covariances`` block (a geometry fit: the full covariance of its points
*and* how they move with the cord lengths and curves it held fixed, so the cord lengths
it pins stay pinned in every draw); a ``posterior`` block (an identification: mean and
full covariance of everything it estimated). The newest information about a parameter
wins; the sources say which record gave what. An identification's ``posterior`` block may
carry ``samples`` (``identify fit --draws``: randomize-then-optimize draws, as deviations
from its mean): they come back with the posterior, centred on the identified files, and the
ensembles take them, unless a newer record changed what they describe (then the Gaussian).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .gaussian import Gaussian, condition_block, inform, replace_block, same_coverage
from .space import MOMENTS, SEGMENTS, ParameterSpace, free_points

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

DEFAULT_INERTIA_REL = 0.10  # [-] 1 sigma, relative, [E]
DEFAULT_K_REL = 0.10  # [-] 1 sigma, relative, [E]
DEFAULT_DAMPING_REL = 0.30  # [-] 1 sigma, relative, [E]
DEFAULT_PATH_SIGMA = 0.003  # [m] 1 sigma per coordinate, [E]
DEFAULT_CORD_SIGMA = 0.001  # [m] 1 sigma of the cord and the horn's zero (r dlambda), [E]
_PATH = re.compile(r"^path\[(\d+)\]\.xyz$")
#: how each kind is named in the sources' lines
HEADS = {
    "cord": "cord lengths",
    "point": "path points",
    "curve": "tubing curves",
    "inertia": "inertias",
    "damping": "damping c",
}


def same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` name the same file (False for None or an unreadable path)."""
    try:
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, TypeError):
        return False


def fixed_length_gradient(muscle) -> dict[int, np.ndarray]:
    """d(sum of the lengths of segments within one link)/d(point) [-] for each point not in theta.

    Those segments only add a constant to the muscle's length, and the points that only
    join such segments are held at their file values: their errors are a cord length error.
    """
    free = set(free_points(muscle))
    grad: dict[int, np.ndarray] = {}
    for k in range(len(muscle.path) - 1):
        a, b = muscle.path[k], muscle.path[k + 1]
        if a.link != b.link:
            continue
        d = np.array(b.xyz) - np.array(a.xyz)
        u = d / max(float(np.linalg.norm(d)), 1e-12)
        for i, sign in ((k, -1.0), (k + 1, 1.0)):
            if i not in free:
                grad[i] = grad.get(i, np.zeros(3)) + sign * u
    return grad


def default_prior(arm: Arm, space: ParameterSpace | None = None, path_sigma: float = DEFAULT_PATH_SIGMA) -> Gaussian:
    """The documented defaults (module docstring) for ``arm``'s model files.

    ``path_sigma`` [m]: the path points' 1 sigma per coordinate instead of the default
    (what a geometry fit would leave, for studies and tests of the identification).
    """
    space = space or ParameterSpace.of(arm)
    cov, sources = _defaults(arm, space, path_sigma)
    return Gaussian(space, space.nominal, cov, _source_lines(space, sources), "prior (documented defaults)")


def _defaults(
    arm: Arm, space: ParameterSpace, path_sigma: float = DEFAULT_PATH_SIGMA
) -> tuple[np.ndarray, dict[str, str]]:
    """The default covariance and, per kind, the line saying where it comes from."""
    names = space.names
    where = {n: i for i, n in enumerate(names)}
    cov = np.zeros((space.size, space.size))
    by_name = {m.name: m for m in arm.muscle_file.muscles}
    for p in space.parameters:
        i = where[p.name]
        if p.kind == "point":
            cov[i, i] = path_sigma**2
        elif p.kind == "cord":
            muscle = by_name[p.name.split(".")[0]]
            folded = sum(float(g @ g) for g in fixed_length_gradient(muscle).values())
            cov[i, i] = DEFAULT_CORD_SIGMA**2 + path_sigma**2 * folded
        elif p.kind == "damping":
            cov[i, i] = (DEFAULT_DAMPING_REL * p.nominal) ** 2
    for link in SEGMENTS:
        idx = [where[f"{link}.{k}"] for k in MOMENTS if f"{link}.{k}" in where]
        if idx:
            v = space.nominal[idx]
            cov[np.ix_(idx, idx)] = DEFAULT_INERTIA_REL**2 * np.outer(v, v)
    with_cov = []
    for m, key in zip(arm.muscle_file.muscles, space.curve_of):
        idx = [where[n] for n in (f"curve.{key}.{p}" for p in ("k", "toe_force", "toe_strain")) if n in where]
        if not idx or np.any(cov[np.ix_(idx, idx)]):
            continue
        if m.curve.covariance is not None:
            cov[np.ix_(idx, idx)] = np.array(m.curve.covariance)[: len(idx), : len(idx)]
            with_cov.append(key)
        else:
            scale = m.curve.params[: len(idx)].copy()
            scale[2:] = 0.0  # a common force scale leaves the toe's strain scale alone
            cov[np.ix_(idx, idx)] = DEFAULT_K_REL**2 * np.outer(scale, scale)
    curves = f"default {DEFAULT_K_REL:.0%} on the force (no covariance)"
    if with_cov:
        curves = f"covariance of the curves {', '.join(sorted(with_cov))} in the muscle file; others: {curves}"
    sources = {
        "cord": f"{HEADS['cord']}: default {DEFAULT_CORD_SIGMA * 1e3:g} mm plus the points they fold in (no record)",
        "point": f"{HEADS['point']}: default {path_sigma * 1e3:g} mm per coordinate (no record)",
        "curve": f"{HEADS['curve']}: {curves}",
        "inertia": f"{HEADS['inertia']}: default {DEFAULT_INERTIA_REL:.0%}, a common scale per segment (no record)",
        "damping": f"{HEADS['damping']}: default {DEFAULT_DAMPING_REL:.0%} (no calibration measures it)",
    }
    return cov, sources


def _source_lines(space: ParameterSpace, sources: dict) -> tuple[str, ...]:
    kinds = set(space.kinds.tolist())
    return tuple(line for kind, line in sources.items() if kind in kinds)


def read_records(records_dir) -> list[tuple[Path, dict]]:
    """(path, record) of each ``calibrate apply`` record in ``records_dir``, oldest first (unreadable ones skipped)."""
    if not records_dir or not Path(records_dir).is_dir():
        return []
    out = []
    for path in sorted(Path(records_dir).glob("*-apply.json")):  # stamps sort oldest first
        try:
            out.append((path, json.loads(path.read_text(encoding="utf-8"))))
        except (OSError, json.JSONDecodeError):
            continue
    return out


class _Assembly:
    """The covariance being assembled from the defaults and the records, and who said what."""

    def __init__(self, space: ParameterSpace, cov: np.ndarray):
        self.space = space
        self.where = {n: i for i, n in enumerate(space.names)}
        self.cov = np.array(cov)
        self.defaults = np.array(cov)  # the muscle file's curve covariances are in here
        self.used: dict[str, list[str]] = {k: [] for k in ("cord", "point", "curve", "inertia", "damping")}
        self.posterior: str | None = None
        self.samples: np.ndarray | None = None  # the posterior's samples' deviations, NaN where they say nothing
        self.sampled: tuple[np.ndarray, np.ndarray] | None = None  # (indices, covariance) the samples go with

    def _note(self, kind: str, record: Path, what: str = "") -> None:
        line = record.name + (f" ({what})" if what else "")
        if line not in self.used[kind]:
            self.used[kind].append(line)

    def diagonal(self, name: str, sigma: float, kind: str, record: Path) -> None:
        if name in self.where and np.isfinite(sigma):
            i = np.array([self.where[name]])
            self.cov = replace_block(self.cov, i, np.array([[float(sigma) ** 2]]))
            self._note(kind, record)

    def change(self, change: dict, files: tuple[Path, Path], record: Path) -> None:
        """One value an apply changed, with its sigma (old-style records: no correlations).

        ``files``: the (URDF, muscle file) of the arm; a change to other files is not its.
        """
        urdf, muscles = files
        sigma, target, field = change.get("sigma"), str(change.get("target", "")), str(change.get("field"))
        if change.get("new") is None or (sigma is None and field != "tubing_curve"):
            return
        if field == "tubing_curve" and target.startswith("colour ") and same_file(change.get("file"), muscles):
            # a Hooke fit applied: the file holds that curve's covariance now, newer than any older block
            idx = np.array([self.where[n] for n in self.where if n.startswith(f"curve.{target[7:]}.")])
            if idx.size:
                self.cov = replace_block(self.cov, idx, self.defaults[np.ix_(idx, idx)])
                self._note("curve", record, "Hooke fit")
            return
        if target.startswith("link ") and same_file(change.get("file"), urdf) and field in MOMENTS:
            self.diagonal(f"{target[5:]}.{field}", float(sigma or 0.0), "inertia", record)
        elif target.startswith("muscle ") and same_file(change.get("file"), muscles):
            name, match = target[7:], _PATH.match(field)
            if match:
                for axis, s in zip("xyz", np.broadcast_to(np.asarray(sigma, dtype=float), 3)):
                    self.diagonal(f"{name}.path[{match.group(1)}].{axis}", float(s), "point", record)
            elif field == "tubing.k" and float(change["new"]) > 0 and f"curve.{name}.k" in self.where:
                k = self.space.nominal[self.where[f"curve.{name}.k"]]
                self.diagonal(f"curve.{name}.k", float(sigma or 0.0) / float(change["new"]) * k, "curve", record)

    def block(self, block: dict, record: Path) -> None:
        """A fit's full covariance, conditional on what it held fixed (``given``)."""
        names = [n for n in block.get("names", []) if n in self.where]
        if not names:
            return
        all_names = list(block["names"])
        keep = [all_names.index(n) for n in names]
        C = np.asarray(block["covariance"], dtype=float)[np.ix_(keep, keep)]
        idx = np.array([self.where[n] for n in names])
        given = block.get("given") or {}
        g_names = [n for n in given.get("names", []) if n in self.where and n not in names]
        if g_names:
            cols = [list(given["names"]).index(n) for n in g_names]
            g_idx = np.array([self.where[n] for n in g_names])
            if given.get("information") is not None:  # what the fit's data say of the curves themselves
                H = np.asarray(given["information"], dtype=float)[np.ix_(cols, cols)]
                self.cov = inform(self.cov, g_idx, H)
            G = np.asarray(given["sensitivity"], dtype=float)[np.ix_(keep, cols)]
            self.cov = condition_block(self.cov, idx, g_idx, G, C)
        else:
            self.cov = replace_block(self.cov, idx, C)
        kinds = {str(self.space.kinds[i]) for i in idx}
        for kind in kinds:
            what = f"{block.get('kind', 'fit')} covariance" + (", with the curves it held" if g_names else "")
            self._note(kind, record, what)

    def replace(self, posterior: dict, record: Path) -> None:
        """An identification's posterior: its block replaces everything known of its parameters."""
        names = [n for n in posterior.get("names", []) if n in self.where]
        if not names:
            return
        all_names = list(posterior["names"])
        keep = [all_names.index(n) for n in names]
        C = np.asarray(posterior["covariance"], dtype=float)[np.ix_(keep, keep)]
        idx = np.array([self.where[n] for n in names])
        self.cov = replace_block(self.cov, idx, C)
        for kind in {str(self.space.kinds[i]) for i in idx}:
            self.used[kind] = [f"{record.name} (posterior of identify)"]
        self.posterior = record.name
        self.samples = self.sampled = None
        if posterior.get("samples"):
            deviations = _samples(posterior, record)[:, keep]
            self.samples = np.full((deviations.shape[0], self.space.size), np.nan)
            self.samples[:, idx] = deviations
            self.sampled = (idx, C)

    def current_samples(self) -> tuple[np.ndarray | None, str]:
        """The posterior's samples if nothing newer changed what they describe, and a line saying which."""
        if self.samples is None or self.sampled is None:
            return None, ""
        idx, C = self.sampled
        if not np.allclose(self.cov[np.ix_(idx, idx)], C, rtol=1e-12, atol=0.0):
            return None, f"the draws of {self.posterior} are not used: a newer record changed what they describe"
        said = f"{len(self.samples)} draws of {self.posterior} (randomize-then-optimize) make the ensembles"
        return self.samples, said


def _samples(posterior: dict, record: Path) -> np.ndarray:
    """A posterior block's ``samples`` (k, names), null as NaN; DataFileError naming the record if malformed."""
    from ..errors import DataFileError

    fix = "run pantomime identify fit --draws N --apply again, or delete the record's posterior.samples"
    width = len(posterior.get("names", []))
    try:
        rows = [[np.nan if v is None else float(v) for v in row] for row in posterior["samples"]]
    except (TypeError, ValueError):
        raise DataFileError("posterior.samples: not rows of numbers (or null)", record, fix=fix) from None
    for k, row in enumerate(rows):
        if len(row) != width:
            raise DataFileError(f"posterior.samples row {k + 1}: {len(row)} values for {width} names", record, fix=fix)
    samples = np.array(rows).reshape(len(rows), width)
    if not same_coverage(samples):
        raise DataFileError("posterior.samples: the rows cover different parameters (null in some, not others)",
                            record, fix=fix)  # fmt: skip
    return samples


def from_records(arm: Arm, records_dir="calibration/records", space: ParameterSpace | None = None, *,
                 leave_out=(), files: tuple[Path, Path] | None = None) -> Gaussian:  # fmt: skip
    """The belief about ``arm``'s theta: the defaults, replaced by what the records measured.

    Returns the prior (or, after ``pantomime identify``, the posterior) centred on the
    model files' values, with its sources per kind.

    ``leave_out``: records (paths) not to read, e.g. a geometry fit whose force-sensor rows
    the identification takes as data (:mod:`pantomime.identify.force_prior`). ``files``:
    the (URDF, muscle file) the records name for this arm, when ``arm`` was loaded from a
    backup of them (default: the arm's own files).
    """
    space = space or ParameterSpace.of(arm)
    cov, defaults = _defaults(arm, space)
    state = _Assembly(space, cov)
    urdf, muscles = files or (arm.urdf_path, arm.muscles_path)
    skipped = {Path(p).resolve() for p in leave_out}
    for path, record in read_records(records_dir):
        if path.resolve() in skipped:
            continue
        mine_urdf = same_file(record.get("urdf"), urdf)
        mine_muscles = same_file(record.get("muscles"), muscles)
        for change in record.get("changes", []):
            state.change(change, (urdf, muscles), path)
        if mine_urdf and mine_muscles:
            for block in record.get("covariances", []):
                state.block(block, path)
            if record.get("posterior"):
                state.replace(record["posterior"], path)
    lines = {
        kind: (f"{HEADS[kind]}: {', '.join(state.used[kind])}" if state.used[kind] else line)
        for kind, line in defaults.items()
    }
    label = f"posterior of identify ({state.posterior})" if state.posterior else "prior (calibration records)"
    if not any(state.used.values()):
        label = "prior (documented defaults)"
    samples, said = state.current_samples()
    sources = _source_lines(space, lines) + ((said,) if said else ())
    if samples is not None:
        label += f", {len(samples)} draws"
    return Gaussian(space, space.nominal, 0.5 * (state.cov + state.cov.T), sources, label, samples)
