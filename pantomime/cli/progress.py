"""The command line's one progress indicator (library code only calls ``progress(done, total)``)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """A one-line progress indicator on stderr: rewritten in place on a terminal, else a line every 5 s.

    Args:
        label: what is progressing ('simulate reach', 'ensemble').
        template: the text after the label, formatted with ``done`` and ``total``.
        delay: nothing is shown before this much wall time [s] (short runs stay quiet).
        stream: where to write (default ``sys.stderr``).
    """

    def __init__(
        self,
        label: str,
        template: str = "{done:7.2f} / {total:.2f} s simulated",
        delay: float = 1.0,
        stream: TextIO | None = None,
    ):
        self.label, self.template, self.delay = label, template, delay
        self.stream = stream or sys.stderr
        self.started = time.monotonic()
        self.shown = 0.0

    def __call__(self, done: float, total: float) -> None:
        """Show ``done`` of ``total`` (simulated seconds, ensemble members, ...)."""
        now = time.monotonic()
        live = self.stream.isatty()
        finished = done >= total
        if now - self.started < self.delay or (now - self.shown < (0.25 if live else 5.0) and not finished):
            return
        self.shown = now
        text = f"{self.label}: {self.template.format(done=done, total=total)}"
        print(f"\r{text}" if live else text, end="" if live else "\n", file=self.stream, flush=True)

    def done(self) -> None:
        """End the progress line."""
        if self.shown and self.stream.isatty():
            print(file=self.stream)
            self.shown = 0.0
