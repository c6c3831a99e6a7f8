"""The gravity a Pinocchio model carries: set for one computation, given back after it.

The arm's model is shared (``Arm.model``, loaded once): a run that sets the gravity of
each instant (a flight's profile) must not leave its last instant on the model, or the
next ``pin.computeGeneralizedGravity(arm.model, ...)`` would use it.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np


@contextmanager
def model_gravity(model, gravity=None) -> Iterator[None]:
    """In the block, ``model.gravity.linear`` is ``gravity`` [m/s^2, world frame]; after it, what it was.

    ``gravity`` None leaves it as it is on entry (for a block that sets it itself, instant by instant).
    """
    saved = model.gravity.linear.copy()
    if gravity is not None:
        model.gravity.linear = np.asarray(gravity, dtype=float)
    try:
        yield
    finally:
        model.gravity.linear = saved


__all__ = ["model_gravity"]
