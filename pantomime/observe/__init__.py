"""Observed versus predicted (issue 7): import a measured motion, align it, score the prediction.

Modules, one concept each: ``table`` (the CSV reader), ``video``, ``sonic``,
``angle_sensors`` (importers), ``load`` (any of them), ``registration`` and ``landmarks``
(camera frame -> inertial frame), ``time_alignment``, ``drive_log``, ``accelerometer``
(flight gravity), ``scoring`` (error figures), ``uncertainty`` and ``ensemble``
(prediction band), ``figures``, ``report``, ``compare`` (the pipeline), ``cli``.
"""

from .errors import AlignmentError, ObservationError, RegistrationError
from .load import load_observation
from .observation import AngleObservation, DistanceObservation, HandObservation
from .registration import Registration, RigidTransform, kabsch
from .time_alignment import TimeAlignment, cross_correlate, from_sync

__all__ = [
    "AlignmentError",
    "AngleObservation",
    "DistanceObservation",
    "HandObservation",
    "ObservationError",
    "Registration",
    "RegistrationError",
    "RigidTransform",
    "TimeAlignment",
    "cross_correlate",
    "from_sync",
    "kabsch",
    "load_observation",
]
