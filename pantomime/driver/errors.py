"""Exceptions of the servo driver.

Input errors (a bad rig file, a set that breaks the rig's limits, a rate the link
cannot carry) are ``ValueError``s raised before any byte moves a servo. Link and device
failures during a session are :class:`DriverError`, which is both a
:class:`~pantomime.errors.PantomimeError` and an ``IOError`` (as pyserial's
``SerialException`` is an ``IOError``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import PantomimeError


class RigFileError(PantomimeError, ValueError):
    """A rig configuration file is malformed; the message names the file, field and fix."""


@dataclass(frozen=True)
class Violation:
    """One sample of an instruction set that breaks a rig limit.

    Attributes:
        muscle: muscle name.
        time: instruction-set time of the sample [s].
        quantity: ``"lambda"`` (value [rad]) or ``"slew"`` (rate [rad/s]).
        value: the offending value [rad] or [rad/s].
        limit: the limit it breaks, as text with units (``"[0, 3.14159] rad"``).
    """

    muscle: str
    time: float
    quantity: str
    value: float
    limit: str

    def __str__(self) -> str:
        unit = "rad" if self.quantity == "lambda" else "rad/s"
        return f"{self.muscle} at t = {self.time:.4f} s: {self.quantity} = {self.value:.6g} {unit}, limit {self.limit}"


class LimitViolationError(PantomimeError, ValueError):
    """An instruction set breaks the rig's limits; ``violations`` lists every offence."""

    def __init__(self, message: str, violations: list[Violation]):
        super().__init__(message)
        self.violations = violations


class LinkBudgetError(PantomimeError, ValueError):
    """The requested frame rate needs more bits per second than the serial link carries.

    Attributes:
        rate: requested rate [Hz].
        best_rate: highest rate the link can carry [Hz].
    """

    def __init__(self, message: str, rate: float, best_rate: float):
        super().__init__(message)
        self.rate = rate
        self.best_rate = best_rate


class DriverError(PantomimeError, IOError):
    """The serial link or a servo controller failed during a session."""


class LinkError(DriverError):
    """The serial port could not be opened, read or written (cable pulled, port vanished)."""


class DeviceTimeout(DriverError):
    """The controller did not answer within the reply timeout (or a write timed out)."""


class HeartbeatLost(DriverError):
    """A BrainStem module sent no heartbeat within the heartbeat timeout."""


class DeviceReportedError(DriverError):
    """The controller reported an error (Maestro error flags, unexpected BrainStem packet).

    Attributes:
        code: the controller's error code (Maestro: the 16-bit error register).
    """

    def __init__(self, message: str, code: int = 0):
        super().__init__(message)
        self.code = code
