"""A rig: per muscle the tubing colour, tubing rest length, cord length and spool (horn) radius; and its arm.

Everything else of the muscle file (paths, servos' range, slew, stall torque, stops) is the
arm's own. The bounds are what a builder can make [E]: tubing pieces of 4-30 cm (two tied
or crimped ends need a free length of a few cm; 30 cm is the run along the torso from a
servo to its guide), cords of 2-60 cm, spools of 10-50 mm radius (printed on the horn;
below 10 mm the cord's own diameter is a tenth of the radius); tubing cut to the
millimetre, spools to 0.5 mm, cords to 0.1 mm (the cord's prior sigma is 1 mm).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .colours import DAMPING_TIME, f100

REST_LENGTH_BOUNDS = (0.04, 0.30)  # [m] tubing piece [E]
CORD_BOUNDS = (0.02, 0.60)  # [m] cord, horn to the origin's guide included [E]
RADIUS_BOUNDS = (0.010, 0.050)  # [m] spool radius [E]
REST_LENGTH_STEP = 1e-3  # [m] tubing cut to the millimetre
RADIUS_STEP = 5e-4  # [m] spools in 0.5 mm steps
CORD_STEP = 1e-4  # [m]


@dataclass(frozen=True)
class MuscleRig:
    """One muscle's part of a rig. SI units.

    Attributes:
        colour: Thera-Band colour (:data:`~.colours.CHART`). rest_length: tubing [m].
        cord_length: [m]. horn_radius: spool radius [m].
    """

    colour: str
    rest_length: float
    cord_length: float
    horn_radius: float


def rig_of(arm) -> tuple[MuscleRig, ...]:
    """The rig of ``arm``'s muscle file, in its muscle order."""
    return tuple(
        MuscleRig(m.colour, m.tubing_rest_length, m.cord_length, m.servo.horn_radius) for m in arm.muscle_file.muscles
    )


def damping_of(curve, rest_length: float) -> float:
    """[N s/m] the bundled rule: c = DAMPING_TIME x F(100 %) / rest_length [E]."""
    return DAMPING_TIME * f100(curve) / rest_length


def arm_with(arm, rig, curves):
    """A copy of ``arm`` whose muscles have ``rig``'s tubing, cords and spools (``curves``: colour -> curve).

    A muscle whose colour and rest length are unchanged keeps its curve and damping (a
    measured curve, a calibrated damping); a new piece gets its colour's curve and the
    bundled damping rule.
    """
    from ...physics.arm import Arm
    from ...physics.muscle_layer import MuscleLayer

    file = arm.muscle_file
    table = dict(file.curves)
    muscles = []
    for m, r in zip(file.muscles, rig):
        same = r.colour == m.colour and r.rest_length == m.tubing_rest_length
        if r.colour not in table:
            table[r.colour] = curves[r.colour]
        curve = m.curve if r.colour == m.colour else table[r.colour]
        muscles.append(
            dataclasses.replace(
                m,
                colour=r.colour,
                curve=curve,
                tubing_rest_length=float(r.rest_length),
                damping=m.damping if same else damping_of(curve, r.rest_length),
                cord_length=float(r.cord_length),
                servo=dataclasses.replace(m.servo, horn_radius=float(r.horn_radius)),
            )
        )
    muscle_file = dataclasses.replace(file, muscles=tuple(muscles), curves=table)
    model = arm.model.copy()
    layer = MuscleLayer(model, muscle_file.muscles, source=f"{arm.muscles_path} (rig candidate)")
    return Arm(model, model.createData(), arm.shoulder, muscle_file, layer, arm.urdf_path, arm.muscles_path)


__all__ = ["CORD_BOUNDS", "RADIUS_BOUNDS", "REST_LENGTH_BOUNDS", "MuscleRig", "arm_with", "damping_of", "rig_of"]
