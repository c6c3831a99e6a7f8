"""What was observed: hand positions, a sonic range, or joint angles, versus time.

All three are frozen records in SI units with read-only arrays. Times are on the
*observation's* clock (video frame times, detector times); :mod:`.time_alignment`
relates them to the instruction set's time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ObservationError

INERTIAL_NAMES = ("inertial", "i", "shoulder", "world")  # names of the arm's frame i
ANGLE_NAMES = ("phi", "theta1", "psi", "theta2")  # the seed's angles, docs/frames.md


def is_inertial(frame: str) -> bool:
    """True if ``frame`` names the arm's inertial frame i (no registration needed)."""
    return frame.strip().lower() in INERTIAL_NAMES


def _freeze(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


@dataclass(frozen=True)
class HandObservation:
    """The hand point's position versus time (digitised video, two views combined).

    Attributes:
        t: observation times [s], strictly increasing, shape (N,).
        hand: hand position [m] in ``frame``, shape (N, 3).
        frame: frame of ``hand``: 'inertial' (the arm's frame i) or a lab frame such
            as 'camera', which needs a registration.
        source: file read (for reports).
        sync: observation time [s] of the sync event (the first frame of the drive
            stream), if the file or the command line declares one.
    """

    t: np.ndarray
    hand: np.ndarray
    frame: str
    source: str = ""
    sync: float | None = None

    def __post_init__(self):
        t = np.array(self.t, dtype=float)
        hand = np.array(self.hand, dtype=float)
        if t.ndim != 1 or hand.shape != (t.size, 3) or t.size < 2:
            raise ObservationError(
                f"need t (N,) and hand (N, 3) with N >= 2, got {t.shape}, {hand.shape}", self.source or None
            )
        if np.any(np.diff(t) <= 0):
            raise ObservationError("observation times must strictly increase", self.source or None)
        _freeze(t, hand)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "hand", hand)

    @property
    def kind(self) -> str:
        """'hand'."""
        return "hand"


@dataclass(frozen=True)
class DistanceObservation:
    """A sonic motion detector's range to the hand versus time.

    The detector at ``origin`` looks along the unit vector ``direction``; the reading is
    taken as the hand's distance along that direction, ``d = direction . (hand - origin)``,
    which holds while the hand stays near the beam axis.

    Attributes:
        t: observation times [s], shape (N,).
        distance: range [m], shape (N,).
        origin: detector position [m] in ``frame``, shape (3,).
        direction: unit vector of the beam in ``frame``, shape (3,).
        frame: frame of ``origin`` and ``direction``.
        source: file read.
        sync: observation time [s] of the sync event, if declared.
    """

    t: np.ndarray
    distance: np.ndarray
    origin: np.ndarray
    direction: np.ndarray
    frame: str
    source: str = ""
    sync: float | None = None

    def __post_init__(self):
        t = np.array(self.t, dtype=float)
        d = np.array(self.distance, dtype=float)
        origin = np.array(self.origin, dtype=float).reshape(3)
        direction = np.array(self.direction, dtype=float).reshape(3)
        norm = float(np.linalg.norm(direction))
        if not norm > 0:
            raise ObservationError("the beam direction is the zero vector", self.source or None)
        direction = direction / norm
        if t.ndim != 1 or d.shape != t.shape or t.size < 2:
            raise ObservationError("need t and distance of the same length N >= 2", self.source or None)
        _freeze(t, d, origin, direction)
        for name, value in (("t", t), ("distance", d), ("origin", origin), ("direction", direction)):
            object.__setattr__(self, name, value)

    @property
    def kind(self) -> str:
        """'distance'."""
        return "distance"


@dataclass(frozen=True)
class AngleObservation:
    """Joint angles from angle sensors versus time (no frame: they are the joints').

    Attributes:
        t: observation times [s], shape (N,).
        names: which of the seed's angles were measured (subset of ANGLE_NAMES).
        angles: [rad], shape (N, len(names)), same conventions as docs/frames.md.
        source: file read.
        sync: observation time [s] of the sync event, if declared.
    """

    t: np.ndarray
    names: tuple[str, ...]
    angles: np.ndarray
    source: str = ""
    sync: float | None = None

    def __post_init__(self):
        t = np.array(self.t, dtype=float)
        angles = np.array(self.angles, dtype=float).reshape(t.size, -1)
        if angles.shape[1] != len(self.names) or not set(self.names) <= set(ANGLE_NAMES):
            raise ObservationError(
                f"angle names {self.names} must be among {ANGLE_NAMES}, one per column", self.source or None
            )
        _freeze(t, angles)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def kind(self) -> str:
        """'angles'."""
        return "angles"
