"""A measured or fitted value with its 1-sigma uncertainty and unit."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Estimate:
    """A value with its standard (1-sigma) uncertainty.

    Attributes:
        value: best estimate, in ``unit``.
        sigma: 1-sigma uncertainty, in ``unit`` (>= 0).
        unit: SI unit string, e.g. ``"kg m^2"``.
    """

    value: float
    sigma: float
    unit: str = ""

    def __post_init__(self):
        if not math.isfinite(self.value):
            raise ValueError(f"Estimate value {self.value} is not finite")
        if not (math.isfinite(self.sigma) and self.sigma >= 0):
            raise ValueError(f"Estimate sigma {self.sigma} must be finite and >= 0")

    def __str__(self) -> str:
        return f"{self.value:.6g} +/- {self.sigma:.2g} [{self.unit}]"

    def to_dict(self) -> dict:
        """JSON-ready mapping {value, sigma, unit}."""
        return {"value": self.value, "sigma": self.sigma, "unit": self.unit}

    @classmethod
    def from_dict(cls, d: dict) -> Estimate:
        """Inverse of :meth:`to_dict`."""
        return cls(float(d["value"]), float(d["sigma"]), str(d.get("unit", "")))
