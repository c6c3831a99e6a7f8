"""Read any observation file, recognising its kind from the columns (or ``kind=``)."""

from __future__ import annotations

from pathlib import Path

from . import angle_sensors, sonic, video
from .errors import ObservationError
from .table import read_table

KINDS = ("hand", "distance", "angles")


def load_observation(
    path: str | Path,
    kind: str | None = None,
    units: str | None = None,
    frame: str | None = None,
    sync: float | None = None,
):
    """Read a video track, a sonic range log or an angle-sensor log.

    Args:
        path: the file.
        kind: 'hand', 'distance' or 'angles'; default from the columns (x, y, z ->
            hand; distance -> distance; phi/theta1/psi/theta2 -> angles) or a ``# kind:`` line.
        units: unit of the values when the header has none (lengths or angles).
        frame: frame of positions, overriding ``# frame:``.
        sync: observation time [s] of the sync event, overriding ``# sync:``.

    Returns:
        A :class:`~.observation.HandObservation`, :class:`~.observation.DistanceObservation`
        or :class:`~.observation.AngleObservation`.
    """
    table = read_table(path)
    kind = kind or table.meta_value("kind")
    if kind is None:
        kind = (
            "hand"
            if video.is_video(table)
            else "distance"
            if sonic.is_sonic(table)
            else ("angles" if angle_sensors.is_angles(table) else None)
        )
    if kind == "hand":
        return video.from_table(table, units, frame, sync)
    if kind == "distance":
        return sonic.from_table(table, units, frame, sync)
    if kind == "angles":
        return angle_sensors.from_table(table, units, sync)
    raise ObservationError(
        f"cannot tell what was observed (kind {kind!r}; columns {[c.label for c in table.columns]})",
        path,
        table.header_line,
        fix=f"use x, y, z (video), distance (sonic) or phi/theta1/psi/theta2 (angle sensors) columns, "
        f"or pass --kind one of {KINDS}",
    )
