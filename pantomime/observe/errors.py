"""Errors of the observed-versus-predicted comparison (issue 7).

Every message names the file and, where one exists, the row (1-based line number in
the file) and column, and says how to fix the input.
"""

from __future__ import annotations

from ..errors import PantomimeError


class ObservationError(PantomimeError, ValueError):
    """An observation, landmark, transform, drive-log or accelerometer file is unusable.

    Attributes:
        path: the file (or ``None`` for in-memory data).
        row: 1-based line number in the file, or ``None``.
        column: column header (or 1-based index), or ``None``.
    """

    def __init__(self, message: str, path=None, row: int | None = None, column=None, fix: str = ""):
        where = str(path) if path is not None else "observation"
        if row is not None:
            where += f", row {row}"
        if column is not None:
            where += f", column {column!r}" if isinstance(column, str) else f", column {column}"
        text = f"{where}: {message}"
        if fix:
            text += f"; fix: {fix}"
        super().__init__(text)
        self.path, self.row, self.column = path, row, column


class RegistrationError(PantomimeError, ValueError):
    """Landmarks cannot give a proper rigid transform (too few, collinear, a reflection)."""


class AlignmentError(PantomimeError, ValueError):
    """The observation and the prediction cannot be put on one time axis."""
