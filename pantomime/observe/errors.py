"""Errors of the observed-versus-predicted comparison (issue 7).

Every message names the file and, where one exists, the row (1-based line number in
the file) and column, and says how to fix the input.
"""

from __future__ import annotations

from ..errors import DataFileError, PantomimeError


class ObservationError(DataFileError):
    """An observation, landmark, transform, drive-log or accelerometer file is unusable.

    Constructed as every file error is: ``ObservationError(message, path, row, column,
    fix)`` (see :class:`~pantomime.errors.DataFileError`); the message says 'row' and
    'fix:', as the comparison's documentation does.

    Attributes:
        path: the file (or ``None`` for in-memory data).
        row: 1-based line number in the file, or ``None``.
        column: column header (or 1-based index), or ``None``.
    """

    line_word = "row"
    fix_prefix = "fix: "
    unnamed_source = "observation"

    @property
    def row(self) -> int | None:
        """1-based line number in the file, or None."""
        return self.line


class RegistrationError(PantomimeError, ValueError):
    """Landmarks cannot give a proper rigid transform (too few, collinear, a reflection)."""


class AlignmentError(PantomimeError, ValueError):
    """The observation and the prediction cannot be put on one time axis."""
