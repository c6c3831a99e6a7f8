"""The suggested rig checked as a user would: each set designed on the rig read back, its spread re-scored.

Each set is designed in full on the arm of the written muscle file (:func:`~pantomime.design.design`:
the designer refuses what the servos cannot make, then predicts the set forward and scores
its tracking), and its quasi-static linear spread re-scored by
:func:`~pantomime.design.robust.static_spread` over that file's documented uncertainties,
independently of the search's own split of it. A few forward ensemble members
(:func:`~pantomime.parameters.ensemble.run_ensemble`, each arm from the rest pose, as
``design --ensemble``) check the linear figure at a fraction of the sigmas (where it holds)
and at the full sigmas (where the cords go slack in members and it does not:
docs/design.md, What to calibrate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...errors import DesignError

if TYPE_CHECKING:  # the types only
    from ..designer import Design
    from ..robust import StaticSpread


@dataclass(frozen=True)
class SetCheck:
    """One set on one rig: its design (verified), static spread, and servo use per muscle.

    Attributes:
        label: the set. design: the :class:`~pantomime.design.Design`. spread: its
            :class:`~pantomime.design.robust.StaticSpread`.
    """

    label: str
    design: Design
    spread: StaticSpread


def check_sets(arm, sets, options, say: Callable[[str], None] = lambda text: None) -> list[SetCheck]:
    """Design every (label, target, gravity) on ``arm`` and re-score it; a refusal names the set."""
    from ...parameters.prior import default_prior
    from ..designer import design
    from ..robust import static_spread

    checks = []
    for label, target, gravity in sets:
        say(f"rig: checking {label} on {arm.muscles_path}: design, forward prediction, static spread")
        try:
            result = design(arm, target, gravity, options)
        except DesignError as e:
            raise DesignError(f"{label} on {arm.muscles_path}: {str(e).splitlines()[0]}") from e
        checks.append(SetCheck(label, result, static_spread(result, default_prior(result.arm))))
    return checks


@dataclass(frozen=True)
class EnsembleCheck:
    """Forward ensemble members of one set at a fraction of the sigmas against the linear figure [m]."""

    scale: float
    members: int
    failed: int
    ensemble: float
    linear: float


def ensemble_checks(check: SetCheck, members: int, seed: int, scales=(0.3, 1.0)) -> list[EnsembleCheck]:
    """``members`` predictions of ``check``'s set on arms drawn at each scale of the sigmas."""
    from ...parameters.ensemble import run_ensemble
    from ...parameters.gaussian import Gaussian
    from ...parameters.prior import default_prior

    d = check.design
    prior = default_prior(d.arm)
    out = []
    for scale in scales:
        belief = Gaussian(prior.space, prior.mean, prior.covariance * scale**2, prior.sources, f"{scale:g} x prior")
        ens = run_ensemble(d.arm, d.instructions, d.gravity, belief, members, seed, servo=d.options.servo)
        rms = float("nan")
        if ens.size >= 2:
            rms = float(np.sqrt(np.mean(np.sum(ens.hand_sigma() ** 2, axis=1))))
        out.append(EnsembleCheck(scale, ens.size, len(ens.failed), rms, scale * check.spread.spread))
    return out


def servo_use(checks: list[SetCheck]) -> list[dict]:
    """Per muscle over the sets: horn angles used [rad], peak slew and torque as fractions of the servo's."""
    arm = checks[0].design.arm
    out = []
    for j, m in enumerate(arm.muscle_file.muscles):
        lam = np.concatenate([c.design.servo.lam[:, j] for c in checks])
        rate = max(float(np.max(np.abs(c.design.servo.lam_rate[:, j]))) for c in checks)
        tension = max(float(np.max(c.design.tensions.tension[:, j])) for c in checks)
        lo, hi = m.servo.range
        use = {
            "horn range": 1.0 - 2.0 * min(lam.min() - lo, hi - lam.max()) / (hi - lo),
            "slew": rate / m.servo.speed,
            "torque": tension * m.servo.horn_radius / m.servo.stall_torque,
        }
        out.append({"lam": (float(lam.min()), float(lam.max())), **use, "binding": max(use, key=lambda k: use[k])})
    return out


__all__ = ["EnsembleCheck", "SetCheck", "check_sets", "ensemble_checks", "servo_use"]
