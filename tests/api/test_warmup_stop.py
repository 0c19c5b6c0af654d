"""A warm-up the server's stop cuts short (its workers killed under it) ends quietly; any other failure
of the warm-up is still raised (and printed) as the bug it is."""

import concurrent.futures
import threading

import pytest

from app import warmup, workers
from app.workers import WorkerFailed


def killed() -> float:
    raise WorkerFailed("the worker process failed (EOFError)")


@pytest.fixture
def fresh_warm_up(monkeypatch):
    # the process's own warm-up (an earlier test's app started it) must be over: it sets these futures
    if warmup._thread is not None:
        warmup._thread.join()
    monkeypatch.setattr(warmup, "done", concurrent.futures.Future())
    monkeypatch.setattr(warmup, "warmed", concurrent.futures.Future())
    monkeypatch.setattr(warmup, "warm_up", killed)


@pytest.mark.usefixtures("fresh_warm_up")
def test_a_warm_up_cut_short_by_the_stop_ends_quietly(monkeypatch):
    stopping = threading.Event()
    stopping.set()
    monkeypatch.setattr(workers, "_closing", stopping)
    warmup._warm()  # no exception out of the warm-up thread
    assert isinstance(warmup.done.exception(), WorkerFailed)  # a request still waiting is told


@pytest.mark.usefixtures("fresh_warm_up")
def test_a_warm_up_that_fails_while_serving_raises(monkeypatch):
    monkeypatch.setattr(workers, "_closing", threading.Event())
    with pytest.raises(WorkerFailed):
        warmup._warm()
    assert isinstance(warmup.warmed.exception(), WorkerFailed)
