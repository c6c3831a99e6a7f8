"""Batch: results in order, a job's exception reaches the caller, and then the jobs not started are dropped."""

from pathlib import Path

import pytest

from pantomime.batch import CHUNKS_PER_WORKER, Batch

JOBS = 48  # 2 workers x CHUNKS_PER_WORKER chunks of 6


def _square(arm, context, item):
    return item * item + context


def _mark_then_fail_first(arm, context, item):
    """Leave a file per job run; job 0 fails at once, the others take 0.2 s each."""
    import time

    Path(context, f"{item}").touch()
    if item == 0:
        raise ValueError("job 0 failed")
    time.sleep(0.2)
    return item


@pytest.mark.parametrize("workers", [1, 2])
def test_the_results_come_in_the_jobs_order(arm, workers):
    with Batch(arm, workers=workers, context=1) as batch:
        assert batch.map(_square, range(JOBS)) == [i * i + 1 for i in range(JOBS)]


def test_a_jobs_error_reaches_the_caller_and_the_jobs_not_started_are_dropped(arm, tmp_path):
    with pytest.raises(ValueError, match="job 0 failed"):
        with Batch(arm, workers=2, context=str(tmp_path)) as batch:
            batch.map(_mark_then_fail_first, range(JOBS))
    ran = len(list(tmp_path.iterdir()))
    # job 0 alone of its chunk, and the chunks running or handed to the pool's call queue (its
    # workers + 1) finish: at most 5 of the 8; before, all 48 jobs ran before the error was seen
    chunk = JOBS // (2 * CHUNKS_PER_WORKER)
    assert ran <= 1 + 5 * chunk < JOBS, ran
