"""Errors of the calibration tools: every message names the file, the line and the fix."""

from __future__ import annotations

from ..errors import DataFileError, PantomimeError


class CalibrationError(PantomimeError, ValueError):
    """A calibration input is malformed, implausible, or a result is unphysical."""


class CalibrationDataError(CalibrationError, DataFileError):
    """A raw-measurement CSV is malformed or holds an implausible value.

    Constructed as every file error is: ``CalibrationDataError(message, path, line,
    column, fix)`` (see :class:`~pantomime.errors.DataFileError`).

    Attributes:
        path: the CSV file.
        line: 1-based line number in that file (None if the problem is the whole file).
    """


class CalibrationFitError(CalibrationError, RuntimeError):
    """A fit did not converge or its answer is not determined by the data."""
