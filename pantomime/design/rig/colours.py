"""The Thera-Band tubing range a rig may choose from, with each colour's force curve as the project models it.

The manufacturer's F(100 %) and F(200 %) [S] (``../shared/reference/theraband.md``) fix
the toe law's k and toe_force for the bundled toe strain of 0.15 [E]
(:meth:`~pantomime.model.tubing.TubingCurve.from_points`, the recipe of the bundled
``[tubing_curve.COLOUR]`` tables), with the bundled covariance convention [E]: 10 % on
the force scale, k and toe_force correlated 0.9, 0.05 on toe_strain. A muscle file that
has its own table for a colour (a measured one, ``calibrate hooke``) keeps it:
:func:`tubing_range` takes the file's curves first.

Damping follows the bundled file's rule [E]: c = 0.005 s x F(100 %) / rest_length.
"""

from __future__ import annotations

import numpy as np

from ...model.tubing import TubingCurve

#: colour -> (F(100 %), F(200 %)) [N], softest first (theraband.md's newton columns [S], as the bundled tables)
CHART = {
    "tan": (10.7, 15.1),
    "yellow": (13.3, 19.1),
    "red": (16.5, 24.5),
    "green": (20.5, 29.8),
    "blue": (25.8, 38.3),
    "black": (32.5, 45.4),
    "silver": (45.4, 68.1),
    "gold": (63.2, 94.7),
}
TOE_STRAIN = 0.15  # [-] [E] the bundled curves' toe
FORCE_SCALE_SIGMA = 0.10  # [-] [E] pieces of one colour differ by about this (the bundled covariance)
K_TOE_CORRELATION = 0.9  # [-] [E] mostly a common scale
TOE_STRAIN_SIGMA = 0.05  # [-] [E]
DAMPING_TIME = 0.005  # [s] [E] c = DAMPING_TIME x F(100 %) / rest_length (the bundled file's rule)


def chart_curve(colour: str) -> TubingCurve:
    """The toe law through the chart's F(100 %), F(200 %) of ``colour``, with the bundled covariance [E]."""
    f100, f200 = CHART[colour]
    curve = TubingCurve.from_points(f100, f200, TOE_STRAIN)
    sk, st = FORCE_SCALE_SIGMA * curve.k, FORCE_SCALE_SIGMA * curve.toe_force
    cov = np.array([[sk**2, K_TOE_CORRELATION * sk * st, 0.0], [K_TOE_CORRELATION * sk * st, st**2, 0.0],
                    [0.0, 0.0, TOE_STRAIN_SIGMA**2]])  # fmt: skip
    source = f"Thera-Band {colour}: F(100 %) = {f100:g} N, F(200 %) = {f200:g} N [S theraband.md]; toe_strain [E]"
    return curve.with_params(curve.params, cov, source)


def tubing_range(file_curves) -> dict[str, TubingCurve]:
    """Every colour of the range: the muscle file's own table where it has one, else the chart's curve."""
    return {colour: file_curves.get(colour) or chart_curve(colour) for colour in CHART}


def f100(curve: TubingCurve) -> float:
    """F(100 %) [N] of a curve (for the damping rule)."""
    return float(curve.force(1.0))


__all__ = ["CHART", "DAMPING_TIME", "chart_curve", "f100", "tubing_range"]
