"""Landmarks for registration: measured in the camera frame, computed from the model in i.

Landmark file (one row per landmark; a pose is ``rest`` or the seed's angles
``phi theta1 psi theta2`` in degrees, docs/frames.md)::

    # frame: camera
    landmark,pose,x (cm),y (cm),z (cm)
    shoulder,rest,10.2,3.1,120.4
    elbow,rest,...
    hand,rest,...
    hand,-90 60 180 45,...

Landmarks: ``shoulder`` (the shoulder centre, the origin of i), ``elbow`` (the elbow
centre) and ``hand`` (the tracked hand point).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .errors import ObservationError
from .registration import Registration, kabsch
from .table import parse_table, read_lines
from .units import choices, factor

LANDMARKS = ("shoulder", "elbow", "hand")


def model_landmarks(arm, euler) -> dict[str, np.ndarray]:
    """Inertial positions [m] of the landmarks at the pose ``euler`` = (phi, theta1, psi, theta2) [rad]."""
    import pinocchio as pin

    q = arm.q_from_euler(np.asarray(euler, dtype=float))
    pin.framesForwardKinematics(arm.model, arm.data, q)
    return {
        "shoulder": np.zeros(3),
        "elbow": arm.data.oMi[arm.elbow_joint].translation.copy(),
        "hand": arm.data.oMf[arm.hand_frame].translation.copy(),
    }


def _pose(text: str, arm, path, row) -> np.ndarray:
    if text.strip().lower() == "rest":
        return np.asarray(arm.rest_euler, dtype=float)
    try:
        values = [float(v) for v in text.replace(";", " ").split()]
        if len(values) != 4:
            raise ValueError
    except ValueError:
        raise ObservationError(
            f"pose '{text}' is neither 'rest' nor four angles",
            path,
            row,
            "pose",
            fix="write 'rest' or 'phi theta1 psi theta2' in degrees separated by spaces",
        ) from None
    return np.radians(values)


def read_landmarks(path: str | Path, arm, units: str | None = None) -> Registration:
    """Read a landmark file and register its frame to the arm's inertial frame.

    Args:
        path: landmark CSV (see the module docstring).
        arm: the loaded arm that gives the landmarks' inertial positions.
        units: length unit when the header has none.

    Returns:
        The :class:`~.registration.Registration` (transform camera -> i, RMS residual).
    """
    path = Path(path)
    lines = read_lines(path)
    rows = [(n, ln) for n, ln in enumerate(lines, start=1) if ln.strip() and not ln.lstrip().startswith("#")]
    if len(rows) < 2:
        raise ObservationError("no header and landmark rows", path, fix="see pantomime/observe/landmarks.py")
    header = [c.strip().lower() for c in next(csv.reader([rows[0][1]]))]
    if header[:2] != ["landmark", "pose"]:
        raise ObservationError(
            f"header starts {header[:2]}", path, rows[0][0], 1, fix="start the header with 'landmark,pose,'"
        )
    # The numeric reader sees the same lines (same row numbers) without the two text columns.
    numeric = list(lines)
    for n, ln in rows:
        numeric[n - 1] = ",".join(next(csv.reader([ln]))[2:])
    table = parse_table(numeric, path, min_rows=3)
    cols = [table.need(a, a) for a in "xyz"]
    unit = cols[0].unit or units or table.meta_value("units")
    f = factor(unit, "length") if unit else None
    if f is None:
        raise ObservationError(
            f"no known length unit ({unit!r})",
            path,
            rows[0][0],
            "x",
            fix=f"write it in the header, e.g. 'x (cm)', or pass --units ({choices('length')})",
        )
    measured, model, names = [], [], []
    for k, (number, line) in enumerate(rows[1:]):
        cells = next(csv.reader([line]))
        name = cells[0].strip().lower()
        if name not in LANDMARKS:
            raise ObservationError(
                f"unknown landmark '{cells[0]}'", path, number, "landmark", fix=f"use one of {LANDMARKS}"
            )
        pose_text = cells[1] if len(cells) > 1 else ""
        model.append(model_landmarks(arm, _pose(pose_text, arm, path, number))[name])
        measured.append(table.data[k, [c.index for c in cols]] * f)
        names.append(f"{name}@{pose_text.strip()}")
    return kabsch(np.array(measured), np.array(model), names, label=f"landmarks of {path.name}")
