"""The identification's residuals and their Jacobian, in whitened coordinates.

Unknowns ``x = (xi, nu)``: theta = prior mean + L xi with the prior's factor L (so the
prior is xi ~ N(0, I), whatever its correlations), and the nuisances nu: each camera
set-up's registration error (omega [rad], tau [m]) = L_r nu_r, L_r the Cholesky factor
of its Kabsch covariance, and each motion's sync lateness dt = mean + sigma nu_t [s].
Residuals, each over its 1-sigma:

- a hold: ``m(q*(theta)) + omega x m + tau - observed``, hand and elbow (6), q* the rest pose
  (:func:`pantomime.sensitivity.holds.equilibrium`);
- a motion: the same at every frame, the markers predicted at the frame's time plus dt;
- a force sensor's row (``data.forces``, :mod:`.force_rows`): the model tension minus the one
  read, after the markers';
- the priors: ``x`` itself.

Jacobians: holds by the implicit function theorem (:func:`~pantomime.sensitivity.holds.hold_jacobians`),
motions along the columns of L by their variational equations, each motion a job of a
:class:`~pantomime.batch.Batch` (:mod:`pantomime.sensitivity.analytic`, the default: ~17 x
faster than finite differences on the 6 s 1 g reach and free of their truncation error,
``benchmarks/bench_sensitivity.py``) or by finite differences of whole predictions in it
(:mod:`pantomime.sensitivity.finite_differences`, ``motion_jacobian="finite-differences"``;
a motion that touches a stop always is, and under the servo model one whose cords go slack and
taut), the nuisances analytically (-[m]x, I, dm/dt), the force rows by forward differences in
theta (:meth:`~.force_rows.ForceRows.jacobian`: static tensions, 129 columns in ~30 ms). With
``linear`` set, the motions' markers are instead their tangent at the point
:meth:`Problem.linearize` was given (:mod:`.tangent`), residual and Jacobian alike; the
Jacobian of the last point is reused when the exact Jacobian is asked there again.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import PantomimeError
from ..sensitivity import analytic
from ..sensitivity.finite_differences import STEP_SIGMAS, jacobians, open_batch
from ..sensitivity.holds import Hold, equilibria, equilibrium, hold_jacobians, one_step_jacobians
from ..sensitivity.markers import marker_positions
from ..sensitivity.motion import Motion
from .tangent import MotionTangent

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

FAILED_RESIDUAL = 1e4  # [sigma] what a hold or motion that cannot be predicted at x contributes per value
#: [m] a hold's predicted marker this far from the observed one may be another rest pose than the
#: arm's: the rest pose from the pose seen is tried too (the fit's misfits near the optimum are < 1 mm)
OTHER_REST = 0.003
#: how the motions' Jacobians are computed (module docstring)
MOTION_JACOBIANS = ("analytic", "finite-differences")
#: [-] the motions' integrator tolerance. Their finite-difference columns (steps STEP_SIGMAS of the prior's
#: sigma, forward) differ from 1e-9's by 1e-4 (relative, Frobenius; 7e-4 at 1e-7), 270 x below the forward
#: differences' own truncation error (2.7 % against central ones), and the markers by 3e-6 of the camera's
#: sigma (seeded arm 3's planned 1 g excitation); the lab's synthetic runs are driven at 1e-8 too. A
#: prediction costs 0.65 x 1e-9's
MOTION_TOLERANCE = 1e-8


def _skew(p: np.ndarray) -> np.ndarray:
    """(..., 3, 3) cross-product matrices of (..., 3) vectors."""
    out = np.zeros((*p.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -p[..., 2], p[..., 1], -p[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = p[..., 2], -p[..., 1], p[..., 0]
    return out


class Problem:
    """Residuals ``r(x)`` and Jacobian of one identification (see the module docstring).

    Args:
        arm: the nominal arm (its files' values are the prior's mean).
        prior: a :class:`~pantomime.parameters.gaussian.Gaussian` over theta.
        data: the :class:`~.observations.LabData` to fit (role 'fit').
        workers: processes for the motions' predictions (default every core).
        one_step: model each hold by one Newton step from the pose seen
            (:func:`~pantomime.sensitivity.holds.one_step_jacobians`: defined far from the
            truth) instead of its rest pose; the fit starts so and ends without it.
        motion_jacobian: one of :data:`MOTION_JACOBIANS`.

    Use as a context manager (the motions' batch of workers).

    Raises:
        ValueError: an unknown ``motion_jacobian``.
    """

    def __init__(self, arm: Arm, prior, data, workers: int | None = None, one_step: bool = False,
                 motion_jacobian: str = "analytic"):  # fmt: skip
        if motion_jacobian not in MOTION_JACOBIANS:
            raise ValueError(f"motion Jacobian {motion_jacobian!r} unknown; choose from {MOTION_JACOBIANS}")
        self.motion_jacobian = motion_jacobian
        self.arm, self.prior, self.data = arm, prior, data
        self.one_step = one_step
        self.stiffness_theta: np.ndarray | None = None  # one_step: theta of the stiffness held fixed (None: K at theta)
        self.noise_scale = 1.0  # [-] data sigmas inflated by this (continuation from the prior: > 1)
        self.space = prior.space
        self.L = prior.factor()
        self.r = self.L.shape[1]
        self.registrations = list(data.registrations)
        self.reg_factor = {n: np.linalg.cholesky(data.registrations[n].covariance) for n in self.registrations}
        self.n = self.r + 6 * len(self.registrations) + len(data.motions)
        self.holds = [Hold(h.lam, h.gravity, h.q_start, h.label) for h in data.holds]
        self.motions = [
            Motion(m.instructions, m.gravity, m.t, m.servo, tol=MOTION_TOLERANCE, start=m.q_start, label=m.label)
            for m in data.motions
        ]
        self.batch = open_batch(arm, self.space, self.motions, workers) if self.motions else None
        self.linear = False  # the motions by their tangent (linearize) instead of predictions
        self.tangent: MotionTangent | None = None  # the motions' last Jacobian
        self.jacobians = 0  # Jacobians of the motions computed
        self.misfit = 0.0  # [sigma] the last tangent_misfit
        self._predicted: tuple[bytes, list] | None = None  # (xi, motions' markers) of the last prediction
        self._observed, self._sigma = self._stack_observations()
        self.forces = data.forces  # the force sensors' rows (after the markers' among the data rows), or None
        self.evaluations = 0

    def __enter__(self) -> Problem:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the workers."""
        if self.batch is not None:
            self.batch.close()
            self.batch = None

    # ------------------------------------------------------------------ coordinates
    def theta(self, x: np.ndarray) -> np.ndarray:
        """Theta of ``x`` (positive kinds clipped)."""
        return self.space.clip(self.prior.mean + self.L @ x[: self.r])

    def directions(self, x: np.ndarray) -> np.ndarray:
        """Theta's derivative in xi at ``x``, (n_theta, r): L, with the rows of parameters clipped there zero.

        A positive parameter below its floor (:meth:`~pantomime.parameters.space.ParameterSpace.clip`)
        is held at the floor, so the model does not move with it: a Jacobian along L there
        promised the data a change they never saw, and the fit's trust region shrank until
        it stopped (seeded arm 1: TRIlat's damping at 1.3 prior sigma below its floor, its
        draws stopped by ``xtol`` after 14-36 evaluations with a gradient of 11-27 left).
        """
        clipped = self.theta(x) > self.prior.mean + self.L @ x[: self.r]
        return np.where(clipped[:, None], 0.0, self.L)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds on x (n,) that keep the positive parameters of one coordinate above their floor.

        A positive parameter whose row of L has one entry (each damping and each segment's inertia
        scale, which no record correlates; the first of a correlated block) is at its floor at a
        bound on that coordinate. Below it the model holds still and the prior pulls back, so the
        optimum with the bound is the optimum without; but a solver without it stops at the kink
        the floor makes: seeded arm 1's posterior draws (TRIlat's damping at its floor) stopped
        with a gradient of 24 left, and with the bound with 0.6, 3.9 whitened units from the MAP
        instead of 1.4. :mod:`.posterior_draws` takes the bounds; the MAP fit keeps the clip
        alone (with bounds trust-region reflective scales the bounded coordinates by their
        distance to the bound, so every fit's path, and where a stopped one ends, would move).
        A parameter of several coordinates (a curve fitted with the cords and points) keeps the
        clip (:meth:`directions`). Unbounded: +-inf.
        """
        from ..parameters.space import MIN_FACTOR, POSITIVE_KINDS

        lower, upper = np.full(self.n, -np.inf), np.full(self.n, np.inf)
        nominal = self.space.nominal
        positive = np.isin(self.space.kinds, POSITIVE_KINDS) & (nominal > 0)
        for i in np.flatnonzero(positive):
            (columns,) = np.nonzero(self.L[i])
            if columns.size != 1:
                continue
            c = columns[0]
            at = (MIN_FACTOR * nominal[i] - self.prior.mean[i]) / self.L[i, c]
            if self.L[i, c] > 0:
                lower[c] = max(lower[c], at)
            else:
                upper[c] = min(upper[c], at)
        return lower, upper

    def nuisance(self, x: np.ndarray) -> tuple[dict, np.ndarray]:
        """({set-up: (omega [rad], tau [m])}, motions' dt [s]) of ``x``."""
        regs = {}
        for k, name in enumerate(self.registrations):
            v = self.reg_factor[name] @ x[self.r + 6 * k : self.r + 6 * k + 6]
            regs[name] = (v[:3], v[3:])
        start = self.r + 6 * len(self.registrations)
        dt = np.array([m.offset_mean + m.offset_sigma * x[start + j] for j, m in enumerate(self.data.motions)])
        return regs, dt

    # ------------------------------------------------------------------ observations
    def _stack_observations(self) -> tuple[np.ndarray, np.ndarray]:
        obs, sig = [], []
        for h in self.data.holds:
            obs.append(h.markers.ravel())
            sig.append(h.sigma.ravel())
        for m in self.data.motions:
            obs.append(m.markers.ravel())
            sig.append(np.full(m.markers.size, m.sigma))
        o = np.concatenate(obs) if obs else np.zeros(0)
        s = np.concatenate(sig) if sig else np.zeros(0)
        self.seen = np.isfinite(o) & np.isfinite(s) & (s > 0)
        return o[self.seen], s[self.seen]

    @property
    def data_size(self) -> int:
        """Number of data residuals (marker values seen, then the force sensors' rows)."""
        return int(self.seen.sum()) + (self.forces.size if self.forces is not None else 0)

    # ------------------------------------------------------------------ model
    def predict(self, x: np.ndarray) -> tuple[list, list]:
        """(hold markers (2, 3) or None, motion markers (N, 2, 3) or None) at ``x``, before the nuisances."""
        at = self.space.apply(self.arm, self.theta(x))
        holds = []
        if self.one_step and self.holds:
            seen = np.array([h.q_start for h in self.data.holds])
            HJ = one_step_jacobians(self.arm, self.space, self.theta(x), self.holds, seen, self.L[:, :0], np.ones(0),
                                    stiffness_theta=self.stiffness_theta)  # fmt: skip
            holds = list(HJ.markers)
        found = equilibria(at, self.holds) if not self.one_step else []
        rested = [i for i, f in enumerate(found) if not isinstance(f, PantomimeError)]
        poses = np.array([found[i][0] for i in rested]).reshape(-1, at.nq)
        rest_markers = dict(zip(rested, marker_positions(at, poses)))
        for i, (hold, f) in enumerate(zip(self.holds, found)):  # (an item replaced, none added)
            if i not in rest_markers:
                holds.append(self._restart(at, i))
                continue
            self.holds[i] = Hold(hold.lam, hold.gravity, f[0], hold.label)  # the next start: here
            markers = rest_markers[i]
            if np.nanmax(np.abs(markers - self.data.holds[i].markers)) > OTHER_REST:
                markers = self._nearer_rest(at, i, markers)
            holds.append(markers)
        if self.linear:
            return holds, self._linearized().predict(x[: self.r])
        return holds, self.predict_motions(x)

    def predict_motions(self, x: np.ndarray) -> list:
        """Motion markers (N, 2, 3) [m] or None (failed) predicted at ``x``, before the nuisances."""
        if not self.motions:
            return []
        if self._predicted is not None and self._predicted[0] == x[: self.r].tobytes():
            return self._predicted[1]
        from ..sensitivity.finite_differences import predict_many

        theta = self.theta(x)
        motions = predict_many(self.batch, self.space, [(j, theta) for j in range(len(self.motions))])
        motions = [None if isinstance(m, str) else m for m in motions]
        self._predicted = (x[: self.r].tobytes(), motions)
        return motions

    def linearize(self, x: np.ndarray) -> None:
        """Model the motions by their tangent at ``x`` (their Jacobian there) until ``linear`` is unset."""
        self._tangent_at(x)
        self.linear = True

    def tangent_misfit(self, x: np.ndarray) -> float:
        """Norm [sigma] over the motions' values of their predicted markers at ``x`` against the tangent.

        Infinite when a motion cannot be predicted at ``x``.
        """
        sigma = [self.noise_scale * m.sigma for m in self.data.motions]
        markers = self.predict_motions(x)
        failed = any(m is None for m in markers)
        self.misfit = np.inf if failed else self._linearized().misfit(x[: self.r], markers, sigma)
        return self.misfit

    def _linearized(self) -> MotionTangent:
        """The tangent :meth:`linearize` took."""
        if self.tangent is None:
            raise RuntimeError("the motions' tangent is used before Problem.linearize was called")
        return self.tangent

    def _tangent_at(self, x: np.ndarray) -> MotionTangent:
        """The motions' Jacobian at ``x`` (``motion_jacobian``; reused when the last one was taken there)."""
        if self.tangent is None or not self.tangent.at(x[: self.r]):
            theta, steps = self.theta(x), np.full(self.r, STEP_SIGMAS)
            compute = analytic.jacobians if self.motion_jacobian == "analytic" else jacobians
            MJ = compute(self.batch, self.space, theta, self.motions, steps, directions=self.directions(x))
            self.tangent = MotionTangent(x[: self.r], [mj.markers for mj in MJ], [mj.jacobian for mj in MJ])
            self._predicted = (x[: self.r].tobytes(), [mj.markers for mj in MJ])
            self.jacobians += 1
        return self.tangent

    def state_events(self, x: np.ndarray) -> list[tuple[str, ...]]:
        """Per motion, its state events at ``x``: cords going slack and taut, a bone stop touched (none: ``()``).

        From one integration of each motion's sensitivity along a null direction (about a prediction's
        cost), whichever way the Jacobians are computed.
        """
        theta, none = self.theta(x), np.zeros((self.space.size, 1))  # one null column: S stays 0
        out = []
        for m in self.motions:
            try:
                out.append(analytic.integrate_sensitivity(self.arm, self.space, theta, m, none).events)
            except PantomimeError as e:  # the slopes' test (fit._kinked_motions) then decides
                out.append((f"its sensitivity could not be integrated ({e})",))
        return out

    def unpredicted(self, x: np.ndarray) -> list[str]:
        """Labels of the runs the model cannot predict at ``x`` (a hold without a rest pose, a failed motion)."""
        holds, motions = self.predict(x)
        runs = list(self.data.holds) + list(self.data.motions)
        return [run.label for run, m in zip(runs, list(holds) + list(motions)) if m is None]

    def _nearer_rest(self, at, i: int, markers: np.ndarray) -> np.ndarray:
        """Hold ``i``'s rest pose from the pose seen, if its markers are nearer the observed ones than ``markers``.

        The fit starts each hold's Newton from its last rest pose; that can follow a rest pose
        of another basin (216 mm from the one seen, seen on a seeded arm) while the arm's
        nearest rest is the one observed.
        """
        d = self.data.holds[i]
        try:
            q, _ = equilibrium(at, Hold(d.lam, d.gravity, d.q_start, d.label))
        except PantomimeError:
            return markers
        seen = marker_positions(at, q[None])[0]
        if np.nanmax(np.abs(seen - d.markers)) < np.nanmax(np.abs(markers - d.markers)):
            self.holds[i] = Hold(d.lam, d.gravity, q, d.label)
            return seen
        return markers

    def _restart(self, at, i: int):
        """Markers of hold ``i`` from the observed pose, else the planned one (None if neither has a rest pose)."""
        d = self.data.holds[i]
        for start in (d.q_start, d.q_plan):
            if start is None:
                continue
            try:
                q, _ = equilibrium(at, Hold(d.lam, d.gravity, start, d.label))
            except PantomimeError:
                continue
            self.holds[i] = Hold(d.lam, d.gravity, q, d.label)
            return marker_positions(at, q[None])[0]
        return None

    def residual(self, x: np.ndarray, predicted=None) -> np.ndarray:
        """Normalized data residuals (values seen) and then ``x`` (the priors)."""
        self.evaluations += 1
        holds, motions = predicted if predicted is not None else self.predict(x)
        regs, dt = self.nuisance(x)
        values = []
        for h, m in zip(self.data.holds, holds):
            values.append(self._apply_registration(m, regs[h.registration]) if m is not None else None)
        for j, (d, m) in enumerate(zip(self.data.motions, motions)):
            if m is None:
                values.append(None)
                continue
            rate = np.gradient(m, d.t, axis=0)  # [m/s] for the sync's lateness
            values.append(self._apply_registration(m + dt[j] * rate, regs[d.registration]))
        sizes = [h.markers.size for h in self.data.holds] + [d.markers.size for d in self.data.motions]
        flat = np.concatenate(
            [v.ravel() if v is not None else np.full(n, np.nan) for v, n in zip(values, sizes)]
        ) if sizes else np.zeros(0)  # fmt: skip
        model = flat[self.seen]
        r = (model - self._observed) / (self.noise_scale * self._sigma)
        r = np.where(np.isfinite(r), r, FAILED_RESIDUAL)
        if self.forces is not None:
            forces = self.forces.residual(self.space.apply(self.arm, self.theta(x))) / self.noise_scale
            r = np.concatenate([r, forces])
        return np.concatenate([r, x])

    @staticmethod
    def _apply_registration(markers: np.ndarray, reg) -> np.ndarray:
        omega, tau = reg
        return markers + np.cross(omega, markers) + tau

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(residual)/dx, (data size + n, n)."""
        theta, L = self.theta(x), self.directions(x)
        regs, dt = self.nuisance(x)
        blocks = []
        if self.holds and self.one_step:
            seen = np.array([h.q_start for h in self.data.holds])
            HJ = one_step_jacobians(self.arm, self.space, theta, self.holds, seen, L, np.ones(self.r),
                                    stiffness_theta=self.stiffness_theta)  # fmt: skip
            for i, h in enumerate(self.data.holds):
                blocks.append(self._rows(HJ.markers[i], HJ.jacobian[i], h.registration, regs, None))
        elif self.holds:
            HJ = hold_jacobians(self.arm, self.space, theta, self.holds, L, np.ones(self.r), skip_failed=True)
            for i, h in enumerate(self.data.holds):
                blocks.append(self._rows(HJ.markers[i], HJ.jacobian[i], h.registration, regs, None))
                self.holds[i] = Hold(h.lam, h.gravity, HJ.q[i], h.label)
        if self.motions:
            tangent = self._linearized() if self.linear else self._tangent_at(x)
            markers = tangent.predict(x[: self.r]) if self.linear else tangent.markers
            for j, (d, m, dm) in enumerate(zip(self.data.motions, markers, tangent.jacobian)):
                rate = np.gradient(m, d.t, axis=0)  # the residual's markers are m + dt rate, rate m's gradient:
                late = dm + dt[j] * np.gradient(dm, d.t, axis=0)  # so are their slopes (both linear in m)
                blocks.append(self._rows(m + dt[j] * rate, late, d.registration, regs, (j, rate)))
        J = np.concatenate([b.reshape(-1, self.n) for b in blocks])[self.seen] if blocks else np.zeros((0, self.n))
        J = np.nan_to_num(J / (self.noise_scale * self._sigma[:, None]))
        if self.forces is not None:
            forces = np.zeros((self.forces.size, self.n))
            forces[:, : self.r] = self.forces.jacobian(self.space, self.arm, theta) @ L / self.noise_scale
            J = np.vstack([J, forces])
        return np.vstack([J, np.eye(self.n)])

    def _rows(self, markers, dm_dxi, registration, regs, motion) -> np.ndarray:
        """(..., 3, n) rows of one hold or motion: xi columns, its set-up's columns, its dt column."""
        omega, _ = regs[registration]
        rows = np.zeros((*markers.shape, self.n))
        rows[..., : self.r] = dm_dxi + np.einsum("ij,...jr->...ir", _skew(omega), dm_dxi)
        k = self.registrations.index(registration)
        start = self.r + 6 * k
        local = np.concatenate([-_skew(markers), np.broadcast_to(np.eye(3), (*markers.shape, 3))], axis=-1)
        rows[..., start : start + 6] = local @ self.reg_factor[registration]
        if motion is not None:
            j, rate = motion
            m = self.data.motions[j]
            rows[..., self.r + 6 * len(self.registrations) + j] = m.offset_sigma * (rate + np.cross(omega, rate))
        return rows
