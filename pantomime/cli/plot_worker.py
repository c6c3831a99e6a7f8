"""Plots drawn by helper processes, so that a command's prediction and its plots overlap.

``pantomime simulate`` spends about as long importing matplotlib and drawing as it does
predicting (numba's start, Pinocchio, the integration). A helper process, forked before
either starts, imports matplotlib and draws a first small figure (fonts, caches) while
the command predicts, then draws the figures as they are submitted. One helper: a second
would draw the three figures sooner but takes CPU from the prediction while it warms
up, and on a loaded machine costs more than it saves. Where forking is not safe (no
``fork`` on the platform, or threads already running in this process) or there is one
core, the figures are drawn here, in order, with the same results.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from typing import Any


def _serve(jobs, results) -> None:
    """A helper: import the plots, then run ``(index, function name, args)`` jobs until ``None``."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the command's to handle; it stops us
    from .. import plots

    plots.warm_up()  # matplotlib's import and first draw, while the command still predicts

    while True:
        try:
            job = jobs.get()
        except (EOFError, OSError):  # the command is gone
            return
        if job is None:
            return
        index, name, args = job
        try:
            results.put((index, "ok", getattr(plots, name)(*args)))
        except Exception as e:  # sent back: the command raises it
            results.put((index, "error", e if _picklable(e) else RuntimeError(f"{type(e).__name__}: {e}")))


def _picklable(value: object) -> bool:
    import pickle

    try:
        pickle.dumps(value)
    except Exception:
        return False
    return True


class PlotWorker:
    """Run functions of :mod:`pantomime.plots` in helper processes (or here); use as a context manager.

    ``submit(name, *args)`` queues ``pantomime.plots.<name>(*args)``; :meth:`results`
    waits for every job and returns their results in the order submitted, raising the
    first error.

    Args:
        helpers: processes to fork (default: 1 on a machine with two cores or more, else 0:
            everything drawn here).
    """

    def __init__(self, helpers: int | None = None) -> None:
        count = (1 if (os.cpu_count() or 1) > 1 else 0) if helpers is None else helpers
        self._processes: list[Any] = []
        self._submitted: list[Any] = []  # per job: its result when drawn here, else None
        if count < 1 or "fork" not in multiprocessing.get_all_start_methods() or threading.active_count() > 1:
            return
        context = multiprocessing.get_context("fork")
        # jobs through a Queue: its feeder thread writes them, so submit() does not wait while the
        # helper is still importing matplotlib (a SimpleQueue's write blocked ~0.5 s on a full pipe)
        self._jobs, self._results = context.Queue(), context.SimpleQueue()
        for k in range(count):
            process = context.Process(target=_serve, args=(self._jobs, self._results), daemon=True, name=f"plots-{k}")
            process.start()
            self._processes.append(process)

    def submit(self, name: str, *args) -> None:
        """Queue ``pantomime.plots.<name>(*args)``."""
        if not self._processes:
            from .. import plots

            self._submitted.append(("ok", getattr(plots, name)(*args)))
            return
        self._jobs.put((len(self._submitted), name, args))
        self._submitted.append(None)

    def results(self) -> list:
        """Every submitted job's result, in order (waits for them)."""
        outcomes = list(self._submitted)
        for _ in range(outcomes.count(None)):
            index, status, value = self._results.get()
            outcomes[index] = (status, value)
        self._submitted = []
        for status, value in outcomes:
            if status == "error":
                raise value
        return [value for _, value in outcomes]

    def close(self, now: bool = False) -> None:
        """Stop the helpers: after their queued jobs, or ``now``."""
        for process in self._processes:
            if now:
                process.kill()
            else:
                self._jobs.put(None)
        for process in self._processes:
            process.join(timeout=10)
        self._processes = []

    def __enter__(self) -> PlotWorker:
        return self

    def __exit__(self, kind, error, trace) -> None:
        self.close(now=error is not None)  # a failed command does not wait for its plots
