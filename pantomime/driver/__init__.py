"""Servo driver: stream instruction sets to the arm's 12 servos over real protocols.

``pantomime drive`` is the command; :class:`Streamer` runs a session on an open
:class:`ServoBus` (:class:`MaestroBus`, :class:`BrainStemBus`) described by a :class:`Rig`
file. Emulators for rehearsals and tests are in :mod:`pantomime.driver.emulator`.
"""

from .brainstem import BrainStemBus
from .bus import ServoBus
from .checks import best_rate, check_limits, check_link_budget, find_violations, link_budget
from .errors import (
    DeviceReportedError,
    DeviceTimeout,
    DriverError,
    HeartbeatLost,
    LimitViolationError,
    LinkBudgetError,
    LinkError,
    RigFileError,
    Violation,
)
from .maestro import MaestroBus
from .rig import BrainStemOpcodes, Channel, Link, Rig, load_rig
from .stream import Streamer, StreamReport

__all__ = [
    "BrainStemBus",
    "BrainStemOpcodes",
    "Channel",
    "DeviceReportedError",
    "DeviceTimeout",
    "DriverError",
    "HeartbeatLost",
    "LimitViolationError",
    "Link",
    "LinkBudgetError",
    "LinkError",
    "MaestroBus",
    "Rig",
    "RigFileError",
    "ServoBus",
    "StreamReport",
    "Streamer",
    "Violation",
    "best_rate",
    "check_limits",
    "check_link_budget",
    "find_violations",
    "link_budget",
    "load_rig",
]
