"""The camera's own errors, fitted with the lab iteration's input disturbance: its registration and its clock.

An observation registered by landmarks is off by a small rigid motion (the registration's
error: a rotation ``omega`` [rad] and a translation ``tau`` [m], inertial frame, such that
``observed_i = true_i + omega x true_i + tau``) and its frames are labelled a little early
(the sync is seen to a frame: the arm is at set time ``t + dt`` in the frame labelled ``t``,
``dt`` [s] in [0, one frame)). Both are systematic: a correction that takes them for the
arm's tracking error drives the arm off by them (on the synthetic lab, 2.2 mm RMS after
three trials with them, 0.4 mm with the camera's noise alone). So the observation fit
estimates them with the disturbance, each against its prior, as the identification does
(:mod:`pantomime.identify.problem`): the registration's covariance from the landmarks'
errors (:func:`pantomime.identify.registration.registration_prior`) and the sync's
half a frame +- frame/sqrt(12). The unknowns are whitened (``z``, 1 = one prior sigma):
``(omega, tau) = mean + L z[:6]`` (L the covariance's Cholesky factor), ``dt = mean + sigma z[6]``.

The translation and the clock are seen through the arm's fixed shoulder and bone lengths
and its speed. A rotation about the shoulder is what the corrected set can make the arm do
too, so it trades with the disturbance: fitted, its estimate takes up whatever the
disturbance cannot represent (on an arm identified to about a millimetre, 0.1-0.2 deg, 2 mm
at the hand, where the landmarks had left 0.8 mm). So it is held at its prior's mean unless
told (``fit_rotation``, right where the offsets represent the arm exactly, as for a cord
error): the landmarks' registration, or an identification's of the same camera (from holds
in many poses, where the physics rather than a free input explains the arm). What is left of
the rotation's error stays in the corrected motion: docs/design.md, "Lab iteration".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIZE = 7  # unknowns: omega (3), tau (3), dt (1), whitened


@dataclass(frozen=True)
class CameraErrors:
    """The priors of one observation's camera errors (module docstring).

    Attributes:
        covariance: (6, 6) of (omega [rad], tau [m]). offset_mean, offset_sigma: of dt [s].
        mean: (6,) the prior's (omega, tau) (None: zero, the landmarks' registration as it is;
            an identification's fitted registration of the same camera:
            :func:`pantomime.identify.camera_registration.identified_camera`).
        fit_rotation: whether omega is fitted; otherwise held at the prior's mean and tau
            fitted given it (module docstring: the rotation trades with the disturbance).
    """

    covariance: np.ndarray
    offset_mean: float
    offset_sigma: float
    mean: np.ndarray | None = None
    fit_rotation: bool = False

    @property
    def factor(self) -> np.ndarray:
        """L with L L^T = covariance (a singular one, as a given transform's, made definite at 1e-12 of it)."""
        cov = np.asarray(self.covariance, float)
        return np.linalg.cholesky(cov + 1e-12 * np.trace(cov) * np.eye(6))

    def unpack(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(omega [rad], tau [m], dt [s]) of the whitened unknowns."""
        v = self.factor @ z[:6] + (0.0 if self.mean is None else self.mean)
        return v[:3], v[3:], self.offset_mean + self.offset_sigma * float(z[6])

    def apply(self, t: np.ndarray, dense_t: np.ndarray, dense: np.ndarray, z: np.ndarray) -> np.ndarray:
        """What the camera reports (M, k, 3) [m] at frames ``t`` of markers known (T, k, 3) at ``dense_t`` [s]."""
        omega, tau, dt = self.unpack(z)
        at = _at(t + dt, dense_t, dense)
        return at + np.cross(omega, at) + tau

    def columns(self, t: np.ndarray, dense_t: np.ndarray, dense: np.ndarray, z: np.ndarray) -> np.ndarray:
        """(M, k, 3, SIZE): the reported markers' derivatives by the whitened unknowns (linear in omega and tau)."""
        omega, _, dt = self.unpack(z)
        at = _at(t + dt, dense_t, dense)
        velocity = _at(t + dt, dense_t, np.gradient(dense, dense_t, axis=0))
        skew = np.zeros((*at.shape, 3))  # d(omega x p)/d omega = -[p]x
        x, y, zc = at[..., 0], at[..., 1], at[..., 2]
        skew[..., 0, 1], skew[..., 0, 2] = zc, -y
        skew[..., 1, 0], skew[..., 1, 2] = -zc, x
        skew[..., 2, 0], skew[..., 2, 1] = y, -x
        local = np.concatenate([skew, np.broadcast_to(np.eye(3), (*at.shape, 3))], axis=-1)
        out = np.zeros((*at.shape, SIZE))
        out[..., :6] = local @ self.factor
        out[..., 6] = self.offset_sigma * (velocity + np.cross(omega, velocity))
        if (
            not self.fit_rotation
        ):  # z[:3] stays 0: omega at the mean, tau's whitening (L[3:, 3:]) then tau's given omega
            out[..., :3] = 0.0
        return out


def _at(t: np.ndarray, dense_t: np.ndarray, dense: np.ndarray) -> np.ndarray:
    """``dense`` (T, k, 3) linearly interpolated at ``t`` (M,)."""
    flat = dense.reshape(len(dense_t), -1)
    return np.column_stack([np.interp(t, dense_t, flat[:, c]) for c in range(flat.shape[1])]).reshape(
        t.size, *dense.shape[1:]
    )


def describe(errors: CameraErrors | None, z: np.ndarray | None) -> str:
    """A clause for a report: the fitted registration error and clock offset."""
    if errors is None or z is None:
        return ""
    omega, tau, dt = errors.unpack(z)
    held = "" if errors.fit_rotation else " (held at its prior's)"
    return (
        f"; the camera's errors: registration off by {np.degrees(np.linalg.norm(omega)):.3f} deg{held} and "
        f"{1e3 * np.linalg.norm(tau):.2f} mm, frames late by {1e3 * dt:.1f} ms"
    )


__all__ = ["CameraErrors", "SIZE", "describe"]
