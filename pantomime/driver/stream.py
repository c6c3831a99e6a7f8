"""Streaming an instruction set to an open bus: approach, trigger, deadline-scheduled frames.

Frame k of a phase is due at the absolute deadline ``start + (t_k - t_0)`` on the
monotonic clock (``t_k = t_0 + k / rate``), never ``previous + period``, so errors do
not add up over a 25 s parabola. A frame whose successor is already due is dropped
(logged with ``sent = 0``) rather than sent late. The deadline error of a frame is the
clock when its bytes are handed to the port minus its deadline [s].

Python's cyclic garbage collector is frozen and paused while frames stream: a
collection takes tens of milliseconds here (measured 51 ms), longer than a 20 ms frame,
and dropped one frame in every 25 s benchmark run. Reference counting still frees
everything the loop allocates; the collector runs again when streaming ends.

On Ctrl-C, SIGTERM or SIGHUP (:mod:`.signals`) or a
:class:`~pantomime.driver.errors.DriverError` the stream stops, the rig's ``on_fault``
action (safe pose or release) is commanded if the link still works and a frame was sent,
and the log is finished with its ``# end:`` line; the caller closes the port. A signal
never cuts a frame in two: the frame being written is finished and logged first, and the
safe stop itself runs to its end.

Every frame is logged as sent: the angles [rad] the bytes encode (the controller's
quantisation, :meth:`~.bus.ServoBus.encoded`), ``sent = 1`` only when the write
completed; a frame whose write failed is logged ``sent = 0`` with the fault.
"""

from __future__ import annotations

import contextlib
import gc
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ..instructions import InstructionSet
from .bus import ServoBus
from .checks import frame_times, frame_values
from .errors import DeviceReportedError, DriverError
from .frame_log import FrameLog
from .rig import Rig
from .signals import NoSignals, StopSignal, StopSignals

AT_END = ("hold", "safe_pose", "release")


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Freeze what exists and pause the cyclic collector inside the block.

    No collection first: in a large process a full collection can hold the interpreter
    for longer than a heartbeat timeout (seen in the test suite: 0.56 s).
    """
    was_enabled = gc.isenabled()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if was_enabled:
            gc.enable()


@dataclass
class StreamReport:
    """What a session did.

    Attributes:
        frames_sent: frames of the set sent (the approach not counted).
        frames_dropped: frames of the set skipped because they were already late.
        deadline_errors: deadline error of each sent frame of the set [s].
        outcome: one line for the log and the user.
        fault: the exception that stopped the stream, or None.
        notes: warnings raised on the way (unknown present pose, failed safe stop).
    """

    frames_sent: int = 0
    frames_dropped: int = 0
    deadline_errors: np.ndarray = field(default_factory=lambda: np.zeros(0))
    outcome: str = ""
    fault: BaseException | None = None
    notes: list[str] = field(default_factory=list)


class Streamer:
    """Drives one session on an open bus.

    Args:
        bus: an open bus of the rig.
        rig: the rig.
        instructions: the set, columns in rig order (``reorder(rig.names)``), already checked.
        rate: frame rate [Hz].
        log: the frame log, or None.
        status: called as ``status(frames sent, frames, force=last frame, phase=..., t=set time [s],
            worst=worst deadline error [s])`` after each frame, or None.
        trigger: called as ``trigger(health)`` after the approach; returns when streaming
            may start (``health()`` raises if the controller failed meanwhile), or None.
        at_end: after the last frame: ``hold``, ``safe_pose`` or ``release``.
        spin: the last part of each wait spent polling the clock instead of sleeping [s].
        signals: the active :class:`~.signals.StopSignals` (default: none handled here;
            Ctrl-C still raises ``KeyboardInterrupt``, at any byte).
    """

    def __init__(
        self,
        bus: ServoBus,
        rig: Rig,
        instructions: InstructionSet,
        rate: float,
        log: FrameLog | None = None,
        status: Callable | None = None,
        trigger: Callable | None = None,
        at_end: str = "hold",
        spin: float = 0.0005,
        signals: StopSignals | None = None,
    ):
        if at_end not in AT_END:
            raise ValueError(f"at_end {at_end!r}: choose from {AT_END}")
        self.bus, self.rig, self.rate = bus, rig, float(rate)
        self.instructions = instructions
        self.log, self.status, self.trigger = log, status, trigger
        self.at_end, self.spin = at_end, spin
        self._pulse_at_zero = np.array([c.pulse_at_zero for c in rig.channels])
        self._us_per_rad = np.array([c.sign * c.us_per_rad for c in rig.channels])
        self._index = 0  # frames handed to the bus so far (approach included)
        self._written = 0  # frames whose write completed (approach included)
        self.signals = signals if signals is not None else NoSignals()

    # ------------------------------------------------------------------ session
    def run(self) -> StreamReport:
        """Approach, wait for the trigger, stream; stop safely on a fault."""
        report = StreamReport()
        times = frame_times(self.instructions, self.rate)
        values = frame_values(self.instructions, times)
        try:
            start = self._present_pose(report)
            a_times, a_values = self._approach(start, values[0])
            with collector_paused():
                self._phase("approach", a_times, a_values, None)
            if self.trigger is not None:
                self.trigger(self._health)
            with collector_paused():
                self._phase("stream", times, values, report)
            report.outcome = f"completed: {report.frames_sent} frames sent, {report.frames_dropped} dropped"
            self._end(report)
        except KeyboardInterrupt as e:
            report.fault = e
            report.outcome = f"interrupted by {e.name}" if isinstance(e, StopSignal) else "interrupted (Ctrl-C)"
        except DriverError as e:
            report.fault = e
            report.outcome = f"stopped on a fault: {e}"
        except Exception as e:  # a bug: stop the servos all the same, then let it be reported
            report.fault = e
            report.outcome = f"stopped on an internal error (a bug in pantomime): {e!r}"
        with self.signals.shielded():  # a second signal does not cut the safe stop short
            if report.fault is not None:
                report.outcome += "; " + self._safe_stop()
            if self.status is not None and hasattr(self.status, "done"):
                self.status.done()
            later = [s.name for s in self.signals.received[1 if isinstance(report.fault, StopSignal) else 0 :]]
            if later:
                report.notes.append(f"{', '.join(later)} received while stopping: the stop ran to its end")
            if self.log is not None:
                for note in report.notes:
                    self.log.note(note)
                self.log.finish(report.outcome)
        if report.fault is not None and not isinstance(report.fault, (KeyboardInterrupt, DriverError)):
            raise report.fault
        return report

    def pulses(self, lambdas: np.ndarray) -> np.ndarray:
        """Pulse widths [us] for horn angles [rad] (rig order)."""
        return self._pulse_at_zero + self._us_per_rad * lambdas

    # ------------------------------------------------------------------ phases
    def _present_pose(self, report: StreamReport) -> np.ndarray:
        present = self.rig.angles(self.bus.get_positions())
        safe = self.rig.safe_pose
        unknown = [n for n, x in zip(self.rig.names, present, strict=True) if not math.isfinite(x)]
        if unknown:
            report.notes.append(f"present pose unknown for {unknown} (servo off): assumed the safe pose")
        present = np.where(np.isfinite(present), present, safe)
        lo = np.array([c.lambda_min for c in self.rig.channels])
        hi = np.array([c.lambda_max for c in self.rig.channels])
        rows = zip(self.rig.names, present, lo, hi, strict=True)
        outside = [n for n, x, a, b in rows if not a <= x <= b]
        if outside:
            report.notes.append(f"present pose outside the range for {outside}: approach starts at the range edge")
        return np.clip(present, lo, hi)

    def _approach(self, start: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Frames from ``start`` to ``first`` [rad] at ``approach_speed`` on the fastest channel."""
        distance = float(np.max(np.abs(first - start)))
        n = max(1, math.ceil(distance / self.rig.approach_speed * self.rate))
        k = np.arange(1, n + 1)
        times = k / self.rate
        values = start + np.outer(k / n, first - start)
        return times, values

    def _phase(self, phase: str, times: np.ndarray, values: np.ndarray, report: StreamReport | None) -> None:
        pulses = self.pulses(values)
        sent_values = np.array([self.rig.angles(self.bus.encoded(p)) for p in pulses])  # as the bytes say
        n = len(times)
        errors = np.full(n, np.nan)
        clock = time.monotonic
        start = clock()
        worst = 0.0
        for k in range(n):
            deadline = start + (times[k] - times[0])
            now = self._wait_until(deadline)
            if k + 1 < n and now > start + (times[k + 1] - times[0]):
                if report is not None:
                    report.frames_dropped += 1
                self._log(k, phase, False, times[k], now - start, now - deadline, sent_values[k], "dropped: late")
                continue
            sent_at = clock()
            with self.signals.deferred():  # written and logged, or neither: a signal waits for both
                self._send(k, phase, times[k], sent_at - start, sent_at - deadline, pulses[k], sent_values[k])
            errors[k] = sent_at - deadline
            worst = max(worst, errors[k])
            if report is not None:
                report.frames_sent += 1
            if self.status is not None:
                self.status(k + 1, n, force=k == n - 1, phase=phase, t=float(times[k]), worst=worst)
        if report is not None:
            report.deadline_errors = errors[np.isfinite(errors)]

    def _send(self, k, phase, t, clock, error, pulses, values) -> None:
        """Stream one frame and log it as sent: ``sent = 1`` only if its write completed."""
        writes = self.bus.writes
        try:
            reply = self.bus.stream_frame(pulses, self._index)
        except DriverError as e:
            written = self.bus.writes > writes
            self._written += written
            told = f"FAULT: {e}" if written else f"FAULT: not sent: {e}"
            self._log(k, phase, written, t, clock, error, values, told)
            raise
        finally:
            self._index += 1
        self._written += 1
        self._log(k, phase, True, t, clock, error, values, reply)

    def _wait_until(self, deadline: float) -> float:
        clock, spin = time.monotonic, self.spin
        now = clock()
        while now < deadline:
            remaining = deadline - now
            if remaining > spin:
                time.sleep(remaining - spin)
            now = clock()
        return now

    def _log(self, k, phase, sent, t, clock, error, values, reply) -> None:
        if self.log is not None:
            self.log.frame(k, phase, sent, float(t), float(clock), float(error), values, reply)

    # ------------------------------------------------------------------ stopping
    def _health(self) -> None:
        code = self.bus.get_errors()
        if code:
            raise DeviceReportedError(f"controller on {self.bus.port} reports error 0x{code:04X}", code)

    def _end(self, report: StreamReport) -> None:
        if self.at_end == "safe_pose":
            self._go_safe()
        elif self.at_end == "release":
            self.bus.release()

    def _go_safe(self) -> None:
        speed = self.rig.safe_speed * min(c.us_per_rad for c in self.rig.channels)  # [us/s]
        self.bus.go_safe(self.pulses(self.rig.safe_pose), speed)

    def _safe_stop(self) -> str:
        action = self.rig.on_fault
        if self._written == 0:  # nothing has moved: commanding a pose now would be the first move
            return "no frame had been sent: nothing commanded"
        try:
            if action == "safe_pose":
                self._go_safe()
                return f"safe pose commanded (at most {self.rig.safe_speed:g} rad/s)"
            self.bus.release()
            return "servos released (pulses stopped)"
        except (DriverError, OSError) as e:
            return f"could not command the {action.replace('_', ' ')} ({e})"
