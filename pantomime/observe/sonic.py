"""Range to the hand versus time from a sonic motion detector, along a known direction.

File layout (the detector's position and beam direction in the declared frame)::

    # frame: inertial                  (or camera, with a registration)
    # origin: 0.0 0.0 -0.60 m          (detector position)
    # direction: 0 0 1                 (beam direction; normalised on reading)
    Time (s),Distance (m)
    0.00,0.732

The reading is modelled as the hand's distance along the beam,
``d = direction . (hand - origin)`` [m] (:class:`~.observation.DistanceObservation`).
"""

from __future__ import annotations

from pathlib import Path

from .errors import ObservationError
from .observation import DistanceObservation
from .table import Table, read_table


def is_sonic(table: Table) -> bool:
    """True if the table has a distance column."""
    return table.find("distance", "d", "position") is not None


def from_table(table: Table, units: str | None = None, frame: str | None = None, sync: float | None = None):
    """A :class:`DistanceObservation` from a parsed table (see :func:`read_sonic`)."""
    t = table.time()
    d = table.si(table.need("distance", "distance", "d", "position"), "length", units)
    origin = table.vector("origin", "length", units)
    direction = table.vector("direction", None)
    if origin is None or direction is None:
        raise ObservationError(
            f"no '# {'origin' if origin is None else 'direction'}:' line",
            table.path,
            table.header_line,
            fix="declare the detector's position ('# origin: x y z m') and beam direction "
            "('# direction: ux uy uz') in the file's frame",
        )
    frame = table.frame(frame, "origin and direction", "add '# frame: inertial' or '# frame: camera', or pass --frame")
    if not abs(direction).sum() > 0:
        raise ObservationError(
            "the beam direction is zero", table.path, table.meta["direction"][1], fix="give a non-zero direction"
        )
    return DistanceObservation(t, d, origin, direction, frame, str(table.path), table.sync(sync))


def read_sonic(path: str | Path, units: str | None = None, frame: str | None = None, sync: float | None = None):
    """Read a sonic motion detector log; ``units``, ``frame``, ``sync`` as in :func:`.video.read_video`."""
    return from_table(read_table(path), units, frame, sync)
