"""The lab iteration's fits: Levenberg-Marquardt on the model for the input (and camera errors) matching markers.

Used by :mod:`pantomime.design.correction`: the unknowns are the input disturbance's (in
units of their finite-difference steps, the Jacobian by forward differences of whole
predictions on every core, recomputed each iteration) and, for an observation, the
camera's errors (:mod:`pantomime.design.camera_errors`, whitened, analytic columns, each
against its prior). The damping is relative to the Jacobian's largest singular value and
raised until the objective falls.
"""

from __future__ import annotations

import numpy as np

from .camera_errors import SIZE, CameraErrors, _at

FIT_ITERATIONS = 12  # Gauss-Newton iterations of each fit at most
FIT_PROGRESS = 0.02  # [-] a fit stops when an iteration lowers the objective by less than this share
RAISES = 8  # damping raises (x10 each) tried before a fit gives up on an iteration


def damped_step(J: np.ndarray, r: np.ndarray, scale: np.ndarray, mu: float) -> np.ndarray:
    """The step minimising |r + J p|^2 + (mu s_max)^2 |p / scale|^2 (unknowns in units of ``scale``; s_max of J scale).

    (Marquardt's scaling by the column norms was tried: a column that barely moves the hand
    then takes a step of its own size over a tiny norm, 1e9 rad; the unknowns' own scales,
    their finite-difference steps, keep the damping where the model's physics puts it.)
    """
    U, s, Vt = np.linalg.svd(J * scale, full_matrices=False)
    m = mu * s[0]
    return -scale * (Vt.T @ ((s / np.maximum(s**2 + m**2, 1e-300)) * (U.T @ r)))


def rms(e: np.ndarray) -> float:
    """RMS length [m] of 3-vectors (a flat array of their coordinates)."""
    return float(np.sqrt(3.0 * np.mean(np.square(e)))) if np.size(e) else float("nan")


class InputFit:
    """Levenberg-Marquardt on the model: the input whose predicted markers at ``t`` match given ones (NaN: not used).

    ``job(arm, context, u)`` returns a whole prediction's (times [s], hand and elbow [m] (T, 2, 3)).
    """

    def __init__(self, batch, job, t: np.ndarray, steps: np.ndarray, damping: float, say):
        self.batch, self.job, self.t, self.steps, self.damping, self.say = batch, job, t, steps, damping, say
        self.predictions = 0

    def dense(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The model's prediction under ``u`` (times, markers (T, 2, 3))."""
        self.predictions += 1
        return self.batch.map(self.job, [u])[0]

    def markers(self, u: np.ndarray) -> np.ndarray:
        """The model's markers (M, 2, 3) [m] at the frames under ``u`` (no camera errors)."""
        return _at(self.t, *self.dense(u))

    def _reported(self, dense, camera: CameraErrors | None, z) -> np.ndarray:
        times, markers = dense
        return _at(self.t, times, markers) if camera is None else camera.apply(self.t, times, markers, z)

    def _jacobian(self, u, z, at, used, camera) -> np.ndarray:
        n = self.steps.size
        live = np.flatnonzero(self.steps > 0)  # a part left out has no column
        shifted = self.batch.map(self.job, [u + self.steps[c] * np.eye(n)[c] for c in live])
        self.predictions += live.size
        J = np.zeros((int(used.sum()), n + (0 if camera is None else SIZE)))
        for c, dense in zip(live, shifted):
            J[:, c] = ((self._reported(dense, camera, z) - at) / self.steps[c])[used]
        return np.where(np.isfinite(J), J, 0.0)  # a failed column: that unknown is not moved

    def solve(self, wanted, noise: float, what: str, start=None, camera: CameraErrors | None = None):
        """(u, z, residual [m RMS per marker sample]) until the objective stops falling.

        ``start``: u to start from (default 0). With ``camera``, its whitened errors ``z`` are
        fitted too (from 0), against their prior: the objective is |markers - wanted|^2 +
        noise^2 |z|^2, ``noise`` [m] per axis.
        """
        used = np.isfinite(wanted)
        n = self.steps.size
        u = np.zeros(n) if start is None else np.array(start, dtype=float)
        z = np.zeros(0 if camera is None else SIZE)

        def residual(at, z):
            return np.concatenate([(at - wanted)[used], noise * z])

        scale = np.concatenate([self.steps, np.ones(z.size)])
        dense = self.dense(u)
        at = self._reported(dense, camera, z)
        r, mu = residual(at, z), self.damping
        for k in range(FIT_ITERATIONS):
            objective, data = float(r @ r), rms(r[: used.sum()])
            if data < noise:
                break
            J = self._jacobian(u, z, at, used, camera)
            if camera is not None:
                J[:, n:] = camera.columns(self.t, dense[0], dense[1], z)[used]
                J = np.vstack([J, np.hstack([np.zeros((z.size, n)), noise * np.eye(z.size)])])
            for _ in range(RAISES):  # raise the damping until the step lowers the objective
                step = damped_step(J, r, scale, mu)
                trial_u, trial_z = u + step[:n], z + step[n:]
                trial_dense = self.dense(trial_u)
                trial_at = self._reported(trial_dense, camera, trial_z)
                trial_r = residual(trial_at, trial_z)
                if np.all(np.isfinite(trial_r)) and float(trial_r @ trial_r) < objective:
                    break
                mu *= 10.0
            else:
                break
            u, z, dense, at, r = trial_u, trial_z, trial_dense, trial_at, trial_r
            mu = max(mu / 10.0, self.damping)
            self.say(f"  {what}, iteration {k + 1}: {1e3 * rms(r[: used.sum()]):.2f} mm RMS")
            if float(r @ r) > (1.0 - FIT_PROGRESS) * objective:
                break
        return u, z, rms(r[: used.sum()])


__all__ = ["InputFit", "damped_step", "rms"]
