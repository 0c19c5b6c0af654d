"""Models of descriptions for the adapters: from memory or disk at once, else derived off the event loop.

Deriving a description never seen is the only symbolic work on a request path. It
runs in one worker thread at a time, behind a bounded queue: a full queue is a
`Busy` (503 + Retry-After), so a crowd of new robots cannot stall the server.
"""

import asyncio
import threading

from app import cache, robots
from app.api.errors import RequestError
from app.robots.derivation import Intractable, RobotModel

QUEUE = 4  # derivations waiting or running at once
_slots = threading.BoundedSemaphore(QUEUE)
_one_at_a_time = threading.Lock()


class Busy(RuntimeError):
    """Too many new robots are being derived; try again in `retry_after` seconds."""

    retry_after = 5


def _derive(description: robots.Description) -> RobotModel:
    with _one_at_a_time:
        return robots.model(description)


def intractable(error: Intractable) -> RequestError:
    """The 422 for a robot too large to derive symbolically."""
    return RequestError(("body", "robot", "joints"), str(error), "intractable")


async def model_of(description: robots.Description) -> RobotModel:
    """The model; raises Intractable for a robot too large to derive, Busy if the queue is full."""
    if robots.in_memory(description) or (cache.enabled() and robots.on_disk(description)):
        m = robots.model(description)
    else:
        if not _slots.acquire(blocking=False):
            raise Busy("several new robots are being derived right now; try again in a few seconds")
        try:
            m = await asyncio.to_thread(_derive, description)
        finally:
            _slots.release()
    return m


async def busy(request, exc: Busy):
    """503 with Retry-After: the derivation queue is full (shared/API.md, "Overload and size")."""
    from fastapi.responses import JSONResponse

    return JSONResponse(
        status_code=503,
        content={"detail": str(exc)},
        headers={"Retry-After": str(exc.retry_after)},
    )
