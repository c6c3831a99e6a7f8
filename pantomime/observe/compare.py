"""The comparison pipeline: register, align in time, score, check against the prediction band.

:func:`compare` takes an observation, a predicted :class:`~pantomime.trajectory.Trajectory`
and optionally an :class:`~.ensemble.Ensemble`, and returns a :class:`Comparison` with
every figure the report shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..trajectory import Trajectory
from .ensemble import BAND_SIGMAS, Ensemble
from .errors import AlignmentError
from .observable import Observable, observable
from .registration import Registration, RigidTransform
from .scoring import ErrorSeries, compare_series, interpolate
from .time_alignment import TimeAlignment, cross_correlate, from_sync, rate_signal

INSIDE_FRACTION = 0.9  # [-] the observation "lies inside the band" if at least this share of samples does
DEFAULT_MAX_LAG = 5.0  # [s] cross-correlation search half-width


@dataclass(frozen=True)
class BandCheck:
    """Where the observation lies relative to the prediction band.

    Attributes:
        members: completed ensemble members; failed: members that failed.
        sigma: ensemble standard deviation at the compared samples, (N, k) [unit].
        measurement_sigma: 1-sigma measurement noise per component assumed [unit].
        inside_band: share of samples inside nominal +/- BAND_SIGMAS sigma, per component.
        inside_widened: same, band widened by the measurement noise (added in quadrature).
        inside_all: share of samples inside the widened band on every component.
    """

    members: int
    failed: int
    sigma: np.ndarray
    measurement_sigma: float
    inside_band: np.ndarray
    inside_widened: np.ndarray
    inside_all: float

    @property
    def inside(self) -> bool:
        """True if at least INSIDE_FRACTION of the samples lie in the widened band on every component."""
        return self.inside_all >= INSIDE_FRACTION


@dataclass(frozen=True)
class Comparison:
    """An observation scored against a prediction.

    Attributes:
        observable: the observation in comparable form (hand positions in frame i).
        trajectory: the prediction.
        transform: camera -> i transform used (identity when observed in i).
        registration: the landmark fit, when one was made.
        alignment: the time offset.
        errors: observed minus predicted at the observation's samples.
        predicted: the prediction at those samples, (N, k).
        band: the band check, when an ensemble was run.
        ensemble: the ensemble, when run.
    """

    observable: Observable
    trajectory: Trajectory
    transform: RigidTransform
    registration: Registration | None
    alignment: TimeAlignment
    errors: ErrorSeries
    predicted: np.ndarray
    band: BandCheck | None = None
    ensemble: Ensemble | None = None

    @property
    def observed(self) -> np.ndarray:
        """Observed values at the compared samples, (N, k) (hand: inertial frame [m])."""
        return self.predicted + self.errors.error


def align(
    obs: Observable,
    trajectory,
    sync: float | None,
    sync_set: float,
    offset: float | None,
    max_lag: float = DEFAULT_MAX_LAG,
) -> TimeAlignment:
    """Time offset: given, from a sync event, or by cross-correlation.

    The sync event is seen at observation time ``sync`` [s] and happens at set time
    ``sync_set`` [s]; the cross-correlation compares the rate of the observed components
    with the predicted ones.
    """
    if offset is not None:
        return TimeAlignment(float(offset), 0.0, "given")
    if sync is not None:
        return from_sync(sync, sync_set, obs.t)
    predicted = obs.predict(trajectory.hand, trajectory.euler)
    t_pred, s_pred = rate_signal(trajectory.t, predicted)
    t_obs, s_obs = rate_signal(obs.t, obs.observed)
    return cross_correlate(t_pred, s_pred, t_obs, s_obs, max_lag)


def band_check(obs: Observable, errors: ErrorSeries, ensemble: Ensemble, measurement_sigma: float) -> BandCheck:
    """Compare the errors with the ensemble's spread (see :class:`BandCheck`)."""
    members = np.array([obs.predict(h, e) for h, e in zip(ensemble.hand, ensemble.euler)])
    spread = members.std(axis=0, ddof=1) if ensemble.size > 1 else np.zeros(members.shape[1:])
    sigma = interpolate(ensemble.t, spread, errors.t)
    band = BAND_SIGMAS * sigma
    widened = BAND_SIGMAS * np.sqrt(sigma**2 + measurement_sigma**2)
    inside_band = np.abs(errors.error) <= band
    inside_widened = np.abs(errors.error) <= widened
    return BandCheck(
        ensemble.size,
        len(ensemble.failed),
        sigma,
        float(measurement_sigma),
        inside_band.mean(axis=0),
        inside_widened.mean(axis=0),
        float(inside_widened.all(axis=1).mean()),
    )


def compare(
    observation,
    trajectory,
    *,
    transform: RigidTransform | None = None,
    registration: Registration | None = None,
    sync_set: float | None = None,
    offset: float | None = None,
    max_lag: float = DEFAULT_MAX_LAG,
    ensemble: Ensemble | None = None,
    measurement_sigma: float | None = None,
) -> Comparison:
    """Register, align and score an observation against a prediction.

    Args:
        observation: a Hand-, Distance- or AngleObservation.
        trajectory: the prediction (set time axis).
        transform: camera -> i transform (or taken from ``registration``).
        registration: a landmark fit; its RMS sets the default measurement noise.
        sync_set: set time [s] of the sync event (default the prediction's first time).
        offset: a known offset (set time - observation time) [s]; skips the alignment.
        max_lag: cross-correlation search half-width [s].
        ensemble: member predictions for the band.
        measurement_sigma: 1-sigma observation noise per component [m or rad]; default
            the registration RMS / sqrt(3) (per axis) or 0.

    Returns:
        The :class:`Comparison`.
    """
    if transform is None and registration is not None:
        transform = registration.transform
    obs = observable(observation, transform)
    sync_set = float(trajectory.t[0]) if sync_set is None else sync_set
    alignment = align(obs, trajectory, observation.sync, sync_set, offset, max_lag)
    predicted_all = obs.predict(trajectory.hand, trajectory.euler)
    try:
        errors = compare_series(
            trajectory.t, predicted_all, alignment.to_set_time(obs.t), obs.observed, obs.names, obs.unit, wrap=obs.wrap
        )
    except ValueError as e:
        raise AlignmentError(f"{observation.source}: {e}") from None
    predicted = interpolate(trajectory.t, predicted_all, errors.t)
    band = None
    if ensemble is not None and ensemble.size > 0:
        if measurement_sigma is None:
            from_landmarks = registration is not None and obs.kind == "hand"
            measurement_sigma = registration.rms / np.sqrt(3) if registration is not None and from_landmarks else 0.0
        band = band_check(obs, errors, ensemble, measurement_sigma)
    return Comparison(
        obs,
        trajectory,
        transform or RigidTransform.identity(),
        registration,
        alignment,
        errors,
        predicted,
        band,
        ensemble,
    )
