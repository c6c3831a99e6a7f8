"""The synthetic lab's first steps, before any hold: force-sensor data of the true arm, fitted and applied.

SYNTHETIC (a real arm needs real runs). The lab's order is Hooke (each colour's curve on
a sample), the force-sensor geometry fit (calibration/PROTOCOL.md section 5), then the
holds. The synthetic truth draws each colour's curve from the muscle file's covariance
(the piece in the arm differs from the chart or a sample by about 10 %), so the Hooke
step adds nothing here and the geometry fit finds the curves in the arm with the points
and cords (:mod:`pantomime.calibrate.geometry_curves`).

- :func:`geometry_tensions`: the force-sensor CSV of a true arm;
- :func:`calibrate_geometry`: that CSV fitted (``calibrate geometry``) and applied to
  copies of the model files (``calibrate apply``, with its record), so
  :func:`pantomime.parameters.prior.from_records` makes the identification's prior from it.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # types only; the module stays light
    from ..calibrate.results import CalibrationResult
    from ..physics.arm import Arm
    from .truth import TrueArm

GEOMETRY_POSES = 40  # poses of the force-sensor data (PROTOCOL.md: 40 over the working range, 3x the coordinates)


def geometry_tensions(truth: TrueArm, seed: int = 0, poses: int = GEOMETRY_POSES) -> str:
    """SYNTHETIC force-sensor CSV of the true arm: every muscle's tension at seeded poses (0.3 N noise).

    The true muscles (every point, cord and curve as drawn) on the arm's own kinematics in
    the seed's Euler angles, the servos set for 1-5 cm of stretch, as
    :func:`pantomime.calibrate.synthetic.geometry_csv` makes them.
    """
    from ..calibrate.synthetic import geometry_csv
    from ..physics.arm import load_arm

    euler = load_arm(truth.arm.urdf_path, truth.arm.muscles_path, shoulder="euler")
    rng = np.random.default_rng(np.random.SeedSequence([11, truth.seed, seed]))
    return geometry_csv(euler, truth.arm.muscle_file.muscles, rng, seed=seed, poses=poses)


@dataclass(frozen=True)
class GeometryStep:
    """The geometry step's files and what it made.

    Attributes:
        arm: the arm of the applied model files (the identification's nominal arm).
        result: the geometry fit. records: the records folder (``from_records`` reads it).
        urdf, muscles: the applied copies of the model files.
    """

    arm: Arm
    result: CalibrationResult
    records: Path
    urdf: Path
    muscles: Path


def calibrate_geometry(truth: TrueArm, folder, seed: int = 0, poses: int = GEOMETRY_POSES) -> GeometryStep:
    """Write the true arm's force-sensor CSV into ``folder``, fit it, apply it to copies of the model files there."""
    from ..calibrate.apply import apply_results
    from ..calibrate.geometry import fit_geometry
    from ..calibrate.results import save_result
    from ..physics.arm import load_arm

    folder = Path(folder)
    (folder / "model").mkdir(parents=True, exist_ok=True)
    urdf, muscles = folder / "model" / truth.arm.urdf_path.name, folder / "model" / truth.arm.muscles_path.name
    shutil.copy2(truth.arm.urdf_path, urdf)
    shutil.copy2(truth.arm.muscles_path, muscles)
    csv = folder / "geometry.csv"
    csv.write_text(geometry_tensions(truth, seed, poses), encoding="utf-8")
    result = fit_geometry(csv, urdf=urdf, muscles=muscles)
    saved = save_result(result, folder / "geometry.result.json")
    apply_results([saved], urdf=urdf, muscles=muscles, records_dir=folder / "records")
    return GeometryStep(load_arm(urdf, muscles), result, folder / "records", urdf, muscles)
