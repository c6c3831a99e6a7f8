"""The live status line on stderr: phase, frame, set time, worst deadline error."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class StatusLine:
    r"""Rewrites one line (``\r``) at most every ``period`` seconds.

    Args:
        stream: where to write (default ``sys.stderr``).
        period: shortest time between two updates [s].
    """

    def __init__(self, stream: TextIO | None = None, period: float = 0.2):
        self.stream = stream or sys.stderr
        self.period = period
        self._last = -float("inf")
        self._shown = False

    def __call__(self, phase: str, frame: int, frames: int, t: float, worst: float, force: bool = False) -> None:
        """Show frame ``frame`` of ``frames``, set time ``t`` [s], worst deadline error [s]."""
        now = time.monotonic()
        if not force and now - self._last < self.period:
            return
        self._last = now
        self._shown = True
        self.stream.write(
            f"\r{phase:8s} frame {frame + 1:6d}/{frames:<6d} t = {t:8.3f} s  "
            f"worst deadline error = {worst * 1e3:7.3f} ms "
        )
        self.stream.flush()

    def done(self) -> None:
        """End the line."""
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False
