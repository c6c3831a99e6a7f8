"""Unit factors to SI for observation files: lengths to [m], times to [s], angles to [rad]."""

from __future__ import annotations

import math

LENGTH = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}  # -> [m]
TIME = {"s": 1.0, "ms": 0.001, "min": 60.0}  # -> [s]
ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}  # -> [rad]
ACCELERATION = {"m/s^2": 1.0, "m/s2": 1.0, "g": 9.80665}  # -> [m/s^2]; 1 g = standard gravity
KINDS = {"length": LENGTH, "time": TIME, "angle": ANGLE, "acceleration": ACCELERATION}


def factor(unit: str, kind: str) -> float | None:
    """SI factor of ``unit`` (e.g. 'cm' -> 0.01 for kind 'length'), or None if unknown."""
    return KINDS[kind].get(unit.strip().lower().replace(" ", ""))


def choices(kind: str) -> str:
    """The accepted unit names of ``kind``, for error messages."""
    return ", ".join(KINDS[kind])
