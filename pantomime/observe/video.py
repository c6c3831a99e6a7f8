"""Hand x, y, z versus time from digitised video (a Videopoint-style export, two views combined).

Videopoint exports one row per video frame: the time, then the x, y (and, with two
views combined, z) of each tracked point, units in the header. PANTOMIME reads::

    # frame: camera                   (or inertial; --frame overrides)
    # sync: 0.84 s                    (optional: video time of the drive's first frame)
    Time (s),x (cm),y (cm),z (cm)
    0.000,12.31,-4.02,80.11

The time column may be named ``Time`` or ``t``; the coordinates ``x``, ``y``, ``z`` or
Videopoint's point-numbered ``x1``, ``y1``, ``z1``. Units may sit in the header cells,
on a ``# units: cm`` line, or on the command line (``--units cm``); comma, tab or
semicolon delimited.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .observation import HandObservation
from .table import Table, read_table


def is_video(table: Table) -> bool:
    """True if the table has x, y, z columns."""
    return all(table.find(a, f"{a}1") is not None for a in "xyz")


def from_table(table: Table, units: str | None = None, frame: str | None = None, sync: float | None = None):
    """A :class:`HandObservation` from a parsed table (see :func:`read_video`)."""
    t = table.time()
    hand = np.column_stack([table.si(table.need(a, a, f"{a}1"), "length", units) for a in "xyz"])
    frame = table.frame(
        frame, "x, y, z", "add '# frame: camera' (or '# frame: inertial' if already in the arm's frame) or pass --frame"
    )
    return HandObservation(t, hand, frame, str(table.path), table.sync(sync))


def read_video(path: str | Path, units: str | None = None, frame: str | None = None, sync: float | None = None):
    """Read a digitised-video hand track.

    Args:
        path: the CSV export.
        units: length unit when the header has none ('m', 'cm', 'mm', 'in', 'ft').
        frame: frame of the coordinates, overriding the file's ``# frame:`` line.
        sync: observation time [s] of the sync event, overriding ``# sync:``.

    Returns:
        A :class:`HandObservation` (positions [m], times [s]).
    """
    return from_table(read_table(path), units, frame, sync)
