"""Forward sensitivities d(markers)/d(theta) by finite differences of whole predictions, on every core.

For each motion and each parameter k, the markers of the arm at ``theta + h_k e_k``
minus those at ``theta``, over ``h_k`` (forward differences; ``central=True`` uses
``theta +/- h_k e_k``, twice the predictions, for a check). One prediction per column
per motion, so the cost is (n + 1) predictions per motion; they run as one
:class:`pantomime.batch.Batch` whose workers hold the arm and the motions once (each job
carries only its theta). Steps default to ``STEP_SIGMAS`` of each parameter's prior
sigma: large against the integrator's error at the motions' tolerance (1e-9, ~0.1 um at
the hand), small against the range where the response bends. :mod:`.analytic` computes the
same Jacobian from the variational equations in one integration; ``benchmarks/bench_sensitivity.py``
times both and compares them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .motion import Motion, predict_markers

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

STEP_SIGMAS = 0.02  # [-] finite-difference step in prior sigmas


@dataclass(frozen=True)
class MotionJacobian:
    """The markers of one motion and their derivatives with respect to theta.

    Attributes:
        motion: what was predicted.
        markers: (N, 2, 3) [m] hand and elbow at ``motion.t``, inertial frame, at theta.
        jacobian: (N, 2, 3, r) [m per unit of each direction's coordinate, a parameter's unit by
            default]; NaN columns where a step failed.
        failed: messages of the predictions that failed.
        events: why the analytical sensitivity (:mod:`.analytic`) does not hold on this motion
            (a bone stop touched; for the servo model, a cord going slack and taut), when it was
            asked for and the finite differences were computed instead; empty otherwise.
    """

    motion: Motion
    markers: np.ndarray
    jacobian: np.ndarray
    failed: tuple[str, ...] = ()
    events: tuple[str, ...] = ()

    def flat(self) -> tuple[np.ndarray, np.ndarray]:
        """(markers (N*6,), jacobian (N*6, n)): sample-major, hand x y z then elbow x y z."""
        n = self.jacobian.shape[-1]
        return self.markers.reshape(-1), self.jacobian.reshape(-1, n)


def _markers_job(arm: Arm, context, item):
    """A worker's job: the markers of motion ``item[0]`` on the arm of ``item[1]`` (theta), or the error."""
    from ..errors import PantomimeError

    space, motions = context
    index, theta = item
    try:
        return predict_markers(space.apply(arm, theta), motions[index])
    except PantomimeError as e:
        return f"{type(e).__name__}: {e}"


def default_steps(space, sigma: np.ndarray) -> np.ndarray:
    """Steps ``STEP_SIGMAS x sigma``, or ``1e-4 x |nominal|`` for a parameter without a sigma."""
    sigma = np.asarray(sigma, dtype=float)
    fallback = 1e-4 * np.maximum(np.abs(space.nominal), 1e-6)
    return np.where(sigma > 0, STEP_SIGMAS * sigma, fallback)


def predict_many(batch, space, items: Sequence[tuple[int, np.ndarray]], progress=None) -> list:
    """Markers of ``(motion index, theta)`` items in ``batch`` (whose context is ``(space, motions)``)."""
    return batch.map(_markers_job, list(items), progress)


def open_batch(arm: Arm, space, motions: Sequence[Motion], workers: int | None = None):
    """A :class:`~pantomime.batch.Batch` for :func:`jacobians`: workers hold the arm, space and motions."""
    from ..batch import Batch

    return Batch(arm, workers, context=(space, tuple(motions)), warm_up=motions[0].instructions)


def jacobians(
    batch,
    space,
    theta: np.ndarray,
    motions: Sequence[Motion],
    steps: np.ndarray,
    *,
    directions: np.ndarray | None = None,
    central: bool = False,
    progress: Callable[[int, int], None] | None = None,
    indices: Sequence[int] | None = None,
) -> list[MotionJacobian]:
    """The :class:`MotionJacobian` of every motion at ``theta`` (``batch`` from :func:`open_batch`).

    Args:
        batch: the pool; its context must be ``(space, motions)``.
        space, theta: the parameters and where to differentiate.
        motions: the motions, in the batch context's order.
        steps: (r,) finite-difference steps, in the units of each direction's coordinate.
        directions: (n, r) directions in theta to differentiate along (default the identity:
            one column per parameter, steps in parameter units); a belief's factor ``L``
            gives d(markers)/d(xi) in its whitened coordinates xi (theta = mean + L xi),
            which a correlated belief needs: the columns of strongly correlated parameters
            cancel, and their own finite-difference errors would not.
        central: central differences (2 predictions per column) instead of forward.
        progress: ``progress(done, total)`` as predictions finish.
        indices: the motions' positions in the batch context's motions (default 0, 1, ...).
    """
    theta = np.asarray(theta, dtype=float)
    D = np.eye(space.size) if directions is None else np.asarray(directions, dtype=float)
    r = D.shape[1]
    signs = (1.0, -1.0) if central else (1.0,)
    items: list[tuple[int, np.ndarray]] = []
    for i in range(len(motions)) if indices is None else indices:
        items.append((i, theta))
        items += [(i, theta + sign * steps[c] * D[:, c]) for c in range(r) for sign in signs]
    results = predict_many(batch, space, items, progress)
    per_motion = 1 + r * len(signs)
    out = []
    for i, motion in enumerate(motions):
        chunk = results[i * per_motion : (i + 1) * per_motion]
        base = chunk[0]
        if isinstance(base, str):
            raise _failure(motion, base)
        J = np.zeros((*base.shape, r))
        failed = []
        for c in range(r):
            values = chunk[1 + c * len(signs) : 1 + (c + 1) * len(signs)]
            if any(isinstance(v, str) for v in values):
                failed += [v for v in values if isinstance(v, str)]
                J[..., c] = np.nan
            elif central:
                J[..., c] = (values[0] - values[1]) / (2 * steps[c])
            else:
                J[..., c] = (values[0] - base) / steps[c]
        out.append(MotionJacobian(motion, base, J, tuple(failed)))
    return out


def _failure(motion: Motion, message: str):
    from ..errors import SimulationError

    return SimulationError(f"the prediction of {motion.label or 'a motion'} failed at theta: {message}")
