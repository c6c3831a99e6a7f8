"""Reader of the raw-measurement CSV files shared by every calibration subcommand.

File layout (``calibration/PROTOCOL.md``)::

    # SYNTHETIC: ...            <- free comment lines start with '#'
    # param: link = upper_arm   <- text parameter
    # param: mass [kg] = 0.1812 +/- 0.0005   <- numeric parameter, unit, 1-sigma
    axis,pivot,trial,period [s],period_sigma [s]   <- header: name [unit]
    y,A,1,1.0123,0.002

Units are part of the header and are checked: a column or parameter given in another
unit than the one the subcommand expects is an error (give SI units). Errors name the
file and the 1-based line number.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..table import CsvTable, header_cell
from . import limits
from .errors import CalibrationDataError

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_PARAM = re.compile(r"^param:\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*=\s*(.+?)\s*$")
_PLUSMINUS = re.compile(r"^(\S+)\s*(?:\+/-|±)\s*(\S+)$")


@dataclass(frozen=True)
class Param:
    """One ``# param:`` line.

    Attributes:
        name: parameter name.
        unit: unit in brackets ('' if none).
        value: float for numeric parameters, str otherwise.
        sigma: stated 1-sigma uncertainty (0 if not given), in ``unit``.
        line: 1-based line number.
    """

    name: str
    unit: str
    value: float | str
    sigma: float
    line: int


@dataclass(frozen=True)
class Table:
    """A parsed measurement CSV.

    Attributes:
        path: the file read.
        columns: column name -> array (float for columns with a unit, str otherwise).
        lines: 1-based file line number of every data row.
        params: parameter name -> :class:`Param`.
        comments: the free comment lines (without '#').
    """

    path: Path
    columns: Mapping[str, np.ndarray]
    lines: np.ndarray
    params: Mapping[str, Param]
    comments: tuple[str, ...] = field(default_factory=tuple)

    def __len__(self) -> int:
        return len(self.lines)

    def has(self, name: str) -> bool:
        """Whether the file has column ``name``."""
        return name in self.columns

    def param(self, name: str, unit: str | None = None, default=None) -> Param:
        """The parameter ``name``; checks its unit; ``default`` (a value) if absent."""
        if name not in self.params:
            if default is not None:
                return Param(name, unit or "", default, 0.0, 0)
            raise CalibrationDataError(
                f"missing parameter '{name}'",
                self.path,
                None,
                fix=f"add a line '# param: {name}{f' [{unit}]' if unit else ''} = VALUE +/- SIGMA' above the header",
            )
        p = self.params[name]
        if unit is not None and p.unit != unit:
            raise CalibrationDataError(
                f"parameter '{name}' is in [{p.unit}]", self.path, p.line, fix=f"give it in [{unit}]"
            )
        if unit is not None and not isinstance(p.value, float):
            raise CalibrationDataError(
                f"parameter '{name}' = {p.value!r} is not a number", self.path, p.line, fix="write a number (SI units)"
            )
        return p

    def subset(self, mask: np.ndarray) -> Table:
        """The rows where ``mask`` is true (same parameters)."""
        return Table(
            self.path,
            {k: v[mask] for k, v in self.columns.items()},
            self.lines[mask],
            self.params,
            self.comments,
        )

    def at_least(self, count: int, what: str, fix: str) -> None:
        """Refuse fewer than ``count`` rows: 'too few WHAT: N', naming the last row (if any)."""
        if len(self) < count:
            line = int(self.lines[-1]) if len(self) else None
            raise CalibrationDataError(f"too few {what}: {len(self)}", self.path, line, fix=fix)

    def check_range(self, column: str, low: float, high: float, fix: str, low_inclusive: bool = False) -> None:
        """Raise naming the first row where ``column`` is outside (low, high]."""
        values = self.columns[column]
        bad = (values < low if low_inclusive else values <= low) | (values > high)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationDataError(
                f"{column} = {values[i]:g} is outside the plausible range "
                f"{'[' if low_inclusive else '('}{low:g}, {high:g}]",
                self.path,
                int(self.lines[i]),
                fix=fix,
            )

    def check_choices(self, column: str, allowed) -> None:
        """Raise naming the first row where ``column`` holds a value not in ``allowed``."""
        values = self.columns[column]
        bad = ~np.isin(values, allowed)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationDataError(
                f"{column} = {values[i]!r}", self.path, int(self.lines[i]), fix=f"use one of {allowed}"
            )


def check_param_range(table: Table, p: Param, low: float, high: float, fix: str) -> None:
    """Raise naming the parameter's line unless low < value <= high."""
    if not (low < float(p.value) <= high):
        raise CalibrationDataError(
            f"parameter '{p.name}' = {p.value:g} [{p.unit}] is outside the plausible range ({low:g}, {high:g}]",
            table.path,
            p.line,
            fix=fix,
        )


#: g where the file gives none [m/s^2], and its 1-sigma: latitude and altitude spread, location unknown
G_DEFAULT, G_SIGMA_DEFAULT = 9.81, 0.005


def mass_param(table: Table, name: str, weighed: str) -> Param:
    """Parameter ``name`` [kg], refused unless positive (the fix says to weigh ``weighed``)."""
    p = table.param(name, "kg")
    if float(p.value) <= 0:
        raise CalibrationDataError(
            f"{name} = {p.value:g} kg is not positive", table.path, p.line, fix=f"weigh {weighed}; give kilograms"
        )
    return p


def local_gravity(table: Table) -> tuple[Param, float]:
    """The ``g [m/s^2]`` parameter (default :data:`G_DEFAULT`) and its 1-sigma [m/s^2], checked."""
    g = table.param("g", "m/s^2", default=G_DEFAULT)
    check_param_range(table, g, *limits.GRAVITY, "give local g in [m/s^2]")
    return g, g.sigma if g.line else G_SIGMA_DEFAULT


def _parse_param(path: Path, lineno: int, match: re.Match) -> Param:
    name, unit, text = match.group(1), (match.group(2) or "").strip(), match.group(3)
    pm = _PLUSMINUS.match(text)
    value_text, sigma_text = (pm.group(1), pm.group(2)) if pm else (text, None)
    try:
        value: float | str = float(value_text)
    except ValueError:
        if unit or sigma_text:
            raise CalibrationDataError(
                f"parameter '{name}' value {value_text!r} is not a number",
                path,
                lineno,
                fix="write e.g. '# param: mass [kg] = 0.181 +/- 0.001'",
            ) from None
        return Param(name, unit, text, 0.0, lineno)
    sigma = 0.0
    if sigma_text is not None:
        try:
            sigma = float(sigma_text)
        except ValueError:
            raise CalibrationDataError(
                f"parameter '{name}' uncertainty {sigma_text!r} is not a number",
                path,
                lineno,
                fix="write 'VALUE +/- SIGMA'",
            ) from None
    if not math.isfinite(float(value)) or not math.isfinite(sigma) or sigma < 0:
        raise CalibrationDataError(
            f"parameter '{name}' = {text!r} is not finite or has a negative sigma",
            path,
            lineno,
            fix="write finite numbers, sigma >= 0",
        )
    return Param(name, unit, value, sigma, lineno)


def read_table(
    path: str | Path,
    columns: Mapping[str, str | None],
    optional: Mapping[str, str | None] | None = None,
    min_rows: int = 1,
) -> Table:
    """Read a measurement CSV and check its columns and units.

    Args:
        path: CSV file.
        columns: required column name -> unit (``None`` for a text column).
        optional: optional columns, same form.
        min_rows: fewest data rows accepted.

    Returns:
        The parsed :class:`Table`.

    Raises:
        CalibrationDataError: missing file, column, wrong unit, non-number, NaN, too few rows.
    """
    csv = CsvTable.read(path, CalibrationDataError, example="period [s]")
    for col in csv.columns:
        if not _NAME.match(col.name):
            csv.fail(
                f"header cell {col.label!r} is not 'name' or 'name [unit]'",
                csv.header_line,
                fix="write e.g. 'period [s]'",
            )
    params: dict[str, Param] = {}
    comments = []
    for comment in csv.comments:
        match = _PARAM.match(comment.text)
        if match:
            p = _parse_param(csv.path, comment.line, match)
            params[p.name] = p
        else:
            comments.append(comment.text)
    need = ", ".join(header_cell(n, u) for n, u in columns.items())
    wanted = {**columns, **dict(optional or {})}
    for name in columns:
        csv.column(name, fix=f"the header needs: {need}")
    for col in csv.columns:
        if col.name in wanted:
            csv.check_unit(col, wanted[col.name])
    csv.need_rows(min_rows, "take more measurements")
    out = {}
    for col in csv.columns:
        if col.name in wanted:
            kind = wanted[col.name]
            out[col.name] = csv.texts(col) if kind is None else csv.floats(col, "write a number in SI units")
    return Table(csv.path, out, csv.lines, params, tuple(comments))
