"""``pantomime identify plan``: the lab runs that best shrink the uncertainty of the target predictions.

The target is one or more motions (a set and the gravity it is for, typically a gesture
designed for the flight in 0 g); its hand is linearised in the prior's whitened
coordinates xi (theta = mean + L xi, xi ~ N(0, I)): ``J_t = d(hand)/d(xi)`` from its
variational equations (:mod:`pantomime.sensitivity.analytic`), each motion a job of a
:class:`~pantomime.batch.Batch`. A lab run c observed with per-frame noise sigma carries
the information ``J_c^T J_c / sigma^2`` (hold markers by the implicit function theorem,
motions as the targets), and the posterior covariance of xi
after a set S of runs is ``P = (I + sum H_c)^-1``. The planned spread is the target
hand's RMS standard deviation ``sqrt(trace(J_t P J_t^T) / samples)`` [m].

Runs are chosen greedily, by the largest fall of that spread per second of lab time,
within the lab-time budget (``BUDGET`` = 15 min, counting the validation run), from
the candidates: the safe holds of :mod:`.candidates` and the 1 g versions of the target
gestures driven as excitations (they move every joint at speed, which is what informs
damping and inertias: holds carry no information about either). One extra motion run
that is not fitted (role 'validate') is predicted before and after, as a check.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .holds_set import RECORD, lab_time

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

BUDGET = 900.0  # [s] total lab time of the plan (15 min), the validation run included
SETTLE = 10.0  # [s] before and after a driven motion: the arm brought to rest, the camera started
HOLD_NOISE = 1e-3  # [m] per axis per frame assumed in planning (the camera model's default)
FRAME_RATE = 100.0  # [Hz] assumed in planning
MIN_GAIN = 0.002  # [-] stop when the best run shrinks the planned spread by less than this share
HOLDS_PER_RUN = 12  # holds per driven hold sequence (about 1.6 min of lab time each)


@dataclass(frozen=True)
class Candidate:
    """A lab run the planner may choose.

    Attributes:
        kind: 'hold' or 'motion'. label: a name. cost: lab time [s].
        rows: (k, r) its whitened Jacobian over its noise (information = rows^T rows).
        payload: the CandidateHold, or (name, InstructionSet, gravity) of a motion.
    """

    kind: str
    label: str
    cost: float
    rows: np.ndarray
    payload: Any


@dataclass(frozen=True)
class Plan:
    """What the planner chose.

    Attributes:
        chosen: the candidates, in order of choice. validation: (name, set) or None.
        spread_prior, spread_planned: the target hand's RMS sigma [m] before and after.
        spread_steps: the planned spread [m] after each choice. lab_time: total [s].
    """

    chosen: tuple[Candidate, ...]
    validation: tuple | None
    spread_prior: float
    spread_planned: float
    spread_steps: tuple[float, ...]
    lab_time: float


def hold_candidates(arm: Arm, prior, holds, gravity: float = 9.81) -> list[Candidate]:
    """Each :class:`~.candidates.CandidateHold` as a Candidate (markers' information at its planned pose)."""
    from ..sensitivity.holds import Hold, hold_jacobians

    L = prior.factor()
    g = np.array([-gravity, 0.0, 0.0])
    model_holds = [Hold(h.lam, g, h.q, h.label) for h in holds]
    HJ = hold_jacobians(arm, prior.space, prior.mean, model_holds, L, np.ones(L.shape[1]))
    noise = HOLD_NOISE / np.sqrt(RECORD * FRAME_RATE)  # the window's mean
    per_hold = lab_time(1) - lab_time(0)
    return [Candidate("hold", h.label, per_hold, HJ.jacobian[i].reshape(6, -1) / noise, h) for i, h in enumerate(holds)]


def motion_rows(batch, prior, motions) -> list[np.ndarray]:
    """Whitened hand-and-elbow Jacobians (N*6, r) of ``motions`` (:class:`~pantomime.sensitivity.motion.Motion`).

    Analytical (:mod:`pantomime.sensitivity.analytic`, one job of ``batch`` per motion; by
    finite differences for a motion that touches a stop, or whose cords go slack and taut under the
    servo model).
    """
    from ..sensitivity.analytic import jacobians
    from ..sensitivity.finite_differences import STEP_SIGMAS

    L = prior.factor()
    out = jacobians(batch, prior.space, prior.mean, motions, np.full(L.shape[1], STEP_SIGMAS), directions=L)
    return [np.nan_to_num(mj.flat()[1]) for mj in out]


def spread(Jt: np.ndarray, P: np.ndarray) -> float:
    """RMS over samples of the target hand's sigma [m]: sqrt(trace(J_t P J_t^T) / samples), Jt (samples*3, r)."""
    return float(np.sqrt(np.sum((Jt.T @ Jt) * P) / (Jt.shape[0] / 3)))


def choose(Jt: np.ndarray, candidates: list[Candidate], budget: float) -> tuple[list[Candidate], list[float]]:
    """Greedy choice (module docstring); returns the chosen runs and the spread after each.

    A candidate's fall of the variance is scored without forming its posterior: with its
    rows R, G = J_t^T J_t, K = P R^T and S = I + R K (Woodbury, P_new = P - K S^-1 K^T),
    trace(G P_new) = trace(G P) - trace(S^-1 K^T G K), a (rows x rows) solve.
    """
    G = Jt.T @ Jt
    samples = Jt.shape[0] / 3
    P = np.eye(Jt.shape[1])
    # a motion has far more rows than parameters: its information R^T R is that of QR's (r x r) factor
    rows = {
        id(c): c.rows if c.rows.shape[0] <= P.shape[0] else np.asarray(np.linalg.qr(c.rows, mode="r"))
        for c in candidates
    }
    variance = float(np.sum(G * P)) / samples  # [m^2] the spread squared
    left = list(candidates)
    chosen, steps = [], [float(np.sqrt(variance))]
    used = 0.0
    while left:
        best, best_gain, best_K = None, 0.0, None
        for c in left:
            if used + c.cost > budget:
                continue
            R = rows[id(c)]
            K = P @ R.T
            S = np.eye(R.shape[0]) + R @ K
            fall = float(np.trace(np.linalg.solve(S, K.T @ G @ K))) / samples
            gain = (steps[-1] - np.sqrt(max(variance - fall, 0.0))) / c.cost
            if gain > best_gain:
                best, best_gain, best_K = c, gain, (K, S)
        if best is None or best_gain * best.cost < MIN_GAIN * steps[-1]:
            break
        chosen.append(best)
        left.remove(best)
        used += best.cost
        assert best_K is not None  # set with best
        K, S = best_K
        P = P - K @ np.linalg.solve(S, K.T)
        variance = float(np.sum(G * P)) / samples
        steps.append(float(np.sqrt(variance)))
    return chosen, steps


@dataclass(frozen=True)
class Target:
    """A motion the plan is for: a set and the gravity it is for, and its 1 g excitation (or None).

    Attributes:
        name: e.g. 'reach'. instructions: the set. gravity: its gravity setting.
        lab: the 1 g version driven in the lab as an excitation (an InstructionSet) or None.
    """

    name: str
    instructions: object
    gravity: object
    lab: object = None


def target_motions(arm: Arm, targets, rate: float = 20.0):
    """Motions (sensitivity.Motion) of the targets' hands at ``rate`` [Hz], each from its set's start at rest."""
    from ..sensitivity.motion import Motion

    out = []
    for tg in targets:
        s = tg.instructions
        out.append(Motion(s, tg.gravity, np.arange(s.t[0], s.duration, 1.0 / rate), tol=1e-8, start=arm.rest_q(),
                          label=f"{tg.name} target"))  # fmt: skip
    return out


def excitation(arm: Arm, name: str, instructions, label: str):
    """The Motion of a 1 g excitation as the camera sees it (FRAME_RATE)."""
    from ..sensitivity.motion import Motion

    t = np.arange(instructions.t[0], instructions.duration, 1.0 / FRAME_RATE)
    return Motion(instructions, 9.81, t, tol=1e-8, start=arm.rest_q(), label=label)


def plan_runs(arm: Arm, prior, targets, *, holds: list | None = None, validation=None, budget: float = BUDGET,
              workers: int | None = None) -> tuple[Plan, np.ndarray]:  # fmt: skip
    """Choose the lab runs for ``targets`` (module docstring); returns the plan and the targets' J_t.

    Args:
        arm, prior: the nominal arm and the belief the plan starts from.
        targets: :class:`Target` list.
        holds: candidate holds (default :func:`~.candidates.candidate_holds` of the arm in 1 g).
        validation: (name, InstructionSet) of a 1 g run predicted, not fitted (its lab time is reserved).
        budget: total lab time [s].
    """
    from ..errors import PantomimeError
    from ..sensitivity.finite_differences import open_batch
    from .candidates import candidate_holds
    from .errors import IdentifyError

    holds = candidate_holds(arm) if holds is None else holds
    cands = hold_candidates(arm, prior, holds)
    goals = target_motions(arm, targets)
    lab = [(tg.name, tg.lab) for tg in targets if tg.lab is not None]
    excite = [excitation(arm, n, s, f"{n}_1g") for n, s in lab]
    motions = goals + excite
    try:
        with open_batch(arm, prior.space, motions, workers) as batch:
            rows = motion_rows(batch, prior, motions)
    except PantomimeError as e:
        raise IdentifyError(f"the target motions cannot be predicted on the nominal arm ({e})") from e
    Jt = np.concatenate([r.reshape(-1, 2, 3, r.shape[-1])[:, 0].reshape(-1, r.shape[-1]) for r in rows[: len(goals)]])
    for (n, s), r in zip(lab, rows[len(goals) :]):
        cands.append(Candidate("motion", f"{n}_1g", float(s.duration) + 2 * SETTLE, r / HOLD_NOISE, (n, s, 9.81)))
    reserve = float(validation[1].duration) + 2 * SETTLE if validation is not None else 0.0
    # each hold sequence adds its lead and way back: reserve them for the runs the holds will fill
    overhead = lab_time(0) * np.ceil(len(cands) / HOLDS_PER_RUN)
    chosen, steps = choose(Jt, cands, budget - reserve - min(overhead, lab_time(0) * 8))
    holds_chosen = sum(c.kind == "hold" for c in chosen)
    total = sum(c.cost for c in chosen if c.kind == "motion") + reserve
    total += sum(lab_time(len(chunk)) for chunk in _chunks(holds_chosen))
    plan = Plan(tuple(chosen), validation, steps[0], steps[-1], tuple(steps), float(total))
    return plan, Jt


def _chunks(n: int) -> list[range]:
    return [range(k, min(k + HOLDS_PER_RUN, n)) for k in range(0, n, HOLDS_PER_RUN)]
