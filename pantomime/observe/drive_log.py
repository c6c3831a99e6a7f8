"""Read the CSV log of ``pantomime drive`` (``pantomime/driver/frame_log.py``).

Only the ``stream`` phase counts: its frames carry the set time ``t`` [s], the clock
since the stream's first frame ``clock`` [s] and the angles sent [rad]. The commands
*as sent* are ``lambda(t_0 + clock)``: the prediction then sees the real timing, late
frames included; frames not sent (``sent = 0``) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..instructions import InstructionSet
from ..table import CsvTable
from .errors import ObservationError

FIXED = ("frame", "phase", "sent", "t [s]", "clock [s]", "deadline_error [s]")


@dataclass(frozen=True)
class DriveLog:
    """The stream phase of a drive session.

    Attributes:
        path: the log file.
        names: muscle names, rig order.
        t: set time of each sent frame [s], (N,).
        clock: time since the stream's first frame [s], (N,).
        values: horn angles sent [rad], (N, m).
        dropped: frames of the stream not sent.
        worst_late: largest deadline error [s].
        outcome: the '# end:' line, or 'no end line (session cut off)'.
    """

    path: Path
    names: tuple[str, ...]
    t: np.ndarray
    clock: np.ndarray
    values: np.ndarray
    dropped: int
    worst_late: float
    outcome: str

    @property
    def start(self) -> float:
        """Set time of the stream's first frame [s]: the sync event's set time."""
        return float(self.t[0])

    def as_sent(self, interpolation: str = "previous") -> InstructionSet:
        """The commands as sent, at their real times ``t_0 + clock`` [s] (held between frames)."""
        times = self.start + self.clock
        keep = np.concatenate([[True], np.diff(times) > 0])
        return InstructionSet(times[keep], self.names, self.values[keep], interpolation, f"{self.path} (as sent)")


def read_drive_log(path: str | Path) -> DriveLog:
    """Read a drive log; errors name the file, row and column."""
    table = CsvTable.read(path, ObservationError, row_fix="the log was cut mid-line: delete the last line")
    if not table.comments or table.comments[0].line != 1 or table.comments[0].text != "pantomime drive log":
        table.fail(
            "not a drive log (first line is not '# pantomime drive log')",
            1,
            fix="pass the file written by 'pantomime drive --log'",
        )
    labels = tuple(c.label for c in table.columns)
    if labels[: len(FIXED)] != FIXED or labels[-1] != "reply":
        table.fail(
            f"header {list(labels[: len(FIXED)])} is not a drive log's",
            table.header_line,
            fix=f"the header must start {list(FIXED)} and end 'reply'",
        )
    stream = table.subset(table.texts(table.columns[1]) == "stream")
    fix = "repair or delete this row"
    sent = stream.floats(stream.columns[2], fix) >= 0.5
    t, clock, late = (stream.floats(stream.columns[k], fix)[sent] for k in (3, 4, 5))
    values = [stream.floats(c, fix)[sent] for c in stream.columns[len(FIXED) : -1]]
    if t.size < 2:
        table.fail(
            "fewer than 2 sent frames in the stream phase",
            table.header_line,
            fix="the session did not stream; pass the log of a completed drive",
        )
    ends = [c.text for c in table.comments if c.text.startswith("end:")]
    outcome = ends[-1][len("end:") :].strip() if ends else "no end line (session cut off)"
    names = tuple(c.name for c in table.columns[len(FIXED) : -1])
    return DriveLog(
        Path(path),
        names,
        t,
        clock,
        np.column_stack(values).reshape(t.size, len(names)),
        int(np.count_nonzero(~sent)),
        max(0.0, float(late.max())),
        outcome,
    )
