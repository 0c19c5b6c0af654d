"""Derive and compile every model and solver once per process, after the port answers.

Start-up binds the port first and warms in a background thread: a health check answers at once,
and `WarmGate` holds any other request until the derivations are done (it waits, it never fails),
so a page or a lab opened during warm-up gets the same answer as afterwards. Steps added with
`also_warm` (the exam page's render) run after that; whoever needs one of them before it is
finished waits for it on its own.
"""

import asyncio
import concurrent.futures
import threading
import time
from collections.abc import Callable, Iterable

# Requests that need nothing derived: the health check (load balancers, start-up probes) and files.
UNGATED = ("/api/health", "/static/")

done: concurrent.futures.Future = concurrent.futures.Future()  # the derivations: their seconds
warmed: concurrent.futures.Future = concurrent.futures.Future()  # and every added step: the seconds of all
_steps: list[Callable[[], object]] = []
_lock = threading.Lock()
_thread: threading.Thread | None = None


def warm_up() -> float:
    """Run every derivation and compilation; return the seconds it took."""
    start = time.perf_counter()
    # Imported here, not above: app.starting imports this module before the port is bound, and these
    # import sympy and derive nothing until called.
    from app.exercises import ex1, ex2, ex3, ex4, ex5, rp
    from app.quantities import quantities

    for module in (rp, ex1, ex2, ex3, ex4, ex5):
        module.warm()
    quantities()
    return time.perf_counter() - start


def also_warm(step: Callable[[], object]) -> None:
    """Add a step (an adapter's page render) to the warm-up, run after the derivations; it must be
    safe to call concurrently with a request that needs its result (a cache behind a lock)."""
    with _lock:
        if step not in _steps:
            _steps.append(step)


def start_warming(then: Iterable[Callable[[], object]] = ()) -> concurrent.futures.Future:
    """Start this process's warm-up in a daemon thread unless it has started; `done` tells when it ends."""
    global _thread
    with _lock:
        for step in then:
            done.add_done_callback(lambda _future, step=step: step())
        if _thread is None:
            _thread = threading.Thread(target=_warm, name="rplab-warm-up", daemon=True)
            _thread.start()
    return done


def _warm() -> None:
    start = time.perf_counter()
    try:
        seconds = warm_up()
    except BaseException as error:  # every gated request then reports it instead of waiting forever
        done.set_exception(error)
        warmed.set_exception(error)
        from app import workers  # here: importing it at start-up would cost the port's first answer

        if workers.closing():  # the server stopped while warming (its workers killed): no bug to print
            return
        raise
    done.set_result(seconds)
    with _lock:
        steps = list(_steps)
    try:
        for step in steps:
            step()
    except BaseException as error:
        warmed.set_exception(error)
        raise
    warmed.set_result(time.perf_counter() - start)


class WarmGate:
    """ASGI middleware: every request but the health check and static files waits for the derivations."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if not done.done() and scope["type"] in ("http", "websocket") and not _ungated(scope["path"]):
            await asyncio.wrap_future(start_warming())
        await self.app(scope, receive, send)


def _ungated(path: str) -> bool:
    return path == UNGATED[0] or path.startswith(UNGATED[1])
