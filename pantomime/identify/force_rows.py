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
from typing import TYPE_CHECKING, cast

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
        layer = arm.muscles
        jid = layer.point_joint
        world = np.einsum("rpij,pj->rpi", self.rotation[:, jid], layer.point_local) + self.translation[:, jid]
        seg = np.linalg.norm(world[:, layer.seg_b] - world[:, layer.seg_a], axis=2)  # (rows, segments)
        length = np.add.reduceat(seg, layer.seg_start, axis=1)  # (rows, muscles)
        rows = np.arange(self.size)
        k = self.muscle
        stretch = np.zeros((self.size, len(layer.names)))  # each row's own muscle; the others slack (no force)
        stretch[rows, k] = length[rows, k] - layer.slack_length[k] + layer.horn_radius[k] * self.lam
        return layer.elastic_force(stretch)[rows, k]

    def residual(self, arm: Arm) -> np.ndarray:
        """Normalized residuals (model - measured) / sigma of every row on ``arm``."""
        return (self.tensions(arm) - self.tension) / self.sigma

    def jacobian(self, space: ParameterSpace, arm: Arm, theta: np.ndarray) -> np.ndarray:
        """d(residual)/d(theta), (rows, theta's size), by forward differences of STEP (relative).

        The inertias' and damping's columns are zero, not differenced: a static tension is the
        tubing's elastic force alone (:meth:`tensions`).
        """
        base = self.residual(cast("Arm", space.apply(arm, theta)))
        J = np.zeros((self.size, theta.size))
        for i in np.flatnonzero(~np.isin(space.kinds, STATIC_FREE)):
            value = theta[i]
            moved = theta.copy()
            moved[i] = value + STEP * max(abs(value), 1e-3)
            J[:, i] = (self.residual(cast("Arm", space.apply(arm, moved))) - base) / (moved[i] - value)
        return J
