"""The seed's question: how much larger are the muscle contractions a motion needs in 1 g than in 0 g.

The seed claims that "the muscle contractions required to move an arm at typical speeds
in the presence of gravity are generally over an order of magnitude larger than they
would be if gravity were absent", defining the *degree of contraction* as the muscle's
length minus its resting length (the resting length set by the contractile element,
here the servo): the tubing's stretch ``s = L - (cord + tubing rest - r lambda)`` [m].

:func:`compare_contractions` designs the same gesture in 1 g and in 0 g at several
speeds (the designer's open-loop pipeline: same joint path, tensions by the chosen
objective with a pretension floor, stretch from the tubing law) and reports, per muscle
and overall, the RMS degree of contraction over the gesture and the 1 g / 0 g ratio.
The floor matters: with cords kept taut at f_min, no stretch drops below F^-1(f_min), so
the 0 g contractions cannot shrink with the motion's demands; the comparison is run at
several floors to show it.

How sure the ratio is: :func:`contraction_band` repeats the comparison on arms drawn from a
belief about the arm's parameters (the documented uncertainties, the calibration records,
or an identification's posterior: :func:`pantomime.parameters.prior.from_records`), each
arm designed as the designer would design it, so the spread of the ratio is what the lab
does not yet know about the arm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DesignError, PantomimeError
from .designer import DesignOptions, design_open_loop
from .gestures import gesture

if TYPE_CHECKING:
    from ..parameters.gaussian import Gaussian
    from ..physics.arm import Arm

DEFAULT_SPEEDS = (0.5, 1.0, 2.0)  # [-] multiples of the gesture's nominal speed
DEFAULT_FLOORS = (2.0, 0.5, 0.1)  # [N] pretension floors compared
ONE_G = 9.81  # [m/s^2]


@dataclass(frozen=True)
class ContractionRow:
    """One (speed, floor) pair.

    Attributes:
        speed: multiple of the nominal speed [-]. floor: pretension floor [N].
        rms_1g, rms_0g: per muscle, RMS degree of contraction over the gesture [m] (m,);
            NaN where that design was impossible.
        note: why a design was impossible ('' if both worked).
    """

    speed: float
    floor: float
    rms_1g: np.ndarray
    rms_0g: np.ndarray
    note: str = ""

    @property
    def ratio(self) -> np.ndarray:
        """Per muscle, 1 g / 0 g RMS contraction [-]."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.rms_1g / self.rms_0g

    @property
    def overall(self) -> float:
        """All muscles together: RMS over muscles and time, 1 g / 0 g [-]."""
        return float(np.sqrt(np.sum(self.rms_1g**2)) / np.sqrt(np.sum(self.rms_0g**2)))


@dataclass(frozen=True)
class ContractionBand:
    """The overall ratio of every (speed, floor) row on arms drawn from a belief.

    Attributes:
        label: the belief ("prior (documented defaults)", "posterior of identify (...)").
        seed: base seed of the draws (member k from ``SeedSequence(seed).spawn(n)[k]``).
        overall: (members, rows) each member's overall 1 g / 0 g ratio [-]; NaN where
            that member's design was impossible.
    """

    label: str
    seed: int
    overall: np.ndarray

    @property
    def members(self) -> int:
        """Arms drawn."""
        return int(self.overall.shape[0])

    def summary(self) -> np.ndarray:
        """Per row: (members designed, mean, standard deviation, min, max) of the overall ratio, (rows, 5)."""
        out = np.full((self.overall.shape[1], 5), np.nan)
        for j, column in enumerate(self.overall.T):
            good = column[np.isfinite(column)]
            out[j, 0] = good.size
            if good.size:
                out[j, 1:] = good.mean(), good.std(ddof=1) if good.size > 1 else np.nan, good.min(), good.max()
        return out


@dataclass(frozen=True)
class ContractionComparison:
    """The table of :func:`compare_contractions`: one row per speed and floor (and, optionally, its band)."""

    gesture: str
    muscle_names: tuple[str, ...]
    rows: tuple[ContractionRow, ...]
    objective: str
    stiffness_margin: float | None
    band: ContractionBand | None = None


def _rms_contraction(arm: Arm, name, speed, gravity, options) -> np.ndarray:
    target = gesture(arm, name, speed)
    result = design_open_loop(arm, target, gravity, options)
    return np.sqrt(np.mean(result.servo.stretch**2, axis=0))


def compare_contractions(
    arm: Arm,
    name: str = "reach",
    speeds=DEFAULT_SPEEDS,
    floors=DEFAULT_FLOORS,
    objective: str = "min-tension",
    stiffness_margin: float | None = None,
    progress=lambda text: None,
) -> ContractionComparison:
    """Design ``name`` in 1 g and 0 g at each speed and floor; the degrees of contraction and their ratio."""
    rows = []
    m = len(arm.muscle_names)
    for floor in floors:
        for speed in speeds:
            options = DesignOptions(objective=objective, pretension=floor, stiffness_margin=stiffness_margin)
            progress(f"{name} at {speed:g}x speed, floor {floor:g} N: 1 g and 0 g")
            try:
                label = "1 g"
                rms_1g = _rms_contraction(arm, name, speed, ONE_G, options)
                label = "0 g"
                rms_0g = _rms_contraction(arm, name, speed, 0.0, options)
                rows.append(ContractionRow(speed, floor, rms_1g, rms_0g))
            except DesignError as e:
                nan = np.full(m, np.nan)
                rows.append(ContractionRow(speed, floor, nan, nan, f"{label}: {_first_reason(e)}"))
    return ContractionComparison(name, tuple(arm.muscle_names), tuple(rows), objective, stiffness_margin)


def _member_overall(arm: Arm, context, theta) -> np.ndarray:
    """One drawn arm's overall ratio per row (a Batch job; NaN where its design failed)."""
    space, name, speeds, floors, objective, stiffness_margin = context
    try:
        drawn = space.apply(arm, theta)
        rows = compare_contractions(drawn, name, speeds, floors, objective, stiffness_margin).rows
    except PantomimeError:  # an unphysical draw: no design at all
        return np.full(len(speeds) * len(floors), np.nan)
    return np.array([np.nan if row.note else row.overall for row in rows])


def contraction_band(
    arm: Arm,
    belief: Gaussian,
    members: int,
    seed: int = 0,
    name: str = "reach",
    speeds=DEFAULT_SPEEDS,
    floors=DEFAULT_FLOORS,
    objective: str = "min-tension",
    stiffness_margin: float | None = None,
    *,
    workers: int | None = None,
    progress=None,
) -> ContractionBand:
    """:func:`compare_contractions` on ``members`` arms drawn from ``belief`` (made of ``arm``), on every core.

    ``progress(done, total)`` as members finish.
    """
    from ..batch import Batch
    from ..parameters.ensemble import draws

    context = (belief.space, name, tuple(speeds), tuple(floors), objective, stiffness_margin)
    with Batch(arm, workers, context=context) as batch:
        overall = batch.map(_member_overall, list(draws(belief, members, seed)), progress)
    return ContractionBand(belief.label, seed, np.array(overall).reshape(members, len(speeds) * len(floors)))


def _first_reason(error: Exception) -> str:
    """The refusal and its first particular (a multi-line error gives its heading and first item)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return " ".join(lines[:2])


__all__ = ["ContractionBand", "ContractionComparison", "ContractionRow", "compare_contractions", "contraction_band"]
