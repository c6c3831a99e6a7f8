"""A serial device played on a pseudo-terminal, with recording and fault injection.

The emulator owns the master side of a pty pair (``os.openpty``; the slave is put in raw
mode) and serves it from a thread. The driver opens :attr:`PtyDevice.port`, the slave's
device path, through pyserial like any serial port: it is a real serial peer, not a
mock. Subclasses parse the protocol byte by byte in :meth:`feed`.

Faults: :meth:`mute` (stop answering, still reading), :meth:`disappear` (close the pty
as a pulled cable does), :meth:`report_error` (the device reports an error); each can
be scheduled to happen at the n-th target command with :meth:`schedule_fault`.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty
from dataclasses import dataclass

FAULTS = ("mute", "disappear", "error")


@dataclass(frozen=True)
class Received:
    """One command the emulator parsed.

    Attributes:
        time: ``time.monotonic()`` when its last byte arrived [s].
        data: its bytes, exactly as received.
        name: the command's name (``"set_multiple_targets"``, ``"heartbeat_answer"``, ...).
    """

    time: float
    data: bytes
    name: str


class PtyDevice:
    """Base of the protocol emulators; use as a context manager or start()/stop().

    Args:
        tick: period of :meth:`on_tick`, the hook for unsolicited output (heartbeats) [s].
    """

    #: Name used in messages.
    kind = "device"

    def __init__(self, tick: float = 0.01):
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        #: Device path of the slave side, for pyserial.
        self.port = os.ttyname(self._slave)
        self.tick = tick
        #: Every parsed command, in order.
        self.received: list[Received] = []
        #: Every byte received, with its arrival time [s].
        self.raw: list[tuple[float, int]] = []
        self.target_commands = 0
        self.muted = False
        self.gone = False
        self._schedule: list[tuple[int, str]] = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._serve, name=f"{self.kind}-emulator", daemon=True)

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> PtyDevice:
        """Serve the pty from a daemon thread."""
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and close both sides of the pty."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        self._close_fds()

    def __enter__(self) -> PtyDevice:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # ------------------------------------------------------------------ faults
    def mute(self) -> None:
        """Stop answering (and sending anything); input is still read and recorded."""
        self.muted = True

    def disappear(self) -> None:
        """Close the pty, as a pulled cable or a lost USB device does."""
        self.gone = True
        self._stop.set()
        self._close_fds()

    def report_error(self) -> None:
        """Make the device report an error (protocol specific)."""
        raise NotImplementedError

    def schedule_fault(self, kind: str, after_targets: int) -> None:
        """Inject fault ``kind`` (``mute``, ``disappear``, ``error``) at a target command.

        The fault happens once the ``after_targets``-th target command (counting from 1)
        has been parsed and recorded.
        """
        if kind not in FAULTS:
            raise ValueError(f"fault {kind!r} unknown; choose from {FAULTS}")
        self._schedule.append((after_targets, kind))

    # ------------------------------------------------------------------ for subclasses
    def feed(self, byte: int, now: float) -> None:
        """Parse one received byte (subclasses)."""
        raise NotImplementedError

    def on_tick(self, now: float) -> None:
        """Called every ``tick`` seconds from the serving thread (subclasses)."""

    def send(self, data: bytes) -> None:
        """Write ``data`` to the host, unless muted or gone."""
        if self.muted or self.gone:
            return
        try:
            os.write(self._master, data)
        except OSError:
            self.gone = True

    def record(self, data: bytes, name: str, now: float, counts_as_target: bool = False) -> None:
        """Record a parsed command; a target command may trigger a scheduled fault."""
        with self._lock:
            self.received.append(Received(now, bytes(data), name))
        if counts_as_target:
            self.target_commands += 1
            for n, kind in list(self._schedule):
                if n == self.target_commands:
                    self._schedule.remove((n, kind))
                    {"mute": self.mute, "disappear": self.disappear, "error": self.report_error}[kind]()

    def commands(self, name: str | None = None) -> list[Received]:
        """A snapshot of the recorded commands, optionally only those called ``name``."""
        with self._lock:
            return [r for r in self.received if name is None or r.name == name]

    # ------------------------------------------------------------------ serving
    def _serve(self) -> None:
        next_tick = time.monotonic()
        while not self._stop.is_set():
            timeout = max(0.0, next_tick - time.monotonic())
            try:
                ready, _, _ = select.select([self._master], [], [], timeout)
                chunk = os.read(self._master, 4096) if ready else b""
            except (OSError, ValueError, TypeError):  # closed by disappear() or stop()
                return
            now = time.monotonic()
            for byte in chunk:
                self.raw.append((now, byte))
                self.feed(byte, now)
                if self.gone:
                    return
            if now >= next_tick:
                next_tick = now + self.tick
                if not self.muted:
                    self.on_tick(now)

    def _close_fds(self) -> None:
        for name in ("_master", "_slave"):
            fd = getattr(self, name)
            if fd is not None:
                setattr(self, name, None)
                try:
                    os.close(fd)
                except OSError:
                    pass
