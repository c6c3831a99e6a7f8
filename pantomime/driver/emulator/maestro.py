"""Emulator of a Pololu Mini Maestro on a pty: compact and Pololu protocols, byte for byte.

It keeps a target, speed and acceleration per channel, slews its reported position
toward the target at the set speed (0.25 us per 10 ms; acceleration is recorded, not
simulated), answers Get Position, Get Moving State and Get Errors as the device does,
and sets the serial-protocol error bit (0x0010) on bytes it cannot parse.
"""

from __future__ import annotations

from collections.abc import Sequence

from .. import maestro as m
from .pty_device import PtyDevice

#: Data bytes after the command byte, for fixed-length commands.
_LENGTHS = {
    m.SET_TARGET: 3,
    m.SET_SPEED: 3,
    m.SET_ACCELERATION: 3,
    m.GET_POSITION: 1,
    m.GET_MOVING_STATE: 0,
    m.GET_ERRORS: 0,
    m.GO_HOME: 0,
}
_NAMES = {
    m.SET_TARGET: "set_target",
    m.SET_SPEED: "set_speed",
    m.SET_ACCELERATION: "set_acceleration",
    m.GET_POSITION: "get_position",
    m.GET_MOVING_STATE: "get_moving_state",
    m.GET_ERRORS: "get_errors",
    m.GO_HOME: "go_home",
    m.SET_MULTIPLE_TARGETS: "set_multiple_targets",
}
PROTOCOL_ERROR = 0x0010


class MaestroEmulator(PtyDevice):
    """A Mini Maestro on a pty.

    Args:
        channels: number of outputs (12 for a Mini Maestro 12).
        device: device number answered in the Pololu protocol.
        initial: pulse [us] each channel starts at (0 = off, as at power-up).
        home: pulse [us] each channel goes to on Go Home (0 = off).
        error_code: register value :meth:`report_error` sets (default: serial timeout, 0x0020).
    """

    kind = "maestro"

    def __init__(
        self,
        channels: int = 12,
        device: int = 12,
        initial: Sequence[float] | None = None,
        home: Sequence[float] | None = None,
        error_code: int = 0x0020,
    ):
        super().__init__()
        self.channels = channels
        self.device = device
        q = [m.quarter_us(p) for p in (initial or [0.0] * channels)]
        self.targets = list(q)  # [quarter-us]
        self.positions = [float(x) for x in q]  # [quarter-us]
        self.speeds = [0] * channels  # [0.25 us per 10 ms]
        self.accelerations = [0] * channels
        self.home = [m.quarter_us(p) for p in (home or [0.0] * channels)]
        self.errors = 0
        self.error_code = error_code
        self._buf = bytearray()
        self._last: float | None = None

    def report_error(self) -> None:
        """Set bits of the error register; the next Get Errors reports them."""
        self.errors |= self.error_code

    def positions_us(self, now: float) -> list[float]:
        """Reported positions [us] at ``now`` [s]."""
        self._advance(now)
        return [p / 4.0 for p in self.positions]

    # ------------------------------------------------------------------ parsing
    def feed(self, byte: int, now: float) -> None:
        """Parse one byte of either protocol."""
        buf = self._buf
        if byte & 0x80 and buf:
            # A command byte in the middle of a command: the device drops the partial one.
            self.errors |= PROTOCOL_ERROR
            buf.clear()
        if not buf and not byte & 0x80:
            self.errors |= PROTOCOL_ERROR  # a data byte with no command
            return
        buf.append(byte)
        if buf[0] == m.POLOLU_START:
            if len(buf) < 3:
                return
            command, start = buf[2] | 0x80, 3
        else:
            command, start = buf[0], 1
        data = buf[start:]
        if command == m.SET_MULTIPLE_TARGETS:
            needed = 2 + 2 * data[0] if data else 1
        elif command in _LENGTHS:
            needed = _LENGTHS[command]
        else:
            self.errors |= PROTOCOL_ERROR
            buf.clear()
            return
        if len(data) < needed:
            return
        frame = bytes(buf)
        buf.clear()
        if frame[0] == m.POLOLU_START and frame[1] != self.device:
            self.record(frame, "other_device", now)
            return
        self._execute(command, frame[start:], frame, now)

    def _execute(self, command: int, data: bytes, frame: bytes, now: float) -> None:
        self._advance(now)
        name = _NAMES[command]
        is_target = command in (m.SET_TARGET, m.SET_MULTIPLE_TARGETS)
        if command in (m.SET_TARGET, m.SET_SPEED, m.SET_ACCELERATION):
            ch, value = data[0], data[1] | (data[2] << 7)
            if ch >= self.channels:
                self.errors |= PROTOCOL_ERROR
            elif command == m.SET_TARGET:
                self._set_target(ch, value)
            elif command == m.SET_SPEED:
                self.speeds[ch] = value
            else:
                self.accelerations[ch] = value
        elif command == m.SET_MULTIPLE_TARGETS:
            n, first = data[0], data[1]
            if first + n > self.channels:
                self.errors |= PROTOCOL_ERROR
            else:
                for i in range(n):
                    self._set_target(first + i, data[2 + 2 * i] | (data[3 + 2 * i] << 7))
        elif command == m.GET_POSITION:
            ch = data[0]
            q = int(round(self.positions[ch])) if ch < self.channels else 0
            self.send(bytes([q & 0xFF, q >> 8]))
        elif command == m.GET_MOVING_STATE:
            pairs = zip(self.positions, self.targets, strict=True)
            moving = any(abs(p - t) > 0.5 for p, t in pairs if t)
            self.send(bytes([int(moving)]))
        elif command == m.GET_ERRORS:
            e, self.errors = self.errors, 0
            self.send(bytes([e & 0xFF, e >> 8]))
        elif command == m.GO_HOME:
            for ch, h in enumerate(self.home):
                self._set_target(ch, h)
        self.record(frame, name, now, counts_as_target=is_target)

    def _set_target(self, ch: int, q: int) -> None:
        if self.targets[ch] == 0 or q == 0:
            self.positions[ch] = float(q)  # from off, the first target is taken at once
        self.targets[ch] = q

    def _advance(self, now: float) -> None:
        if self._last is not None:
            steps = (now - self._last) / 0.010  # speed is per 10 ms
            state = zip(self.positions, self.targets, self.speeds, strict=True)
            for ch, (p, t, s) in enumerate(state):
                if s == 0 or abs(t - p) <= s * steps:
                    self.positions[ch] = float(t)
                else:
                    self.positions[ch] = p + s * steps * (1 if t > p else -1)
        self._last = now
