"""Refinement by shooting: correct the designed set until its forward prediction follows the target.

The open-loop design is exact for the model in continuous time; what the prediction
shows beyond rounding comes from sampling the commands, the integrator, and any growth of
small errors where the arm is only weakly stable. Refinement corrects it with the
prediction itself in the loop:

- unknowns: a correction of the joint torques, ``delta_tau(t)`` [N m], piecewise linear
  between knots every :data:`KNOT_SPACING` seconds (4 numbers a knot; the start is fixed
  at zero so the set still starts at equilibrium);
- each correction becomes tension changes through a weighted pseudo-inverse of the moment
  arms (muscles near their floor barely move, so cords stay taut), then servo angles by
  the same inversion as the design (:mod:`.servo_commands`);
- residuals: the predicted hand minus the target hand at every output sample [m], plus
  a small Tikhonov term ``REGULARISATION x delta_tau``;
- scipy's ``least_squares`` (trust-region reflective) with a finite-difference Jacobian,
  every column a forward prediction, until the hand RMS error reaches the tolerance or
  the budget of iterations is spent. Progress is reported after every prediction batch.

The columns of a Jacobian are independent: they run as one :class:`pantomime.batch.Batch`
on every core (each worker gets the design's data once and makes the set and its
prediction from a parameter vector), with the same numbers as one after the other.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from ..instructions import InstructionSet
from .servo_commands import servo_plan
from .verification import predict, score

KNOT_SPACING = 0.5  # [s] between torque-correction knots
REGULARISATION = 1e-3  # [m per N m] weight of the torque correction in the residuals
DIFF_STEP = 1e-3  # [N m] finite-difference step of a torque knot
FLOOR_WEIGHT = 0.05  # [N] a muscle at its floor still shares this much of a correction


class _Converged(Exception):
    """Raised inside the optimiser's residuals once the tolerance is met (least_squares has no callback)."""


@dataclass(frozen=True)
class Refinement:
    """What the refinement did.

    Attributes:
        iterations: Jacobian evaluations (Gauss-Newton iterations) used.
        predictions: forward predictions run.
        rms_before, rms_after: hand RMS error [m] before and after.
        knots: knot times [s]. correction: delta_tau at the knots [N m], (K, nv).
        message: the optimiser's stopping reason.
    """

    iterations: int
    predictions: int
    rms_before: float
    rms_after: float
    knots: np.ndarray
    correction: np.ndarray
    message: str

    def summary(self) -> str:
        """One line for a report."""
        return (
            f"{self.iterations} iterations, {self.predictions} predictions: hand RMS "
            f"{1e3 * self.rms_before:.3f} -> {1e3 * self.rms_after:.3f} mm ({self.message})"
        )


def _basis(t: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Hat functions: value of each knot's piecewise-linear basis at times t, (N, K)."""
    eye = np.eye(knots.size)
    return np.column_stack([np.interp(t, knots, eye[k]) for k in range(knots.size)])


def _sharing(design) -> np.ndarray:
    """Per sample, the map from a torque change to tension changes, (N, m, nv)."""
    from ..physics.statics import moment_arms

    lower = np.full(design.tensions.tension.shape[1], design.options.pretension)
    maps = []
    for k, qk in enumerate(design.q):
        A = moment_arms(design.arm, qk)
        D = np.diag(design.tensions.tension[k] - lower + FLOOR_WEIGHT)
        maps.append(D @ A.T @ np.linalg.inv(A @ D @ A.T))
    return np.array(maps)


@dataclass(frozen=True)
class _Shooting:
    """What a residual needs of the design, picklable (sent once to each worker)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tension: np.ndarray
    basis: np.ndarray
    sharing: np.ndarray
    lengths: tuple
    pretension: float
    servo: str
    interpolation: str
    gravity: object
    target_hand: np.ndarray
    source: str | None
    nv: int

    def commands(self, arm, p: np.ndarray) -> InstructionSet:
        """The set for the torque correction at the knots ``p`` [N m]."""
        delta_tau = self.basis @ p.reshape(-1, self.nv)  # (N, nv)
        tension = np.maximum(self.tension + np.einsum("kmv,kv->km", self.sharing, delta_tau), self.pretension)
        plan = servo_plan(arm, self.t, self.q, self.v, tension, self.servo, self.lengths, self.interpolation)
        return InstructionSet(self.t, arm.muscle_names, plan.command, self.interpolation, self.source)

    def residuals(self, arm, p: np.ndarray) -> np.ndarray:
        """Hand minus target at every sample [m] (1 m where a blown-up prediction stopped), then the Tikhonov term."""
        from ..errors import SimulationError

        try:
            hand = predict(arm, self.commands(arm, p), self.gravity, self.servo, self.q[0]).hand
        except SimulationError as e:  # a correction that blew up: penalise the missing samples
            hand = e.trajectory.hand if e.trajectory is not None else np.zeros((0, 3))
        n = min(len(hand), len(self.target_hand))
        error = np.concatenate([(hand[:n] - self.target_hand[:n]).ravel(), np.ones(3 * (len(self.target_hand) - n))])
        return np.concatenate([error, REGULARISATION * p])


def _residuals_in_worker(arm, shooting: _Shooting, p: np.ndarray) -> np.ndarray:
    return shooting.residuals(arm, p)


def refine(design, say=lambda text: None, workers: int | None = None):
    """A refined copy of ``design`` (``.refinement`` says what was done).

    ``workers``: processes for the Jacobian's predictions (default every core; 1 = here).
    """
    from scipy.optimize import least_squares

    from ..batch import Batch

    options = design.options
    nv = design.torque.shape[1]
    knots = np.arange(design.t[0], design.t[-1] + 1e-9, KNOT_SPACING)
    if knots[-1] < design.t[-1] - 1e-9:
        knots = np.append(knots, design.t[-1])
    basis = _basis(design.t, knots)[:, 1:]  # the first knot stays at zero: the set starts at equilibrium
    sharing = _sharing(design)
    lengths = (design.servo.length, design.servo.length_rate)
    target_hand = design.hand_at(design.prediction.t)
    count = {"predictions": 0}
    best = {"rms": design.tracking.rms, "p": None}
    shooting = _Shooting(
        design.t, design.q, design.v, design.tensions.tension, basis, sharing, lengths, options.pretension,
        options.servo, design.instructions.interpolation, design.gravity, target_hand, design.instructions.source, nv,
    )  # fmt: skip

    def commands(p: np.ndarray) -> InstructionSet:
        return shooting.commands(design.arm, p)

    def residuals(p: np.ndarray) -> np.ndarray:
        count["predictions"] += 1
        return shooting.residuals(design.arm, p)

    n_params = basis.shape[1] * nv
    iterations = {"n": 0}

    def rms_of(r: np.ndarray) -> float:
        return float(np.sqrt(3 * np.mean(r[: 3 * len(target_hand)] ** 2)))

    def checked(p: np.ndarray) -> np.ndarray:
        r = residuals(p)
        if rms_of(r) < best["rms"]:
            best["rms"], best["p"] = rms_of(r), p.copy()
        if best["rms"] <= options.tolerance:
            raise _Converged
        return r

    batch = Batch(design.arm, workers or os.cpu_count(), shooting, warm_up=design.instructions)

    def jacobian(p: np.ndarray) -> np.ndarray:
        iterations["n"] += 1
        steps = [p] + [p + DIFF_STEP * np.eye(n_params)[i] for i in range(n_params)]
        base, *shifted = batch.map(_residuals_in_worker, steps)  # the columns side by side
        count["predictions"] += len(steps)
        J = np.column_stack([(r - base) / DIFF_STEP for r in shifted])
        say(
            f"refinement iteration {iterations['n']}: hand RMS {1e3 * rms_of(base):.3f} mm "
            f"({count['predictions']} predictions)"
        )
        return J

    rms_before = design.tracking.rms
    message = "budget of iterations spent"
    try:
        result = least_squares(
            checked,
            np.zeros(n_params),
            jac=jacobian,
            method="trf",
            x_scale=DIFF_STEP * 10,
            max_nfev=options.max_iterations,
            ftol=1e-10,
            xtol=1e-10,
            gtol=1e-10,
        )
        message = str(result.message)
    except _Converged:
        message = f"hand RMS within the tolerance {1e3 * options.tolerance:.3f} mm"
    finally:
        batch.close()
    if best["p"] is None:
        return replace(
            design,
            refinement=Refinement(
                iterations["n"],
                count["predictions"],
                rms_before,
                rms_before,
                knots,
                np.zeros((knots.size, nv)),
                message,
            ),
        )
    p = best["p"]
    instructions = commands(p)
    prediction = predict(design.arm, instructions, design.gravity, options.servo, design.q[0])
    tracking = score(prediction, target_hand)
    refinement = Refinement(
        iterations["n"],
        count["predictions"] + 1,
        rms_before,
        tracking.rms,
        knots,
        np.vstack([np.zeros(nv), p.reshape(-1, nv)]),
        message,
    )
    say(f"refined ({message}): {tracking.summary()}")
    return replace(design, instructions=instructions, prediction=prediction, tracking=tracking, refinement=refinement)


__all__ = ["KNOT_SPACING", "Refinement", "refine"]
