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

import csv
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import CalibrationDataError

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")
_PARAM = re.compile(r"^#\s*param:\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*=\s*(.+?)\s*$")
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
                self.path,
                None,
                f"missing parameter '{name}'",
                f"add a line '# param: {name}{f' [{unit}]' if unit else ''} = VALUE +/- SIGMA' above the header",
            )
        p = self.params[name]
        if unit is not None and p.unit != unit:
            raise CalibrationDataError(
                self.path, p.line, f"parameter '{name}' is in [{p.unit}]", f"give it in [{unit}]"
            )
        if unit is not None and not isinstance(p.value, float):
            raise CalibrationDataError(
                self.path,
                p.line,
                f"parameter '{name}' = {p.value!r} is not a number",
                "write a number (SI units)",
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

    def check_range(self, column: str, low: float, high: float, fix: str, low_inclusive: bool = False) -> None:
        """Raise naming the first row where ``column`` is outside (low, high]."""
        values = self.columns[column]
        bad = (values < low if low_inclusive else values <= low) | (values > high)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationDataError(
                self.path,
                int(self.lines[i]),
                f"{column} = {values[i]:g} is outside the plausible range "
                f"{'[' if low_inclusive else '('}{low:g}, {high:g}]",
                fix,
            )

    def check_choices(self, column: str, allowed) -> None:
        """Raise naming the first row where ``column`` holds a value not in ``allowed``."""
        values = self.columns[column]
        bad = ~np.isin(values, allowed)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationDataError(
                self.path, int(self.lines[i]), f"{column} = {values[i]!r}", f"use one of {allowed}"
            )


def check_param_range(table: Table, p: Param, low: float, high: float, fix: str) -> None:
    """Raise naming the parameter's line unless low < value <= high."""
    if not (low < float(p.value) <= high):
        raise CalibrationDataError(
            table.path,
            p.line,
            f"parameter '{p.name}' = {p.value:g} [{p.unit}] is outside the plausible range ({low:g}, {high:g}]",
            fix,
        )


def _parse_param(path: Path, lineno: int, match: re.Match) -> Param:
    name, unit, text = match.group(1), (match.group(2) or "").strip(), match.group(3)
    pm = _PLUSMINUS.match(text)
    value_text, sigma_text = (pm.group(1), pm.group(2)) if pm else (text, None)
    try:
        value: float | str = float(value_text)
    except ValueError:
        if unit or sigma_text:
            raise CalibrationDataError(
                path,
                lineno,
                f"parameter '{name}' value {value_text!r} is not a number",
                "write e.g. '# param: mass [kg] = 0.181 +/- 0.001'",
            ) from None
        return Param(name, unit, text, 0.0, lineno)
    sigma = 0.0
    if sigma_text is not None:
        try:
            sigma = float(sigma_text)
        except ValueError:
            raise CalibrationDataError(
                path,
                lineno,
                f"parameter '{name}' uncertainty {sigma_text!r} is not a number",
                "write 'VALUE +/- SIGMA'",
            ) from None
    if not math.isfinite(value) or not math.isfinite(sigma) or sigma < 0:
        raise CalibrationDataError(
            path,
            lineno,
            f"parameter '{name}' = {text!r} is not finite or has a negative sigma",
            "write finite numbers, sigma >= 0",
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
    path = Path(path)
    optional = dict(optional or {})
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise CalibrationDataError(path, None, f"cannot read the file ({e.strerror})", "check the path") from e
    params: dict[str, Param] = {}
    comments: list[str] = []
    header: list[tuple[str, str]] | None = None
    rows: list[tuple[int, list[str]]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            match = _PARAM.match(line)
            if match:
                p = _parse_param(path, lineno, match)
                params[p.name] = p
            else:
                comments.append(line.lstrip("#").strip())
            continue
        cells = next(csv.reader([line]))
        if header is None:
            header = []
            for cell in cells:
                m = _HEADER.match(cell)
                if not m:
                    raise CalibrationDataError(
                        path,
                        lineno,
                        f"header cell {cell!r} is not 'name' or 'name [unit]'",
                        "write e.g. 'period [s]'",
                    )
                header.append((m.group(1), (m.group(2) or "").strip()))
            continue
        if len(cells) != len(header):
            raise CalibrationDataError(
                path,
                lineno,
                f"row has {len(cells)} cells, the header has {len(header)}",
                "give one value per column",
            )
        rows.append((lineno, cells))
    if header is None:
        raise CalibrationDataError(path, None, "no header line", "start the table with a header")
    names = [h[0] for h in header]
    wanted = {**columns, **{k: v for k, v in optional.items()}}
    for name in columns:
        if name not in names:
            need = ", ".join(f"{n} [{u}]" if u else n for n, u in columns.items())
            raise CalibrationDataError(path, None, f"missing column '{name}'", f"the header needs: {need}")
    header_line = min([ln for ln, _ in rows], default=2) - 1
    for name, unit in header:
        if name in wanted:
            expected = wanted[name] or ""
            if unit != expected:
                raise CalibrationDataError(
                    path,
                    header_line,
                    f"column '{name}' is in [{unit}]",
                    f"give it in [{expected}]" if expected else "it is a text column (no unit)",
                )
    if len(rows) < min_rows:
        raise CalibrationDataError(
            path,
            None,
            f"too few data rows: {len(rows)}, need at least {min_rows}",
            "take more measurements",
        )
    lines = np.array([ln for ln, _ in rows], dtype=int)
    out: dict[str, np.ndarray] = {}
    for j, (name, _unit) in enumerate(header):
        if name not in wanted:
            continue
        cells = [r[1][j].strip() for r in rows]
        if wanted[name] is None:
            out[name] = np.array(cells, dtype=object)
            continue
        values = np.empty(len(cells))
        for i, cell in enumerate(cells):
            try:
                values[i] = float(cell)
            except ValueError:
                raise CalibrationDataError(
                    path,
                    int(lines[i]),
                    f"column '{name}' holds {cell!r}, not a number",
                    "write a number in SI units",
                ) from None
            if not math.isfinite(values[i]):
                raise CalibrationDataError(
                    path,
                    int(lines[i]),
                    f"column '{name}' is {cell!r} (not finite)",
                    "remove the row or repeat the measurement",
                )
        out[name] = values
    return Table(path, out, lines, params, tuple(comments))
