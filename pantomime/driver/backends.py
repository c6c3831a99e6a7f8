"""Backends by name: the bus class and the emulator of a rig's ``[link] backend``."""

from __future__ import annotations

from .brainstem import BrainStemBus
from .bus import ServoBus
from .maestro import MaestroBus
from .rig import Rig

BUSES: dict[str, type[ServoBus]] = {"maestro": MaestroBus, "brainstem": BrainStemBus}


def bus_class(rig: Rig) -> type[ServoBus]:
    """The :class:`ServoBus` subclass for the rig's backend."""
    return BUSES[rig.link.backend]


def make_bus(rig: Rig, port: str | None = None, **kwargs) -> ServoBus:
    """An unopened bus for ``rig`` on ``port`` (default: the rig's port)."""
    return bus_class(rig)(rig, port, **kwargs)


def make_emulator(rig: Rig, initial_pulses=None):
    """An unstarted emulator of the rig's controller(s), servos at ``initial_pulses`` [us].

    Args:
        rig: the rig whose controller to emulate.
        initial_pulses: pulse per channel [us] in rig order (default: the safe pose).
    """
    from .emulator import BrainStemEmulator, MaestroEmulator

    pulses = rig.pulses(rig.safe_pose) if initial_pulses is None else initial_pulses
    link = rig.link
    if link.backend == "maestro":
        initial = [0.0] * link.channels
        for c, p in zip(rig.channels, pulses, strict=True):
            initial[c.channel] = float(p)
        return MaestroEmulator(channels=link.channels, device=link.device, initial=initial)
    modules = sorted({c.controller for c in rig.channels})
    positions = {a: [128] * 4 for a in modules}
    for c, p in zip(rig.channels, pulses, strict=True):
        positions[c.controller][c.channel] = int(round((p - link.pulse_at_position_0) / link.us_per_position))
    return BrainStemEmulator(modules, link.opcodes, link.heartbeat_period, positions)
