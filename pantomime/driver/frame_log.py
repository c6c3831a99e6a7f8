"""The CSV log of a drive session, flushed after every row.

A process crash or a pulled cable leaves a complete log up to the last frame sent
(the rows are flushed to the operating system, not fsynced: a power cut of the laptop
may lose the last few). Format::

    # pantomime drive log
    # set: ..., rig: ..., rate: 50 Hz, started: 2024-...
    frame,phase,sent,t [s],clock [s],deadline_error [s],DELT1 [rad],...,reply
    ...
    # end: completed: 1251 frames sent, 0 dropped
"""

from __future__ import annotations

import csv
import datetime
from collections.abc import Sequence
from pathlib import Path


class FrameLog:
    """Append-only CSV of the frames of one session.

    Args:
        path: file to write (replaced if it exists).
        names: muscle names, rig order.
        meta: ``key: value`` pairs written as comment lines at the top.
    """

    def __init__(self, path: str | Path, names: Sequence[str], meta: dict[str, object]):
        self.path = Path(path)
        self.rows = 0
        self._file = self.path.open("w", encoding="utf-8", newline="")
        self._csv = csv.writer(self._file, lineterminator="\n")
        started = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
        self._file.write("# pantomime drive log\n")
        for key, value in {**meta, "started": started}.items():
            self._file.write(f"# {key}: {value}\n")
        self._csv.writerow(
            [
                "frame",
                "phase",
                "sent",
                "t [s]",
                "clock [s]",
                "deadline_error [s]",
                *[f"{n} [rad]" for n in names],
                "reply",
            ]
        )
        self._file.flush()

    def frame(
        self,
        index: int,
        phase: str,
        sent: bool,
        t: float,
        clock: float,
        deadline_error: float,
        values: Sequence[float],
        reply: str,
    ) -> None:
        """One row: set time ``t`` [s], ``clock`` since the phase start [s], angles [rad]."""
        self._csv.writerow(
            [
                index,
                phase,
                int(sent),
                f"{t:.6f}",
                f"{clock:.6f}",
                f"{deadline_error:.6f}",
                *[f"{v:.6f}" for v in values],
                reply,
            ]
        )
        self._file.flush()
        self.rows += 1

    def note(self, text: str) -> None:
        """A comment line (``# note: ...``)."""
        self._file.write(f"# note: {text}\n")
        self._file.flush()

    def finish(self, outcome: str) -> None:
        """Write the closing comment line and close the file; safe to call twice."""
        if self._file.closed:
            return
        self._file.write(f"# end: {outcome}\n")
        self._file.close()
