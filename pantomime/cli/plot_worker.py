"""Plots drawn by helper processes, so that a command's prediction and its plots overlap.

``pantomime simulate`` spends about as long importing matplotlib and drawing as it does
predicting (numba's start, Pinocchio, the integration). A helper process, forked before
either starts, imports matplotlib and draws a first small figure (fonts, caches) while
the command predicts. Once warm it forks a copy of itself, so that two renderers draw
the submitted figures side by side on two cores when the prediction is done (the copy
costs a fork, not a second matplotlib start, which would take CPU from the prediction).
Where forking is not safe (no ``fork`` on the platform, or threads already running in
this process) or there is one core, the figures are drawn here, in order, with the same
results.

A renderer whose parent has gone (the command killed, or the first helper killed by
:meth:`PlotWorker.close`) exits by itself (:func:`pantomime.process_lifetime.end_with_parent`):
nothing is left running after the command.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from pathlib import Path
from typing import Any

from ..process_lifetime import end_with_parent

#: [s] how often :meth:`PlotWorker.results` checks that the helper still runs while it waits
RESULT_POLL_S = 0.005


def _serve(jobs, results, renderers: int, command: int) -> None:
    """The first helper: import the plots, fork ``renderers - 1`` warm copies, then run jobs until ``None``.

    ``command`` is the process id of the command that forked it.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the command's to handle; it stops us
    from .. import plots

    plots.warm_up()  # matplotlib's import and first draw, while the command still predicts
    helper, copies = os.getpid(), []
    for _ in range(renderers - 1):
        try:
            pid = os.fork()
        except OSError:
            break  # fewer renderers: the jobs are the same, drawn later
        if pid == 0:  # the copy: same jobs queue, its parent is this helper
            try:
                end_with_parent(helper, [])
                _run_jobs(jobs, results)
            finally:
                os._exit(0)  # not the helper's exit path (multiprocessing's clean-up is the helper's)
        copies.append(pid)
    end_with_parent(command, copies)
    watch = threading.Thread(target=_wait_for_copies, args=(copies,), name="copies", daemon=True)
    watch.start()
    _run_jobs(jobs, results)
    watch.join()  # the command's join() of this helper covers its copies


def _wait_for_copies(copies: list[int]) -> None:
    """Reap this helper's copies; one ending abnormally (a crash, a kill) ends the helper: the command notices."""
    for pid in copies:
        _, status = os.waitpid(pid, 0)
        if status != 0:
            os._exit(1)  # the command's results() then reports that the figures were not all drawn


def _run_jobs(jobs, results) -> None:
    """Run ``(index, function name, args)`` jobs of :mod:`pantomime.plots` until ``None``."""
    from .. import plots

    while True:
        try:
            job = jobs.get()
        except (EOFError, OSError):  # the command is gone
            return
        if job is None:
            return
        index, name, args = job
        try:
            outcome = (index, "ok", getattr(plots, name)(*args), os.getpid())
        except Exception as e:  # sent back: the command raises it
            outcome = (index, "error", e if _picklable(e) else RuntimeError(f"{type(e).__name__}: {e}"), os.getpid())
        results.put(outcome)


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
        renderers: processes that draw (default: 2 on a machine with two cores or more,
            else 0: everything drawn here). The first is forked from this process; the
            others are forked from it once it is warm.

    Attributes:
        drawn_by: after :meth:`results`, the process id that drew each job, in order.
    """

    def __init__(self, renderers: int | None = None) -> None:
        count = (2 if (os.cpu_count() or 1) > 1 else 0) if renderers is None else renderers
        self._helper: Any = None  # the first renderer (it forks the others); None: drawn here
        self._renderers = 0
        self._submitted: list[Any] = []  # per job: its result when drawn here, else None
        self._files: list[list[Path]] = []  # per job: the paths among its arguments
        self.drawn_by: list[int] = []
        if count < 1 or "fork" not in multiprocessing.get_all_start_methods() or threading.active_count() > 1:
            return
        context = multiprocessing.get_context("fork")
        # jobs through a Queue: its feeder thread writes them, so submit() does not wait while the
        # helper is still importing matplotlib (a SimpleQueue's write blocked ~0.5 s on a full pipe)
        self._jobs, self._results = context.Queue(), context.SimpleQueue()
        self._helper = context.Process(
            target=_serve, args=(self._jobs, self._results, count, os.getpid()), daemon=True, name="plots"
        )
        self._helper.start()
        self._renderers = count

    def submit(self, name: str, *args) -> None:
        """Queue ``pantomime.plots.<name>(*args)``."""
        if self._helper is None:
            from .. import plots

            self._submitted.append(("ok", getattr(plots, name)(*args), os.getpid()))
            return
        self._jobs.put((len(self._submitted), name, args))
        self._submitted.append(None)
        self._files.append([a for a in args if isinstance(a, Path)])

    def results(self) -> list:
        """Every submitted job's result, in order (waits for them)."""
        outcomes = list(self._submitted)
        for _ in range(outcomes.count(None)):
            index, status, value, pid = self._next_result()
            outcomes[index] = (status, value, pid)
        self._submitted, self._files = [], []
        self.drawn_by = [pid for _, _, pid in outcomes]
        for status, value, _ in outcomes:
            if status == "error":
                raise value
        return [value for _, value, _ in outcomes]

    def _next_result(self):
        """The next ``(index, status, value, pid)`` a renderer sent; ChildProcessError if the helper ended first."""
        helper = self._helper
        while self._results.empty():
            if not helper.is_alive() and self._results.empty():  # (a result may have come just before it ended)
                raise ChildProcessError(
                    f"the plot helper process ended unexpectedly (exit code {helper.exitcode}; out of memory?) "
                    "before drawing every figure; the CSV files are complete: run the command again for the plots"
                )
            multiprocessing.connection.wait([helper.sentinel], timeout=RESULT_POLL_S)
        return self._results.get()

    def close(self, now: bool = False) -> None:
        """Stop the renderers: after their queued jobs, or ``now`` (removing unfinished figures' temporary files)."""
        helper = self._helper
        if helper is None:
            return
        if not now:
            for _ in range(self._renderers):
                self._jobs.put(None)  # one each (a renderer that could not be forked leaves one unread)
        if now:
            helper.kill()  # its copies see their parent gone and exit (end_with_parent)
        helper.join(timeout=10)
        if helper.is_alive():  # stuck: stopped as if now
            helper.kill()
            helper.join()
        now = now or helper.exitcode != 0  # ended abnormally: what it had not read stays in the pipe
        self._jobs.close()
        if now:
            # the jobs never read stay in the pipe: do not wait at exit for the thread that writes them
            self._jobs.cancel_join_thread()
            self._remove_temporary_files()
        else:
            self._jobs.join_thread()  # its writer thread gone, the next PlotWorker may fork
        self._helper, self._renderers = None, 0

    def _remove_temporary_files(self) -> None:
        from ..plots import temporary_path

        for job, files in zip(self._submitted, self._files, strict=True):
            if job is None:  # submitted, not reported drawn
                for path in files:
                    temporary_path(path).unlink(missing_ok=True)

    def __enter__(self) -> PlotWorker:
        return self

    def __exit__(self, kind, error, trace) -> None:
        self.close(now=error is not None)  # a failed command does not wait for its plots
