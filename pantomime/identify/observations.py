"""The lab's runs as the fit sees them: registered markers on the set's clock, with their noise.

Each run of a manifest (:mod:`.manifest`) is read as ``pantomime compare`` reads an
observation (hand and elbow markers from .trc or .c3d, or a video CSV of the hand),
registered into the inertial frame with the landmarks' Kabsch fit (or a given transform),
and put on the set's clock by the sync event. Then:

- a **holds** run gives one :class:`HoldData` per window: the mean of the frames in it
  (markers lost in a frame are left out), its sigma (the per-frame noise over sqrt(n)),
  the servo angles held, and a start pose for the fit from the markers (inverse
  kinematics);
- a **motion** run gives a :class:`MotionData`: every frame inside the set's span; the
  frames before the stream (the arm at rest) give the start pose.

The registration's own uncertainty is kept (:class:`~.registration.RegistrationPrior`: the
Kabsch fit's covariance of a small rotation omega [rad] and translation tau [m], from the
goniometer's and the digitising's errors, :mod:`.registration`), and so is the sync's: the
first frame at or after the event is late by 0-1 frame, so the offset's prior is half a
frame late +/- one frame / sqrt(12).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..sensitivity.markers import MARKERS, marker_positions
from .errors import IdentifyError, ManifestError
from .manifest import Manifest, RunEntry
from .registration import registration_prior

if TYPE_CHECKING:  # the types only; the module stays light
    from ..physics.arm import Arm
    from .force_rows import ForceRows

DEFAULT_NOISE = 1e-3  # [m] per axis per frame when neither the manifest nor the frames say [E]
MIN_FRAMES = 5  # frames a hold's window needs (of each marker)
#: a window whose frames scatter more than this x the noise was not still (the arm swung): left out
#: (300 frames estimate a scatter to 4 %: a still arm is far below it)
STILL_RATIO = 1.5


@dataclass(frozen=True)
class HoldData:
    """One static hold.

    Attributes:
        label: run and window. lam: servo angles held [rad] (m,). gravity: [m/s^2] inertial (3,).
        markers: mean observed hand and elbow [m], inertial frame, (2, 3) (NaN: not seen).
        sigma: their 1-sigma [m], (2, 3). frames: frames averaged per marker (2,).
        q_start: a pose near it (from the markers), the arm's form. registration: its set-up's name.
        role: 'fit' or 'validate'. q_plan: the pose it was planned for (or q_start).
    """

    label: str
    lam: np.ndarray
    gravity: np.ndarray
    markers: np.ndarray
    sigma: np.ndarray
    frames: np.ndarray
    q_start: np.ndarray
    registration: str
    role: str = "fit"
    q_plan: np.ndarray | None = None


@dataclass(frozen=True)
class MotionData:
    """One driven motion.

    Attributes:
        label: the run's name. instructions: what was driven. gravity: its setting. servo: the model.
        t: (N,) set times [s] of the frames. markers: (N, 2, 3) [m], inertial, NaN where lost.
        sigma: 1-sigma per axis per frame [m]. q_start: the pose at rest before the stream.
        registration: the set-up's name. offset_mean, offset_sigma: the sync's lateness [s].
        role: 'fit' or 'validate'.
    """

    label: str
    instructions: object
    gravity: object
    servo: str
    t: np.ndarray
    markers: np.ndarray
    sigma: float
    q_start: np.ndarray
    registration: str
    offset_mean: float
    offset_sigma: float
    role: str = "fit"


@dataclass(frozen=True)
class LabData:
    """Everything the manifest's runs gave: holds, motions and the registrations.

    ``forces``: the force sensors' taut rows (:class:`~.force_rows.ForceRows`), fitted with
    the runs (``dataclasses.replace(data, forces=ForceRows.read(csv, arm))``), or None.
    """

    holds: tuple[HoldData, ...]
    motions: tuple[MotionData, ...]
    registrations: dict
    manifest: Manifest
    notes: tuple[str, ...] = ()
    forces: ForceRows | None = None

    def of_role(self, role: str) -> LabData:
        """The holds and motions of one role ('fit' or 'validate')."""
        return LabData(
            tuple(h for h in self.holds if h.role == role),
            tuple(m for m in self.motions if m.role == role),
            self.registrations,
            self.manifest,
            self.notes,
            self.forces,
        )


def _read_markers(entry: RunEntry) -> list[tuple[np.ndarray, np.ndarray]]:
    """[(camera times, positions (n, 3) [m] in the camera frame)] per marker of MARKERS (empty if absent)."""
    from ..observe.load import load_observation
    from ..observe.markers import is_marker_file, read_markers

    if entry.observed is None or not entry.observed.is_file():
        raise ManifestError(
            f"run {entry.name}: no observation file ({entry.observed or 'observed = ... not filled in'})",
            entry.observed,
            fix='record the run and give observed = "FILE" (.trc or .c3d with hand and elbow markers)',
        )
    if is_marker_file(entry.observed):
        out = []
        for marker in MARKERS:
            try:
                obs = read_markers(entry.observed, marker, "camera")
                out.append((np.asarray(obs.t), np.asarray(obs.hand)))
            except Exception:  # noqa: BLE001 - a marker not tracked in this file: the other still counts
                out.append((np.zeros(0), np.zeros((0, 3))))
        return out
    video = load_observation(entry.observed, "hand", None, "camera")
    return [(np.asarray(video.t), np.asarray(video.hand)), (np.zeros(0), np.zeros((0, 3)))]


def _commands(entry: RunEntry):
    from ..instructions import InstructionSet
    from ..observe.drive_log import read_drive_log

    if entry.drive_log is not None:
        log = read_drive_log(entry.drive_log)
        return log.as_sent(), log.start
    assert entry.set is not None  # read_manifest refuses a run with neither set nor drive_log
    instructions = InstructionSet.from_csv(entry.set)
    return instructions, float(instructions.t[0])


def pose_from_markers(arm: Arm, markers: np.ndarray, q_guess: np.ndarray) -> np.ndarray:
    """The pose whose hand and elbow best match ``markers`` (2, 3) [m] (NaN rows ignored), from ``q_guess``."""
    import pinocchio as pin

    from ..sensitivity.holds import marker_jacobian_at

    seen = np.all(np.isfinite(markers), axis=1)
    q = np.array(q_guess, dtype=float)
    for _ in range(30):
        r = (marker_positions(arm, q[None])[0] - markers)[seen].ravel()
        J = marker_jacobian_at(arm, q)[seen].reshape(-1, arm.nv)
        step = -np.linalg.lstsq(J, r, rcond=None)[0]
        q = pin.integrate(arm.model, q, step)
        if np.linalg.norm(step) < 1e-10:
            break
    return q


def _holds(entry, arm: Arm, instructions, series, offset, noise, notes: list) -> list[HoldData]:
    from ..physics.gravity import as_gravity

    gravity = as_gravity(entry.gravity)
    out = []
    for w, (a, b) in enumerate(entry.windows):
        means, sigmas, counts = np.full((2, 3), np.nan), np.full((2, 3), np.nan), np.zeros(2, dtype=int)
        swinging = False
        for k, (t, p) in enumerate(series):
            inside = (t + offset >= a) & (t + offset <= b)
            counts[k] = int(inside.sum())
            if counts[k] >= MIN_FRAMES:
                means[k] = p[inside].mean(axis=0)
                spread = float(np.sqrt(np.mean(p[inside].var(axis=0, ddof=1))))  # [m] per axis
                scatter = noise if noise is not None else spread
                sigmas[k] = scatter / np.sqrt(counts[k])
                swinging |= spread > STILL_RATIO * (noise or DEFAULT_NOISE)
        if swinging:
            notes.append(
                f"run {entry.name}: window {w + 1} ({a:g}-{b:g} s) left out: its frames scatter by more than "
                f"{STILL_RATIO:g} x the noise (the arm was not still: no stable rest pose there, or it was touched)"
            )
            continue
        if not np.isfinite(means[0]).all():
            raise ManifestError(
                f"run {entry.name}: window {w + 1} ({a:g}-{b:g} s) holds {counts[0]} hand frames, "
                f"fewer than {MIN_FRAMES}; check the sync and the windows",
                entry.observed,
            )
        lam = np.asarray(instructions.reorder(arm.muscle_names)((a + b) / 2), dtype=float)
        guess = arm.q_from_euler(np.array(entry.poses[w])) if entry.poses else arm.rest_q()
        out.append(
            HoldData(
                f"{entry.name}[{w + 1}]", lam, np.asarray(gravity((a + b) / 2), dtype=float), means, sigmas,
                counts, pose_from_markers(arm, means, guess), entry.registration, entry.role, guess,
            )
        )  # fmt: skip
    return out


def read_lab(manifest: Manifest, arm: Arm) -> LabData:
    """Read every run of ``manifest`` for ``arm`` (the nominal arm: its kinematics register the camera)."""
    registrations = {n: registration_prior(n, spec, arm) for n, spec in manifest.registrations.items()}
    holds: list[HoldData] = []
    motions: list[MotionData] = []
    notes: list[str] = []
    for entry in manifest.runs:
        reg = registrations[entry.registration]
        instructions, start = _commands(entry)
        raw = _read_markers(entry)
        if entry.offset is None and entry.sync is None:
            raise ManifestError(f"run {entry.name}: give sync (camera time of the stream's first frame) or offset",
                                manifest.path)  # fmt: skip
        offset = entry.offset if entry.offset is not None else start - entry.sync
        frame = float(np.median(np.diff(raw[0][0]))) if raw[0][0].size > 1 else 0.01
        series = [(t, reg.transform.apply(p) if p.size else p) for t, p in raw]
        if entry.kind == "holds":
            holds += _holds(entry, arm, instructions, series, offset, entry.noise, notes)
            continue
        motions.append(_motion(entry, arm, instructions, series, offset, frame, reg.name))
    if not holds and not motions:
        raise IdentifyError(f"{manifest.path}: no run gave data")
    return LabData(tuple(holds), tuple(motions), registrations, manifest, tuple(notes))


def _motion(entry, arm: Arm, instructions, series, offset, frame, registration) -> MotionData:
    t0, t1 = float(instructions.t[0]), float(instructions.duration)
    times = np.unique(np.concatenate([t + offset for t, _ in series if t.size]))
    inside = times[(times >= t0) & (times <= t1)]
    markers = np.full((inside.size, 2, 3), np.nan)
    before = np.full((2, 3), np.nan)
    scatter = []
    for k, (t, p) in enumerate(series):
        if not t.size:
            continue
        index = np.searchsorted(inside, t + offset)
        ok = (index < inside.size) & np.isclose(inside[np.minimum(index, inside.size - 1)], t + offset)
        markers[index[ok], k] = p[ok]
        still = t + offset < t0
        if still.sum() >= MIN_FRAMES:
            before[k] = p[still].mean(axis=0)
            scatter.append(p[still].var(axis=0, ddof=1))
    noise = entry.noise or (float(np.sqrt(np.mean(scatter))) if scatter else DEFAULT_NOISE)
    q_start = pose_from_markers(arm, before, arm.rest_q()) if np.isfinite(before[0]).all() else arm.rest_q()
    return MotionData(
        entry.name, instructions, entry.gravity, entry.servo, inside, markers, noise, q_start, registration,
        0.5 * frame, frame / np.sqrt(12.0), entry.role,
    )  # fmt: skip
