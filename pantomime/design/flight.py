"""Designs for a parabolic flight: hold through the pull-up, gesture in 0 g, hold through the pull-out.

The weightless window is read off the gravity profile itself (the longest run with
|g| below :data:`LOW_G`), so the same works for the built-in ``parabola`` and for a
measured accelerometer log. The gesture is placed :data:`WINDOW_MARGIN` seconds after
the window opens; before it and after it the target holds its start and end poses for
the whole profile (the 1.8 g pull-up and pull-out included), sampled at
:data:`HOLD_RATE`. The designer then solves the holds like any other part: tensions
that balance 1.8 g, within the servos' limits, with the stiffness margin.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import DesignError
from ..physics.gravity import STANDARD_GRAVITY
from .targets import HandTarget, JointTarget

LOW_G = 0.05 * STANDARD_GRAVITY  # [m/s^2] gravity below this counts as weightless
WINDOW_MARGIN = 1.0  # [s] between the window's edges and the gesture
HOLD_RATE = 10.0  # [Hz] samples of the holds (the built-in profile is sampled every 0.1 s)


def is_flight_profile(profile) -> bool:
    """True for a varying profile with both a weightless phase (|g| < LOW_G) and a weighty one (a flight)."""
    if profile.is_constant or profile.t.size < 2:
        return False
    low = _weightless(profile)
    return bool(low.any() and not low.all())


def _weightless(profile) -> np.ndarray:
    """Per sample of the profile, whether |g| < LOW_G."""
    return np.linalg.norm(profile.g, axis=1) < LOW_G


def weightless_window(profile) -> tuple[float, float]:
    """Start and end [s] of the longest stretch of the profile with |g| < LOW_G."""
    low = _weightless(profile)
    if profile.t.size < 2 or not low.any():
        raise DesignError(f"gravity '{profile.label}' has no weightless phase (|g| < {LOW_G:.2f} m/s^2)")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], low.astype(int), [0]])))
    runs = list(zip(edges[::2], edges[1::2]))
    a, b = max(runs, key=lambda r: profile.t[r[1] - 1] - profile.t[r[0]])
    return float(profile.t[a]), float(profile.t[b - 1])


def _pad_times(start: float, end: float) -> np.ndarray:
    n = max(2, int(np.ceil((end - start) * HOLD_RATE)) + 1)
    return np.linspace(start, end, n)


def flight_target(target: HandTarget | JointTarget, profile) -> HandTarget | JointTarget:
    """``target`` moved into the profile's 0 g window, with still holds over the rest of the profile."""
    if not (target.at_rest[0] and target.at_rest[1]):
        raise DesignError("a flight design needs a target that starts and ends at rest (it is held before and after)")
    open_, close = weightless_window(profile)
    duration = float(target.t[-1] - target.t[0])
    room = close - open_ - 2 * WINDOW_MARGIN
    if duration > room:
        raise DesignError(
            f"{target.label} takes {duration:.1f} s; the weightless window of '{profile.label}' leaves "
            f"{room:.1f} s ({close - open_:.1f} s less {WINDOW_MARGIN:g} s at each end): speed it up or shorten it"
        )
    shift = open_ + WINDOW_MARGIN - float(target.t[0])
    t = target.t + shift
    before = _pad_times(float(profile.t[0]), float(t[0]))[:-1]
    after = _pad_times(float(t[-1]), float(profile.t[-1]))[1:]
    times = np.concatenate([before, t, after])
    label = f"{target.label} in the 0 g window of {profile.label}"
    active = (float(t[0]), float(t[-1]))
    if isinstance(target, HandTarget):
        hand = np.concatenate(
            [np.repeat(target.hand[:1], before.size, 0), target.hand, np.repeat(target.hand[-1:], after.size, 0)]
        )
        return replace(target, t=times, hand=hand, label=label, active=active)
    R = np.concatenate(
        [np.repeat(target.R_i_u[:1], before.size, 0), target.R_i_u, np.repeat(target.R_i_u[-1:], after.size, 0)]
    )
    theta2 = np.concatenate(
        [np.full(before.size, target.theta2[0]), target.theta2, np.full(after.size, target.theta2[-1])]
    )
    return replace(target, t=times, R_i_u=R, theta2=theta2, label=label, active=active)


__all__ = ["is_flight_profile", "HOLD_RATE", "LOW_G", "WINDOW_MARGIN", "flight_target", "weightless_window"]
