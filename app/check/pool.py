"""Judging in worker processes with an enforced time budget (issue 6: a runaway simplification
is stopped, not awaited).

Threads cannot be killed, processes can: each judgement runs in a worker process; if its
final verdict is not back within the budget the worker is killed and replaced, and the
request is answered from the numeric verdict the worker sent first (or as "not judged").

Workers come from a forkserver that preloads sympy once, so the first check pays the import
(about a second, outside the budget) and a replacement worker starts in milliseconds. The
pool starts lazily, on the first check, so creating the app stays fast. Workers end with
the server: daemonic processes are terminated at exit, and each worker also exits by itself
when the server process is gone (end of its pipe, or a watchdog on the server's pid).
"""

import atexit
import multiprocessing
import os
import queue
import resource
import signal
import threading
import time
from multiprocessing.connection import Connection

BUDGET = 1.0  # seconds for one judgement, enforced
START_TIMEOUT = 30.0  # seconds for a cold worker (first use: forkserver + sympy import)
ACQUIRE_TIMEOUT = 5.0  # seconds to wait for a free worker before answering "busy"
SIZE = 2  # workers: the machine has 2 cores
MEMORY_LIMIT = 1 << 30  # bytes of address space per worker: a runaway expand() fails instead of swapping


class CheckerBusy(RuntimeError):
    """Every worker stayed busy for ACQUIRE_TIMEOUT seconds."""


def _serve(conn: Connection, server_pid: int) -> None:
    """Worker loop: receive a job, send the messages its judgement reports, until the pipe ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the server, which then ends us
    try:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    except (ValueError, OSError):  # a lower hard limit already applies
        pass
    threading.Thread(target=_watch_server, args=(server_pid,), daemon=True).start()
    from app.check.judge import judge

    conn.send(("ready", None))
    while True:
        try:
            answer, expected, context = conn.recv()
        except (EOFError, OSError):
            return
        try:
            final = judge(answer, expected, context, report=lambda v: conn.send(("partial", v)))
            conn.send(("final", final))
        except (EOFError, OSError):
            return
        except Exception as exc:  # a sympy failure on a strange but valid tree: not equivalent
            conn.send(("failed", f"{type(exc).__name__}: {exc}"[:300]))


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


class Worker:
    """One judging process and our end of its pipe."""

    def __init__(self, ctx: multiprocessing.context.BaseContext):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, os.getpid()), daemon=True, name="rplab-check")
        self.process.start()
        child.close()
        try:
            if not self.conn.poll(START_TIMEOUT):
                raise EOFError
            self.conn.recv()  # ("ready", None)
        except (EOFError, OSError):
            self.stop()
            raise CheckerBusy("a checker process did not start") from None

    def stop(self) -> None:
        """Kill the process and reap it (no zombie, no leak)."""
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=2)
        self.conn.close()


class JudgePool:
    """A few workers, started on demand; `run` sends one job and returns its messages in budget."""

    def __init__(self, size: int = SIZE):
        self.size = size
        self._idle: queue.SimpleQueue[Worker] = queue.SimpleQueue()
        self._workers: set[Worker] = set()
        self._count = 0  # live or starting workers
        self._lock = threading.Lock()
        self._ctx: multiprocessing.context.BaseContext | None = None

    def _context(self) -> multiprocessing.context.BaseContext:
        if self._ctx is None:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["__main__", "app.check.judge"])  # import once, fork many
            self._ctx = ctx
        return self._ctx

    def _start(self) -> Worker | None:
        """A new worker if the pool has room, else None."""
        with self._lock:
            if self._count >= self.size:
                return None
            self._count += 1
        try:
            worker = Worker(self._context())
        except BaseException:
            with self._lock:
                self._count -= 1
            raise
        with self._lock:
            self._workers.add(worker)
        return worker

    def _acquire(self) -> Worker:
        deadline = time.monotonic() + ACQUIRE_TIMEOUT
        while True:
            try:
                worker = self._idle.get_nowait()
                if worker.process.is_alive():
                    return worker
                self._retire(worker)  # died while idle (killed from outside): replace it
            except queue.Empty:
                pass
            worker = self._start()
            if worker is not None:
                return worker
            if time.monotonic() > deadline:
                raise CheckerBusy("every checker process is busy; try again in a moment")
            try:
                return self._idle.get(timeout=0.05)
            except queue.Empty:
                pass

    def _retire(self, worker: Worker) -> None:
        with self._lock:
            if worker in self._workers:
                self._workers.discard(worker)
                self._count -= 1
        worker.stop()

    def warm(self) -> None:
        """Start one idle worker if there is none yet (call from a background thread)."""
        with self._lock:
            if self._count:
                return
        try:
            worker = self._start()
        except CheckerBusy:
            return
        if worker is not None:
            self._idle.put(worker)

    def run(self, job: tuple, budget: float = BUDGET) -> tuple[dict | None, dict | None, str]:
        """(final, partial, status) for one job; status is 'done', 'stopped' or 'failed'."""
        worker = self._acquire()
        partial = None
        deadline = time.monotonic() + budget
        try:
            worker.conn.send(job)
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not worker.conn.poll(remaining):
                    self._retire(worker)  # the runaway is stopped, not awaited
                    return None, partial, "stopped"
                kind, message = worker.conn.recv()
                if kind == "partial":
                    partial = message
                    continue
                if kind == "final":
                    self._idle.put(worker)
                    return message, partial, "done"
                self._retire(worker)  # a failure (MemoryError, say) may leave sympy's caches odd
                return None, partial, "failed"
        except (EOFError, OSError):
            self._retire(worker)
            return None, partial, "failed"

    def pids(self) -> list[int]:
        """The worker processes' ids (tests use them to check that none leaks)."""
        with self._lock:
            return [w.process.pid for w in self._workers if w.process.pid is not None]

    def close(self) -> None:
        """Stop every worker (at exit, or when a test wants a clean slate)."""
        with self._lock:
            workers = list(self._workers)
            self._workers.clear()
            self._count = 0
        for worker in workers:
            worker.stop()
        while True:
            try:
                self._idle.get_nowait()
            except queue.Empty:
                break


_pool: JudgePool | None = None
_pool_lock = threading.Lock()


def pool() -> JudgePool:
    """The process-wide pool, created on first use and closed at exit."""
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = JudgePool()
            atexit.register(_pool.close)
        return _pool


def warm_in_background() -> None:
    """Start one worker in a thread, so that the first check does not pay the cold start."""
    threading.Thread(target=pool().warm, daemon=True, name="rplab-check-warm").start()
