"""Pololu Maestro backend: compact and Pololu serial protocols, byte for byte.

Pololu documentation 0J40, sections 4-5. A command is ``command, data...`` (compact)
or ``0xAA, device, command & 0x7F, data...`` (Pololu protocol). 14-bit values go as two
7-bit data bytes, low first: ``value & 0x7F, (value >> 7) & 0x7F``. Targets are in
quarter-microseconds; 1500 us on channel 2 is ``84 02 70 2E``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .bus import ServoBus
from .errors import DeviceReportedError
from .rig import MAESTRO_SLOWEST_SPEED, Rig

SET_TARGET = 0x84
SET_SPEED = 0x87
SET_ACCELERATION = 0x89
GET_POSITION = 0x90
GET_MOVING_STATE = 0x93
SET_MULTIPLE_TARGETS = 0x9F
GET_ERRORS = 0xA1
GO_HOME = 0xA2
POLOLU_START = 0xAA

#: Bits of the Maestro error register (0J40 section 4.e).
ERROR_BITS = (
    "serial signal error",
    "serial overrun error",
    "serial buffer full",
    "serial CRC error",
    "serial protocol error",
    "serial timeout",
    "script stack error",
    "script call stack error",
    "script program counter error",
)


def encode(command: int, data: Sequence[int] = (), protocol: str = "compact", device: int = 12) -> bytes:
    """One command in the compact or Pololu protocol; data bytes must be 7-bit."""
    if any(not 0 <= b <= 0x7F for b in data):
        raise ValueError(f"Maestro data bytes must be 0-127, got {list(data)}")
    if protocol == "compact":
        return bytes([command, *data])
    if protocol == "pololu":
        return bytes([POLOLU_START, device & 0x7F, command & 0x7F, *data])
    raise ValueError(f"protocol {protocol!r}: choose 'compact' or 'pololu'")


def split14(value: int) -> tuple[int, int]:
    """A 14-bit value as (low 7 bits, high 7 bits)."""
    if not 0 <= value <= 0x3FFF:
        raise ValueError(f"{value} does not fit in 14 bits (0-16383)")
    return value & 0x7F, (value >> 7) & 0x7F


def quarter_us(pulse: float) -> int:
    """Pulse width [us] in the Maestro's unit, quarter-microseconds (0 stops pulses)."""
    return int(round(pulse * 4))


def set_target(channel: int, pulse: float, **proto) -> bytes:
    """Set Target ``0x84 ch lo hi``; ``pulse`` [us]."""
    return encode(SET_TARGET, [channel, *split14(quarter_us(pulse))], **proto)


def set_multiple_targets(first_channel: int, pulses: Sequence[float] | np.ndarray, **proto) -> bytes:
    """Set Multiple Targets ``0x9F n first (lo hi) x n`` (Mini Maestro only); ``pulses`` [us]."""
    data = [len(pulses), first_channel]
    for p in pulses:
        data.extend(split14(quarter_us(p)))
    return encode(SET_MULTIPLE_TARGETS, data, **proto)


def set_speed(channel: int, speed: int, **proto) -> bytes:
    """Set Speed ``0x87 ch lo hi``; ``speed`` in 0.25 us per 10 ms, 0 = unlimited."""
    return encode(SET_SPEED, [channel, *split14(speed)], **proto)


def set_acceleration(channel: int, acceleration: int, **proto) -> bytes:
    """Set Acceleration ``0x89 ch lo hi``; 0-255 (0.25 us per 10 ms per 80 ms), 0 = unlimited."""
    if not 0 <= acceleration <= 255:
        raise ValueError(f"acceleration {acceleration} must be 0-255")
    return encode(SET_ACCELERATION, [channel, *split14(acceleration)], **proto)


def get_position(channel: int, **proto) -> bytes:
    """Get Position ``0x90 ch``; the reply is 2 bytes little-endian, quarter-microseconds."""
    return encode(GET_POSITION, [channel], **proto)


def get_moving_state(**proto) -> bytes:
    """Get Moving State ``0x93``; the reply is 1 byte, 1 while any servo moves."""
    return encode(GET_MOVING_STATE, [], **proto)


def get_errors(**proto) -> bytes:
    """Get Errors ``0xA1``; the reply is 2 bytes little-endian; reading clears them."""
    return encode(GET_ERRORS, [], **proto)


def go_home(**proto) -> bytes:
    """Go Home ``0xA2``: every channel to its configured home (or off)."""
    return encode(GO_HOME, [], **proto)


def decode_u16(reply: bytes) -> int:
    """A 2-byte little-endian reply (position in quarter-us, or the error register)."""
    return reply[0] | (reply[1] << 8)


def describe_errors(code: int) -> str:
    """The names of the bits set in a Maestro error register."""
    names = [name for bit, name in enumerate(ERROR_BITS) if code & (1 << bit)]
    return ", ".join(names) or f"unknown error bits 0x{code:04X}"


SLOWEST_SPEED = MAESTRO_SLOWEST_SPEED  # [us/s] 1 unit = 0.25 us per 10 ms (0 means unlimited)


def speed_units(speed: float) -> int:
    """A speed limit [us/s] in Maestro units (0.25 us per 10 ms), rounded down: never above ``speed``.

    Raises:
        ValueError: ``speed`` is below one unit (:data:`SLOWEST_SPEED`): 0 would mean no limit at all.
    """
    units = min(0x3FFF, math.floor(speed * 4 * 0.010 + 1e-9))
    if units < 1:
        raise ValueError(f"a speed limit of {speed:g} us/s is below the Maestro's slowest, {SLOWEST_SPEED:g} us/s")
    return units


class MaestroBus(ServoBus):
    """One Pololu Maestro driving every channel of the rig.

    At open the error register is read (and so cleared), and each channel's speed is set
    to the channel's ``max_slew`` so the Maestro itself refuses a runaway command.
    Each streamed frame is Set Multiple Targets (or Set Target per channel where the
    rig's channels are not contiguous), Get Position of one channel in turn, and Get
    Errors; a non-zero error register stops the session.
    """

    def __init__(self, rig: Rig, port: str | None = None):
        super().__init__(rig, port)
        self._proto = {"protocol": rig.link.protocol, "device": rig.link.device}
        self._order = sorted(range(len(rig.channels)), key=lambda i: rig.channels[i].channel)
        chans = [rig.channels[i].channel for i in self._order]
        self._contiguous = chans == list(range(chans[0], chans[0] + len(chans)))
        #: Error register read at open (errors left from before this session).
        self.errors_at_open = 0

    def _setup(self) -> None:
        self.errors_at_open = self.get_errors()
        out = b"".join(
            set_speed(c.channel, speed_units(c.max_slew * c.us_per_rad), **self._proto)
            + set_acceleration(c.channel, 0, **self._proto)
            for c in self.rig.channels
        )
        self._write(out)

    def encoded(self, pulses: Sequence[float] | np.ndarray) -> np.ndarray:
        """Targets [us] as the Maestro receives them: whole quarter-microseconds inside each range."""
        return self._quantised(pulses, 0.25, 0.0) / 4.0

    def _targets_bytes(self, pulses: Sequence[float] | np.ndarray, raw: bool = False) -> bytes:
        pulses = np.asarray(pulses, dtype=float) if raw else self.encoded(pulses)
        if self._contiguous:
            first = self.rig.channels[self._order[0]].channel
            return set_multiple_targets(first, [pulses[i] for i in self._order], **self._proto)
        return b"".join(set_target(self.rig.channels[i].channel, pulses[i], **self._proto) for i in self._order)

    def set_targets(self, pulses: Sequence[float] | np.ndarray) -> None:
        """Command every channel in one write; ``pulses`` [us] in rig order."""
        self._write(self._targets_bytes(pulses))

    def stream_frame(self, pulses: Sequence[float] | np.ndarray, index: int) -> str:
        """Targets, Get Position of channel ``index % n``, Get Errors; see the base class."""
        k = index % len(self.rig.channels)
        channel = self.rig.channels[k]
        self._write(
            self._targets_bytes(pulses) + get_position(channel.channel, **self._proto) + get_errors(**self._proto)
        )
        reply = self._read(4, f"Get Position/Get Errors of frame {index}")
        position, errors = decode_u16(reply[:2]) / 4.0, decode_u16(reply[2:])
        if errors:
            raise DeviceReportedError(
                f"Maestro on {self.port} reports error 0x{errors:04X} ({describe_errors(errors)}) at frame {index}",
                code=errors,
            )
        return f"{channel.name}={position:.2f}us errors=0x{errors:04X}"

    def get_positions(self) -> np.ndarray:
        """Positions [us] in rig order; nan for a channel that is off (position 0)."""
        n = len(self.rig.channels)
        self._write(b"".join(get_position(c.channel, **self._proto) for c in self.rig.channels))
        reply = self._read(2 * n, "Get Position")
        q = np.array([decode_u16(reply[2 * i : 2 * i + 2]) for i in range(n)], dtype=float)
        return np.where(q > 0, q / 4.0, np.nan)

    def get_moving_state(self) -> bool:
        """True while the Maestro is still slewing a servo toward its target."""
        self._write(get_moving_state(**self._proto))
        return self._read(1, "Get Moving State")[0] != 0

    def get_errors(self) -> int:
        """The error register (reading clears it)."""
        self._write(get_errors(**self._proto))
        return decode_u16(self._read(2, "Get Errors"))

    def go_home(self) -> None:
        """Go Home ``0xA2`` (the homes configured in the Maestro, not the rig's safe pose)."""
        self._write(go_home(**self._proto))

    def go_safe(self, pulses: Sequence[float] | np.ndarray, speed: float) -> None:
        """Limit every channel to ``speed`` [us/s], then target ``pulses`` [us] (Maestro ramps)."""
        units = speed_units(speed)
        self._write(
            b"".join(set_speed(c.channel, units, **self._proto) for c in self.rig.channels)
            + self._targets_bytes(pulses)
        )

    def release(self) -> None:
        """Target 0 on every channel: the Maestro stops the pulses."""
        self._write(self._targets_bytes([0.0] * len(self.rig.channels), raw=True))

    @classmethod
    def describe_packets(cls, rig: Rig) -> list[str]:
        """What a session sends (Pololu 0J40 codes, all documented: hardware.md)."""
        proto = rig.link.protocol
        return [
            f"at open: Get Errors 0xA1 (read and clear), then Set Speed 0x87 (each channel's max_slew, rounded down) "
            f"and Set Acceleration 0x89 (0) per channel; {proto} protocol",
            "Get Position 0x90 of every channel, before the approach",
            "each frame: Set Multiple Targets 0x9F (or Set Target 0x84 each), Get Position 0x90, Get Errors 0xA1",
            "safe pose: Set Speed 0x87 (safe_speed, rounded down), then the targets; release: target 0",
        ]

    @classmethod
    def frame_bytes(cls, rig: Rig) -> tuple[int, int]:
        """Bytes of one frame: targets, Get Position and Get Errors out; 4 reply bytes in."""
        bus = cls(rig)
        out = len(bus._targets_bytes([1500.0] * len(rig.channels), raw=True))
        out += len(get_position(0, **bus._proto)) + len(get_errors(**bus._proto))
        return out, 4
