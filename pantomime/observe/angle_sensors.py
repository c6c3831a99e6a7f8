"""Joint angles versus time from angle sensors on the joints.

Any subset of the seed's angles (``docs/frames.md``: phi, theta1, psi of the shoulder,
theta2 of the elbow; same zero and sign), units in the header or by ``--units``::

    # sensor: elbow goniometer
    Time (s),theta2 (deg)
    0.00,17.2
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ObservationError
from .observation import ANGLE_NAMES, AngleObservation
from .table import Table, read_table


def is_angles(table: Table) -> bool:
    """True if the table has at least one of the seed's angle columns."""
    return any(table.find(n) is not None for n in ANGLE_NAMES)


def from_table(table: Table, units: str | None = None, sync: float | None = None) -> AngleObservation:
    """An :class:`AngleObservation` from a parsed table (see :func:`read_angles`)."""
    t = table.time()
    names = [n for n in ANGLE_NAMES if table.find(n) is not None]
    if not names:
        raise ObservationError(
            "no angle column", table.path, table.header_line, fix=f"name the columns among {ANGLE_NAMES}"
        )
    angles = np.column_stack([table.si(table.need(n, n), "angle", units) for n in names])
    return AngleObservation(t, tuple(names), angles, str(table.path), table.sync(sync))


def read_angles(path: str | Path, units: str | None = None, sync: float | None = None) -> AngleObservation:
    """Read an angle-sensor log; ``units`` is the angle unit when the header has none ('rad', 'deg')."""
    return from_table(read_table(path), units, sync)
