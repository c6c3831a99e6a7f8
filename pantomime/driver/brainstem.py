"""Acroname BrainStem GP 1.0 backend: modules of 4 servos on one serial link.

Packets are ``[module address][payload length][command][data...]``, no start byte and
no checksum, payload at most 8 bytes; the target module's (even) address goes first.
A module sends heartbeats ``[addr][2][cmdHB][type]``; the host answers type 0 with 2 and
type 1 with 3, from a reader thread, or the module takes the link as down.

Opcodes (``[brainstem.opcodes]``, :class:`~pantomime.driver.rig.BrainStemOpcodes`):
cmdSRV_ABS = 21 and cmdHB = 0 are sourced; cmdSRV_CFG and cmdSRV_LMT are confirmed by no
source and are never sent unless the rig file says the user confirmed them. Without
cmdSRV_CFG nothing configures the servos (enable them and save it in the module first)
and the move to the safe pose is ramped by the host at the rig's ``safe_speed``, one
absolute-position packet per channel per step; ``release`` needs cmdSRV_CFG. No
configuration packet goes out at open: the first one (with cmdSRV_CFG confirmed) goes
with the first target, after every check and the present pose's read.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Sequence

import numpy as np
import serial

from .bus import ServoBus
from .errors import DeviceReportedError, DeviceTimeout, DriverError, HeartbeatLost, LinkError
from .rig import BrainStemOpcodes, Rig

log = logging.getLogger(__name__)

MAX_PAYLOAD = 8
CFG_ENABLE = 0x80
CFG_INVERT = 0x40
CFG_SPEED = 0x0F
HB_ANSWER = {0: 2, 1: 3}

#: Logged at open when a code the driver sends has no public source (the user confirmed it).
OPCODE_WARNING = (
    "WARNING: BrainStem opcode(s) {codes} come from your rig file's confirmed list, not from a public source; "
    "the driver sends them on your word that they were checked against the module"
)
SAFE_RAMP_RATE = 20.0  # [Hz] steps of the host's own ramp to the safe pose (without cmdSRV_CFG)


def packet(address: int, payload: Sequence[int]) -> bytes:
    """``[address][len(payload)][payload...]``; ``payload`` starts with the command byte."""
    if not 1 <= len(payload) <= MAX_PAYLOAD:
        raise ValueError(f"BrainStem payload must be 1-{MAX_PAYLOAD} bytes, got {len(payload)}")
    return bytes([address, len(payload), *payload])


def servo_abs(address: int, servo: int, position: int, op: BrainStemOpcodes) -> bytes:
    """Servo absolute position ``[addr][3][cmdSRV_ABS][servo][position 0-255]``."""
    if not 0 <= position <= 255:
        raise ValueError(f"servo position {position} must be 0-255")
    return packet(address, [_code(op, "cmdSRV_ABS"), servo, position])


def servo_abs_query(address: int, servo: int, op: BrainStemOpcodes) -> bytes:
    """Ask a servo's position ``[addr][2][cmdSRV_ABS][servo]``; the module replies with 3 bytes."""
    return packet(address, [_code(op, "cmdSRV_ABS"), servo])


def _code(op: BrainStemOpcodes, name: str) -> int:
    value = getattr(op, name)
    if value is None:
        raise ValueError(f"{name} is not confirmed (no value in [brainstem.opcodes]): the driver does not send it")
    return value


def servo_cfg(address: int, servo: int, cfg: int, op: BrainStemOpcodes) -> bytes:
    """Servo configuration ``[addr][3][cmdSRV_CFG][servo][cfg]`` (cmdSRV_CFG must be confirmed).

    ``cfg``: enable 0x80, invert 0x40, speed 0x0F (0 immediate, 1 slowest .. 15 fastest).
    """
    return packet(address, [_code(op, "cmdSRV_CFG"), servo, cfg & 0xFF])


def servo_lmt(address: int, servo: int, low: int, high: int, op: BrainStemOpcodes) -> bytes:
    """Servo travel window ``[addr][4][cmdSRV_LMT][servo][low][high]`` (cmdSRV_LMT must be confirmed)."""
    return packet(address, [_code(op, "cmdSRV_LMT"), servo, low, high])


def heartbeat_answer(address: int, kind: int, op: BrainStemOpcodes) -> bytes:
    """The host's answer to heartbeat type 0 (answer 2) or 1 (answer 3)."""
    return packet(address, [_code(op, "cmdHB"), HB_ANSWER[kind]])


class BrainStemBus(ServoBus):
    """BrainStem GP 1.0 modules addressed by the rig's ``controller`` field.

    Args:
        rig: the rig.
        port: serial device or URL.
        warn: called once at open with :data:`OPCODE_WARNING` when a code in use has no public
            source (default: a logged warning).
    """

    def __init__(self, rig: Rig, port: str | None = None, warn: Callable[[str], None] | None = None):
        super().__init__(rig, port)
        self.op = rig.link.opcodes
        self.modules = tuple(sorted({c.controller for c in rig.channels}))
        self._warn = warn or log.warning
        self._replies: queue.Queue = queue.Queue()
        self._last_heartbeat: dict[int, float] = {}
        #: Heartbeats answered so far.
        self.heartbeats_answered = 0
        self._failure: DriverError | None = None
        self._stop = threading.Event()
        self._reader: threading.Thread | None = None
        self._enabled = False  # servos enabled by this session (cmdSRV_CFG confirmed only)
        self._last_positions: np.ndarray | None = None  # the last positions sent, rig order

    # ------------------------------------------------------------------ lifecycle
    def _setup(self) -> None:
        unsourced = [self.op.status(n) for n in self.op.confirmed if not self.op.is_sourced(n)]
        if unsourced:
            self._warn(OPCODE_WARNING.format(codes="; ".join(unsourced)))
        self._stop.clear()
        self._reader = threading.Thread(target=self._read_loop, name="brainstem-reader", daemon=True)
        self._reader.start()
        deadline = time.monotonic() + self.rig.link.heartbeat_timeout
        while time.monotonic() < deadline and len(self._last_heartbeat) < len(self.modules):
            if self._failure:
                raise self._failure
            time.sleep(0.005)
        silent = [a for a in self.modules if a not in self._last_heartbeat]
        if silent:
            raise HeartbeatLost(
                f"no heartbeat from BrainStem module(s) {silent} on {self.port} within "
                f"{self.rig.link.heartbeat_timeout} s; check power, cable, module addresses "
                f"and [brainstem.opcodes] cmdHB = {self.op.cmdHB}"
            )
        # no configuration packet here: the first goes with the first target (set_targets)

    def close(self) -> None:
        """Stop the reader thread, then close the port."""
        self._stop.set()
        if self._reader is not None and self._reader is not threading.current_thread():
            self._reader.join(timeout=2.0)
        self._reader = None
        super().close()

    # ------------------------------------------------------------------ reader
    def _read_loop(self) -> None:
        buf = bytearray()
        ser = self.serial
        if ser is None:  # closed before the reader started
            return
        while not self._stop.is_set():
            try:
                data = ser.read(ser.in_waiting or 1)
            except (serial.SerialException, OSError, TypeError, AttributeError) as e:
                if not self._stop.is_set():
                    self._failure = LinkError(f"read from {self.port} failed: {e}; the cable or port is gone")
                return
            for byte in data:
                buf.append(byte)
                if len(buf) == 2 and not 1 <= buf[1] <= MAX_PAYLOAD:
                    self._failure = DeviceReportedError(
                        f"BrainStem packet framing lost on {self.port}: length byte {buf[1]} "
                        f"after address {buf[0]} (payload is 1-{MAX_PAYLOAD} bytes)"
                    )
                    buf.clear()
                elif len(buf) >= 2 and len(buf) == 2 + buf[1]:
                    self._packet(buf[0], bytes(buf[2:]))
                    buf.clear()

    def _packet(self, address: int, payload: bytes) -> None:
        op = self.op
        if address in self.modules and payload[0] == op.cmdHB and len(payload) == 2 and payload[1] in HB_ANSWER:
            try:
                self._write(heartbeat_answer(address, payload[1], op))
            except DriverError as e:
                self._failure = e
                return
            self.heartbeats_answered += 1
            self._last_heartbeat[address] = time.monotonic()
        elif address in self.modules and payload[0] in {op.cmdSRV_ABS, op.cmdSRV_CFG, op.cmdSRV_LMT} - {None}:
            self._replies.put((address, payload))
        else:
            self._failure = DeviceReportedError(
                f"BrainStem module {address} sent an unexpected packet "
                f"{packet(address, payload).hex(' ')}: an error report, a wrong address or "
                "wrong [brainstem.opcodes]; check the module"
            )

    def check_health(self) -> float:
        """Raise the reader's failure or a lost heartbeat; return the oldest heartbeat age [s]."""
        if self._failure is not None:
            raise self._failure
        now = time.monotonic()
        ages = {a: now - self._last_heartbeat.get(a, -1e9) for a in self.modules}
        address, age = max(ages.items(), key=lambda kv: kv[1])
        if age > self.rig.link.heartbeat_timeout:
            raise HeartbeatLost(
                f"no heartbeat from BrainStem module {address} for {age:.2f} s (timeout "
                f"{self.rig.link.heartbeat_timeout} s): the module is off, reset or unplugged"
            )
        return age

    # ------------------------------------------------------------------ interface
    def position(self, pulse: float) -> int:
        """Servo position 0-255 for a pulse width [us] (no range clipping: see :meth:`positions`)."""
        link = self.rig.link
        return int(min(255, max(0, round((pulse - link.pulse_at_position_0) / link.us_per_position))))

    def positions(self, pulses: Sequence[float] | np.ndarray) -> np.ndarray:
        """Servo positions 0-255 for ``pulses`` [us], rig order, rounded toward the inside of each range."""
        link = self.rig.link
        return np.clip(self._quantised(pulses, link.us_per_position, link.pulse_at_position_0), 0, 255)

    def encoded(self, pulses: Sequence[float] | np.ndarray) -> np.ndarray:
        """The pulses [us] the position packets carry (see the base class)."""
        link = self.rig.link
        return link.pulse_at_position_0 + self.positions(pulses) * link.us_per_position

    def set_targets(self, pulses: Sequence[float] | np.ndarray) -> None:
        """One absolute-position packet per channel, in one write; ``pulses`` [us], rig order.

        With cmdSRV_CFG confirmed, the first call enables the servos first (the session's
        first configuration packets, after every check).
        """
        self._send_positions(self.positions(pulses))

    def _send_positions(self, positions: np.ndarray) -> None:
        enable = b""
        if self.op.usable("cmdSRV_CFG") and not self._enabled:
            enable = b"".join(servo_cfg(c.controller, c.channel, CFG_ENABLE, self.op) for c in self.rig.channels)
        channels = zip(self.rig.channels, positions, strict=True)
        self._write(enable + b"".join(servo_abs(c.controller, c.channel, int(q), self.op) for c, q in channels))
        self._enabled = self._enabled or bool(enable)
        self._last_positions = np.array(positions, dtype=int)

    @classmethod
    def describe_packets(cls, rig: Rig) -> list[str]:
        """What a session sends and why each code is trusted (the dry run prints it)."""
        op = rig.link.opcodes
        lines = [
            f"servo positions [addr][3][{op.cmdSRV_ABS}][servo][0-255] ({op.status('cmdSRV_ABS')})",
            f"position queries [addr][2][{op.cmdSRV_ABS}][servo] before the approach",
            f"heartbeat answers [addr][2][{op.cmdHB}][2|3] ({op.status('cmdHB')})",
        ]
        if op.usable("cmdSRV_CFG"):
            lines.append(
                f"servo configuration [addr][3][{op.cmdSRV_CFG}][servo][cfg]: enable with the first target, speed "
                f"code {rig.link.safe_speed_code} for the safe pose, 0 to release ({op.status('cmdSRV_CFG')})"
            )
        else:
            lines.append(
                "no configuration packets (cmdSRV_CFG unconfirmed): the servos must already be enabled; the move "
                f"to the safe pose is ramped by the host at {rig.safe_speed:g} rad/s"
            )
        lines.append("no travel-window packets (cmdSRV_LMT is never sent)")
        return lines

    def stream_frame(self, pulses: Sequence[float] | np.ndarray, index: int) -> str:
        """Check heartbeats, then send the frame; see the base class."""
        age = self.check_health()
        self.set_targets(pulses)
        return f"heartbeat_age={age * 1000:.0f}ms answered={self.heartbeats_answered}"

    def get_positions(self) -> np.ndarray:
        """Ask each servo its position; pulses [us] in rig order."""
        link = self.rig.link
        out = []
        for c in self.rig.channels:
            self.check_health()
            self._write(servo_abs_query(c.controller, c.channel, self.op))
            deadline = time.monotonic() + link.reply_timeout
            while True:
                try:
                    address, payload = self._replies.get(timeout=max(0.0, deadline - time.monotonic()))
                except queue.Empty:
                    raise DeviceTimeout(
                        f"BrainStem module {c.controller} did not report servo {c.channel}'s "
                        f"position within {link.reply_timeout} s; check cmdSRV_ABS = "
                        f"{self.op.cmdSRV_ABS} in [brainstem.opcodes]"
                    ) from None
                if (
                    address == c.controller
                    and payload[0] == self.op.cmdSRV_ABS
                    and len(payload) == 3
                    and payload[1] == c.channel
                ):
                    out.append(link.pulse_at_position_0 + payload[2] * link.us_per_position)
                    break
        return np.array(out)

    def get_errors(self) -> int:
        """0, or raise what the reader saw (GP 1.0 has no error register we know of)."""
        self.check_health()
        return 0

    def go_home(self) -> None:
        """The GP 1.0 has no home command known to us: drive to the rig's safe pose at its safe speed."""
        self.go_safe(
            self.rig.pulses(self.rig.safe_pose), self.rig.safe_speed * min(c.us_per_rad for c in self.rig.channels)
        )

    def go_safe(self, pulses: Sequence[float] | np.ndarray, speed: float) -> None:
        """Drive to ``pulses`` [us], no channel faster than ``speed`` [us/s].

        With cmdSRV_CFG confirmed: each servo at ``[brainstem] safe_speed_code`` (the
        module ramps), then the targets. Without: the host ramps, one packet per channel
        every step, whole positions per step so that the speed is never exceeded.
        """
        target = self.positions(pulses)
        if self.op.usable("cmdSRV_CFG"):
            code = self.rig.link.safe_speed_code
            cfg = b"".join(servo_cfg(c.controller, c.channel, CFG_ENABLE | code, self.op) for c in self.rig.channels)
            self._write(cfg)
            self._enabled = True
            self._send_positions(target)
            return
        start = self._last_positions if self._last_positions is not None else target
        step_us = self.rig.link.us_per_position
        per_step = max(1, int(np.floor(speed / SAFE_RAMP_RATE / step_us + 1e-9)))  # whole positions per step
        period = per_step * step_us / speed  # [s] so that per_step positions take at least this long
        n = int(np.ceil(np.max(np.abs(target - start)) / per_step)) if speed > 0 else 1
        for k in range(1, n + 1):
            self.check_health()
            self._send_positions(np.rint(start + (target - start) * k / n).astype(int))
            if k < n:
                time.sleep(period)
        if n == 0:
            self._send_positions(target)

    def release(self) -> None:
        """Clear each servo's enable bit: the module stops its pulses (needs cmdSRV_CFG confirmed)."""
        if not self.op.usable("cmdSRV_CFG"):
            raise DeviceReportedError("cannot release the servos: cmdSRV_CFG is not confirmed, so it is never sent")
        self._write(b"".join(servo_cfg(c.controller, c.channel, 0, self.op) for c in self.rig.channels))
        self._enabled = False

    @classmethod
    def frame_bytes(cls, rig: Rig) -> tuple[int, int]:
        """One 5-byte absolute-position packet per channel out; nothing in."""
        return 5 * len(rig.channels), 0

    @classmethod
    def background_bytes_per_s(cls, rig: Rig) -> tuple[float, float]:
        """Heartbeats: 4 bytes each way per module per heartbeat period [1/s]."""
        modules = len({c.controller for c in rig.channels})
        rate = 4 * modules / rig.link.heartbeat_period
        return rate, rate
