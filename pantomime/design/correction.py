"""Lab iteration: correct a set from its observed motion on the arm (iterative learning control).

The seed's trial and error, automated. A set is driven on the real arm and its hand (and
elbow) observed; the tracking error ``observed hand - target hand`` (inertial frame [m])
is what the model got wrong. The arm is taken to be the model driven with a disturbed
input, ``markers_arm(set) = markers_model(set + B d)``, in two parts the model's physics
suggests (:data:`PARTS`; the first alone unless told, :data:`DEFAULT_PARTS`):

- a **horn-angle offset per muscle** (12 numbers, [rad]): what a cord length or path error
  does (a millimetre of path is 2 N of tension at the cords' working strain, and a cord
  that is slack on the arm is a longer cord in the model);
- a **joint-torque correction** ``delta_tau(t)`` [N m] (``parts`` with "torques"), piecewise linear between knots
  every :data:`KNOT_SPACING` s, 4 numbers a knot, the first knot included: what varies along
  the motion (path points move the length error with the pose; inertia, damping); each
  becomes horn angles along the model's prediction of the set, tensions through the moment
  arms' weighted pseudo-inverse (a slack muscle barely moves, :data:`SLACK_WEIGHT`), then
  ``delta_lambda = delta_f / (k r)`` (k the tubing's slope at the predicted tension, r the
  horn radius).

Two fits on the model alone, each damped Gauss-Newton (Levenberg-Marquardt, the unknowns
in units of their finite-difference steps, the damping relative to the Jacobian's largest
singular value and raised until the residual falls, the Jacobian by
forward differences of whole predictions on every core and recomputed each iteration):
``u_obs``, the input under which the model does what was observed (hand and elbow), with
the camera's own errors (its registration's translation and its clock, the rotation too
with ``fit_rotation``: :mod:`pantomime.design.camera_errors`), and ``u_tgt``, the input
under which it follows the target (zero for a set the model already tracks). The
corrected set is ``set + B (u_tgt - u_obs)``: on the arm that is the model under
``u_tgt``, the target. Only a share of the step is taken (:data:`GAIN`), so a trial's misjudged disturbance
is averaged with the next ones'. How much it should improve: to the observation fit's
residual (the camera's noise and what the disturbance cannot represent) combined with the
target fit's and the share of the error not taken. The disturbance depends a little on
the motion, so each trial sharpens it: drive the corrected set, observe, correct again.
A trial observed to track worse than the best one so far, beyond what the camera's noise
makes of two RMS (:func:`worse_than_best`; the camera and its registration error stay put
between trials, so they are common to both), is undone: the next set goes :data:`BACK_OFF`
of the way back to the best set, without a fit, and every later step takes :data:`BACK_OFF`
of the gain (a backtracking line search with a trust region on the observed tracking, the one
measure of the arm a lab has; :attr:`Learning.step_scale`). Where the registration's error dominates
the observation (seed 7: 3.2 mm observed at 1.3 mm true), the fit takes it for the arm's
and the loop walked off, 1.34 -> 1.92 -> 2.43 -> 6.56 mm, while the observed tracking rose
3.18 -> 3.49 mm: with the rule 1.34, 1.92, 1.57, 1.93 mm (docs/design.md, "Lab iteration").

(A single Gauss-Newton step on the observed error with the model's Jacobian at the driven
set was tried first: on the synthetic lab's arms, 100-300 mm from the model with cords
slack, it made the tracking worse, 151 -> 258 mm: the model's sensitivities at its own
motion are not the arm's. The fits linearise where the arm actually went. The torques at
0.5 s knots with the camera's errors fitted: 52 more unknowns that trade with the
registration's rotation, and the loop walked off, 2.8 -> 2.1 -> 5.7 -> 15 mm; the offsets
alone, 2.8 -> 0.8 mm: docs/design.md, "Lab iteration".)

The loop is as good as the camera's registration: a rotation about the shoulder is what the
arm itself can do, so what the landmarks leave of it stays in the corrected motion. Start
from an identified arm and the identification's registration of the same camera
(:func:`pantomime.identify.camera_registration.identified_camera`).

With the synthetic lab (:mod:`pantomime.identify.lab`) the loop runs without hardware
(:mod:`pantomime.identify.lab_iteration`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .camera_errors import CameraErrors, describe
from .correction_fit import InputFit
from .correction_fit import rms as _rms

KNOT_SPACING = 0.5  # [s] between torque-correction knots (the refinement's)
SLACK_WEIGHT = 0.05  # [N] a muscle at zero tension still shares this much of a correction
TORQUE_STEP = 1e-2  # [N m] forward-difference step of a knot torque: ~mm at the hand, far above the integrator
OFFSET_STEP = 2e-3  # [rad] forward-difference step of a horn offset: 50 um of cord, ~0.1 N of tension
DAMPING = 1e-3  # [-] Levenberg-Marquardt damping (scaled columns) to start with and at least
TOLERANCE = 1e-8  # [-] integrator tolerance of the model's predictions: ~1 um at the hand, 1e-3 of a step's effect
PREDICTION_RATE = 500.0  # [Hz] model samples (the set's 50 Hz samples are among them)
PARTS = ("offsets", "torques")  # the disturbance's parts (module docstring); a part left out is held at zero
#: the parts fitted unless told: the offsets alone (with the camera's errors fitted, the torques
#: trade with the registration's rotation and the loop walks off: docs/design.md, "Lab iteration")
DEFAULT_PARTS = ("offsets",)
#: [-] share of each correction taken. Measured on identified arms (docs/design.md, "Lab
#: iteration"): at 1 a fit that explains the observation to the noise can still give a
#: disturbance that does not carry to the next motion (seed 5: 3.7 -> 6.7 -> 7.9 mm); at 0.7
#: none walked off (seed 5: 2.5, 2.0, 2.2 mm; seed 3: 1.3, 0.9, 0.9 mm); 0.5 is slower
GAIN = 0.7
#: [-] a trial observed worse than the best so far is undone: the next set goes back this share of
#: the way to the best one (a backtracking line search on the observed tracking; docs/design.md)
BACK_OFF = 0.5
#: [-] how many standard deviations of the camera's noise in the observed RMS make a trial "worse"
WORSE_SIGMAS = 2.0
SETTLE = 5.0  # [s] an arm with no rest pose near the rest pose is let settle this long (damped: ~1 s to rest)


@dataclass(frozen=True)
class Observed:
    """A driven set's observed markers on the set's clock.

    Attributes:
        t: set times [s] of the frames, (M,). hand: (M, 3) [m], inertial frame, NaN where lost.
        elbow: (M, 3) [m] likewise, or None when not tracked.
        noise: 1 sigma per axis per frame [m]. label: where it came from.
        camera: the priors of the camera's registration and clock errors, fitted with the
            disturbance (:mod:`pantomime.design.camera_errors`); None: taken as exact.
    """

    t: np.ndarray
    hand: np.ndarray
    elbow: np.ndarray | None = None
    noise: float = 1e-3
    label: str = ""
    camera: CameraErrors | None = None


@dataclass(frozen=True)
class Learning:
    """What the iteration has learnt, carried from trial to trial (the basis stays the base set's).

    Attributes:
        base: the first set driven (the basis B is built along the model's prediction of it).
        knot_spacing: [s]. input: the correction p of the set to drive next (base + B p).
        disturbance: the input disturbance d last fitted (None before the first trial).
        target_input: u_tgt, the input under which the model follows the target.
        target_rms: how well it does [m RMS].
        best_input: the input of the trial observed to track best so far (None: none yet).
        best_rms: that trial's observed tracking [m RMS] (:func:`worse_than_best`).
        step_scale: [-] the gain's scale, :data:`BACK_OFF` times each back-off so far (a trust region:
            a fit whose step made a trial worse is trusted less after it).
    """

    base: Any
    knot_spacing: float
    input: np.ndarray
    disturbance: np.ndarray | None
    target_input: np.ndarray | None
    target_rms: float = float("nan")
    best_input: np.ndarray | None = None
    best_rms: float = float("inf")
    step_scale: float = 1.0


@dataclass(frozen=True)
class Correction:
    """One lab iteration's result.

    Attributes:
        instructions: the corrected set. base: the set that was driven.
        offsets: horn-angle offsets per muscle [rad] (m,) added. knots: knot times [s] (K,).
        torque: the torque correction at the knots [N m] (K, nv).
        observed_rms: the observed tracking error [m RMS] (frames inside the target's span).
        predicted_rms: what the corrected set should leave [m RMS] (module docstring).
        model_rms: the model's own tracking of the driven set [m RMS].
        explained_rms: how far the model under ``u_obs`` stays from the observed hand and elbow [m RMS].
        frames: observed frames used. predictions: model predictions run.
        range_clipped: muscles whose corrected horn angles were clipped to the servo's range.
        learning: what to carry to the next trial's correction.
        camera, camera_fit: the observation's camera-error priors and their whitened fit (None: not fitted).
        backed_off: the trial was observed worse than the best so far (:func:`worse_than_best`), so the
            corrected set is :data:`BACK_OFF` of the way back to the best one, without a fit.
        floor: [m RMS] the registration rotation's stated uncertainty at the hand (:func:`registration_floor`).
    """

    instructions: Any
    base: Any
    offsets: np.ndarray
    knots: np.ndarray
    torque: np.ndarray
    observed_rms: float
    predicted_rms: float
    model_rms: float
    explained_rms: float
    frames: int
    predictions: int
    range_clipped: tuple[str, ...] = ()
    learning: Learning | None = None
    camera: CameraErrors | None = None
    camera_fit: np.ndarray | None = None
    backed_off: bool = False
    floor: float = 0.0

    def summary(self) -> str:
        """One line for a report."""
        clipped = f"; clipped to the servo range: {', '.join(self.range_clipped)}" if self.range_clipped else ""
        if self.backed_off and self.learning is not None:
            return (
                f"observed tracking {1e3 * self.observed_rms:.2f} mm RMS ({self.frames} frames): worse than the best "
                f"trial's {1e3 * self.learning.best_rms:.2f} mm beyond the camera's noise, so the corrected set goes "
                f"{BACK_OFF:g} of the way back to the best set (no fit){clipped}"
            )
        return (
            f"observed tracking {1e3 * self.observed_rms:.2f} mm RMS ({self.frames} frames); corrected, it should "
            f"be {1e3 * self.predicted_rms:.2f} mm (the model under the fitted disturbance explains the observation "
            f"to {1e3 * self.explained_rms:.2f} mm; {self.predictions} model predictions)"
            f"{describe(self.camera, self.camera_fit)}; the registration's stated uncertainty leaves "
            f"{1e3 * self.floor:.2f} mm at the hand{clipped}"
        )


def knots_of(t0: float, t1: float, spacing: float = KNOT_SPACING) -> np.ndarray:
    """Knot times [s]: every ``spacing`` from t0, and t1."""
    knots = np.arange(t0, t1 + 1e-9, spacing)
    return knots if knots[-1] >= t1 - 1e-9 else np.append(knots, t1)


def _hat(t: np.ndarray, knots: np.ndarray) -> np.ndarray:
    eye = np.eye(knots.size)
    return np.column_stack([np.interp(t, knots, eye[k]) for k in range(knots.size)])


def still_pose(arm, instructions, gravity) -> np.ndarray:
    """Where the set's first commands hold ``arm`` still, as the lab starts: the arm let go and come to rest.

    The equilibrium near the rest pose (Newton); where there is none near it, the arm is let
    settle under the held first commands for :data:`SETTLE` s and the equilibrium sought from
    there; an arm that settles against a bone stop (no free equilibrium) starts where it settled.
    """
    from ..errors import StaticsError
    from ..instructions import InstructionSet
    from ..sensitivity.motion import Motion, start_pose
    from ..simulation import simulate

    t0 = float(instructions.t[0])
    try:
        return start_pose(arm, Motion(instructions, gravity, np.array([t0]), start=arm.rest_q()))
    except StaticsError:
        pass
    first = instructions.values[0]
    held = InstructionSet(np.array([t0, t0 + SETTLE]), instructions.names, np.vstack([first, first]), "linear")
    settled = simulate(arm, held, gravity, tol=1e-7, sample_rate=10.0, check_start=False).q[-1]
    try:
        return start_pose(arm, Motion(instructions, gravity, np.array([t0]), start=settled))
    except StaticsError:
        return settled


def _predict(arm, instructions, gravity, servo: str):
    from ..simulation import simulate

    q0 = still_pose(arm, instructions, gravity)
    return simulate(
        arm,
        instructions,
        gravity,
        tol=TOLERANCE,
        servo=servo,
        sample_rate=PREDICTION_RATE,
        q0=q0,
        duration=float(instructions.duration - instructions.t[0]) + 1.0 / PREDICTION_RATE,
        check_start=False,
    )


def correction_basis(
    arm, instructions, gravity, servo: str, knots: np.ndarray, parts=PARTS
) -> tuple[np.ndarray, np.ndarray]:
    """(B (N, m, m + K nv), steps): horn angles [rad] at each set sample per unknown (module docstring).

    Unknowns: m horn offsets [rad], then K knots x nv torques [N m]; ``steps`` their
    finite-difference steps.
    """
    from ..physics.statics import moment_arms

    trajectory = _predict(arm, instructions, gravity, servo)
    layer = arm.muscles
    index = np.clip(np.searchsorted(trajectory.t, instructions.t - 1e-9), 0, len(trajectory.t) - 1)
    hat = _hat(instructions.t, knots)
    nv, m = arm.nv, len(arm.muscle_names)
    B = np.zeros((instructions.t.size, m, m + knots.size * nv))
    B[:, :, :m] = np.eye(m)
    for k, i in enumerate(index):
        A = moment_arms(arm, trajectory.q[i])
        f = np.maximum(trajectory.tension[i], 0.0) + SLACK_WEIGHT  # a slack cord: the tubing's slope as it tightens
        share = np.diag(f) @ A.T @ np.linalg.inv(A @ np.diag(f) @ A.T)  # (m, nv): tension change per torque change
        slope = layer.elastic_stiffness(layer.stretch_for_force(f))  # [N/m] the tubing at the tension it carries
        per_torque = share / (slope * layer.horn_radius)[:, None]  # [rad per N m]
        B[k, :, m:] = np.einsum("j,mv->mjv", hat[k], per_torque).reshape(m, -1)
    steps = np.concatenate([np.full(m, OFFSET_STEP), np.full(knots.size * nv, TORQUE_STEP)])
    keep = np.concatenate([np.full(m, "offsets" in parts), np.full(knots.size * nv, "torques" in parts)])
    return B * keep, np.where(keep, steps, 0.0)


@dataclass(frozen=True)
class _Trial:
    """What a worker needs to predict a corrected set (picklable, sent once)."""

    instructions: Any
    basis: np.ndarray
    gravity: Any
    servo: str
    t: np.ndarray

    def commands(self, arm, p: np.ndarray):
        from ..instructions import InstructionSet

        ins = self.instructions.reorder(arm.muscle_names)
        values = ins.values + self.basis @ p
        return InstructionSet(ins.t, ins.names, values, ins.interpolation, source=ins.source)

    def markers(self, arm, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(times [s] (T,), the model's hand and elbow [m] (T, 2, 3)) of its prediction under ``p`` (NaN if it fails).

        The whole prediction at :data:`PREDICTION_RATE`, so a fit can read it at frames shifted by the clock's offset.
        """
        from ..errors import PantomimeError
        from ..sensitivity.motion import marker_positions

        try:
            trajectory = _predict(arm, self.commands(arm, p), self.gravity, self.servo)
        except PantomimeError:
            return self.t, np.full((self.t.size, 2, 3), np.nan)
        return trajectory.t, marker_positions(arm, trajectory.q).reshape(len(trajectory.t), 2, 3)


def _markers_job(arm, trial: _Trial, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return trial.markers(arm, p)


def _wanted(observed: Observed, target_t: np.ndarray, target_hand: np.ndarray):
    """(frame times inside the target's span, observed markers (M, 2, 3) NaN where lost, target there, frames seen).

    Raises DesignError: fewer than 2 frames with the hand seen in the target's span.
    """
    from ..errors import DesignError

    inside = (observed.t >= target_t[0]) & (observed.t <= target_t[-1])
    t = observed.t[inside]
    seen = np.full((t.size, 2, 3), np.nan)
    seen[:, 0] = observed.hand[inside]
    if observed.elbow is not None:
        seen[:, 1] = observed.elbow[inside]
    frames = int(np.all(np.isfinite(seen[:, 0]), axis=1).sum())
    if frames < 2:
        raise DesignError(
            f"{observed.label or 'the observation'}: fewer than 2 frames with the hand seen inside the "
            f"target's span {target_t[0]:g}-{target_t[-1]:g} s; check the sync and the target"
        )
    target = np.full((t.size, 2, 3), np.nan)
    target[:, 0] = np.column_stack([np.interp(t, target_t, target_hand[:, a]) for a in range(3)])
    return t, seen, target, frames


def correct(
    arm,
    instructions,
    gravity,
    target_t: np.ndarray,
    target_hand: np.ndarray,
    observed: Observed,
    *,
    servo: str = "ideal",
    damping: float = DAMPING,
    knot_spacing: float = KNOT_SPACING,
    parts=DEFAULT_PARTS,
    gain: float = GAIN,
    workers: int | None = None,
    learning: Learning | None = None,
    say: Callable[[str], None] = lambda text: None,
) -> Correction:
    """The corrected set from one observed trial (module docstring).

    Args:
        arm: the model (nominal or identified) whose physics steers the correction.
        instructions: the set that was driven. gravity, servo: as it was driven.
        target_t, target_hand: the target hand [s], [m] (inertial frame).
        observed: the trial's observed markers on the set's clock.
        damping: Levenberg-Marquardt's starting damping. knot_spacing: [s]. workers: processes.
        parts: the disturbance's parts, of :data:`PARTS`. gain: share of the step taken (1: all; :data:`GAIN`).
        learning: the last correction's :attr:`Correction.learning` (None for the first trial):
            the basis stays the first set's, the disturbance fit starts from the last one.

    Raises DesignError: fewer than 2 frames with the hand seen in the target's span; the model's prediction fails.
    """
    from ..errors import DesignError

    instructions = instructions.reorder(arm.muscle_names)
    t, seen, target, frames = _wanted(observed, np.asarray(target_t, float), np.asarray(target_hand, float))
    observed_rms = _rms((seen[:, 0] - target[:, 0])[np.all(np.isfinite(seen[:, 0]), axis=1)].ravel())
    base = instructions if learning is None else learning.base.reorder(arm.muscle_names)
    spacing = knot_spacing if learning is None else learning.knot_spacing
    knots = knots_of(float(base.t[0]), float(base.t[-1]), spacing)
    B, steps = correction_basis(arm, base, gravity, servo, knots, parts)
    trial = _Trial(base, B, gravity, servo, t)
    p = np.zeros(steps.size) if learning is None else learning.input
    if learning is not None and not _same_set(trial.commands(arm, p), instructions):
        raise DesignError(DRIVEN_ANOTHER_SET)
    m = len(arm.muscle_names)
    if learning is not None and learning.best_input is not None:
        if worse_than_best(observed_rms, learning.best_rms, observed.noise, frames):
            return _backed_off(arm, instructions, trial, knots, p, learning, observed_rms, frames, observed.camera)
    live = int(np.count_nonzero(steps))
    say(f"disturbance: {live} unknowns ({', '.join(parts)}); {live + 1} predictions a Jacobian")
    fit, model_rms, u_tgt, tgt_rms, u_obs, z, explained = _fits(
        arm, workers, trial, steps, damping, say, p, seen, target, observed, learning
    )
    d = u_obs - p
    floor = registration_floor(observed.camera, seen[:, 0])
    step_scale = 1.0 if learning is None else learning.step_scale
    gain = gain * step_scale  # halved by each back-off so far
    p_next = p + gain * (u_tgt - u_obs)  # = u_tgt - d at gain 1
    corrected, clipped = _clipped(arm, trial.commands(arm, p_next))
    best_input, best_rms = _best_so_far(learning, p, observed_rms)
    return Correction(
        corrected,
        instructions,
        p_next[:m],
        knots,
        p_next[m:].reshape(knots.size, arm.nv),
        observed_rms,
        float(np.sqrt(explained**2 + tgt_rms**2 + ((1.0 - gain) * observed_rms) ** 2)),  # the share not taken stays
        model_rms,
        explained,
        frames,
        fit.predictions,
        clipped,
        Learning(base, spacing, p_next, d, u_tgt, tgt_rms, best_input, best_rms, step_scale),
        observed.camera,
        None if observed.camera is None else z,
        floor=floor,
    )


DRIVEN_ANOTHER_SET = (
    "the driven set is not the one the last correction made (base + its input): give the "
    "observation of that set, or start again without the learning state"
)


def _best_so_far(learning: Learning | None, p: np.ndarray, observed_rms: float):
    """(input, observed RMS [m]) of the best trial so far, this one (input ``p``) included."""
    if learning is not None and learning.best_rms <= observed_rms:
        return learning.best_input, learning.best_rms
    return p, observed_rms


def registration_floor(camera: CameraErrors | None, hand: np.ndarray) -> float:
    """[m RMS] what the registration's stated rotation uncertainty makes of the hand, propagated to the frames.

    ``hand`` (M, 3) [m] the observed hand (NaN where lost); ``observed = true + omega x true + tau``,
    so a frame's error is ``-[p]x omega`` and its variance the trace of that map of omega's (3, 3)
    covariance; the RMS over frames. Only the rotation: the translation and the clock are fitted (the
    fixed shoulder and the arm's speed tell them apart), the rotation is held at its prior's mean and
    trades with the disturbance (:mod:`pantomime.design.camera_errors`). 0 without camera priors.
    """
    if camera is None:
        return 0.0
    p = hand[np.all(np.isfinite(hand), axis=1)]
    cov = np.asarray(camera.covariance, float)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    zero = np.zeros_like(x)
    minus_skew = np.stack(
        [np.stack([zero, z, -y], -1), np.stack([-z, zero, x], -1), np.stack([y, -x, zero], -1)], -2
    )  # d(omega x p)/d omega
    return float(np.sqrt(np.mean(np.einsum("mij,jk,mik->m", minus_skew, cov[:3, :3], minus_skew))))


def worse_than_best(observed_rms: float, best_rms: float, noise: float, frames: int) -> bool:
    """Whether a trial's observed tracking [m RMS] is worse than the best trial's beyond the camera's noise.

    The camera stays put between trials, so its registration error is common to both and only its
    noise (``noise`` [m] per axis per frame, independent frames) tells two trials' RMS apart: an RMS
    r over M frames of error e plus noise has sd(r^2) ~ sqrt(4 noise^2 r^2 + 6 noise^4) / sqrt(M)
    (r standing in for e: conservative), so sd(r) ~ sd(r^2) / (2 r); two trials' difference is sqrt(2)
    of it, and "worse" is :data:`WORSE_SIGMAS` of that.
    """
    r = max(observed_rms, best_rms)
    sd = np.sqrt(4.0 * noise**2 * r**2 + 6.0 * noise**4) / (2.0 * r * np.sqrt(max(frames, 1)))
    return observed_rms > best_rms + WORSE_SIGMAS * np.sqrt(2.0) * sd


def _backed_off(arm, instructions, trial, knots, p, learning, observed_rms, frames, camera):
    """The correction of a trial observed worse than the best: :data:`BACK_OFF` of the way back to the best set.

    A backtracking line search on the observed tracking, the one measure of the arm a lab has: the
    learnt disturbance and target input are kept, the best set stays the best.
    """
    import dataclasses

    p_next = learning.best_input + BACK_OFF * (p - learning.best_input)
    corrected, clipped = _clipped(arm, trial.commands(arm, p_next))
    m = len(arm.muscle_names)
    return Correction(
        corrected,
        instructions,
        p_next[:m],
        knots,
        p_next[m:].reshape(knots.size, arm.nv),
        observed_rms,
        float("nan"),  # no fit: nothing to predict from
        float("nan"),
        float("nan"),
        frames,
        0,
        clipped,
        dataclasses.replace(learning, input=p_next, step_scale=BACK_OFF * learning.step_scale),
        camera,
        None,
        backed_off=True,
    )


def _fits(arm, workers, trial, steps, damping, say, p, seen, target, observed, learning):
    """The model's tracking of the driven set, the target's input and the observation's (module docstring)."""
    from ..batch import Batch
    from ..errors import DesignError

    noise = observed.noise
    with Batch(arm, workers, trial, warm_up=trial.instructions) as batch:
        fit = InputFit(batch, _markers_job, trial.t, steps, damping, say)
        driven = fit.markers(p)
        if not np.all(np.isfinite(driven)):
            raise DesignError("the model's prediction of the driven set failed: the model cannot steer a correction")
        model_rms = _rms((driven[:, 0] - target[:, 0]).ravel())
        u_tgt, tgt_rms = (None, float("nan")) if learning is None else (learning.target_input, learning.target_rms)
        if u_tgt is None:
            u_tgt, tgt_rms = np.zeros_like(p), _rms((fit.markers(np.zeros_like(p))[:, 0] - target[:, 0]).ravel())
            if tgt_rms > noise:
                u_tgt, _, tgt_rms = fit.solve(target, noise, "fit of the target")
        start = p if learning is None or learning.disturbance is None else p + learning.disturbance
        # the camera's errors against the landmarks' prior afresh each trial: carried from trial
        # to trial, the estimate walks (a rotation about the shoulder is what the corrected set
        # makes the arm do too, so the next trial's data cannot tell them apart)
        u_obs, z, explained = fit.solve(seen, noise, "fit of the observation", start, observed.camera)
    return fit, model_rms, u_tgt, tgt_rms, u_obs, z, explained


def _same_set(a, b) -> bool:
    """Whether two sets have the same times and commands (to rounding in a CSV: 1e-8 rad)."""
    return a.t.shape == b.t.shape and np.allclose(a.t, b.t, atol=1e-9) and np.allclose(a.values, b.values, atol=1e-8)


def _clipped(arm, instructions):
    """The set with every horn angle inside its servo's range, and the muscles that needed it."""
    from ..instructions import InstructionSet

    values = instructions.values.copy()
    names = []
    for j, mu in enumerate(arm.muscle_file.muscles):
        lo, hi = mu.servo.range
        if values[:, j].min() < lo or values[:, j].max() > hi:
            names.append(mu.name)
            values[:, j] = np.clip(values[:, j], lo, hi)
    out = InstructionSet(
        instructions.t, instructions.names, values, instructions.interpolation, source=instructions.source
    )
    return out, tuple(names)


__all__ = [
    "BACK_OFF",
    "Correction",
    "DEFAULT_PARTS",
    "GAIN",
    "KNOT_SPACING",
    "Observed",
    "worse_than_best",
    "PARTS",
    "correct",
    "correction_basis",
    "knots_of",
]
