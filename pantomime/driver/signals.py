"""Stop signals of a drive session: SIGINT (Ctrl-C), SIGTERM and SIGHUP stop it safely.

While :class:`StopSignals` is active each of them raises :class:`StopSignal` (a
``KeyboardInterrupt``, so everything that stops safely on Ctrl-C stops on all three),
except inside :meth:`StopSignals.deferred`, where it waits for the end of the block: a
frame that is being written is finished and logged before the stop, so the log holds
every frame the servos got. Inside :meth:`StopSignals.shielded` (the safe stop itself,
the log's end line) a signal is noted and never raised: a second Ctrl-C cannot cut the
safe stop short. The exit code of a stop is ``128 + signal number`` (130, 143, 129), as
a shell reports a process killed by it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

STOP_SIGNALS = tuple(s for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None)


class StopSignal(KeyboardInterrupt):
    """A stop signal arrived.

    Attributes:
        signum: the signal's number; name: its name ('SIGTERM').
    """

    def __init__(self, signum: int):
        self.signum = int(signum)
        self.name = signal.Signals(signum).name
        super().__init__(self.name)

    @property
    def exit_code(self) -> int:
        """``128 + signal number``: 130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP."""
        return 128 + self.signum


class StopSignals:
    """Turn SIGINT, SIGTERM and SIGHUP into :class:`StopSignal` for the duration of a ``with`` block.

    Outside the main thread (where Python cannot handle signals) it does nothing.

    Attributes:
        received: every stop signal that arrived, in order (also the held and ignored ones).
    """

    def __init__(self):
        self.received: list[StopSignal] = []
        self._depth = 0
        self._shielded = 0
        self._pending: StopSignal | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
        self._previous.clear()

    def _handle(self, signum, frame) -> None:
        stop = StopSignal(signum)
        self.received.append(stop)
        if self._shielded:
            return  # the safe stop runs to its end
        if self._depth:
            self._pending = self._pending or stop  # raised when the frame is written and logged
            return
        raise stop

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        """A signal inside the block is raised when the block ends (a frame is never half-handled)."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if self._depth == 0 and self._pending is not None and not self._shielded:
            pending, self._pending = self._pending, None
            raise pending

    @contextlib.contextmanager
    def shielded(self) -> Iterator[None]:
        """A signal inside the block is noted in :attr:`received` and not raised, then or later."""
        self._shielded += 1
        try:
            yield
        finally:
            self._shielded -= 1
            if not self._shielded:
                self._pending = None

    def check(self) -> None:
        """Raise a held signal now (for loops that wait inside a deferred block)."""
        if self._pending is not None and not self._shielded:
            pending, self._pending = self._pending, None
            raise pending


#: A stand-in with the same interface when no signals are handled (library use, threads).
class NoSignals(StopSignals):
    """The :class:`StopSignals` interface without installing any handler."""

    def __enter__(self) -> StopSignals:
        return self
