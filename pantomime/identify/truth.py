"""A seeded "true arm" for the synthetic lab: the model files' arm with every uncertain number redrawn.

SYNTHETIC. The truth is drawn from the documented default uncertainties
(:mod:`pantomime.parameters.prior`), in the model's own terms rather than theta's:
every path point of every muscle moves by ``DEFAULT_PATH_SIGMA`` (3 mm) per coordinate,
also the points joined only to points of their own link, each cord by
``DEFAULT_CORD_SIGMA``, each tubing curve is drawn from its covariance (once per curve,
shared by its muscles), each segment's three moments by one common 10 % factor and each
damping by 30 %. The arm that results has exactly the dynamics of the theta
:func:`true_arm` returns (a point held in theta adds a constant length, folded into the
cord: :func:`reduced_cord`), so an identification's estimate can be compared with it.
A real arm needs real runs: this truth only makes the whole loop testable without hardware.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..parameters.prior import (
    DEFAULT_CORD_SIGMA,
    DEFAULT_DAMPING_REL,
    DEFAULT_INERTIA_REL,
    DEFAULT_PATH_SIGMA,
    default_prior,
)
from ..parameters.space import KINDS, MIN_FACTOR, ParameterSpace, free_points

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm


@dataclass(frozen=True)
class TrueArm:
    """The synthetic lab's arm.

    Attributes:
        arm: the true :class:`~pantomime.physics.arm.Arm` (the model files' arm, every point and cord moved).
        theta: its parameters in ``space``: ``space.apply(nominal, theta)`` moves the same.
        space: the nominal arm's parameter space.
        seed: what it was drawn from.
    """

    arm: Arm
    theta: np.ndarray
    space: ParameterSpace
    seed: int

    def theta_of(self, names) -> np.ndarray:
        """The true values of the parameters ``names`` (another space's, e.g. an identification's), SI."""
        return np.array([self.theta[self.space.index(n)] for n in names])


def _fixed_length(muscle) -> float:
    """Summed length [m] of the segments joining points of one link (constant in the pose)."""
    total = 0.0
    for a, b in zip(muscle.path[:-1], muscle.path[1:]):
        if a.link == b.link:
            total += float(np.linalg.norm(np.array(b.xyz) - np.array(a.xyz)))
    return total


def reduced_cord(nominal, moved) -> float:
    """The cord [m] that gives ``nominal``'s held points the constant length of ``moved``'s (theta's cord).

    stretch = (segments across joints) + (segments within links) - cord - tubing + r lambda;
    with the held points back at their file values the length within links changes, and the
    cord takes that change: c = c_moved + L_within(held at file values) - L_within(moved).
    """
    free = set(free_points(nominal))
    held = [p if i in free else nominal.path[i] for i, p in enumerate(moved.path)]
    return moved.cord_length + _fixed_length(dataclasses.replace(moved, path=tuple(held))) - _fixed_length(moved)


def true_arm(arm: Arm, seed: int, kinds=KINDS, path_sigma: float = DEFAULT_PATH_SIGMA) -> TrueArm:
    """The true arm of ``seed`` (module docstring) for the nominal ``arm``.

    ``kinds`` (of :data:`~pantomime.parameters.space.KINDS`) chooses what is redrawn; the
    others keep the files' values (the same random numbers are drawn either way, so a
    seed's cords are the same with or without its points). Path points (``point``) move
    every point, the held ones too, by ``path_sigma`` [m] per coordinate (the default's 3 mm
    unless given: a smaller one stands for an arm whose geometry a fit has pinned).
    """
    rng = np.random.default_rng(np.random.SeedSequence([2024, seed]))
    space = ParameterSpace.of(arm)
    prior = default_prior(arm, space, path_sigma)
    theta = space.nominal.copy()
    where = {n: i for i, n in enumerate(space.names)}
    geometry = {}
    for m in arm.muscle_file.muscles:  # every point and cord, in the model's own terms
        moves = path_sigma * rng.standard_normal((len(m.path), 3)) * ("point" in kinds)
        path = tuple(dataclasses.replace(p, xyz=tuple(np.array(p.xyz) + d)) for p, d in zip(m.path, moves))
        cord = m.cord_length + DEFAULT_CORD_SIGMA * rng.standard_normal() * ("cord" in kinds)
        moved = dataclasses.replace(m, path=path, cord_length=cord)
        for i in free_points(m):
            for a, axis in enumerate("xyz"):
                theta[where[f"{m.name}.path[{i}].{axis}"]] = moved.path[i].xyz[a]
        theta[where[f"{m.name}.cord_length"]] = reduced_cord(m, moved)
        geometry[m.name] = (moved.path, moved.cord_length)
        factor = max(MIN_FACTOR, 1 + DEFAULT_DAMPING_REL * rng.standard_normal())
        theta[where[f"{m.name}.damping"]] = m.damping * (factor if "damping" in kinds else 1.0)
    for key in dict.fromkeys(space.curve_of):  # each curve once, from its covariance
        idx = [where[n] for n in space.names if n.startswith(f"curve.{key}.")]
        block = prior.covariance[np.ix_(idx, idx)]
        drawn = rng.multivariate_normal(space.nominal[idx], block)
        theta[idx] = drawn if "curve" in kinds else space.nominal[idx]
    for link in ("upper_arm", "forearm"):
        idx = [where[n] for n in space.names if n.startswith(f"{link}.")]
        factor = max(MIN_FACTOR, 1 + DEFAULT_INERTIA_REL * rng.standard_normal())
        theta[idx] = space.nominal[idx] * (factor if "inertia" in kinds else 1.0)
    theta = space.clip(theta)
    return TrueArm(_with_geometry(space.apply(arm, theta), geometry), theta, space, seed)


def _with_geometry(reduced, geometry: dict):
    """``reduced`` (theta's arm) with every muscle's moved path and cord: the truth in the model's own terms."""
    from ..physics.arm import Arm
    from ..physics.muscle_layer import MuscleLayer

    muscles = tuple(
        dataclasses.replace(m, path=geometry[m.name][0], cord_length=geometry[m.name][1])
        for m in reduced.muscle_file.muscles
    )
    layer = MuscleLayer(reduced.model, muscles, source="synthetic true arm")
    muscle_file = dataclasses.replace(reduced.muscle_file, muscles=muscles)
    data = reduced.model.createData()
    return Arm(reduced.model, data, reduced.shoulder, muscle_file, layer, reduced.urdf_path, reduced.muscles_path)
