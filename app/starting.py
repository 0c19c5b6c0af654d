"""The app while it starts: the health check answers at once, everything else waits for the real app.

`rplab serve` binds its port before importing the web framework, sympy, scipy and Viser (about
1.5 s of imports on this machine, several seconds on a loaded one): `StartingApp` builds the real
app in a background thread, runs its lifespan on the server's loop, and from then on passes every
request straight to it. Until then a request other than the health check waits for the app (it is
never refused), so a page opened at once is the same page as later. If building fails, the process
says why and exits instead of answering health checks for an app that will never come.
"""

import asyncio
import contextlib
import json
import os
import sys
import threading
import traceback
from collections.abc import Callable
from typing import Any

from app import warmup
from app.settings import settings_from_env

HEALTH = "/api/health"
EXIT_FAILED = 3  # the process's exit status when the app could not be built or started


class StartingApp:
    """ASGI app that answers GET /api/health itself until `build()`'s app has started, then delegates."""

    def __init__(self, build: Callable[[], Any]):
        self.build = build
        self.app: Any = None
        self._started: asyncio.Future | None = None
        self._lifespan: Any = None
        body = json.dumps({"status": "ok"}).encode()
        self._health = (
            body,
            [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
                (b"x-rplab-worker", str(os.getpid()).encode()),  # as the real app's WorkerHeader says
            ],
        )

    async def __call__(self, scope, receive, send) -> None:
        if self.app is not None:
            return await self.app(scope, receive, send)
        if scope["type"] == "lifespan":
            return await self._serve_lifespan(receive, send)
        if scope["type"] == "http" and scope["path"] == HEALTH and scope["method"] == "GET":
            return await self._answer_health(send)
        await asyncio.shield(self._start())
        await self.app(scope, receive, send)

    def _start(self) -> asyncio.Future:
        if self._started is None:
            self._started = asyncio.ensure_future(self._build_and_start())
        return self._started

    async def _build_and_start(self) -> None:
        try:
            app = await _in_daemon_thread(self.build)
            lifespan = app.router.lifespan_context(app)
            await lifespan.__aenter__()
        except BaseException:
            print("rplab: the app could not start:", file=sys.stderr, flush=True)
            traceback.print_exc()
            sys.stderr.flush()
            os._exit(EXIT_FAILED)
        self._lifespan, self.app = lifespan, app

    async def _serve_lifespan(self, receive, send) -> None:
        await receive()  # lifespan.startup: the port is bound only after we answer it, so answer now
        self._start()
        await send({"type": "lifespan.startup.complete"})
        await receive()  # lifespan.shutdown
        if self._lifespan is not None:  # stopped while building: nothing started yet to stop
            await self._lifespan.__aexit__(None, None, None)
        await send({"type": "lifespan.shutdown.complete"})

    async def _answer_health(self, send) -> None:
        body, headers = self._health
        await send({"type": "http.response.start", "status": 200, "headers": headers})
        await send({"type": "http.response.body", "body": body})


def _in_daemon_thread(fn: Callable[[], Any]) -> asyncio.Future:
    """fn() in a daemon thread: a server stopped while it still imports exits at once, not after."""
    loop = asyncio.get_running_loop()
    future = loop.create_future()

    def run() -> None:
        result, error = None, None
        try:
            result = fn()
        except BaseException as raised:
            error = raised
        with contextlib.suppress(
            RuntimeError
        ):  # the server stopped meanwhile and its loop is closed: nobody waits
            loop.call_soon_threadsafe(_settle, future, result, error)

    threading.Thread(target=run, name="rplab-build", daemon=True).start()
    return future


def _settle(future: asyncio.Future, result: Any, error: BaseException | None) -> None:
    if future.done():
        return
    if error is not None:
        future.set_exception(error)
    else:
        future.set_result(result)


def serving(settings) -> StartingApp:
    """The app of `rplab serve` in one process: built from `settings` after the port answers."""

    def build():
        from app.main import create_app

        return create_app(settings)

    return StartingApp(build)


def worker_app() -> StartingApp:
    """The app of one `rplab serve --workers N` process (uvicorn's factory), built after the fork
    from the settings its parent exported."""

    def build():
        from app.main import create_app

        report_warm_up(f"worker {os.getpid()} ")
        warm_pools_after_warm_up()  # this worker's own checking and simulation pools
        return create_app(settings_from_env())

    return StartingApp(build)


def report_warm_up(who: str = "") -> None:
    """Say on the terminal when this process has warmed up, how long it took, and whether the model
    came from the disk cache: from then on nothing waits for it."""

    def report(warmed) -> None:
        from app import cache

        if warmed.exception() is None:
            source = f"loaded from {cache.cache_dir()}" if cache.loaded else "derived"
            print(
                f"rplab: {who}warmed up in {warmed.result():.2f} s (model {source} in {warmup.done.result():.2f} s)",
                flush=True,
            )

    warmup.warmed.add_done_callback(report)


def warm_pools_after_warm_up() -> None:
    """One idle worker in each bounded pool once this process has warmed up: no cold first check or
    simulation, and no worker start competing with the derivations for the CPU."""
    warmup.done.add_done_callback(lambda _done: warm_pools())


def warm_pools() -> None:
    """One idle worker in each bounded pool (in background threads)."""
    from app.api.ex4 import compute_pool
    from app.check.pool import warm_in_background
    from app.robots.exercises import typed
    from app.services import descriptions

    warm_in_background()
    compute_pool().warm_in_background()
    descriptions.pool().warm_in_background()  # a shared link's first reader is ready when it is clicked
    typed.pool().warm_in_background()
