"""Models of descriptions for the adapters: from memory or disk at once, else derived in a worker process.

Deriving a description never seen is the only symbolic work on a request path. It runs in a worker
process with a time limit (app.workers), in one of two lanes chosen by a cheap cost estimate
(app.robots.derivation.cost): a light lane for the course's robots and a heavy lane of its own for
costly ones, so a small new robot never waits behind a classmate's heavy ones. A request that needs
only numbers (dynamics, exercises, the lab, a page) never queues a heavy derivation: it gets
Newton-Euler's numbers at once. Within a lane, the waiting client served least recently goes next
(clients are told apart by address), each may have only a few jobs waiting, and requests for a robot
already being derived wait for that one job. A full lane answers 503 + Retry-After at once; a derivation past its
limit is stopped (422); the event loop, /api/health and the lab never wait behind it.
"""

import asyncio
from collections import deque
from dataclasses import dataclass

from app import cache, robots
from app.errors import RequestError
from app.robots import numeric
from app.robots.derivation import Intractable, RobotModel
from app.workers import Busy, in_worker, shared_pool

TIME_LIMIT = 30.0  # seconds; a course robot takes 0.2-2 s
COMPILE_SECONDS = 60.0  # CPU seconds to print and compile one model's numeric functions (3R: 1-2 s)
MAX_CLIENTS = 4096  # addresses remembered by a lane for their turn


def compile_in_worker(model: RobotModel) -> dict:
    """From a server thread: the model's numeric functions printed and compiled in a worker process.

    compile() of a large model's printed source holds the GIL for up to a second (0.6 s seen for the
    spatial 3R at load 9), and in a server thread that stalls the event loop, /api/health too; the
    server only loads the marshalled code. A job already in a worker compiles where it is.
    """
    if in_worker():
        return numeric.compiled_code(model, model.tool)
    pool = shared_pool("compile", size=1, queue=16, memory_limit=2 << 30)
    return pool.call(numeric.compiled_code, model, model.tool, time_limit=COMPILE_SECONDS)


robots.compile_elsewhere = compile_in_worker


def derive_and_store(description: robots.Description, known=None) -> tuple[RobotModel | None, robots.Verdict]:
    """In a worker: derive (or load) the model, then check M(q) positive definite at the given values;
    the disk cache keeps the model for every later process.

    `known` is (M, q) of a model the caller holds already (the same shape at other values): only
    the check runs, on that symbolic M, and no model comes back.
    """
    if known is not None:
        return None, robots.check_definite(description, *known)
    model = robots.model(description)
    return model, robots.check_definite(description, model.M, model.q)


def intractable(error: Intractable) -> RequestError:
    """The 422 for a robot too large to derive symbolically."""
    return RequestError(("body", "robot", "joints"), str(error), "intractable")


@dataclass
class _Job:
    description: robots.Description
    done: asyncio.Future
    known: tuple | None = None  # (M, q) when only M's definiteness at new values is asked


class FairLane:
    """Derivations in `workers` processes; the next job is the waiting client's served least recently.

    So a client arriving behind another's backlog is served as soon as a worker is free, before that
    backlog's next job: a plain queue (or turns in order of arrival) would put it behind one more.

    At most `per_client` jobs of one client address and `waiting` in all wait; beyond that, Busy at
    once. Built and used on the event loop only (no lock needed).
    """

    def __init__(self, name: str, workers: int, waiting: int, per_client: int, memory_limit: int):
        self.name, self.workers, self.waiting, self.per_client = name, workers, waiting, per_client
        self.memory_limit = memory_limit
        self.queues: dict[str, deque[_Job]] = {}  # client -> its waiting jobs
        self.served: dict[str, int] = {}  # client -> when it was last served (a dispatch count)
        self.dispatched = 0
        self.running = 0

    def pool(self):
        return shared_pool(self.name, size=self.workers, queue=0, memory_limit=self.memory_limit)

    @property
    def queued(self) -> int:
        return sum(len(q) for q in self.queues.values())

    def submit(
        self, client: str, description: robots.Description, known: tuple | None = None
    ) -> asyncio.Future:
        """Queue a derivation (a future of its model and verdict) or raise Busy at once."""
        mine = self.queues.get(client)
        if self.queued >= self.waiting or (mine is not None and len(mine) >= self.per_client):
            retry = max(1, round(TIME_LIMIT / 10))
            raise Busy(
                f"The server is busy deriving robots ({self.queued} waiting, at most {self.per_client} "
                "per client). Please try again in a moment.",
                retry_after=retry,
            )
        job = _Job(description, asyncio.get_running_loop().create_future(), known)
        self.queues.setdefault(client, deque()).append(job)
        self._dispatch()
        return job.done

    def _dispatch(self) -> None:
        while self.running < self.workers and self.queues:
            client = min(self.queues, key=lambda c: self.served.get(c, -1))
            jobs = self.queues[client]
            job = jobs.popleft()
            if not jobs:
                del self.queues[client]
            self.dispatched += 1
            self.served[client] = self.dispatched
            if len(self.served) > MAX_CLIENTS:  # forget the clients with nothing waiting
                self.served = {c: n for c, n in self.served.items() if c in self.queues}
            self.running += 1
            asyncio.ensure_future(self._run(job))

    async def _run(self, job: _Job) -> None:
        try:
            model = await self.pool().run(derive_and_store, job.description, job.known, time_limit=TIME_LIMIT)
        except BaseException as error:  # noqa: BLE001 - every outcome goes to the waiting requests
            if not job.done.done():
                job.done.set_exception(error)
        else:
            if not job.done.done():
                job.done.set_result(model)
        finally:
            self.running -= 1
            self._dispatch()


LIGHT = FairLane("derive", workers=1, waiting=8, per_client=2, memory_limit=4 << 30)
HEAVY = FairLane("derive heavy", workers=1, waiting=2, per_client=1, memory_limit=4 << 30)
_deriving: dict[str, asyncio.Future] = {}  # description key -> the one job deriving it


def _forget(key: str, done: asyncio.Future) -> None:
    _deriving.pop(key, None)
    if not done.cancelled():
        done.exception()  # retrieved here too: every requester may have gone


def client_of(request) -> str:
    """The requester's address (a Request or a WebSocket), whose turn it is in a derivation lane."""
    return request.client.host if request.client else "?"


async def model_of(
    description: robots.Description,
    client: str = "",
    numeric: bool = False,
    loc: tuple = ("body", "robot", "links"),
) -> RobotModel:
    """The model; raises Intractable for a robot too large to derive, Busy if its lane is full.

    `client` is the requester's address (whose turn it is in the lane); with `numeric`, the caller can
    use Newton-Euler's numbers instead, so a robot estimated costly raises Intractable at once. An M(q)
    not positive definite at the description's values is a 422 at `loc`.
    """
    # M(q)'s definiteness depends on the values too: a stored model with new values is checked again,
    # in a worker (the check is symbolic work), on the model in memory when there is one.
    if robots.definite_known(description):
        if robots.in_memory(description):
            return robots.model(description)
        if cache.enabled() and robots.on_disk(description):  # unpickling takes 0.1-1 s: off the loop
            return await asyncio.to_thread(robots.model, description)
    if why := robots.known_intractable(description):  # tried once already: no worker job to learn it again
        raise Intractable(why)
    heavy = robots.heavy(description)
    if heavy and numeric:
        raise Intractable(robots.HEAVY_REASON)
    held = robots.model(description) if robots.in_memory(description) else None
    known = None if held is None else (held.M, held.q)
    key = robots.values_key(description)  # one job per shape and values
    pending = _deriving.get(key)
    if pending is None:
        pending = (HEAVY if heavy else LIGHT).submit(client, description, known)
        _deriving[key] = pending
        pending.add_done_callback(lambda done: _forget(key, done))
    try:
        model, verdict = await asyncio.shield(pending)  # a client that leaves does not cancel the others' job
    except robots.NotPositiveDefinite as error:
        raise RequestError(loc, str(error), "description_error") from None
    if model is None:  # only the check ran: the shape's model is the one held here (or on disk)
        model = held if held is not None else await asyncio.to_thread(robots.model, description)
    robots.remember(description, model, verdict)
    return model
