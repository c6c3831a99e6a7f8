"""Calibration poses of ``pantomime calibrate geometry`` with measured and fitted muscle lengths.

At each pose of the geometry CSV a sensor read the tension F [N] of a muscle at horn
angle lambda [rad]. With the muscle file's tubing force law F(stretch) that is a *measured*
path length (the fit's own model, ``pantomime.calibrate.geometry``)::

    L_measured = F^-1(F) + (cord_length + tubing_rest_length) - r * lambda      [m]

(a slack row, F below 3 sigma, only bounds it: L <= slack length - r lambda). The
*model* length is the path through the path points at that pose: the fitted points when
a result JSON is given, else the nominal ones of the muscle file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
import pinocchio as pin

from ..errors import PantomimeError

if TYPE_CHECKING:
    from ..physics.arm import Arm


@dataclass(frozen=True)
class CalibrationPose:
    """One calibration pose and its muscle lengths (arrays over the arm's muscles).

    Attributes:
        name: pose label of the CSV. euler: (phi, theta1, psi, theta2) [rad].
        tension: measured tension [N] (NaN: muscle not measured here).
        taut: measured above 3 sigma (a measured length exists).
        measured: length implied by the measurement [m] (NaN if slack or not measured).
        model: path length of the drawn (fitted or nominal) geometry [m].
    """

    name: str
    euler: np.ndarray
    tension: np.ndarray
    taut: np.ndarray
    measured: np.ndarray
    model: np.ndarray


def fitted_muscles(arm: Arm, result: dict):
    """The arm's muscles with the path points and cords of a geometry result's ``updates`` applied.

    The geometry fit fits each muscle's cord with its points (issue 24), and each colour's
    curve with its muscles: the measured length ``F^-1(F) + cord + tubing - r lambda``
    takes the fitted cord and curve, as the fit's residual does.
    """
    by_name = {m.name: m for m in arm.muscle_file.muscles}
    for u in result.get("updates", []):
        field = str(u.get("field", ""))
        if u.get("file") == "muscles" and field == "tubing_curve":  # a colour's curve fitted with its muscles
            by_name.update(_with_curve(by_name, u))
            continue
        if u.get("file") != "muscles" or not (field.startswith("path[") or field == "cord_length"):
            continue
        name = u["muscle"]
        if name not in by_name:
            raise PantomimeError(f"calibration result names muscle {name!r}, not in {arm.muscles_path}")
        if field == "cord_length":
            by_name[name] = dataclasses.replace(by_name[name], cord_length=float(u["value"]))
            continue
        index = int(u["field"][len("path[") : u["field"].index("]")])
        muscle = by_name[name]
        path = list(muscle.path)
        xyz = cast("tuple[float, float, float]", tuple(float(v) for v in u["value"]))
        path[index] = dataclasses.replace(path[index], xyz=xyz)
        by_name[name] = dataclasses.replace(muscle, path=tuple(path))
    return tuple(by_name[m.name] for m in arm.muscle_file.muscles)


def _with_curve(by_name: dict, update: dict) -> dict:
    """The muscles of ``update``'s colour with its fitted curve (k, toe_force, toe_strain)."""
    value = update.get("value") or {}
    params = [float(value.get(k, 0.0)) for k in ("k", "toe_force", "toe_strain")]
    return {n: dataclasses.replace(m, curve=m.curve.with_params(params, None, "geometry fit"))
            for n, m in by_name.items() if m.colour == update.get("colour")}  # fmt: skip


def load_calibration(path: str | Path, arm: Arm) -> tuple[list[CalibrationPose], object, str]:
    """Read a geometry result JSON (or the geometry CSV itself).

    Returns:
        (poses, muscle layer to draw, 'fitted' or 'nominal').
    """
    from ..calibrate.geometry import COLUMNS, SLACK_SIGMAS
    from ..calibrate.geometry_covariance import measured_stretch
    from ..calibrate.table import read_table
    from ..physics.muscle_layer import MuscleLayer

    path = Path(path)
    if path.suffix.lower() == ".json":
        from ..calibrate.results import load_result

        loaded = load_result(path)  # refuses what is not a result file, naming it
        if loaded.kind != "geometry":
            raise PantomimeError(f"{path}: a '{loaded.kind}' result; give the one of `calibrate geometry`")
        result = loaded.to_dict()
        data_file = Path(loaded.data_file)
        candidates = [data_file, path.parent / data_file, path.parent / data_file.name]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise PantomimeError(
                f"{path}: its data file {data_file} is not found (tried {[str(c) for c in candidates]}); "
                "run from the directory `calibrate geometry` ran in, or pass the CSV instead"
            )
        drawn = fitted_muscles(arm, result)
        csv_path, layer, kind = found, MuscleLayer(arm.model, drawn), "fitted"
    else:
        drawn = arm.muscle_file.muscles
        csv_path, layer, kind = path, arm.muscles, "nominal"
    table = read_table(csv_path, COLUMNS, min_rows=1)
    cols = table.columns
    names = list(arm.muscles.names)
    muscles = {m.name: m for m in drawn}  # the fitted cords with the fitted points
    data = arm.model.createData()
    poses = []
    for pose_name in dict.fromkeys(cols["pose"]):
        rows = np.nonzero(cols["pose"] == pose_name)[0]
        euler = np.array([cols[c][rows[0]] for c in ("phi", "theta1", "psi", "theta2")])
        pin.forwardKinematics(arm.model, data, arm.q_from_euler(euler))
        x = layer.points_world(data)
        seg = np.linalg.norm(x[layer.seg_b] - x[layer.seg_a], axis=1)
        model_length = np.add.reduceat(seg, layer.seg_start)  # [m]
        tension = np.full(len(names), np.nan)
        measured = np.full(len(names), np.nan)
        taut = np.zeros(len(names), dtype=bool)
        for r in rows:
            name = cols["muscle"][r]
            if name not in muscles:
                raise PantomimeError(f"{csv_path}: unknown muscle {name!r}; muscles are {names}")
            j = names.index(name)
            m = muscles[name]
            tension[j] = cols["tension"][r]
            taut[j] = cols["tension"][r] >= SLACK_SIGMAS * cols["tension_sigma"][r]
            if taut[j]:
                slack_length = m.cord_length + m.tubing_rest_length
                stretch = float(measured_stretch(m, np.array([cols["tension"][r]]), np.ones(1))[0][0])
                measured[j] = stretch + slack_length - m.servo.horn_radius * cols["lambda"][r]
        poses.append(CalibrationPose(str(pose_name), euler, tension, taut, measured, model_length))
    return poses, layer, kind


def panel_lines(pose: CalibrationPose, names: tuple[str, ...], kind: str) -> list[str]:
    """Side-by-side table of one pose: measured and model length per muscle [mm]."""
    deg = np.degrees(pose.euler)
    lines = [
        f"calibration pose {pose.name}",
        f"phi {deg[0]:.1f}  theta1 {deg[1]:.1f}  psi {deg[2]:.1f}  theta2 {deg[3]:.1f} deg",
        f"{'muscle':8s} {'F [N]':>6s} {'measured':>9s} {kind:>9s} {'diff':>6s}  [mm]",
    ]
    for j, name in enumerate(names):
        if np.isnan(pose.tension[j]):
            lines.append(f"{name:8s}  (not measured)  {1000 * pose.model[j]:9.1f}")
        elif not pose.taut[j]:
            lines.append(f"{name:8s} {pose.tension[j]:6.1f} {'slack':>9s} {1000 * pose.model[j]:9.1f}")
        else:
            diff = 1000 * (pose.model[j] - pose.measured[j])
            lengths = f"{1000 * pose.measured[j]:9.1f} {1000 * pose.model[j]:9.1f}"
            lines.append(f"{name:8s} {pose.tension[j]:6.1f} {lengths} {diff:+6.1f}")
    return lines
