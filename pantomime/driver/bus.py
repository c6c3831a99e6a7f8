"""The servo-bus interface every backend implements, and its serial plumbing.

A bus speaks pulse widths [us] in rig order (one entry per muscle of the rig); the
rig maps horn angles [rad] to pulses. Every pyserial failure is re-raised as a
:class:`~pantomime.driver.errors.DriverError`.
"""

from __future__ import annotations

import abc
import threading
from collections.abc import Sequence

import numpy as np
import serial

from .errors import DeviceTimeout, LinkError
from .rig import Rig


class ServoBus(abc.ABC):
    """A serial link to the servo controller(s) of one rig.

    Use as a context manager, or call :meth:`open` and :meth:`close`.

    Args:
        rig: the rig (link, channels).
        port: serial device or pyserial URL; defaults to the rig's ``[link] port``.
    """

    def __init__(self, rig: Rig, port: str | None = None):
        self.rig = rig
        self.port = port or rig.link.port
        self.serial: serial.SerialBase | None = None
        self._write_lock = threading.Lock()
        #: Writes that completed (every byte handed to the port); a failed write does not count.
        self.writes = 0
        pulses = np.array([[c.pulse(c.lambda_min), c.pulse(c.lambda_max)] for c in rig.channels])
        #: Each channel's allowed pulses [us] (its range, whichever way it turns): no encoding leaves them.
        self.pulse_low, self.pulse_high = pulses.min(axis=1), pulses.max(axis=1)

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> ServoBus:
        """Open the port (exclusively, with read and write timeouts) and set the controller up."""
        link = self.rig.link
        if not self.port:
            raise LinkError(f"{self.rig.source}: no port; pass --port or set [link] port")
        try:
            self.serial = serial.serial_for_url(
                self.port,
                baudrate=link.baud,
                timeout=link.reply_timeout,
                write_timeout=link.write_timeout,
                exclusive=True,
            )
        except (serial.SerialException, OSError, ValueError) as e:
            raise LinkError(
                f"cannot open serial port {self.port}: {e}; check the cable, the port name "
                "(ls /dev/ttyACM* /dev/ttyUSB*) and that no other program holds the port"
            ) from e
        try:
            self._setup()
        except BaseException:
            self.close()
            raise
        return self

    def close(self) -> None:
        """Close the port; safe to call twice and after a link failure."""
        if self.serial is not None:
            try:
                self.serial.close()
            except (serial.SerialException, OSError):
                pass
            self.serial = None

    def __enter__(self) -> ServoBus:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ interface
    def _setup(self) -> None:  # noqa: B027  (optional hook)
        """Configure the controller after the port opens (backends override)."""

    @abc.abstractmethod
    def set_targets(self, pulses: Sequence[float] | np.ndarray) -> None:
        """Command every channel in one frame; ``pulses`` [us] in rig order."""

    @abc.abstractmethod
    def stream_frame(self, pulses: Sequence[float] | np.ndarray, index: int) -> str:
        """Send frame ``index`` (pulses [us], rig order) and check the controller is alive.

        Returns:
            the controller's replies as text for the log.

        Raises:
            DriverError: the link failed, the controller is silent or reports an error.
        """

    @abc.abstractmethod
    def encoded(self, pulses: Sequence[float] | np.ndarray) -> np.ndarray:
        """The pulses [us] the bytes for ``pulses`` [us] carry, rig order.

        Quantised to the controller's step, each rounded toward the inside of its
        channel's range: an encoding never leaves the range.
        """

    @abc.abstractmethod
    def get_positions(self) -> np.ndarray:
        """Positions the controller reports [us], rig order; nan where unknown or off."""

    @abc.abstractmethod
    def get_errors(self) -> int:
        """The controller's error code (0 = none); reading may clear it."""

    @abc.abstractmethod
    def go_home(self) -> None:
        """Send the controller's own home command (or the safe pose where it has none)."""

    @abc.abstractmethod
    def go_safe(self, pulses: Sequence[float] | np.ndarray, speed: float) -> None:
        """Drive to ``pulses`` [us], at most at ``speed`` [us/s] where the controller can."""

    @abc.abstractmethod
    def release(self) -> None:
        """Stop the servo pulses so the servos go limp."""

    @classmethod
    @abc.abstractmethod
    def frame_bytes(cls, rig: Rig) -> tuple[int, int]:
        """Bytes (host to device, device to host) that one streamed frame costs."""

    @classmethod
    def describe_packets(cls, rig: Rig) -> list[str]:
        """What a session sends, one line per kind of command (the dry run prints it)."""
        return []

    @classmethod
    def background_bytes_per_s(cls, rig: Rig) -> tuple[float, float]:
        """Bytes per second (host to device, device to host) spent outside frames [1/s]."""
        return 0.0, 0.0

    # ------------------------------------------------------------------ plumbing
    def _write(self, data: bytes) -> None:
        ser = self._require_open()
        try:
            with self._write_lock:
                ser.write(data)
                self.writes += 1
        except serial.SerialTimeoutException as e:
            raise DeviceTimeout(
                f"write to {self.port} timed out after {self.rig.link.write_timeout} s "
                "(the controller stopped reading); check power and cable"
            ) from e
        except (serial.SerialException, OSError) as e:
            raise LinkError(f"write to {self.port} failed: {e}; the cable or port is gone") from e

    def _read(self, n: int, what: str) -> bytes:
        ser = self._require_open()
        try:
            data = ser.read(n)
        except (serial.SerialException, OSError) as e:
            raise LinkError(f"read from {self.port} failed: {e}; the cable or port is gone") from e
        if len(data) < n:
            raise DeviceTimeout(
                f"no reply to {what} from {self.port} within {self.rig.link.reply_timeout} s "
                f"({len(data)} of {n} bytes); check power, cable and the controller's serial mode"
            )
        return data

    def _quantised(self, pulses: Sequence[float] | np.ndarray, step: float, origin: float) -> np.ndarray:
        """Whole steps ``n`` with ``origin + n step`` nearest ``pulses`` [us], inside each channel's range."""
        n = np.rint((np.asarray(pulses, dtype=float) - origin) / step)
        low = np.ceil((self.pulse_low - origin) / step - 1e-9)
        high = np.floor((self.pulse_high - origin) / step + 1e-9)
        return np.clip(n, low, high).astype(int)

    def _require_open(self) -> serial.SerialBase:
        if self.serial is None:
            raise LinkError(f"port {self.port} is not open; call open() first")
        return self.serial
