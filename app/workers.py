"""Bounded pools of worker processes for CPU-heavy work: admission control.

A `WorkerPool` has `size` worker processes and room for `queue` more jobs waiting. `submit()` takes
a job at once or raises `Busy` at once (the API answers 503 + Retry-After); it never waits for
room, so a crowd gets quick answers instead of a 30 s stall, and the server's own thread pool and
event loop (``/api/health``, the lab) never wait behind heavy work.

A job is ``fn(*args)`` run in a worker process: ``fn`` is a module-level function, its arguments
and result are picklable. A job still running after its ``time_limit`` is stopped: threads cannot
be killed, processes can, so its worker is killed and replaced and the job ends with `TimeLimit`.
The limit counts the worker's CPU time (a cheap job on a crowded machine is not stopped for
waiting for a core), capped at WALL_FACTOR times the limit in wall time; a job stopped at that cap
before using its CPU time and before reporting anything ends as `Busy` (the machine is
overloaded), not as `TimeLimit`.
Inside a worker a job may call `report(value)`; the last value reported comes back even when the
job is stopped (the checker reports its numeric verdict before trying the symbolic one).

Workers come from one forkserver that imports sympy and the solvers once (``PRELOAD``), so a
replacement starts in milliseconds; each runs at a lower priority than the server, under a memory
limit, and exits by itself when the server process is gone. Pools start no process until their
first job (or `warm()`).

Use, e.g. for deriving a new robot's model (a route maps `Busy` to 503 + Retry-After and
`TimeLimit` to 422 through ``app.api.errors``)::

    from app.workers import shared_pool

    DERIVE = shared_pool("derive", size=1, queue=4, memory_limit=4 << 30)
    model = await DERIVE.run(derive_robot, description, time_limit=60.0)
"""

import asyncio
import atexit
import concurrent.futures
import contextlib
import math
import multiprocessing
import os
import pickle
import queue as queue_module
import resource
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from app.logs import configure_worker_log

# imported once in the forkserver
PRELOAD = ["__main__", "app.check.judge", "app.exercises.ex4", "app.robots.exercises.typed"]
START_TIMEOUT = 30.0  # seconds for a cold worker (first use: forkserver start, imports, initializer)
MEMORY_LIMIT = 1 << 30  # bytes of address space per worker: a runaway expand() fails instead of swapping
NICENESS = 2  # workers yield a little to the server's event loop (more starves them on a shared machine)
WALL_FACTOR = 3.0  # a job's time limit counts CPU time, but never more than this times it in wall time
_CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


class Busy(RuntimeError):
    """Every worker is busy and the queue is full: try again after `retry_after` seconds."""

    def __init__(self, message: str, retry_after: int = 1):
        super().__init__(message)
        self.retry_after = retry_after


class Admission:
    """At most `running` jobs at once in threads of their own and `waiting` more; beyond that, Busy at once.

    For in-process work whose inputs do not pickle (a motion compiled from typed text) but which can
    take seconds of CPU (Newton-Euler in Python for a robot too large to derive): a crowd of such
    requests cannot fill the server's thread pool, and at most `running` threads share the GIL with
    the event loop. A job counts until its thread finishes, even if its client has gone.

    Threads cannot be killed, so a job with a `time_limit` (CPU seconds of its thread, capped at
    WALL_FACTOR times it in wall time, as a worker process's) or a `stop` event ends at its next
    `checkpoint()`: the solvers call it in their inner loops (each evaluation of the dynamics).
    """

    def __init__(self, name: str, running: int, waiting: int, retry_after: int = 2):
        self.name, self.limit, self.retry_after = name, running + waiting, retry_after
        self._threads = concurrent.futures.ThreadPoolExecutor(running, thread_name_prefix=f"rplab-{name}")
        self._lock = threading.Lock()
        self._admitted = 0

    def submit(
        self,
        fn: Callable,
        *args: Any,
        time_limit: float | None = None,
        stop: threading.Event | None = None,
    ) -> concurrent.futures.Future:
        """From any thread: admit fn(*args) (a Future of its result) or raise Busy at once."""
        with self._lock:
            if self._admitted >= self.limit:
                raise Busy(f"the server is busy with {self.name} work; try again shortly", self.retry_after)
            self._admitted += 1
        try:
            future = self._threads.submit(_within_budget, fn, args, time_limit, stop)
        except BaseException:
            self._release(None)
            raise
        future.add_done_callback(self._release)
        return future

    async def run(self, fn: Callable, *args: Any, time_limit: float | None = None) -> Any:
        """From the event loop: fn(*args) in one of this admission's threads, or Busy if it is full."""
        return await asyncio.wrap_future(self.submit(fn, *args, time_limit=time_limit))

    def _release(self, _future: concurrent.futures.Future | None) -> None:
        with self._lock:
            self._admitted -= 1


class Stopped(RuntimeError):
    """An admitted job was stopped by its submitter (a newer request superseded it)."""


@dataclass
class _Budget:
    """What an admitted job may still use: its thread's CPU time and wall time from its start."""

    cpu_start: float
    wall_start: float
    time_limit: float | None
    stop: threading.Event | None


_budget = threading.local()  # the admitted job running in this thread, if any
_closing = threading.Event()  # the server is stopping: admitted jobs end at their next checkpoint


def within_budget(fn: Callable, args: tuple, time_limit: float | None, stop: threading.Event | None) -> Any:
    """fn(*args) with a budget its solvers' `checkpoint()` calls end cleanly (in a thread, or a worker job)."""
    return _within_budget(fn, args, time_limit, stop)


def _within_budget(fn: Callable, args: tuple, time_limit: float | None, stop: threading.Event | None) -> Any:
    _budget.current = _Budget(time.thread_time(), time.monotonic(), time_limit, stop)
    try:
        checkpoint()  # stopped while it waited: no work at all
        return fn(*args)
    finally:
        _budget.current = None


def checkpoint() -> None:
    """From a solver's loop: end the admitted job running in this thread if it must end (else nothing).

    Raises Stopped (its submitter stopped it), TimeLimit (it used its time limit of CPU) or Busy (it
    could not get that CPU within WALL_FACTOR times the limit: the machine is overloaded). Outside
    an admitted job (a test, the lab's live readouts) it does nothing.
    """
    budget = getattr(_budget, "current", None)
    if budget is None:
        return
    if _closing.is_set():
        raise Stopped("the server is stopping")
    if budget.stop is not None and budget.stop.is_set():
        raise Stopped("superseded by a newer request")
    limit = budget.time_limit
    if limit is None:
        return
    if time.thread_time() - budget.cpu_start >= limit:
        raise TimeLimit(f"the computation was stopped after {limit:g} s")
    if time.monotonic() - budget.wall_start >= WALL_FACTOR * limit:
        raise Busy("The server is overloaded: the computation could not get its CPU time. Please try again.")


class TimeLimit(RuntimeError):
    """The job was stopped after its time limit; `partial` is the last value it reported."""

    def __init__(self, message: str, partial: Any = None):
        super().__init__(message)
        self.partial = partial


class WorkerFailed(RuntimeError):
    """The worker died or its job raised something that cannot cross a process boundary."""


@dataclass
class Outcome:
    """How a job ended: 'done' (result), 'raised' (error), 'stopped' (it used its time limit of CPU),
    'overloaded' (stopped at the wall-time cap before using it: the machine is too busy) or 'failed'."""

    status: str
    result: Any = None
    error: BaseException | None = None
    partial: Any = None
    seconds: float = 0.0
    exhausted: bool = False  # stopped after using its whole time limit of CPU (not for want of a core)

    def value(self) -> Any:
        """The job's result, or the exception it stands for."""
        if self.status == "done":
            return self.result
        if self.status == "raised" and self.error is not None:
            raise self.error
        if self.status == "stopped":
            raise TimeLimit(f"the computation was stopped after {self.seconds:g} s", self.partial)
        if self.status == "overloaded":
            raise Busy(
                "The server is overloaded: the computation could not get its CPU time. Please try again."
            )
        raise WorkerFailed(str(self.error) if self.error else "the worker process failed")


# --- inside a worker process ------------------------------------------------------------------

_conn: Connection | None = None
_serving = False  # a partial result sent by the start-up function would be read as the worker's "ready"


def in_worker() -> bool:
    """Whether this process is one of the pools' workers (a job there never submits to a pool)."""
    return _conn is not None


def report(value: Any) -> None:
    """From a job inside a worker: send a partial result (kept if the job is stopped later)."""
    if _conn is not None and _serving:
        _conn.send(("partial", value))


def _serve(conn: Connection, server_pid: int, memory_limit: int, initializer: str | None) -> None:
    """Worker loop: run each job received, send its messages, until the pipe ends."""
    global _conn, _serving
    _conn = conn
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the server, which then ends us
    with contextlib.suppress(ValueError, OSError):  # a lower hard limit already applies
        resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))
    with contextlib.suppress(OSError):
        os.nice(NICENESS)
    threading.Thread(target=_watch_server, args=(server_pid,), daemon=True).start()
    configure_worker_log()  # a user's expression may warn (numpy overflow) here as in the server
    if initializer:
        module, _, name = initializer.partition(":")
        getattr(__import__(module, fromlist=[name]), name)()
    try:
        conn.send(("ready", None))
    except OSError:  # the server stopped while this worker started (warmed just before a stop)
        return
    _serving = True
    while True:
        try:
            fn, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            message = ("done", fn(*args))
        except Exception as exc:
            message = ("raised", exc if _travels(exc) else WorkerFailed(f"{type(exc).__name__}: {exc}"[:300]))
        try:
            conn.send(message)
        except (EOFError, OSError):
            return
        except Exception as exc:  # the result does not pickle
            conn.send(("failed", f"{type(exc).__name__}: {exc}"[:300]))


def _travels(exc: BaseException) -> bool:
    """Whether the exception survives pickling both ways (a custom __init__ may not)."""
    try:
        pickle.loads(pickle.dumps(exc))
        return True
    except Exception:
        return False


def _watch_server(server_pid: int) -> None:
    """Exit the worker if the server process disappeared (killed without running atexit)."""
    while True:
        time.sleep(0.5)
        try:
            os.kill(server_pid, 0)
        except ProcessLookupError:
            os._exit(0)
        except PermissionError:
            pass


# --- in the server -----------------------------------------------------------------------------

_context: multiprocessing.context.BaseContext | None = None
_context_lock = threading.Lock()


def _forkserver() -> multiprocessing.context.BaseContext:
    global _context
    with _context_lock:
        if _context is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(PRELOAD)  # import once, fork many
            _context = ctx
        return _context


class Worker:
    """One worker process and our end of its pipe."""

    def __init__(self, name: str, memory_limit: int, initializer: str | None):
        ctx = _forkserver()
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_serve, args=(child, os.getpid(), memory_limit, initializer), daemon=True, name=name
        )
        self.process.start()
        child.close()
        try:
            if not self.conn.poll(START_TIMEOUT):
                raise EOFError
            kind, _ = self.conn.recv()
            if kind != "ready":
                raise EOFError
        except (EOFError, OSError):
            self.stop()
            raise WorkerFailed("a worker process did not start") from None

    def cpu_seconds(self) -> float | None:
        """CPU time the worker has used so far (Linux /proc), or None where that cannot be read."""
        try:
            with open(f"/proc/{self.process.pid}/stat") as stat:
                fields = stat.read().rpartition(")")[2].split()
            return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
        except (OSError, ValueError, IndexError):
            return None

    def run(self, fn: Callable, args: tuple, time_limit: float) -> tuple[Outcome, bool]:
        """(outcome, reusable): send one job and wait for its end, at most time_limit seconds of CPU.

        The limit counts the worker's CPU time, so a busy machine does not stop a cheap job that
        merely waited for a core; WALL_FACTOR x time_limit of wall time is the limit in any case.
        """
        partial = None
        start = time.monotonic()
        start_cpu = self.cpu_seconds()
        deadline, hard_deadline = start + time_limit, start + WALL_FACTOR * time_limit
        try:
            self.conn.send((fn, args))
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    used = self.cpu_seconds()
                    spare = (
                        time_limit - (used - start_cpu) if used is not None and start_cpu is not None else 0
                    )
                    if spare <= 0.01:
                        return Outcome("stopped", partial=partial, seconds=time_limit, exhausted=True), False
                    remaining = min(spare, hard_deadline - time.monotonic())
                    if remaining <= 0.01:  # it could not get its CPU time: the machine is overloaded
                        status = "stopped" if partial is not None else "overloaded"  # answer what it found
                        return Outcome(status, partial=partial, seconds=time_limit), False
                    deadline = time.monotonic() + remaining  # it waited for a core: give it its CPU time
                    continue
                if not self.conn.poll(remaining):
                    continue
                kind, message = self.conn.recv()
                if kind == "partial":
                    partial = message
                    continue
                elapsed = time.monotonic() - start
                if kind == "done":
                    return Outcome("done", result=message, partial=partial, seconds=elapsed), True
                if kind == "raised":
                    # A MemoryError may leave sympy's caches odd: start afresh after one.
                    fresh = not isinstance(message, MemoryError)
                    return Outcome("raised", error=message, partial=partial, seconds=elapsed), fresh
                return Outcome("failed", error=WorkerFailed(message), partial=partial, seconds=elapsed), False
        except Exception as exc:  # the pipe broke (the worker died) or a message would not unpickle
            failure = WorkerFailed(f"the worker process failed ({type(exc).__name__})")
            return Outcome("failed", error=failure, partial=partial), False

    def stop(self) -> None:
        """Kill the process and reap it (no zombie, no leak)."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=2)
        # the pipe may already be gone with a worker that failed (EBADF seen at shutdown): stopping must
        # not raise, or the app's exit fails after its last answer
        with contextlib.suppress(OSError):
            self.conn.close()


class WorkerPool:
    """`size` worker processes and at most `queue` waiting jobs; beyond that, `Busy` at once."""

    def __init__(
        self,
        name: str,
        size: int = 2,
        queue: int = 16,
        memory_limit: int = MEMORY_LIMIT,
        initializer: str | None = None,
    ):
        self.name, self.size, self.queue = name, size, queue
        self.memory_limit, self.initializer = memory_limit, initializer
        self._idle: queue_module.SimpleQueue[Worker] = queue_module.SimpleQueue()
        self._workers: set[Worker] = set()
        self._lock = threading.Lock()
        self._admitted = 0  # jobs running or waiting
        self._threads = concurrent.futures.ThreadPoolExecutor(size, thread_name_prefix=f"rplab-{name}")

    @property
    def load(self) -> int:
        """Jobs running or waiting now."""
        with self._lock:
            return self._admitted

    def submit(self, fn: Callable, *args: Any, time_limit: float) -> concurrent.futures.Future:
        """Admit a job (a Future of its Outcome) or raise Busy at once."""
        with self._lock:
            if self._admitted >= self.size + self.queue:
                raise Busy(
                    f"The server is busy: all {self.size} {self.name} workers are working and "
                    f"{self.queue} more jobs are waiting. Please try again in a moment.",
                    retry_after=max(1, math.ceil(min(time_limit, 10.0) / 2)),
                )
            self._admitted += 1
        try:
            return self._threads.submit(self._execute, fn, args, time_limit)
        except BaseException:
            self._release()
            raise

    async def run(self, fn: Callable, *args: Any, time_limit: float) -> Any:
        """From the event loop: the job's result (or its exception, Busy, TimeLimit, WorkerFailed)."""
        outcome = await asyncio.wrap_future(self.submit(fn, *args, time_limit=time_limit))
        return outcome.value()

    def call(self, fn: Callable, *args: Any, time_limit: float) -> Any:
        """From a thread: the same as `run`, blocking."""
        return self.submit(fn, *args, time_limit=time_limit).result().value()

    def _release(self) -> None:
        with self._lock:
            self._admitted -= 1

    def _execute(self, fn: Callable, args: tuple, time_limit: float) -> Outcome:
        try:
            try:
                worker = self._take()
            except WorkerFailed as exc:
                return Outcome("failed", error=exc)
            outcome, reusable = worker.run(fn, args, time_limit)
            if reusable:
                self._idle.put(worker)
            else:
                self._retire(worker)  # a runaway is stopped, not awaited
            return outcome
        finally:
            self._release()

    def _take(self) -> Worker:
        """An idle live worker, or a new one (at most `size` run jobs at a time: one per thread)."""
        while True:
            try:
                worker = self._idle.get_nowait()
            except queue_module.Empty:
                break
            if worker.process.is_alive():
                return worker
            self._retire(worker)  # died while idle (killed from outside): replace it
        worker = Worker(f"rplab-{self.name}", self.memory_limit, self.initializer)
        with self._lock:
            self._workers.add(worker)
        return worker

    def _retire(self, worker: Worker) -> None:
        with self._lock:
            self._workers.discard(worker)
        worker.stop()

    def warm(self) -> None:
        """Start one idle worker if there is none yet (blocking: call it from a background thread)."""
        with self._lock:
            if self._workers:
                return
        try:
            worker = self._take()
        except WorkerFailed:
            return
        self._idle.put(worker)

    def warm_in_background(self) -> None:
        """`warm()` in a thread, so that the first job does not pay the cold start."""
        threading.Thread(target=self.warm, daemon=True, name=f"rplab-{self.name}-warm").start()

    def pids(self) -> list[int]:
        """The worker processes' ids (tests use them to check that none leaks)."""
        with self._lock:
            return [w.process.pid for w in self._workers if w.process.pid is not None]

    def close(self) -> None:
        """Stop every worker (at exit, or when a test wants a clean slate)."""
        with self._lock:
            workers = list(self._workers)
            self._workers.clear()
        for worker in workers:
            worker.stop()
        while True:
            try:
                self._idle.get_nowait()
            except queue_module.Empty:
                break


_pools: dict[str, WorkerPool] = {}
_pools_lock = threading.Lock()


def shared_pool(name: str, **config: Any) -> WorkerPool:
    """The process-wide pool called `name`, created on first use (with `config`) and closed at exit."""
    with _pools_lock:
        if name not in _pools:
            _pools[name] = WorkerPool(name, **config)
            atexit.register(_pools[name].close)
        return _pools[name]


def closing() -> bool:
    """Whether the server is stopping (close_all called, open_all not since)."""
    return _closing.is_set()


def open_all() -> None:
    """At start-up: admitted jobs run again (an app started after another stopped, as tests do)."""
    _closing.clear()


def close_all() -> None:
    """At shutdown: end every admitted thread job at its next checkpoint and kill every worker process.

    Their threads then return at once, so the interpreter, which joins them before it exits, does
    not wait for a job's time limit.
    """
    _closing.set()
    with _pools_lock:
        pools = list(_pools.values())
    for pool in pools:
        pool.close()
