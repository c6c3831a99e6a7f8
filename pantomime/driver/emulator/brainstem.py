"""Emulator of BrainStem GP 1.0 modules sharing one serial link, on a pty.

Each module has 4 servos (position 0-255, configuration byte, travel window), sends a
heartbeat ``[addr][2][cmdHB][type]`` every ``heartbeat_period`` (types 0 and 1 in
turn) and records the host's answers. It answers position, configuration and limit
queries (a packet of length 2) as the aStem C sources expect:
``[addr][3][cmd][servo][value]`` (limits: two value bytes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ..brainstem import HB_ANSWER, MAX_PAYLOAD, packet
from ..rig import BrainStemOpcodes
from .pty_device import PtyDevice


class BrainStemEmulator(PtyDevice):
    """BrainStem GP 1.0 modules on a pty.

    Args:
        modules: module addresses (even, 2-254).
        opcodes: the command bytes the modules use.
        heartbeat_period: time between a module's heartbeats [s].
        initial: starting servo positions 0-255 by address (default 128 each).
        error_command: command byte of the unsolicited packet :meth:`report_error` sends.
    """

    kind = "brainstem"

    def __init__(
        self,
        modules: Sequence[int] = (2, 4, 6),
        opcodes: BrainStemOpcodes | None = None,
        heartbeat_period: float = 0.25,
        initial: Mapping[int, Sequence[int]] | None = None,
        error_command: int = 0x7E,
    ):
        super().__init__(tick=min(0.01, heartbeat_period / 4))
        self.op = opcodes or BrainStemOpcodes()
        self.modules = tuple(modules)
        initial = initial or {}
        self.positions = {a: list(initial.get(a, [128] * 4)) for a in self.modules}
        self.configs = {a: [0] * 4 for a in self.modules}
        self.limits = {a: [(0, 255)] * 4 for a in self.modules}
        self.heartbeat_period = heartbeat_period
        self.error_command = error_command
        #: (time [s], address, type) of each heartbeat sent.
        self.heartbeats_sent: list[tuple[float, int, int]] = []
        #: (time [s], address, answer) of each heartbeat answer received.
        self.heartbeat_answers: list[tuple[float, int, int]] = []
        self._next_heartbeat = 0.0
        self._heartbeat_type = 0
        self._buf = bytearray()
        self._heartbeat_code = 0 if self.op.cmdHB is None else self.op.cmdHB

    def report_error(self) -> None:
        """Send an unsolicited packet with ``error_command`` from the first module."""
        self.send(packet(self.modules[0], [self.error_command, 1]))

    def on_tick(self, now: float) -> None:
        """Send every module's heartbeat when it is due."""
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + self.heartbeat_period
            kind, self._heartbeat_type = self._heartbeat_type, 1 - self._heartbeat_type
            for address in self.modules:
                self.heartbeats_sent.append((now, address, kind))
                self.send(packet(address, [self._heartbeat_code, kind]))

    def feed(self, byte: int, now: float) -> None:
        """Collect ``[addr][len][payload]``; a bad length byte drops the packet."""
        buf = self._buf
        buf.append(byte)
        if len(buf) == 2 and not 1 <= buf[1] <= MAX_PAYLOAD:
            self.record(bytes(buf), "malformed", now)
            buf.clear()
        elif len(buf) >= 2 and len(buf) == 2 + buf[1]:
            frame = bytes(buf)
            buf.clear()
            self._execute(frame, now)

    def _execute(self, frame: bytes, now: float) -> None:
        address, payload = frame[0], frame[2:]
        op, cmd, n = self.op, frame[2], len(frame) - 2
        if address not in self.modules:
            self.record(frame, "other_address", now)
            return
        servo = payload[1] if n >= 2 else -1  # every command below with a servo byte has n >= 2
        if servo > 3 and cmd != op.cmdHB:
            self.record(frame, "bad_servo", now)
            return
        if cmd == op.cmdSRV_ABS and n == 3:
            self.positions[address][servo] = payload[2]
            self.record(frame, "servo_abs", now, counts_as_target=True)
        elif cmd == op.cmdSRV_ABS and n == 2:
            self.send(packet(address, [cmd, servo, self.positions[address][servo]]))
            self.record(frame, "servo_abs_query", now)
        elif cmd == op.cmdSRV_CFG and n == 3:
            self.configs[address][servo] = payload[2]
            self.record(frame, "servo_cfg", now)
        elif cmd == op.cmdSRV_CFG and n == 2:
            self.send(packet(address, [cmd, servo, self.configs[address][servo]]))
            self.record(frame, "servo_cfg_query", now)
        elif cmd == op.cmdSRV_LMT and n == 4:
            self.limits[address][servo] = (payload[2], payload[3])
            self.record(frame, "servo_lmt", now)
        elif cmd == op.cmdSRV_LMT and n == 2:
            self.send(packet(address, [cmd, servo, *self.limits[address][servo]]))
            self.record(frame, "servo_lmt_query", now)
        elif cmd == op.cmdHB and n == 2 and payload[1] in HB_ANSWER.values():
            self.heartbeat_answers.append((now, address, payload[1]))
            self.record(frame, "heartbeat_answer", now)
        else:
            self.record(frame, "unknown", now)
