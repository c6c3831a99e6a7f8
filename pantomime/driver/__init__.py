"""Servo driver: stream instruction sets to the arm's 12 servos over real protocols.

``pantomime drive`` is the command; :class:`Streamer` runs a session on an open
:class:`ServoBus` (:class:`MaestroBus`, :class:`BrainStemBus`) described by a :class:`Rig`
file. Emulators for rehearsals and tests are in :mod:`pantomime.driver.emulator`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes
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

#: public name -> module that defines it (imported on first access)
_LAZY = {
    "BrainStemBus": ".brainstem",
    "BrainStemOpcodes": ".rig",
    "Channel": ".rig",
    "Link": ".rig",
    "MaestroBus": ".maestro",
    "Rig": ".rig",
    "ServoBus": ".bus",
    "StreamReport": ".stream",
    "Streamer": ".stream",
    "best_rate": ".checks",
    "check_limits": ".checks",
    "check_link_budget": ".checks",
    "find_violations": ".checks",
    "link_budget": ".checks",
    "load_rig": ".rig",
}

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

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, eagerly
    from .brainstem import BrainStemBus
    from .bus import ServoBus
    from .checks import best_rate, check_limits, check_link_budget, find_violations, link_budget
    from .maestro import MaestroBus
    from .rig import BrainStemOpcodes, Channel, Link, Rig, load_rig
    from .stream import Streamer, StreamReport
