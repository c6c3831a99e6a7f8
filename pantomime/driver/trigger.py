"""External start triggers: a key press, or a byte on a serial line (the aircraft's 0 g signal).

While waiting, the controller's health is checked every ``poll`` seconds so that a
fault during the wait still takes the safe-stop path.
"""

from __future__ import annotations

import logging
import select
import sys
from collections.abc import Callable

import serial

from .errors import LinkError

log = logging.getLogger(__name__)


def parse_trigger(spec: str) -> Callable[[Callable[[], None]], None]:
    """A trigger from ``key`` or ``serial:PORT``; raises ValueError otherwise."""
    if spec == "key":
        return key_trigger
    if spec.startswith("serial:") and len(spec) > len("serial:"):
        port = spec[len("serial:") :]
        return lambda health: serial_trigger(port, health)
    raise ValueError(f"--trigger {spec!r}: use 'key' or 'serial:PORT'")


def key_trigger(health: Callable[[], None], stream=None, poll: float = 0.1) -> None:
    """Wait for Enter on ``stream`` (default stdin)."""
    stream = stream or sys.stdin
    log.warning("at the first frame; press Enter to start streaming")
    while True:
        ready, _, _ = select.select([stream], [], [], poll)
        if ready:
            stream.readline()
            return
        health()


def serial_trigger(port: str, health: Callable[[], None], baud: int = 9600, poll: float = 0.1) -> None:
    """Wait for any byte on the serial line ``port``."""
    try:
        line = serial.serial_for_url(port, baudrate=baud, timeout=poll)
    except (serial.SerialException, OSError, ValueError) as e:
        raise LinkError(f"cannot open trigger port {port}: {e}; check --trigger serial:PORT") from e
    log.warning("at the first frame; waiting for the trigger on %s", port)
    try:
        while True:
            try:
                if line.read(1):
                    return
            except (serial.SerialException, OSError) as e:
                raise LinkError(f"trigger port {port} failed: {e}") from e
            health()
    finally:
        line.close()
