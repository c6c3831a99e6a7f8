"""Errors of the calibration tools: every message names the file, the line and the fix."""

from __future__ import annotations

from pathlib import Path

from ..errors import PantomimeError


class CalibrationError(PantomimeError, ValueError):
    """A calibration input is malformed, implausible, or a result is unphysical."""


class CalibrationDataError(CalibrationError):
    """A raw-measurement CSV is malformed or holds an implausible value.

    Attributes:
        path: the CSV file.
        line: 1-based line number in that file (None if the problem is the whole file).
    """

    def __init__(self, path: str | Path, line: int | None, message: str, fix: str = ""):
        self.path = Path(path)
        self.line = line
        where = f"{self.path}" + (f", line {line}" if line is not None else "")
        text = f"{where}: {message}"
        if fix:
            text += f"; {fix}"
        super().__init__(text)


class CalibrationFitError(CalibrationError, RuntimeError):
    """A fit did not converge or its answer is not determined by the data."""
