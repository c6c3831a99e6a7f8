"""Bundled instruction sets for the default arm (the seed's example motions).

``reach.csv``, ``wave.csv`` and ``salute.csv`` are made by :mod:`pantomime.sets.build`
from key poses: at each key pose the servo angles that hold it still in 1 g
(:func:`pantomime.physics.statics.holding_angles`), blended smoothly in time between poses.
Rebuild them after calibrating the arm: ``python -m pantomime.sets.build``.
"""

from pathlib import Path

SET_NAMES = ("reach", "wave", "salute")


def set_path(name: str) -> Path:
    """Path of a bundled instruction set by name ('reach', 'wave', 'salute')."""
    if name not in SET_NAMES:
        raise ValueError(f"no bundled set '{name}'; choose from {SET_NAMES}")
    return Path(__file__).resolve().parent / f"{name}.csv"
