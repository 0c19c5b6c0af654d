"""A worker whose start-up function reports progress (as the engine's derivation does) still starts and
answers its first job: the progress must not be read as the worker's "ready"."""

import math

from app.workers import WorkerPool, report


def reports_while_starting() -> None:
    """A pool's start-up function that sends a partial result, as deriving a model there does."""
    report("half way")


def test_a_start_up_that_reports_progress_still_gives_a_working_worker():
    pool = WorkerPool("reporting-start", size=1, queue=2, initializer=f"{__name__}:reports_while_starting")
    try:
        assert pool.call(math.factorial, 5, time_limit=60) == 120
        assert pool.call(math.factorial, 6, time_limit=60) == 720  # and the next job on it
    finally:
        pool.close()
