"""The prior of an identification that fits the force sensors' rows as data (``identify fit --forces CSV``).

When the rows of a geometry CSV enter the fit themselves (:mod:`.force_rows`), the prior
must not hold them too. After ``calibrate geometry`` and ``calibrate apply`` they are in
two places: the apply's record (a Laplace Gaussian of the cords, points and curves) and
the model files (the fitted values, and each fitted curve's covariance in the muscle
file). So, for the model files in use:

- the geometry records of that CSV are left out of the prior (:func:`~pantomime.parameters.prior.from_records`'s
  ``leave_out``);
- the prior is centred on the muscle file as it was before the first of them (the apply's
  backup), with that file's curve covariances: what was known before the sensors;
- the fit starts from the model files' values (where the geometry fit put them), so its
  Gauss-Newton steps start in the rows' valley, not 3 mm from it.

The arm the fit is made on is the one loaded from the backup (its values are the prior's
mean); the result's values are absolute, and ``calibrate apply`` writes them into the model
files in use. Refused, each with its fix: a record of an identification (its posterior
carries what the sensors said already), a geometry record of other data than the CSV
given, an apply that mixed the geometry fit with other results, a later record that
changed the muscle file (the backup would undo it), and a missing backup. Without a
geometry record the prior is the records' as they are: nothing in them came from the rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import IdentifyError

if TYPE_CHECKING:  # the types only; the module stays light
    import numpy as np

    from ..parameters.gaussian import Gaussian
    from ..physics.arm import Arm
    from .force_rows import ForceRows

GEOMETRY = "geometry"  # the kind calibrate geometry's results carry into the apply records


@dataclass(frozen=True)
class ForcePrior:
    """What an identification with the force sensors' rows as data starts from.

    Attributes:
        arm: the arm the fit is made on: the model files before the geometry fit (the apply's backup of
            the muscle file, the URDF in use), or the files in use when no geometry record is left out.
        prior: the records' belief about it, the geometry records left out; centred on ``arm``'s values.
        start: theta [SI] the fit starts from: the model files' values in use (None: the prior's mean).
        left_out: the geometry records left out (their rows are the data now).
        rows: the CSV's taut rows on ``arm``, for :attr:`.observations.LabData.forces`.
    """

    arm: Arm
    prior: Gaussian
    start: np.ndarray | None
    left_out: tuple[Path, ...]
    rows: ForceRows

    def line(self) -> str:
        """What the prior is, for the command's output."""
        if not self.left_out:
            return "prior: the records as they are (no geometry fit of these rows applied to the model files)"
        names = ", ".join(p.name for p in self.left_out)
        return (f"prior: the records without {names} (the rows are the data), centred on the muscle file before "
                f"it ({self.arm.muscles_path}); the fit starts from the model files' values")  # fmt: skip


def force_prior(arm: Arm, records_dir, csv, space=None) -> ForcePrior:
    """The :class:`ForcePrior` of ``arm``'s model files when ``csv``'s rows are fitted (module docstring).

    ``space``: the parameter space (default: every kind of ``arm``).

    Raises:
        IdentifyError: a case the module docstring refuses, naming the record and the fix.
    """
    from ..parameters.prior import from_records, read_records, same_file
    from ..parameters.space import ParameterSpace
    from ..physics.arm import load_arm
    from .force_rows import ForceRows

    if not Path(csv).is_file():
        raise IdentifyError(f"--forces {csv}: no such file; give the force sensors' CSV that calibrate geometry read")
    space = space or ParameterSpace.of(arm)
    mine = [(p, r) for p, r in read_records(records_dir) if same_file(r.get("muscles"), arm.muscles_path)]
    for path, record in mine:
        if record.get("posterior") and same_file(record.get("urdf"), arm.urdf_path):
            raise IdentifyError(
                f"--forces: {path} is an identification's posterior for {arm.muscles_path}: it holds what the force "
                "sensors said already (their geometry record or their rows). Fit without --forces, or give --records "
                "a folder without that record"
            )
    first = next((k for k, (_, r) in enumerate(mine) if GEOMETRY in _kinds(r)), None)
    if first is None:
        return ForcePrior(arm, from_records(arm, records_dir, space), None, (), ForceRows.read(csv, arm))
    left_out = []
    for path, record in mine[first:]:
        kinds = _kinds(record)
        if GEOMETRY not in kinds:
            if any(same_file(c.get("file"), arm.muscles_path) for c in record.get("changes", [])):
                raise IdentifyError(
                    f"--forces: {path} changed {arm.muscles_path} after the geometry fit {mine[first][0].name}; the "
                    "prior is the muscle file before that fit (its backup), which would undo it. Apply that result "
                    "again after this identification, or fit without --forces"
                )
            continue
        if kinds != {GEOMETRY}:
            raise IdentifyError(
                f"--forces: {path} applied a geometry fit together with {sorted(kinds - {GEOMETRY})}: their values "
                "cannot be told apart in the backup. Restore its backup and apply the geometry result by itself"
            )
        data = {c.get("data_file") for c in record.get("changes", []) if c.get("kind") == GEOMETRY}
        if not all(same_file(d, csv) for d in data):
            raise IdentifyError(
                f"--forces {csv}: {path} is a geometry fit of {', '.join(sorted(map(str, data)))}, not of these rows; "
                "give --forces that file (the rows the model files were fitted to)"
            )
        left_out.append(path)
    backup = _backup_of(mine[first], arm.muscles_path)
    before = load_arm(arm.urdf_path, backup, shoulder=arm.shoulder)
    before_space = ParameterSpace.of(before, tuple(dict.fromkeys(space.kinds.tolist())))
    if before_space.names != space.names:
        raise IdentifyError(
            f"--forces: the muscle file before the geometry fit ({backup}) has other parameters than "
            f"{arm.muscles_path} (a tubing law per muscle then, per colour now?): the prior cannot be centred on it. "
            "Fit without --forces"
        )
    prior = from_records(before, records_dir, before_space, leave_out=left_out,
                         files=(arm.urdf_path, arm.muscles_path))  # fmt: skip
    return ForcePrior(before, prior, space.nominal, tuple(left_out), ForceRows.read(csv, before))


def _kinds(record: dict) -> set[str]:
    """The result kinds an apply record carries (its changes' and its covariance blocks')."""
    kinds = {str(c.get("kind")) for c in record.get("changes", []) if c.get("kind")}
    return kinds | {str(b.get("kind")) for b in record.get("covariances", []) if b.get("kind")}


def _backup_of(entry: tuple[Path, dict], muscles: Path) -> Path:
    """The backup of the muscle file the record ``entry`` made before writing it."""
    path, record = entry
    beside = path.parent / "backups" / path.name.removesuffix("-apply.json") / muscles.name  # records.backup's place
    listed = [Path(c) for c in record.get("backups", []) if Path(c).name == muscles.name]
    for copy in (beside, *listed):  # the listed path is relative to where apply ran
        if copy.is_file():
            return copy
    raise IdentifyError(
        f"--forces: the backup of {muscles} made by {path} is missing (listed: {record.get('backups', [])}): the "
        "muscle file before the geometry fit is the prior's centre. Restore the backup folder, or fit without --forces"
    )
