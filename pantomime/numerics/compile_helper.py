"""Compile the Runge-Kutta stepper in a second process while this one compiles the force kernel.

With an empty compile cache the first prediction compiles two independent halves: the
force kernel (:func:`pantomime.numerics.kernels.arm_forces` and what it calls, needed
first, by the start check) and the stepper (:func:`.dopri5.advance`, ``resume``,
``start``: needed only when the integration starts). numba compiles in one thread per
process, so on two cores :func:`start` runs ``python -m pantomime.numerics.compile_helper``
when the kernel's compile begins; the helper compiles the stepper into numba's on-disk
cache, and this process, reaching the stepper a few seconds later, loads it from there
(numba checks the cache before every compile) instead of compiling it.

This process waits for the helper (a minute at most) before it needs the stepper:
:func:`wait`. If the helper failed, or was not started, this process compiles the
stepper itself, as without it. numba writes each cache file whole and renames it into
place, so two processes compiling the same function leave one valid entry. The helper
exits when done, or as soon as the process that started it has gone; that process stops
it at exit if it still runs. ``PANTOMIME_COMPILE_HELPER=0`` switches it off.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import time

#: environment switch: "0" = compile everything in this process
SWITCH = "PANTOMIME_COMPILE_HELPER"
_helper: subprocess.Popen | None = None


def start() -> bool:
    """Start the helper (once per process, unless switched off); True if it was started now."""
    global _helper
    if _helper is not None or os.environ.get(SWITCH, "1") == "0":
        return False
    env = {**os.environ, SWITCH: "0", "PANTOMIME_HELPER_PARENT": str(os.getpid())}
    try:
        _helper = subprocess.Popen(
            [sys.executable, "-m", __name__],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    except OSError:
        return False  # no second process: compile here
    atexit.register(stop)
    return True


def wait(timeout: float = 60.0) -> None:
    """Wait (at most ``timeout`` [s]) for a helper this process started to finish its compiles.

    Called before the stepper is first needed: a helper that is part-way through costs
    less to wait for than compiling the stepper here from the start.
    """
    if _helper is not None and _helper.poll() is None:
        from .compiled_cache import CLOCK

        started = time.perf_counter()
        try:
            _helper.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass  # compile here whatever it has not cached
        CLOCK.add(time.perf_counter() - started)  # compile time, not prediction time


def stop() -> None:
    """Stop the helper if it still runs (at exit: its cache files are complete or absent)."""
    if _helper is not None and _helper.poll() is None:
        _helper.terminate()
        try:
            _helper.wait(timeout=5)
        except subprocess.TimeoutExpired:
            _helper.kill()


def stepper_state_type():
    """Numba type of the stepper's state as :func:`pantomime.numerics.integrator.integrate` builds it."""
    import numba
    import numpy as np
    import pinocchio as pin

    from ..model.arm import load_arm
    from .integrator import _Run

    model = load_arm().model
    t_eval = np.linspace(0.0, 1.0, 3)  # [s] (the type depends on no size)
    run = _Run(model, pin.neutral(model), np.zeros(model.nv + 2), t_eval, t_eval, 1e-6, None, None, None, None, None)
    return numba.typeof(run.state)


def compile_stepper(parent: int | None = None) -> None:
    """Compile the stepper's functions for the arm's state type (into numba's cache)."""
    from . import dopri5

    state = (stepper_state_type(),)
    for function in (dopri5.advance, dopri5.start):  # advance compiles resume and _request with it
        if parent is not None and os.getppid() != parent:
            return  # the process that wanted them has gone
        function.compile(state)


if __name__ == "__main__":
    parent = os.environ.get("PANTOMIME_HELPER_PARENT")
    compile_stepper(int(parent) if parent else None)
