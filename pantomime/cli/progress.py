"""The command line's one progress line (library code only calls ``progress(done, total, ...)``)."""

from __future__ import annotations

import logging
import sys
import time
from typing import TextIO


class Progress:
    """A one-line progress indicator on stderr: rewritten in place on a terminal, else a line every 5 s.

    Used for a prediction's simulated time, an ensemble's members and the driver's frames.

    Args:
        label: what is progressing ('simulate reach', 'ensemble', 'drive').
        template: the text after the label, formatted with ``done``, ``total`` and the
            keyword fields of each call.
        delay: nothing is shown before this much wall time [s] (short runs stay quiet).
        period: shortest time between two updates on a terminal [s].
        stream: where to write (default ``sys.stderr``).

    Silent when the package's log level hides INFO (``pantomime -q``).
    """

    def __init__(
        self,
        label: str,
        template: str = "{done:7.2f} / {total:.2f} s simulated",
        delay: float = 1.0,
        period: float = 0.25,
        stream: TextIO | None = None,
    ):
        self.label, self.template, self.delay, self.period = label, template, delay, period
        self.stream = stream or sys.stderr
        self.started = time.monotonic()
        self.shown = 0.0
        self.quiet = not logging.getLogger("pantomime").isEnabledFor(logging.INFO)

    def __call__(self, done: float, total: float, force: bool = False, **fields) -> None:
        """Show ``done`` of ``total`` (simulated seconds, members, frames); ``force`` shows it now."""
        if self.quiet:
            return
        now = time.monotonic()
        live = self.stream.isatty()
        due = now - self.shown >= (self.period if live else 5.0)
        if now - self.started < self.delay or not (due or force or done >= total):
            return
        self.shown = now
        text = f"{self.label}: {self.template.format(done=done, total=total, **fields)}"
        print(f"\r{text}" if live else text, end="" if live else "\n", file=self.stream, flush=True)

    def done(self) -> None:
        """End the progress line."""
        if self.shown and self.stream.isatty():
            print(file=self.stream)
            self.shown = 0.0
