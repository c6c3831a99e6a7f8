"""Acroname BrainStem GP 1.0 backend: modules of 4 servos on one serial link.

Packets are ``[module address][payload length][command][data...]``, no start byte and
no checksum, payload at most 8 bytes; the target module's (even) address goes first.
A module sends heartbeats ``[addr][2][cmdHB][type]``; the host answers type 0 with 2 and
type 1 with 3, from a reader thread, or the module takes the link as down.

The numeric opcodes of cmdSRV_ABS, cmdSRV_CFG, cmdSRV_LMT and cmdHB are NOT confirmed by
any source: they come from the rig file (``[brainstem.opcodes]``) and the start-up
prints :data:`OPCODE_WARNING`.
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

OPCODE_WARNING = (
    "WARNING: the BrainStem GP 1.0 opcodes cmdSRV_ABS={cmdSRV_ABS}, cmdSRV_CFG={cmdSRV_CFG}, "
    "cmdSRV_LMT={cmdSRV_LMT}, cmdHB={cmdHB} come from the rig file and are NOT confirmed by "
    "any source; check them against the module (watch its traffic with pyserial's "
    "spy://PORT?file=log.txt) before trusting this rig."
)


def packet(address: int, payload: Sequence[int]) -> bytes:
    """``[address][len(payload)][payload...]``; ``payload`` starts with the command byte."""
    if not 1 <= len(payload) <= MAX_PAYLOAD:
        raise ValueError(f"BrainStem payload must be 1-{MAX_PAYLOAD} bytes, got {len(payload)}")
    return bytes([address, len(payload), *payload])


def servo_abs(address: int, servo: int, position: int, op: BrainStemOpcodes) -> bytes:
    """Servo absolute position ``[addr][3][cmdSRV_ABS][servo][position 0-255]``."""
    if not 0 <= position <= 255:
        raise ValueError(f"servo position {position} must be 0-255")
    return packet(address, [op.cmdSRV_ABS, servo, position])


def servo_abs_query(address: int, servo: int, op: BrainStemOpcodes) -> bytes:
    """Ask a servo's position ``[addr][2][cmdSRV_ABS][servo]``; the module replies with 3 bytes."""
    return packet(address, [op.cmdSRV_ABS, servo])


def servo_cfg(address: int, servo: int, cfg: int, op: BrainStemOpcodes) -> bytes:
    """Servo configuration ``[addr][3][cmdSRV_CFG][servo][cfg]``.

    ``cfg``: enable 0x80, invert 0x40, speed 0x0F (0 immediate, 1 slowest .. 15 fastest).
    """
    return packet(address, [op.cmdSRV_CFG, servo, cfg & 0xFF])


def servo_lmt(address: int, servo: int, low: int, high: int, op: BrainStemOpcodes) -> bytes:
    """Servo travel window ``[addr][4][cmdSRV_LMT][servo][low][high]``."""
    return packet(address, [op.cmdSRV_LMT, servo, low, high])


def heartbeat_answer(address: int, kind: int, op: BrainStemOpcodes) -> bytes:
    """The host's answer to heartbeat type 0 (answer 2) or 1 (answer 3)."""
    return packet(address, [op.cmdHB, HB_ANSWER[kind]])


class BrainStemBus(ServoBus):
    """BrainStem GP 1.0 modules addressed by the rig's ``controller`` field.

    Args:
        rig: the rig.
        port: serial device or URL.
        warn: called once at open with :data:`OPCODE_WARNING` (default: a logged warning).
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

    # ------------------------------------------------------------------ lifecycle
    def _setup(self) -> None:
        self._warn(OPCODE_WARNING.format(**vars(self.op)))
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
        self._write(b"".join(servo_cfg(c.controller, c.channel, CFG_ENABLE, self.op) for c in self.rig.channels))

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
        elif address in self.modules and payload[0] in (
            op.cmdSRV_ABS,
            op.cmdSRV_CFG,
            op.cmdSRV_LMT,
        ):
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
        """Servo position 0-255 for a pulse width [us]."""
        link = self.rig.link
        return int(min(255, max(0, round((pulse - link.pulse_at_position_0) / link.us_per_position))))

    def set_targets(self, pulses: Sequence[float] | np.ndarray) -> None:
        """One absolute-position packet per channel, in one write; ``pulses`` [us], rig order."""
        self._write(
            b"".join(
                servo_abs(c.controller, c.channel, self.position(p), self.op)
                for c, p in zip(self.rig.channels, pulses, strict=True)
            )
        )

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
        """The GP 1.0 has no home command known to us: drive to the rig's safe pose."""
        self.go_safe(self.rig.pulses(self.rig.safe_pose), 0.0)

    def go_safe(self, pulses: Sequence[float] | np.ndarray, speed: float) -> None:
        """Enable each servo at ``[brainstem] safe_speed_code``, then send ``pulses`` [us].

        ``speed`` [us/s] is not used: the module's speed codes have no documented unit.
        """
        code = self.rig.link.safe_speed_code
        self._write(b"".join(servo_cfg(c.controller, c.channel, CFG_ENABLE | code, self.op) for c in self.rig.channels))
        self.set_targets(pulses)

    def release(self) -> None:
        """Clear each servo's enable bit: the module stops its pulses."""
        self._write(b"".join(servo_cfg(c.controller, c.channel, 0, self.op) for c in self.rig.channels))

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
