"""The force-sensor rows of a geometry CSV as identification data, not as a Gaussian record.

A geometry fit (``calibrate geometry``) reduces the in-line sensors' tensions to a
Laplace Gaussian of the cords, points and curves. Those data pin each cord's length to
tens of micrometres while a path point slides along its cord, so their likelihood is a
curved valley, and the Gaussian its tangent: on seeded arm 9 the truth fits the sensor
data as well as the geometry fit's optimum does (chi^2 494 against 414 for ~110 fitted
coordinates) yet lies 7.4 sigma from the record's mean along one of its directions (blue
tubing's curve with TRIlong's cord and points), and the identification's band of the 0 g
reach, held there by that prior, missed the truth (docs/identify.md, "The geometry
record's tangent"). Given as :attr:`.observations.LabData.forces`, the rows enter the
fit's likelihood themselves:

    r_i = (F(stretch_i(theta)) - F_i) / sigma_i

at each taut row (tension >= ``SLACK_SIGMAS`` sigma, as the geometry fit takes them),
``stretch_i`` the muscle layer's at the row's pose and horn angle, ``F`` the muscle's
tubing law. The prior must then not hold the geometry fit's record too (the same data
twice): the documented defaults, or records without it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import IdentifyError

if TYPE_CHECKING:  # the types only; the module stays light
    from ..parameters.space import ParameterSpace
    from ..physics.arm import Arm

#: [-] relative forward-difference step of a parameter in the rows' Jacobian (their law is smooth
#: on taut rows: a row at 3 sigma of tension is 1 mm of stretch from slack, the step 1e-6 of a cord)
STEP = 1e-6
STATIC_FREE = ("inertia", "damping")  # kinds a static tension does not depend on


@dataclass(frozen=True)
class ForceRows:
    """Taut rows of one force-sensor CSV, on one arm's kinematics.

    Attributes:
        path: the CSV read.
        muscle: (rows,) index into the arm's muscles of each row's sensor.
        rotation, translation: (rows, joints, 3, 3) and (rows, joints, 3): each row's joint placements
            in the inertial frame (pose read as the seed's angles phi, theta1, psi, theta2 [rad]).
        lam: (rows,) horn angle [rad]. tension, sigma: (rows,) [N].
        notes: rows left out (slack) and why.
    """

    path: Path
    muscle: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    lam: np.ndarray
    tension: np.ndarray
    sigma: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def size(self) -> int:
        """Number of rows."""
        return int(self.tension.size)

    @classmethod
    def read(cls, path, arm: Arm) -> ForceRows:
        """The taut rows of the geometry CSV ``path`` (``calibrate geometry``'s format) on ``arm``.

        Raises:
            pantomime.calibrate.errors.CalibrationDataError: the file is malformed (names its line).
            IdentifyError: a muscle the arm does not have, or no taut row.
        """
        import pinocchio as pin

        from ..calibrate.geometry import SLACK_SIGMAS, read_geometry_table

        table = read_geometry_table(path)
        names = list(arm.muscles.names)
        cols = table.columns
        unknown = sorted(set(cols["muscle"]) - set(names))
        if unknown:
            raise IdentifyError(f"{path}: muscles {unknown} are not the arm's; its muscles are {names}")
        taut = cols["tension"] >= SLACK_SIGMAS * cols["tension_sigma"]
        if not taut.any():
            raise IdentifyError(f"{path}: no taut row (every tension below {SLACK_SIGMAS:g} sigma): measure with "
                                "the cords stretched")  # fmt: skip
        euler = np.stack([cols[c][taut] for c in ("phi", "theta1", "psi", "theta2")], axis=1)
        model, data = arm.model, arm.model.createData()
        R = np.zeros((len(euler), model.njoints, 3, 3))
        t = np.zeros((len(euler), model.njoints, 3))
        for i, e in enumerate(euler):
            pin.forwardKinematics(model, data, arm.q_from_euler(e), np.zeros(model.nv))
            for j in range(model.njoints):
                R[i, j], t[i, j] = data.oMi[j].rotation, data.oMi[j].translation
        slack = int(np.sum(~taut))
        notes = (f"{path}: {slack} slack rows left out (tension < {SLACK_SIGMAS:g} sigma)",) if slack else ()
        muscle = np.array([names.index(n) for n in cols["muscle"][taut]])
        return cls(Path(path), muscle, R, t, cols["lambda"][taut], cols["tension"][taut], cols["tension_sigma"][taut],
                   notes)  # fmt: skip

    def tensions(self, arm: Arm) -> np.ndarray:
        """Each row's model tension [N] on ``arm`` (the same kinematics, its muscles)."""
        return self._tensions(arm.static_inputs, range(len(arm.muscles.names)))

    def residual(self, arm: Arm) -> np.ndarray:
        """Normalized residuals (model - measured) / sigma of every row on ``arm``."""
        return (self.tensions(arm) - self.tension) / self.sigma

    def jacobian(self, space: ParameterSpace, arm: Arm, theta: np.ndarray) -> np.ndarray:
        """d(residual)/d(theta), (rows, theta's size), by forward differences of STEP (relative).

        ``arm``: the nominal arm ``space`` was made of. Each column moves the static inputs of
        one parameter (:class:`~pantomime.parameters.static_inputs.StaticInputs`, equal to
        ``space.apply``'s) and recomputes the rows of the muscles it changed only. The
        inertias' and damping's columns are zero, not differenced: a static tension is the
        tubing's elastic force alone (:meth:`tensions`).
        """
        from ..parameters.static_inputs import PARAMS, PATHS, StaticInputs

        inputs = StaticInputs(space, arm)
        base = inputs(theta)
        muscles = len(arm.muscles.names)
        point_muscle = np.zeros(len(base[PATHS][0]), dtype=int)  # each path point's muscle
        point_muscle[base[PATHS][2]] = base[PATHS][4]
        point_muscle[base[PATHS][3]] = base[PATHS][4]
        tension = self._tensions(base, range(muscles))
        J = np.zeros((self.size, theta.size))
        for i in np.flatnonzero(~np.isin(space.kinds, STATIC_FREE)):
            moved = theta.copy()
            moved[i] = theta[i] + STEP * max(abs(theta[i]), 1e-3)
            step = inputs(moved)
            changed = np.zeros(muscles, dtype=bool)
            for now, was in zip(step[PARAMS], base[PARAMS]):
                changed |= now != was
            changed[point_muscle[np.any(step[PATHS][0] != base[PATHS][0], axis=1)]] = True
            rows = np.isin(self.muscle, np.flatnonzero(changed))
            J[rows, i] = (self._tensions(step, np.flatnonzero(changed))[rows] - tension[rows]) / (moved[i] - theta[i])
        return J / self.sigma[:, None]

    def _tensions(self, inputs: tuple, muscles) -> np.ndarray:
        """The rows' tensions [N] from an arm's static inputs (:attr:`Arm.static_inputs`), the rows of ``muscles``.

        Rows of other muscles are left 0. Per muscle: the points of its segments placed by each
        row's joint placements, its length, the stretch of its slack length and horn angle, and
        its tubing law's force (:func:`pantomime.model.tubing.laws_force`; 0 slack).
        """
        from ..model.tubing import laws_force
        from ..parameters.static_inputs import PARAMS, PATHS

        local, joint, seg_a, seg_b, seg_muscle = inputs[PATHS]
        slack, horn, stiffness, toe_force, inv_toe = inputs[PARAMS]
        out = np.zeros(self.size)
        for m in muscles:
            rows = np.flatnonzero(self.muscle == m)
            if not rows.size:
                continue
            segments = np.flatnonzero(seg_muscle == m)
            ends = []
            for points in (seg_a[segments], seg_b[segments]):
                R, t = self.rotation[rows][:, joint[points]], self.translation[rows][:, joint[points]]
                ends.append(np.einsum("rsij,sj->rsi", R, local[points]) + t)
            length = np.linalg.norm(ends[1] - ends[0], axis=2).sum(axis=1)
            stretch = length - slack[m] + horn[m] * self.lam[rows]
            out[rows] = laws_force(stretch, stiffness[m], toe_force[m], inv_toe[m])
        return out
