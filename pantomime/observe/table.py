"""A small reader for the CSV files of observations: ``#`` metadata lines, a header, numbers.

Layout shared by every observation file (``docs/compare.md``)::

    # synthetic: ...                      <- free comments
    # frame: camera                       <- '# key: value' lines are metadata
    # units: cm
    Time (s),x (cm),y (cm),z (cm)         <- header: name, unit in () or []
    0.000,12.31,-4.02,80.11

Comma, tab or semicolon delimited (Videopoint exports tabs). Every error names the file,
the row (line number in the file) and the column.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import units as _units
from .errors import ObservationError

_HEADER_CELL = re.compile(r"^\s*(?P<name>[^\(\[]*?)\s*(?:[\(\[](?P<unit>[^\)\]]*)[\)\]])?\s*$")


@dataclass(frozen=True)
class Column:
    """One header cell.

    Attributes:
        name: lower-case name without the unit ('time', 'x', 'theta2').
        unit: the unit written in the header, or None.
        label: the header cell as written.
        index: 0-based position in the row.
    """

    name: str
    unit: str | None
    label: str
    index: int


@dataclass(frozen=True)
class Table:
    """A parsed observation file.

    Attributes:
        path: the file read.
        meta: metadata key (lower case) -> (value, row).
        columns: the header cells.
        header_row: line number of the header.
        data: numbers, shape (N, len(columns)), read-only.
        rows: line number of each data row, shape (N,).
    """

    path: Path
    meta: dict
    columns: tuple[Column, ...]
    header_row: int
    data: np.ndarray
    rows: np.ndarray

    def find(self, *aliases: str) -> Column | None:
        """The first column whose name is one of ``aliases`` (lower case), or None."""
        for alias in aliases:
            for col in self.columns:
                if col.name == alias:
                    return col
        return None

    def need(self, what: str, *aliases: str) -> Column:
        """Like :meth:`find`, but a missing column is an :class:`ObservationError`."""
        col = self.find(*aliases)
        if col is None:
            have = [c.label for c in self.columns]
            raise ObservationError(
                f"no {what} column (looked for {list(aliases)}; the header has {have})",
                self.path,
                self.header_row,
                fix=f"name the {what} column '{aliases[0]}' with its unit, e.g. '{aliases[0]} (m)'",
            )
        return col

    def meta_value(self, key: str, default: str | None = None) -> str | None:
        """Metadata value of ``key`` (lower case) or ``default``."""
        return self.meta[key][0] if key in self.meta else default

    def si(self, col: Column, kind: str, override: str | None = None) -> np.ndarray:
        """Column ``col`` in SI units of ``kind`` ('length', 'time', 'angle', 'acceleration').

        The unit comes from the header cell; if the header has none, from ``override``
        (the command line's ``--units``), else from a ``# units:`` line (lengths only).
        A header unit that contradicts ``override`` is refused.
        """
        unit = col.unit
        if unit is not None and override is not None and _units.factor(unit, kind) != _units.factor(override, kind):
            raise ObservationError(
                f"the header says [{unit}] but the command line says --units {override}",
                self.path,
                self.header_row,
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
            raise ObservationError(
                f"no {kind} unit declared",
                self.path,
                self.header_row,
                col.label,
                fix=f"write it in the header, e.g. '{col.name} ({'m' if kind == 'length' else 'deg'})', "
                f"or pass --units ({_units.choices(kind)})",
            )
        f = _units.factor(unit, kind)
        if f is None:
            raise ObservationError(
                f"unknown {kind} unit '{unit}'",
                self.path,
                self.header_row,
                col.label,
                fix=f"use one of {_units.choices(kind)}",
            )
        return self.data[:, col.index] * f

    def time(self) -> np.ndarray:
        """The time column in [s], checked to increase strictly."""
        col = self.need("time", "time", "t")
        self.check_increasing(col)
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

    def check_increasing(self, col: Column) -> None:
        """Refuse a time column that does not strictly increase."""
        values = self.data[:, col.index]
        bad = np.flatnonzero(np.diff(values) <= 0)
        if bad.size:
            k = bad[0] + 1
            raise ObservationError(
                f"time {values[k]:g} does not increase (previous row {values[k - 1]:g})",
                self.path,
                int(self.rows[k]),
                col.label,
                fix="sort the rows by time and remove duplicated frames",
            )


def _split(line: str) -> list[str]:
    delimiter = "\t" if "\t" in line else (";" if ";" in line and "," not in line else ",")
    return [c.strip() for c in next(csv.reader([line], delimiter=delimiter))]


def read_table(path: str | Path, min_rows: int = 2) -> Table:
    """Read an observation CSV (see the module docstring).

    Raises:
        ObservationError: unreadable file, no header, a blank or non-numeric cell, a row
            of the wrong length, fewer than ``min_rows`` data rows.
    """
    return parse_table(read_lines(path), Path(path), min_rows)


def read_lines(path: str | Path) -> list[str]:
    """The lines of a text file; unreadable or non-UTF-8 files are an :class:`ObservationError`."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8-sig").splitlines()
    except OSError as e:
        raise ObservationError(f"cannot read the file ({e.strerror})", path, fix="check the path") from e
    except UnicodeDecodeError as e:
        raise ObservationError("not a text file (UTF-8)", path, fix="export the data as CSV text") from e


def parse_table(lines: list[str], path: Path, min_rows: int = 2) -> Table:
    """Parse the lines of an observation file (``path`` only names it in errors)."""
    meta: dict = {}
    header: list[Column] | None = None
    header_row = 0
    data, rows = [], []
    for number, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            key, sep, value = stripped[1:].partition(":")
            if sep and key.strip() and " " not in key.strip():
                meta[key.strip().lower()] = (value.strip(), number)
            continue
        cells = _split(line)
        if header is None:
            header = []
            for k, cell in enumerate(cells):
                m = _HEADER_CELL.match(cell)
                name = (m.group("name") if m else cell).strip().lower()
                unit = m.group("unit").strip() if m and m.group("unit") is not None else None
                header.append(Column(name, unit, cell, k))
            header_row = number
            try:
                [float(c) for c in cells]
            except ValueError:
                continue
            raise ObservationError(
                "the first non-comment line is numbers, not a header",
                path,
                number,
                fix="add a header line such as 'Time (s),x (m),y (m),z (m)'",
            )
        if len(cells) != len(header):
            raise ObservationError(
                f"{len(cells)} values for {len(header)} header columns",
                path,
                number,
                fix="every row needs one value per header column (check for a missing or extra delimiter)",
            )
        values = []
        for col, cell in zip(header, cells):
            try:
                value = float(cell)
            except ValueError:
                what = "blank" if not cell else f"'{cell}' is not a number"
                raise ObservationError(
                    what,
                    path,
                    number,
                    col.label,
                    fix="re-digitise or delete this frame (a lost track must be removed, not left blank)",
                ) from None
            if not math.isfinite(value):
                raise ObservationError(f"'{cell}' is not finite", path, number, col.label, fix="delete this frame")
            values.append(value)
        data.append(values)
        rows.append(number)
    if header is None:
        raise ObservationError("no header line and no data", path, fix="export the data with its column names")
    if len(data) < min_rows:
        raise ObservationError(
            f"{len(data)} data rows; at least {min_rows} are needed",
            path,
            header_row,
            fix="export the whole digitised clip",
        )
    array = np.array(data, dtype=float)
    array.setflags(write=False)
    return Table(path, meta, tuple(header), header_row, array, np.array(rows))
