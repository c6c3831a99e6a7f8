"""Read the CSV log of ``pantomime drive`` (``pantomime/driver/frame_log.py``).

Only the ``stream`` phase counts: its frames carry the set time ``t`` [s], the clock
since the stream's first frame ``clock`` [s] and the angles sent [rad]. The commands
*as sent* are ``lambda(t_0 + clock)``: the prediction then sees the real timing, late
frames included; frames not sent (``sent = 0``) are left out.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..instructions import InstructionSet
from .errors import ObservationError
from .table import read_lines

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
    path = Path(path)
    lines = read_lines(path)
    if not lines or not lines[0].startswith("# pantomime drive log"):
        raise ObservationError(
            "not a drive log (first line is not '# pantomime drive log')",
            path,
            1,
            fix="pass the file written by 'pantomime drive --log'",
        )
    header, header_row, outcome = None, 0, "no end line (session cut off)"
    t, clock, values, dropped, late = [], [], [], 0, 0.0
    for number, line in enumerate(lines, start=1):
        if line.startswith("# end:"):
            outcome = line[len("# end:") :].strip()
        if not line.strip() or line.startswith("#"):
            continue
        cells = next(csv.reader([line]))
        if header is None:
            header, header_row = cells, number
            if tuple(header[: len(FIXED)]) != FIXED or header[-1] != "reply":
                raise ObservationError(
                    f"header {header[: len(FIXED)]} is not a drive log's",
                    path,
                    number,
                    fix=f"the header must start {list(FIXED)} and end 'reply'",
                )
            continue
        if len(cells) != len(header):
            raise ObservationError(
                f"{len(cells)} values for {len(header)} columns",
                path,
                number,
                fix="the log was cut mid-line: delete the last line",
            )
        if cells[1] != "stream":
            continue
        try:
            numbers = [float(c) for c in cells[2 : len(header) - 1]]
        except ValueError:
            bad = next(k for k, c in enumerate(cells[2:-1], start=2) if not _is_number(c))
            raise ObservationError(
                f"'{cells[bad]}' is not a number", path, number, header[bad], fix="repair or delete this row"
            ) from None
        if numbers[0] < 0.5:
            dropped += 1
            continue
        t.append(numbers[1])
        clock.append(numbers[2])
        late = max(late, numbers[3])
        values.append(numbers[4:])
    if header is None or len(t) < 2:
        raise ObservationError(
            "fewer than 2 sent frames in the stream phase",
            path,
            header_row or None,
            fix="the session did not stream; pass the log of a completed drive",
        )
    names = tuple(h.split(" [")[0] for h in header[len(FIXED) : -1])
    return DriveLog(path, names, np.array(t), np.array(clock), np.array(values), dropped, late, outcome)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
