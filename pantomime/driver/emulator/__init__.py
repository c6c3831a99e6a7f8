"""Device emulators on pseudo-terminals: real serial peers for tests and ``--dry-run``."""

from .brainstem import BrainStemEmulator
from .maestro import MaestroEmulator
from .pty_device import FAULTS, PtyDevice, Received

__all__ = ["FAULTS", "BrainStemEmulator", "MaestroEmulator", "PtyDevice", "Received"]
