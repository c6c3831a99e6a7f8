"""Checks made before any byte moves a servo: rig limits and the link budget.

The frames checked are the ones the streamer will send: the instruction set sampled at
``t0 + k / rate`` (plus its last sample), so a slew limit is checked on the steps the
servos will actually be asked to make.
"""

from __future__ import annotations

import math

import numpy as np

from ..instructions import InstructionSet
from .errors import LimitViolationError, LinkBudgetError, Violation
from .rig import Rig, RigFileError

#: Bits on the wire per byte: start bit, 8 data bits, stop bit.
BITS_PER_BYTE = 10
#: Violations listed in full in an error message; the rest are counted.
MAX_LISTED = 20


def frame_times(instructions: InstructionSet, rate: float) -> np.ndarray:
    """Set times [s] of the streamed frames: ``t0 + k / rate`` up to the last sample."""
    t0, t1 = float(instructions.t[0]), float(instructions.t[-1])
    n = int(math.floor((t1 - t0) * rate + 1e-9)) + 1
    times = t0 + np.arange(n) / rate
    if t1 - times[-1] > 1e-9:
        times = np.append(times, t1)
    return times


def frame_values(instructions: InstructionSet, times: np.ndarray) -> np.ndarray:
    """Commanded horn angles [rad] at ``times`` [s], shape (len(times), muscles)."""
    return np.array([instructions(float(t)) for t in times]).reshape(len(times), len(instructions.names))


def find_violations(rig: Rig, instructions: InstructionSet, rate: float) -> list[Violation]:
    """Every sample and frame outside a channel's range, and every step faster than its slew limit.

    ``instructions`` must have the rig's columns in rig order (``reorder(rig.names)``).
    """
    violations = []
    times = frame_times(instructions, rate)
    values = frame_values(instructions, times)
    for col, c in enumerate(rig.channels):
        limit = f"[{c.lambda_min:g}, {c.lambda_max:g}] rad"
        seen = set()
        for t_set, column in (
            (instructions.t, instructions.values[:, col]),
            (times, values[:, col]),
        ):
            bad = np.nonzero((column < c.lambda_min - 1e-12) | (column > c.lambda_max + 1e-12))[0]
            for i in bad:
                key = round(float(t_set[i]), 9)
                if key not in seen:
                    seen.add(key)
                    violations.append(Violation(c.name, float(t_set[i]), "lambda", float(column[i]), limit))
        if len(times) > 1:
            slew = np.abs(np.diff(values[:, col])) / np.diff(times)  # [rad/s]
            for i in np.nonzero(slew > c.max_slew * (1 + 1e-9))[0]:
                violations.append(
                    Violation(
                        c.name,
                        float(times[i + 1]),
                        "slew",
                        float(slew[i]),
                        f"max_slew {c.max_slew:g} rad/s",
                    )
                )
    violations.sort(key=lambda v: (v.time, rig.names.index(v.muscle)))
    return violations


def check_limits(rig: Rig, instructions: InstructionSet, rate: float) -> None:
    """Raise :class:`LimitViolationError` listing the violations, if any."""
    violations = find_violations(rig, instructions, rate)
    if not violations:
        return
    where = instructions.source or "instruction set"
    lines = [f"  {v}" for v in violations[:MAX_LISTED]]
    if len(violations) > MAX_LISTED:
        lines.append(f"  ... and {len(violations) - MAX_LISTED} more")
    raise LimitViolationError(
        f"{where}: {len(violations)} sample(s) break the limits of rig {rig.source} at "
        f"{rate:g} Hz; nothing was sent. Fix the set (or the rig's range / max_slew):\n" + "\n".join(lines),
        violations,
    )


def link_budget(rig: Rig, rate: float) -> tuple[float, float]:
    """(needed, available) bits per second on the busier direction of the link [bit/s]."""
    from .backends import bus_class

    cls = bus_class(rig)
    out, back = cls.frame_bytes(rig)
    bg_out, bg_back = cls.background_bytes_per_s(rig)
    needed = max(out * rate + bg_out, back * rate + bg_back) * BITS_PER_BYTE
    return needed, float(rig.link.baud)


def best_rate(rig: Rig) -> float:
    """Highest frame rate the link carries [Hz], rounded down to 0.1 Hz."""
    from .backends import bus_class

    cls = bus_class(rig)
    out, back = cls.frame_bytes(rig)
    bg_out, bg_back = cls.background_bytes_per_s(rig)
    bytes_per_s = rig.link.baud / BITS_PER_BYTE
    candidates = [(bytes_per_s - bg) / per for per, bg in ((out, bg_out), (back, bg_back)) if per]
    best = max(0.0, min(candidates))
    return math.floor(best * 10) / 10


def check_link_budget(rig: Rig, rate: float) -> None:
    """Raise :class:`LinkBudgetError` if ``rate`` [Hz] needs more than the link's baud rate."""
    needed, available = link_budget(rig, rate)
    if needed > available:
        best = best_rate(rig)
        raise LinkBudgetError(
            f"{rig.source}: {rate:g} Hz needs {needed:.0f} bit/s but the link carries "
            f"{available:.0f} bit/s ([link] baud, {BITS_PER_BYTE} bits per byte); the best this "
            f"link can do is {best:g} Hz: use --rate {best:g} or raise the baud rate",
            rate,
            best,
        )


def check_at_end(rig: Rig, at_end: str) -> None:
    """Refuse an end-of-stream action the rig's controller cannot do with its confirmed commands."""
    if at_end == "release" and rig.link.backend == "brainstem" and not rig.link.opcodes.usable("cmdSRV_CFG"):
        raise RigFileError(
            f"{rig.source}: --at-end release needs cmdSRV_CFG, which is not confirmed (the driver does not send it); "
            "use --at-end hold or safe_pose, or confirm cmdSRV_CFG in [brainstem.opcodes]"
        )
