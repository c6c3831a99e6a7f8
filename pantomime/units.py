"""Unit factors to SI for the CSV files: lengths to [m], times to [s], angles to [rad], accelerations to [m/s^2]."""

from __future__ import annotations

import math

LENGTH = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}  # -> [m]
TIME = {"s": 1.0, "ms": 0.001, "min": 60.0}  # -> [s]
ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}  # -> [rad]
ACCELERATION = {"m/s^2": 1.0, "m/s2": 1.0, "g": 9.80665}  # -> [m/s^2]; 1 g = standard gravity
KINDS = {"length": LENGTH, "time": TIME, "angle": ANGLE, "acceleration": ACCELERATION}
_ALIASES = {"degree": "deg", "degrees": "deg", "sec": "s", "radian": "rad", "radians": "rad"}


def _key(unit: str) -> str:
    key = unit.strip().lower().replace(" ", "")
    return _ALIASES.get(key, key)


def factor(unit: str, kind: str) -> float | None:
    """SI factor of ``unit`` (e.g. 'cm' -> 0.01 for kind 'length'), or None if unknown."""
    return KINDS[kind].get(_key(unit))


def choices(kind: str) -> str:
    """The accepted unit names of ``kind``, for error messages."""
    return ", ".join(KINDS[kind])


def kind_of(unit: str) -> str | None:
    """The kind ('length', 'time', ...) whose table knows ``unit``, or None."""
    return next((kind for kind, table in KINDS.items() if _key(unit) in table), None)


def conversion(unit: str, target: str) -> str:
    """'1 deg = 0.0174533 rad' when both units are of one known kind, else ''."""
    kind = kind_of(unit)
    if kind is None or kind != kind_of(target):
        return ""
    table = KINDS[kind]
    return f"1 {unit} = {table[_key(unit)] / table[_key(target)]:g} {target}"
