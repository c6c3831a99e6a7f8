"""Device emulators on pseudo-terminals: real serial peers for tests and ``--dry-run``."""

from .maestro import MaestroEmulator
from .pty_device import FAULTS, PtyDevice, Received

__all__ = ["FAULTS", "MaestroEmulator", "PtyDevice", "Received"]
