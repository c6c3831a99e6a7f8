"""The compiled restoring force's inputs for any theta, without building the arm of theta.

A hold's Jacobian differentiates ``Q(q; lambda, theta)`` (:func:`pantomime.physics.statics.restoring_force`)
along every direction of the prior, at every fit iteration: two arms per direction.
:meth:`ParameterSpace.apply` builds a whole :class:`~pantomime.physics.arm.Arm` (~0.4 ms:
muscles, curves, the muscle layer, the model), while Q depends on theta only through a few
arrays of :attr:`~pantomime.physics.arm.Arm.static_inputs`:

- ``cord``: the slack length, cord + tubing rest length [m];
- ``point``: the path point in its parent joint's frame, the link frame's placement applied [m];
- ``curve``: the per-muscle law, stiffness k / L0 [N/m], toe force [N], 1 / (toe strain x L0) [1/m];
- ``inertia`` and ``damping``: nothing (statics depend on the masses and centres of mass,
  which are weighed and not varied, and not on the damping).

:class:`StaticInputs` writes those arrays directly; ``tests/identify/test_static_inputs.py``
checks them equal to ``space.apply(arm, theta).static_inputs`` at seeded thetas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelFileError
from .space import CURVE_PARAMETERS, ParameterSpace

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

PATHS, PARAMS = 6, 7  # positions of the paths and the muscle parameters in Arm.static_inputs
SLACK, HORN, STIFFNESS, TOE_FORCE, INV_TOE = 0, 1, 2, 3, 4  # rows of the muscle parameters


class StaticInputs:
    """``theta -> space.apply(arm, theta).static_inputs``, written directly (module docstring).

    Args:
        space: the parameter space, made of ``arm``.
        arm: the nominal arm.
    """

    def __init__(self, space: ParameterSpace, arm: Arm):
        import pinocchio as pin

        self.space, self.base = space, arm.static_inputs
        layer, model = arm.muscles, arm.model
        self.rest = layer.tubing_rest_length
        names = {name: i for i, name in enumerate(space.names)}
        first = np.cumsum([0] + [len(m.path) for m in arm.muscle_file.muscles])
        cords = [j for j, m in enumerate(arm.muscle_file.muscles) if f"{m.name}.cord_length" in names]
        self.cord_muscle = np.array(cords, dtype=int)
        self.cord_index = np.array([names[f"{arm.muscle_file.muscles[j].name}.cord_length"] for j in cords], dtype=int)
        points = []  # (global point, theta index or -1 per axis, the file's xyz, frame rotation, translation)
        for j, m in enumerate(arm.muscle_file.muscles):
            for k, point in enumerate(m.path):
                at = [names.get(f"{m.name}.path[{k}].{a}", -1) for a in "xyz"]
                if max(at) >= 0:
                    placement = model.frames[model.getFrameId(point.link, pin.BODY)].placement
                    points.append((first[j] + k, at, point.xyz, placement.rotation, placement.translation))
        self.point = np.array([p[0] for p in points], dtype=int)
        self.point_index = np.array([p[1] for p in points], dtype=int).reshape(-1, 3)
        self.point_xyz = np.array([p[2] for p in points], dtype=float).reshape(-1, 3)
        self.point_R = np.array([p[3] for p in points], dtype=float).reshape(-1, 3, 3)
        self.point_t = np.array([p[4] for p in points], dtype=float).reshape(-1, 3)
        self.curves = []  # (muscles using it, theta index or -1 per curve parameter, the file's parameters)
        for key in dict.fromkeys(space.curve_of):
            muscles = np.array([j for j, c in enumerate(space.curve_of) if c == key])
            index = np.array([names.get(f"curve.{key}.{p}", -1) for p in CURVE_PARAMETERS])
            if max(index) >= 0:
                self.curves.append((muscles, index, arm.muscle_file.muscles[muscles[0]].curve.params))

    def __call__(self, theta: np.ndarray) -> tuple:
        """The inputs of ``theta`` (the layout of :attr:`Arm.static_inputs`); the nominal ones shared, the rest new."""
        return self.many(np.asarray(theta, dtype=float)[None])[0]

    def many(self, thetas: np.ndarray) -> list[tuple]:
        """:meth:`__call__` of each row of ``thetas`` (C, n), written for all rows at once (a Jacobian's columns).

        Raises:
            ModelFileError: a row's tubing curve parameters are unphysical.
        """
        points, params = self._written(thetas)
        base_paths = self.base[PATHS]
        out = []
        for c in range(len(params[SLACK])):
            paths = base_paths if points is None else (points[c], *base_paths[1:])
            row = tuple(a if i == HORN else a[c] for i, a in enumerate(params))
            out.append((*self.base[:PATHS], tuple(paths), row))
        return out

    def stacked(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The inputs of the rows of ``thetas`` (C, n) that theta moves, stacked for one compiled call.

        Returns:
            (points, params): (C, P, 3) the path points in their joint's frame [m], and (C, 4, m)
            each muscle's slack [m], stiffness [N/m], toe force [N] and inverse toe stretch [1/m]
            (:func:`~pantomime.numerics.kernels.statics.static_force_differences`); the horn
            radii are the arm's.

        Raises:
            ModelFileError: a row's tubing curve parameters are unphysical.
        """
        points, params = self._written(thetas)
        rows = len(params[SLACK])
        if points is None:
            points = np.repeat(self.base[PATHS][0][None], rows, axis=0)
        return points, np.stack([params[i] for i in (SLACK, STIFFNESS, TOE_FORCE, INV_TOE)], axis=1)

    def _written(self, thetas: np.ndarray) -> tuple[np.ndarray | None, list[np.ndarray]]:
        """(points (C, P, 3) or None when theta moves none, muscle parameters each (C, m) but the horn's (m,))."""
        thetas = np.asarray(thetas, dtype=float).reshape(-1, self.space.size)
        rows = len(thetas)
        base_paths, base_params = self.base[PATHS], self.base[PARAMS]
        params = [np.repeat(a[None], rows, axis=0) if i != HORN else a for i, a in enumerate(base_params)]
        params[SLACK][:, self.cord_muscle] = thetas[:, self.cord_index] + self.rest[self.cord_muscle]
        points = None
        if self.point.size:
            local = np.where(self.point_index >= 0, thetas[:, np.maximum(self.point_index, 0)], self.point_xyz)
            points = np.repeat(base_paths[0][None], rows, axis=0)
            points[:, self.point] = np.einsum("pij,cpj->cpi", self.point_R, local) + self.point_t
        for muscles, index, nominal in self.curves:
            k, toe, strain = np.where(index >= 0, thetas[:, np.maximum(index, 0)], nominal).T
            bad = ~((k > 0) & (toe >= 0) & ((toe == 0) | (strain > 0)))
            if bad.any():
                at = int(np.argmax(bad))
                raise ModelFileError(f"tubing curve parameters {[k[at], toe[at], strain[at]]} are unphysical "
                                     "(k > 0, toe >= 0)")  # fmt: skip
            rest = self.rest[muscles]
            params[STIFFNESS][:, muscles] = k[:, None] / rest
            params[TOE_FORCE][:, muscles] = toe[:, None]
            with np.errstate(divide="ignore"):
                inverse = np.where(toe[:, None] > 0, 1.0 / (strain[:, None] * rest), 0.0)
            params[INV_TOE][:, muscles] = inverse
        return points, params
