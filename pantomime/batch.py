"""Many predictions of one arm at once, across processes, with little cost per run.

The comparison's band (:func:`pantomime.parameters.ensemble.run_ensemble`: one arm, many
parameter draws) and the designer's refinement (:mod:`pantomime.design.refinement`: one
arm, many instruction sets per Jacobian) run dozens of predictions of the same arm.
:class:`Batch` keeps a pool of worker processes for them:

- each worker gets the arm (and any shared ``context``) once, when the pool starts, and
  has the compiled hot path loaded before the first job (a warm-up prediction of 0.1 s),
  so a job pays only its own prediction;
- jobs travel in chunks (a few per worker, so both cores stay busy to the end) and a
  prediction sends back only the trajectory fields asked for (``fields``), not the
  whole :class:`~pantomime.trajectory.Trajectory`;
- results come back in the order of the jobs, whatever process ran them; a job that
  fails (a :class:`~pantomime.errors.PantomimeError`, an unphysical draw) is reported in
  its :class:`Outcome`, not raised.

With ``workers=1`` everything runs in this process (no pool): the same results, for
tests and for machines with one core. ``benchmarks/run.py`` measures the parallel
efficiency and the overhead per run (section 5).
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .simulation import DEFAULT_SAMPLE_RATE, DEFAULT_TOLERANCE

if TYPE_CHECKING:
    from .physics.arm import Arm
    from .trajectory import Trajectory

#: what a prediction sends back by default: times [s], hand path [m], seed angles [rad]
FIELDS = ("t", "hand", "euler")
CHUNKS_PER_WORKER = 4  # jobs go out in this many chunks per worker: few round trips, even finish
WARM_UP = 0.1  # [s] of the first set a worker predicts before its first job


@dataclass(frozen=True)
class Job:
    """One prediction (the arguments of :func:`pantomime.simulate`; SI units).

    ``arm_change``: ``arm_change(arm) -> arm``, a picklable callable run in the worker
    before the prediction (a parameter draw, say); None predicts the batch's own arm.
    """

    instructions: object
    gravity: object = 9.81
    tol: float = DEFAULT_TOLERANCE
    servo: str = "ideal"
    sample_rate: float = DEFAULT_SAMPLE_RATE
    duration: float | None = None
    q0: np.ndarray | None = None
    v0: np.ndarray | None = None
    arm_change: Callable | None = None
    check_start: bool = True


@dataclass(frozen=True)
class Outcome:
    """What one job gave.

    Attributes:
        values: the requested trajectory fields (``values["hand"]``...); for a failed
            prediction, the motion up to the failure (empty if there is none).
        metadata: the trajectory's metadata (evaluations, wall_time_s, ...).
        error: None, or "SimulationError: ..." when the prediction failed.
    """

    values: dict[str, np.ndarray] = field(default_factory=dict)
    metadata: dict[str, str] = field(default_factory=dict)
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the prediction completed."""
        return self.error is None


# ---------------------------------------------------------------------- in the workers
_worker: dict = {}  # the arm and context of this process (set once per worker)


def _init_worker(arm: Arm, context, warm_up, parent: int | None) -> None:
    from .process_lifetime import end_with_parent

    # a killed parent leaves no worker waiting for jobs. ``parent``: the Batch's process, this
    # worker's parent under 'fork' and 'spawn'; None under 'forkserver' (Python 3.14's default on
    # Linux), where the parent is the server, which itself ends with the Batch's process
    end_with_parent(os.getppid() if parent is None else parent)
    _worker["arm"], _worker["context"] = arm, context
    if warm_up is not None:  # load numba's cache now, not in the first job (its motion is not looked at)
        _predict(arm, context, (Job(warm_up, duration=WARM_UP, check_start=False), ()))


def _run_chunk(function: Callable, items: list) -> list:
    arm, context = _worker["arm"], _worker["context"]
    return [function(arm, context, item) for item in items]


def _predict(arm: Arm, context, item) -> Outcome:
    """One :class:`Job` (``item`` = (job, fields)) in this process."""
    from .errors import PantomimeError
    from .simulation import simulate

    job, fields = item
    if job.arm_change is not None:
        arm = job.arm_change(arm)
    trajectory: Trajectory | None
    try:
        trajectory = simulate(
            arm,
            job.instructions,
            job.gravity,
            duration=job.duration,
            tol=job.tol,
            servo=job.servo,
            sample_rate=job.sample_rate,
            q0=job.q0,
            v0=job.v0,
            check_start=job.check_start,
        )
        error = None
    except PantomimeError as e:
        trajectory, error = getattr(e, "trajectory", None), f"{type(e).__name__}: {e}"
    if trajectory is None:
        return Outcome(error=error)
    return Outcome({f: getattr(trajectory, f) for f in fields}, dict(trajectory.metadata), error)


# ---------------------------------------------------------------------- the pool
class Batch:
    """A pool of worker processes that predict many motions of one arm (use as a context manager).

    Args:
        arm: the :class:`~pantomime.physics.arm.Arm` every job starts from (sent to each worker once).
        workers: processes; default every core (``os.cpu_count()``); 1 = in this process.
        context: anything picklable the functions given to :meth:`map` need, sent once.
        warm_up: an instruction set each worker predicts for 0.1 s when it starts, so the
            compiled hot path is loaded before the first job; None skips it.
    """

    def __init__(self, arm: Arm, workers: int | None = None, context=None, warm_up=None):
        self.arm, self.context = arm, context
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._pool = None
        if self.workers > 1:
            start = multiprocessing.get_context()
            parent = os.getpid() if start.get_start_method() in ("fork", "spawn") else None
            self._pool = ProcessPoolExecutor(
                self.workers, start, initializer=_init_worker, initargs=(arm, context, warm_up, parent)
            )

    def __enter__(self) -> Batch:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        self.close(cancel=kind is not None)

    def close(self, cancel: bool = False) -> None:
        """Stop the workers; ``cancel``: drop the jobs not started (a ``with`` block left by an exception).

        Without it an error in one job (or Ctrl-C in this process) would wait for every queued
        job before it is reported; the chunks already running still finish.
        """
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=cancel)
            self._pool = None

    def predict(
        self,
        jobs: Sequence[Job],
        fields: Sequence[str] = FIELDS,
        progress: Callable[[int, int], None] | None = None,
    ) -> list[Outcome]:
        """Run the jobs; one :class:`Outcome` per job, in order. ``progress(done, total)`` as they finish."""
        return self.map(_predict, [(job, tuple(fields)) for job in jobs], progress)

    def map(self, function: Callable, items: Iterable, progress: Callable[[int, int], None] | None = None) -> list:
        """``[function(arm, context, item) for item in items]``, in the workers; results in order.

        ``function`` must be picklable (a module-level function); its exceptions propagate.
        """
        items = list(items)
        total = len(items)
        if self._pool is None:
            here = []
            for item in items:
                here.append(function(self.arm, self.context, item))
                if progress is not None:
                    progress(len(here), total)
            return here
        size = max(1, math.ceil(total / (self.workers * CHUNKS_PER_WORKER)))
        starts = range(0, total, size)
        futures = {self._pool.submit(_run_chunk, function, items[s : s + size]): s for s in starts}
        results: list = [None] * total
        done = 0
        for future in as_completed(futures):
            start, chunk = futures[future], future.result()
            results[start : start + len(chunk)] = chunk
            done += len(chunk)
            if progress is not None:
                progress(done, total)
        return results


__all__ = ["FIELDS", "Batch", "Job", "Outcome"]
