"""A camera set-up's registration to the inertial frame, and how uncertain it is.

The landmarks (shoulder, elbow and hand digitised at a few poses set with a goniometer,
:mod:`pantomime.observe.landmarks`) are registered by an unweighted Kabsch fit. Its error,
a small rotation omega [rad] and translation tau [m] (``observed = true + omega x true +
tau``), is linear in the landmarks' errors ``e`` (3n,) to first order: ``(omega, tau) =
(A^T A)^-1 A^T e``, rows ``A_i = [-[p_i]x, I]`` at the landmarks' inertial positions p_i. Two
errors make ``e``, with the covariance ``C`` they imply:

- the digitising: ``landmark_sigma`` [m] per axis, independent per landmark;
- the pose: each goniometer angle off by ``pose_sigma`` [rad], the same error for every
  landmark of that pose (the elbow and the hand move together; the shoulder not at all):
  ``J_i Sigma_pose J_j^T`` between landmarks i and j of one pose, J the landmark's
  derivative with respect to the seed angles.

The registration's covariance is the sandwich ``(A^T A)^-1 A^T C A (A^T A)^-1`` (the
estimator actually used), scaled up by the Birge ratio when the fit's residuals scatter
more than ``C`` predicts (their expected sum of squares is ``trace((I - H) C)``, H the hat
matrix). Treating the landmarks' errors as independent, from their scatter alone, missed
the pose's correlation: on the synthetic lab that made the registration look 3 x better
than it was, and the identification pushed what it could not absorb into the cords (5
posterior sigma off; the posterior's band covered the truth at 43-100 % of samples).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the types only; the module stays light
    from ..observe.registration import RigidTransform
    from ..physics.arm import Arm

#: [rad] default 1-sigma of each seed angle a landmark pose is set to (a goniometer, 0.17 deg) [E]
POSE_SIGMA = 0.003
#: [m] default 1-sigma per axis of a digitised landmark [E]
LANDMARK_SIGMA = 1e-3
ANGLE_STEP = 1e-6  # [rad] central-difference step of a landmark's derivative with respect to its pose
GIVEN_COVARIANCE = np.diag([1e-6] * 3 + [1e-8] * 3)  # (omega [rad^2], tau [m^2]) of a given transform [E]


@dataclass(frozen=True)
class RegistrationPrior:
    """A camera set-up's registration and its uncertainty.

    Attributes:
        name: the manifest's name of it. transform: camera -> inertial estimate.
        covariance: (6, 6) of (omega [rad], tau [m]): observed_i = true_i + omega x true_i + tau.
        label: how it was obtained.
    """

    name: str
    transform: RigidTransform
    covariance: np.ndarray
    label: str


def _skew(p) -> np.ndarray:
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def landmark_covariance(arm: Arm, names, poses, pose_sigma: float, landmark_sigma: float) -> np.ndarray:
    """C (3n, 3n) [m^2] of the landmarks' inertial positions: digitising plus the shared error of each pose.

    Args:
        names: each landmark's point ("shoulder", "elbow", "hand"). poses: its pose, seed angles [rad] (n, 4);
            landmarks with equal poses were digitised at one setting of the goniometer.
    """
    from ..observe.landmarks import model_landmarks

    n = len(names)
    J = np.zeros((n, 3, 4))
    for i, (name, pose) in enumerate(zip(names, poses, strict=True)):
        for k in range(4):
            step = np.zeros(4)
            step[k] = ANGLE_STEP
            J[i, :, k] = (model_landmarks(arm, pose + step)[name] - model_landmarks(arm, pose - step)[name]) / (
                2 * ANGLE_STEP
            )
    C = landmark_sigma**2 * np.eye(3 * n)
    poses = np.asarray(poses, dtype=float)
    for i in range(n):
        for j in range(n):
            if np.array_equal(poses[i], poses[j]):
                C[3 * i : 3 * i + 3, 3 * j : 3 * j + 3] += pose_sigma**2 * J[i] @ J[j].T
    return C


def kabsch_covariance(points: np.ndarray, C: np.ndarray, residuals: np.ndarray) -> tuple[np.ndarray, float]:
    """((6, 6) covariance of (omega, tau), Birge ratio >= 1) of an unweighted Kabsch fit (module docstring).

    Args:
        points: the landmarks' inertial positions [m] (n, 3). C: their errors' covariance (3n, 3n) [m^2].
        residuals: the fit's residuals [m] (n, 3).
    """
    A = np.concatenate([np.hstack([-_skew(p), np.eye(3)]) for p in points])
    inverse = np.linalg.inv(A.T @ A)
    cov = inverse @ A.T @ C @ A @ inverse
    expected = float(np.trace((np.eye(A.shape[0]) - A @ inverse @ A.T) @ C))
    birge = max(1.0, float(np.sum(np.asarray(residuals) ** 2)) / expected)
    return 0.5 * (cov + cov.T) * birge, birge


def registration_prior(name: str, spec: dict, arm: Arm) -> RegistrationPrior:
    """The registration of a set-up from its landmarks (Kabsch, with covariance) or a given transform.

    ``spec``: the manifest's ``[registration.NAME]``: ``landmarks`` (a file) with optional
    ``pose_sigma`` [rad] and ``landmark_sigma`` [m] (defaults :data:`POSE_SIGMA`,
    :data:`LANDMARK_SIGMA`), or ``transform`` (a file).
    """
    from ..observe.landmarks import _pose, model_landmarks, read_landmarks
    from ..observe.registration import read_transform

    if "transform" in spec:
        transform = read_transform(spec["transform"])
        return RegistrationPrior(name, transform, GIVEN_COVARIANCE, f"given ({spec['transform']})")
    registration = read_landmarks(spec["landmarks"], arm)
    names, poses = [], []
    for label in registration.names:  # "hand@rest": each landmark and the pose it was digitised at
        point, pose = label.split("@", 1)
        names.append(point)
        poses.append(_pose(pose, arm, spec["landmarks"], None))
    points = np.array([model_landmarks(arm, pose)[point] for point, pose in zip(names, poses, strict=True)])
    pose_sigma = spec.get("pose_sigma", POSE_SIGMA)
    landmark_sigma = spec.get("landmark_sigma", LANDMARK_SIGMA)
    C = landmark_covariance(arm, names, poses, pose_sigma, landmark_sigma)
    cov, birge = kabsch_covariance(points, C, registration.residuals)
    label = (
        f"{registration.transform.label}, RMS {registration.rms * 1e3:.2f} mm (poses to {pose_sigma:g} rad, "
        f"landmarks to {landmark_sigma * 1e3:g} mm{f', scaled x{birge:.2f} by their scatter' if birge > 1 else ''})"
    )
    return RegistrationPrior(name, registration.transform, cov, label)


__all__ = ["LANDMARK_SIGMA", "POSE_SIGMA", "RegistrationPrior", "kabsch_covariance", "landmark_covariance",
           "registration_prior"]  # fmt: skip
