"""The observation files' table: metadata lines, a header with units, numbers in SI.

Layout shared by every observation file (``docs/compare.md``)::

    # synthetic: ...                      <- free comments
    # frame: camera                       <- '# key: value' lines are metadata
    # units: cm
    Time (s),x (cm),y (cm),z (cm)         <- header: name, unit in () or []
    0.000,12.31,-4.02,80.11

Comma, tab or semicolon delimited (Videopoint exports tabs); column names are read in
lower case. The parsing is :mod:`pantomime.table`'s; this layer adds what observations
need: the unit from the header, the command line or a ``# units:`` line, the sync time
and metadata vectors. Every error names the file, the row (line number in the file) and
the column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import units as _units
from ..table import Column, CsvTable
from .errors import ObservationError

__all__ = ["Column", "Table", "read_table"]

#: a blank or non-numeric cell in an observation is a lost track
LOST_FRAME_FIX = "re-digitise or delete this frame (a lost track must be removed, not left blank)"


class Table(CsvTable):
    """A parsed observation file (a :class:`~pantomime.table.CsvTable` with lower-case names)."""

    def floats(self, col: Column, fix: str = LOST_FRAME_FIX) -> np.ndarray:
        """The cells of ``col`` as finite floats (a bad cell is a lost frame)."""
        return super().floats(col, fix)

    def need(self, what: str, *aliases: str) -> Column:
        """Like :meth:`find`, but a missing column is an :class:`ObservationError`."""
        col = self.find(*aliases)
        if col is None:
            have = [c.label for c in self.columns]
            self.fail(
                f"no {what} column (looked for {list(aliases)}; the header has {have})",
                self.header_line,
                fix=f"name the {what} column '{aliases[0]}' with its unit, e.g. '{aliases[0]} (m)'",
            )
        return col

    def si(self, col: Column, kind: str, override: str | None = None) -> np.ndarray:
        """Column ``col`` in SI units of ``kind`` ('length', 'time', 'angle', 'acceleration').

        The unit comes from the header cell; if the header has none, from ``override``
        (the command line's ``--units``), else from a ``# units:`` line (lengths only).
        A header unit that contradicts ``override`` is refused.
        """
        unit = col.unit
        if unit is not None and override is not None and _units.factor(unit, kind) != _units.factor(override, kind):
            self.fail(
                f"the header says [{unit}] but the command line says --units {override}",
                self.header_line,
                col.label,
                fix="drop --units or correct the header",
            )
        if unit is None:
            unit = override if kind != "time" and override else None
        if unit is None and kind == "length":
            unit = self.meta_value("units")
        if unit is None and kind == "time":
            unit = "s"
        if unit is None:
            self.fail(
                f"no {kind} unit declared",
                self.header_line,
                col.label,
                fix=f"write it in the header, e.g. '{col.name} ({'m' if kind == 'length' else 'deg'})', "
                f"or pass --units ({_units.choices(kind)})",
            )
        return self.to_si(col, kind, unit)

    def frame(self, override: str | None, what: str, fix: str) -> str:
        """The frame of ``what``: ``override`` (``--frame``) or the ``# frame:`` line; refused if neither."""
        frame = override or self.meta_value("frame")
        if not frame:
            self.fail(f"the frame of {what} is not declared", self.header_line, fix=fix)
        return frame

    def time(self) -> np.ndarray:
        """The time column in [s], checked to increase strictly."""
        col = self.need("time", "time", "t")
        self.check_increasing(col, fix="sort the rows by time and remove duplicated frames")
        return self.si(col, "time")

    def sync(self, override: float | None = None) -> float | None:
        """Observation time [s] of the sync event: ``override`` or a ``# sync: 1.23 s`` line."""
        if override is not None:
            return float(override)
        text = self.meta_value("sync")
        if text is None:
            return None
        number = text.split()[0] if text.split() else ""
        unit = text.split()[1] if len(text.split()) > 1 else "s"
        f = _units.factor(unit, "time")
        try:
            return float(number) * f if f is not None else float("nan")
        except ValueError:
            pass
        raise ObservationError(
            f"'# sync: {text}' is not a time",
            self.path,
            self.meta["sync"][1],
            fix="write the observation time of the sync event, e.g. '# sync: 0.84 s'",
        )

    def vector(self, key: str, kind: str | None = "length", override: str | None = None) -> np.ndarray | None:
        """A ``# key: a b c [unit]`` metadata 3-vector in SI (``kind`` None: dimensionless)."""
        text = self.meta_value(key)
        if text is None:
            return None
        parts = text.replace(",", " ").split()
        unit = parts[3] if len(parts) == 4 else override or (self.meta_value("units") if kind == "length" else None)
        try:
            values = np.array([float(p) for p in parts[:3]])
            if len(parts) not in (3, 4) or not np.all(np.isfinite(values)):
                raise ValueError
        except ValueError:
            raise ObservationError(
                f"'# {key}: {text}' is not three numbers",
                self.path,
                self.meta[key][1],
                fix=f"write e.g. '# {key}: 0.1 0.0 0.5{' m' if kind else ''}'",
            ) from None
        if kind is None:
            return values
        f = _units.factor(unit, kind) if unit else None
        if f is None:
            raise ObservationError(
                f"'# {key}: {text}' has no known {kind} unit",
                self.path,
                self.meta[key][1],
                fix=f"end the line with one of {_units.choices(kind)}",
            )
        return values * f


def read_table(path: str | Path, min_rows: int = 2) -> Table:
    """Read an observation CSV (see the module docstring).

    Raises:
        ObservationError: unreadable file, no header, a row of the wrong length, fewer
            than ``min_rows`` data rows; a blank or non-numeric cell when its column is read.
    """
    table = Table.read(path, ObservationError, parentheses=True, fold_case=True, example="Time (s),x (m),y (m),z (m)")
    table.need_rows(min_rows, "export the whole digitised clip")
    return table
