"""Spool radius and cord length that keep a muscle's plans inside its servo's travel, slew and torque.

On a rig the horn angle is ``lambda = (s - L + cord + L0) / r`` (s the tubing's stretch, L
the path length). With the plans' tensions f(t) kept, the stretch of a tubing of colour c
cut to L0 is ``s = e_c(f) L0`` (e_c the strain that carries f, damping neglected: the
headroom below covers it), so the cord the horn must take up, ``u = s - L``, is known over
every plan, and

- travel: ``max u - min u <= r (hi - lo)``;
- slew: ``max |du/dt| <= r speed``;
- torque: ``max f <= stall / r`` (what the servo holds); and the tubing's 250 % limit.

So r lies in ``[max(span / (hi - lo), rate / speed), stall / max f]``, each limit with
:data:`HEADROOM` to spare (the designer's own plan on the new rig differs a little from
the plans it is judged on here); the radius taken is the muscle's own spool where it lies
in that interval (one part fewer to make), else the geometric mean of the two ends (the
same ratio to spare at both) on the builder's 0.5 mm grid inside the bounds, and the cord
puts the middle of u's range at the middle of the horn's. The spread does not
depend on r or the cord (a hold's stretch is set by its tension), only whether the
plans fit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model.muscle_file import MAX_ELONGATION
from .candidate import CORD_BOUNDS, CORD_STEP, RADIUS_BOUNDS, RADIUS_STEP

HEADROOM = 0.10  # [-] of each servo limit kept free for the designer's own plan on the new rig
LIMITS = ("horn travel", "horn slew", "servo torque", "tubing 250 %")


@dataclass(frozen=True)
class Fit:
    """A muscle's spool and cord for a tubing, and how much of each limit its plans use.

    Attributes:
        feasible: some radius in the bounds keeps every limit with the headroom.
        horn_radius, cord_length: [m] (nan when not feasible).
        used: fraction of (travel, slew, torque, tubing limit) the plans use at that radius (4,).
        binding: what stops a smaller or larger radius (or why it is not feasible).
    """

    feasible: bool
    horn_radius: float
    cord_length: float
    used: tuple[float, float, float, float]
    binding: str


def take_up(plans, j: int, curve, rest_length: float) -> tuple[float, float, float, float, float]:
    """(min u, max u [m], max |du/dt| [m/s], max f [N], max strain [-]) of muscle ``j`` over ``plans``."""
    lo, hi, rate, fmax, emax = np.inf, -np.inf, 0.0, 0.0, 0.0
    for p in plans:
        f = np.maximum(p.tension[:, j], 0.0)
        e = curve.strain_for_force(f)
        u = e * rest_length - p.length[:, j]
        lo, hi = min(lo, float(u.min())), max(hi, float(u.max()))
        rate = max(rate, float(np.max(np.abs(np.gradient(u, p.t)))))
        fmax, emax = max(fmax, float(f.max())), max(emax, float(e.max()))
    return lo, hi, rate, fmax, emax


def fit(plans, j: int, servo, curve, rest_length: float) -> Fit:
    """The spool and cord of muscle ``j`` for a tubing ``curve`` cut to ``rest_length`` [m].

    ``servo``: the muscle's servo (its horn radius is kept where it fits).
    """
    u_lo, u_hi, rate, fmax, emax = take_up(plans, j, curve, rest_length)
    travel = servo.range[1] - servo.range[0]
    keep = 1.0 - HEADROOM
    needs = {"horn travel": (u_hi - u_lo) / (travel * keep), "horn slew": rate / (servo.speed * keep)}
    low_kind = max(needs, key=lambda k: needs[k])
    r_low = max(needs[low_kind], RADIUS_BOUNDS[0])
    r_high = min(servo.stall_torque * keep / max(fmax, 1e-9), RADIUS_BOUNDS[1])
    if emax > MAX_ELONGATION * keep:
        return Fit(False, math.nan, math.nan, (math.nan,) * 4, f"tubing strain {emax:.2f} near its 250 % limit")
    r = (
        servo.horn_radius
        if r_low <= servo.horn_radius <= r_high
        else _on_grid(math.sqrt(r_low * r_high), r_low, r_high)
    )
    if r is None:
        why = "servo torque" if r_high < RADIUS_BOUNDS[1] else f"radius bound {1e3 * RADIUS_BOUNDS[1]:g} mm"
        return Fit(False, math.nan, math.nan, (math.nan,) * 4, f"{low_kind} needs r >= {1e3 * r_low:.1f} mm, "
                   f"{why} allows <= {1e3 * r_high:.1f} mm")  # fmt: skip
    cord = r * 0.5 * (servo.range[0] + servo.range[1]) - rest_length - 0.5 * (u_lo + u_hi)
    cord = round(cord / CORD_STEP) * CORD_STEP
    used = ((u_hi - u_lo) / (r * travel), rate / (r * servo.speed), fmax * r / servo.stall_torque,
            emax / MAX_ELONGATION)  # fmt: skip
    if not CORD_BOUNDS[0] <= cord <= CORD_BOUNDS[1]:
        return Fit(False, r, cord, used, f"cord {1e3 * cord:.0f} mm outside {CORD_BOUNDS} m")
    return Fit(True, r, cord, used, LIMITS[int(np.argmax(used))])


def _on_grid(r: float, low: float, high: float) -> float | None:
    """The 0.5 mm grid value nearest ``r`` inside [low, high], or None."""
    first, last = math.ceil(low / RADIUS_STEP - 1e-9), math.floor(high / RADIUS_STEP + 1e-9)
    if first > last:
        return None
    return min(max(round(r / RADIUS_STEP), first), last) * RADIUS_STEP


__all__ = ["HEADROOM", "LIMITS", "Fit", "fit", "take_up"]
