"""The rig search: per muscle the colour and rest length that lower the gestures' spread, spools and cords that fit.

Objective: the RMS over the given sets (gesture x gravity) of each set's quasi-static linear
spread (:func:`pantomime.design.robust.static_spread`) on the designer's own plan for it
on the rig. A round

1. designs every set open loop on the current rig (:func:`~pantomime.design.designer.design_open_loop`:
   within the tension ceilings, the stiffness margin and every servo's horn range and
   slew; a set it refuses ends the search at the last rig that made them all) and splits
   each plan's spread (:func:`.fixed_plan.plan_data`), which scores the current rig exactly;
2. with those plans' tensions kept, runs coordinate descent over the muscles: for each, every
   colour of the range at rest lengths on a 10 mm grid in the bounds, then the best two
   colours to the millimetre about their best, each candidate first fitted a spool and cord
   inside its servo's travel, slew and torque with :data:`~.limits.HEADROOM` to spare
   (:func:`.limits.fit`; a piece none fits is skipped), until a sweep gains less than
   :data:`SWEEP_GAIN`;
3. the rig found is the next round's, kept only if its own plans score lower.

The first round descends twice, from the file's rig and from every muscle in the stiffest
colour tried at :data:`UNIFORM_LENGTH`, and keeps the lower: measured on the bundled plans,
descents from four starts (the file's rig; gold 60 mm, silver 150 mm, blue 50 mm on every
muscle) end within 91.3-92.1 mm, the landscape flat near its floor.

Why this shape: the spread is a smooth function of each muscle's stiffness given the plan,
but the colours are discrete and the feasible lengths per colour an interval only roughly,
so a grid per muscle with a fine polish is sturdier than a gradient; the plans change little
with the tubing (the tension programme sees the rig only through its limits), so a few
rounds settle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ...errors import DesignError
from .candidate import REST_LENGTH_BOUNDS, REST_LENGTH_STEP, MuscleRig, arm_with, rig_of
from .colours import tubing_range
from .fixed_plan import curve_factor, muscle_tubing, non_curve_factor, plan_data, spread_of
from .limits import fit

COARSE_STEP = 0.01  # [m] rest lengths tried for every colour
POLISH_SPAN = 0.009  # [m] the best colours polished to the millimetre within this of their best
SWEEP_GAIN = 1e-3  # [-] a sweep that lowers the objective by less than this fraction ends the descent
MAX_SWEEPS = 4
MAX_ROUNDS = 3
UNIFORM_LENGTH = 0.06  # [m] the second start's pieces (the bundled short ones)


@dataclass
class Round:
    """One round: the rig, its plans' scores per set [m] and objective [m]."""

    rig: tuple[MuscleRig, ...]
    spreads: tuple[float, ...]
    objective: float
    note: str = ""


@dataclass
class SearchResult:
    """The search: the rounds in order (the first the arm's own rig), the best round's index, the labels."""

    labels: tuple[str, ...]
    rounds: list[Round] = field(default_factory=list)
    best: int = 0

    @property
    def base(self) -> Round:
        """The arm's own rig."""
        return self.rounds[0]

    @property
    def suggested(self) -> Round:
        """The least objective of every rig whose plans were all made."""
        return self.rounds[self.best]


def objective(spreads) -> float:
    """[m] RMS over the sets of their spreads."""
    return float(np.sqrt(np.mean(np.square(spreads))))


def design_sets(arm, sets, options) -> list:
    """Design every (label, target, gravity) open loop on ``arm``; a refusal names the set."""
    from ..designer import design_open_loop

    plans = []
    for label, target, gravity in sets:
        try:
            plans.append(design_open_loop(arm, target, gravity, options))
        except DesignError as e:
            raise DesignError(f"{label}: {str(e).splitlines()[0]}", getattr(e, "problems", ())) from e
    return plans


class Descent:
    """Coordinate descent over the muscles' colour and rest length with the plans' tensions kept."""

    def __init__(self, arm, data, curves, say: Callable[[str], None]):
        self.arm, self.data, self.curves, self.say = arm, data, curves, say
        self.servos = [m.servo for m in arm.muscle_file.muscles]
        self.factors: dict = {}
        self._fits: dict = {}

    def curve_for(self, j: int, colour: str):
        """(key, curve) of muscle ``j`` in ``colour``: its own curve (and group) if it has that colour now."""
        from ...parameters.space import curve_key

        m = self.arm.muscle_file.muscles[j]
        key, curve = (
            (curve_key(m, self.arm.muscle_file), m.curve) if colour == m.colour else (colour, self.curves[colour])
        )
        self.factors.setdefault(key, curve_factor(curve))
        return key, curve

    def fit(self, j: int, colour: str, rest_length: float):
        """The cached :func:`.limits.fit` of muscle ``j``'s tubing."""
        key = (j, colour, round(rest_length / REST_LENGTH_STEP))
        if key not in self._fits:
            self._fits[key] = fit(self.data, j, self.servos[j], self.curve_for(j, colour)[1], rest_length)
        return self._fits[key]

    def tubing(self, j: int, colour: str, rest_length: float) -> list:
        key, curve = self.curve_for(j, colour)
        return [muscle_tubing(d, j, key, curve, rest_length) for d in self.data]

    def spreads(self, tubing) -> list[float]:
        """[m] each plan's spread with ``tubing[j][p]`` for muscle j in plan p."""
        return [spread_of(d, [t[p] for t in tubing], self.factors)[0] for p, d in enumerate(self.data)]

    def score(self, tubing) -> float:
        """[m] the objective (:func:`objective`) of ``tubing``."""
        return objective(self.spreads(tubing))

    def best_for(self, j: int, tubing, choice) -> tuple[float, tuple[str, float]]:
        """(objective, (colour, rest length)) of muscle ``j``'s best tubing, the others' kept."""
        lo, hi = REST_LENGTH_BOUNDS
        coarse = np.round(np.arange(lo, hi + 1e-9, COARSE_STEP) / REST_LENGTH_STEP) * REST_LENGTH_STEP
        by_colour: dict[str, tuple[float, float]] = {}
        for colour in self.curves:
            for length in coarse:
                if self.fit(j, colour, length).feasible:
                    value = self.score(tubing[:j] + [self.tubing(j, colour, length)] + tubing[j + 1 :])
                    if value < by_colour.get(colour, (math.inf,))[0]:
                        by_colour[colour] = (value, float(length))
        best = (self.score(tubing), choice)
        for colour in sorted(by_colour, key=lambda c: by_colour[c][0])[:2]:
            centre = by_colour[colour][1]
            for length in np.arange(max(lo, centre - POLISH_SPAN), min(hi, centre + POLISH_SPAN) + 1e-9,
                                    REST_LENGTH_STEP):  # fmt: skip
                length = round(float(length) / REST_LENGTH_STEP) * REST_LENGTH_STEP
                if self.fit(j, colour, length).feasible:
                    value = self.score(tubing[:j] + [self.tubing(j, colour, length)] + tubing[j + 1 :])
                    if value < best[0]:
                        best = (value, (colour, length))
        return best

    def run(self, choice: list[tuple[str, float]]) -> tuple[list[tuple[str, float]], float]:
        """The descent from ``choice`` (colour, rest length per muscle); returns the choice and its objective."""
        tubing = [self.tubing(j, c, L0) for j, (c, L0) in enumerate(choice)]
        current = self.score(tubing)
        for sweep in range(MAX_SWEEPS):
            start = current
            for j in range(len(choice)):
                current, choice[j] = self.best_for(j, tubing, choice[j])
                tubing[j] = self.tubing(j, *choice[j])
            self.say(f"rig: sweep {sweep + 1}: {1e3 * current:.2f} mm (with the plans' tensions kept)")
            if current > start * (1.0 - SWEEP_GAIN):
                break
        return choice, current


def fitted_rig(descent: Descent, choice, start: tuple[MuscleRig, ...]) -> tuple[MuscleRig, ...]:
    """The rig of ``choice`` with each muscle's fitted spool and cord.

    A muscle whose tubing no fit gives the headroom keeps the start's spool and cord: the
    descent moves only to fitted tubing, so that muscle's tubing is the start's too.
    """
    out = []
    for j, (colour, length) in enumerate(choice):
        f = descent.fit(j, colour, length)
        if f.feasible:
            out.append(MuscleRig(colour, length, f.cord_length, f.horn_radius))
        else:
            out.append(start[j])
    return tuple(out)


def _uniform_start(descent: Descent, curves, choice, value: float, say) -> tuple[list, float]:
    """The better of ``choice`` and the descent from every muscle in the stiffest colour at :data:`UNIFORM_LENGTH`."""
    stiffest = max(curves, key=lambda c: float(curves[c].force(1.0)))
    uniform = [(stiffest, UNIFORM_LENGTH)] * len(choice)
    if not all(descent.fit(j, c, L0).feasible for j, (c, L0) in enumerate(uniform)):
        return choice, value
    say(f"rig: a second descent, from {stiffest} tubing {1e3 * UNIFORM_LENGTH:g} mm long on every muscle")
    other, other_value = descent.run(uniform)
    return (other, other_value) if other_value < value else (choice, value)


def search(
    arm, sets, options, say: Callable[[str], None] = lambda text: None, rounds: int = MAX_ROUNDS, colours=None
) -> SearchResult:
    """Search a rig for ``sets`` ((label, target, gravity) each) on ``arm`` (module docstring).

    Each rig is scored over the documented uncertainties of its own muscle file
    (:func:`~pantomime.parameters.prior.default_prior`: its cords, curves and damping are
    the means; the points', cords' and curves' sigmas do not depend on the rig but through
    the colours' covariances). ``colours``: the colours tried (default the whole range).

    Raises:
        DesignError: a set the arm's own rig cannot make (nothing to start from).
    """
    from ...parameters.prior import default_prior

    curves = {c: v for c, v in tubing_range(arm.muscle_file.curves).items() if colours is None or c in colours}
    base = rig_of(arm)
    result = SearchResult(tuple(label for label, _, _ in sets))
    rig, current_arm = base, arm
    for k in range(rounds + 1):
        say(f"rig: round {k}: designing {len(sets)} sets on " + ("the arm's own rig" if k == 0 else "the candidate"))
        try:
            plans = design_sets(current_arm, sets, options)
        except DesignError as e:
            if k == 0:
                raise
            result.rounds.append(Round(rig, (), math.inf, f"refused: {str(e).splitlines()[0]}"))
            say(f"rig: round {k}: the candidate cannot make every set ({str(e).splitlines()[0]}): kept the last")
            break
        belief = default_prior(plans[0].arm)  # the rig's own file: its values are the means
        L = non_curve_factor(belief)
        data = [plan_data(p, belief, label, L) for p, (label, _, _) in zip(plans, sets)]
        descent = Descent(current_arm, data, curves, say)
        start = [(r.colour, r.rest_length) for r in rig]
        spreads = tuple(descent.spreads([descent.tubing(j, c, L0) for j, (c, L0) in enumerate(start)]))
        result.rounds.append(Round(rig, spreads, objective(spreads)))
        say(f"rig: round {k}: spread {1e3 * objective(spreads):.2f} mm RMS over the sets")
        if result.rounds[k].objective < result.suggested.objective:
            result.best = k
        elif k > 0:
            result.rounds[k].note = "no lower than the best: search ends"
            break
        if k == rounds:
            break
        choice, predicted = descent.run(list(start))
        if k == 0:  # a second start: the landscape is flat near its floor, and one colour is simpler to build
            choice, predicted = _uniform_start(descent, curves, choice, predicted, say)
        new = fitted_rig(descent, choice, rig)
        if new == rig:
            break
        rig, current_arm = new, arm_with(arm, new, curves)
    return result


__all__ = ["MAX_ROUNDS", "Round", "SearchResult", "design_sets", "objective", "search"]
