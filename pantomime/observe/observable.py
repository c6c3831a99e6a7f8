"""What an observation can be compared with: its values and the same quantity predicted.

An :class:`Observable` puts the three kinds of observation in one form: component names,
the observed values (hand positions already registered into the inertial frame i), and a
function giving the same components from a predicted hand path and seed angles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .errors import RegistrationError
from .observation import ANGLE_NAMES, AngleObservation, DistanceObservation, HandObservation, is_inertial
from .registration import RigidTransform


@dataclass(frozen=True)
class Observable:
    """Observed values and how to predict them.

    Attributes:
        kind: 'hand', 'distance' or 'angles'.
        names: component names ('x', 'y', 'z' / 'distance' / angle names).
        unit: 'm' or 'rad'.
        t: observation times [s] on the observation's clock, (N,).
        observed: (N, k) values; hand positions in the inertial frame i [m].
        predict: ``predict(hand_i (M, 3) [m], euler (M, 4) [rad]) -> (M, k)``.
        wrap: differences are angles to wrap into (-pi, pi].
    """

    kind: str
    names: tuple[str, ...]
    unit: str
    t: np.ndarray
    observed: np.ndarray
    predict: Callable[[np.ndarray, np.ndarray], np.ndarray]
    wrap: bool = False


def needs_transform(observation) -> bool:
    """True if the observation is in a frame other than i (a registration is needed)."""
    return not isinstance(observation, AngleObservation) and not is_inertial(observation.frame)


def observable(observation, transform: RigidTransform | None = None) -> Observable:
    """The :class:`Observable` of an observation, using ``transform`` (camera -> i) if its frame is not i."""
    if needs_transform(observation):
        if transform is None:
            raise RegistrationError(
                f"{observation.source}: the data are in frame '{observation.frame}', not the arm's inertial frame; "
                "give --landmarks FILE (shoulder, elbow, hand at reference poses) or --transform FILE"
            )
    else:
        transform = RigidTransform.identity()
    if isinstance(observation, HandObservation):
        return Observable(
            "hand",
            ("x", "y", "z"),
            "m",
            observation.t,
            transform.apply(observation.hand),
            lambda hand, euler: np.asarray(hand),
        )
    if isinstance(observation, DistanceObservation):
        origin = transform.apply(observation.origin)
        direction = transform.rotate(observation.direction)
        return Observable(
            "distance",
            ("distance",),
            "m",
            observation.t,
            observation.distance[:, None],
            lambda hand, euler: ((np.asarray(hand) - origin) @ direction)[:, None],
        )
    if isinstance(observation, AngleObservation):
        index = [ANGLE_NAMES.index(n) for n in observation.names]
        return Observable(
            "angles",
            observation.names,
            "rad",
            observation.t,
            observation.angles,
            lambda hand, euler: np.asarray(euler)[:, index],
            wrap=True,
        )
    raise TypeError(f"not an observation: {type(observation).__name__}")
