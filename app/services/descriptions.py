"""Robots read from what a user sent (a description, a shared link): in a worker process, remembered.

Reading a description parses each entry and evaluates it at the given values. The parser's size and
growth rules bound that work, and it runs in a worker process anyway (app.workers: a job past its
limit is a killed process, not an awaited thread, and a thread doing one long sympy or bigint
operation would hold the GIL and so the event loop), so whatever slips past a rule costs one
worker READ_SECONDS and never stalls /api/health. The validated Description comes back pickled
(about 2 kB, 0.2 ms for the 4R) and is kept, keyed by the JSON text it was read from: a repeated
link, a page's lab and every websocket of that lab cost a dictionary lookup.
"""

import asyncio
import json
import threading
from collections import OrderedDict

from app import robots
from app.robots import share
from app.robots.description import DescriptionError
from app.workers import TimeLimit, shared_pool

READ_SECONDS = 5.0  # CPU seconds to read one description; a course robot takes 5-30 ms
REMEMBERED = 512  # descriptions (and refusals) kept by their text


def pool():
    """The worker processes that read descriptions."""
    return shared_pool("read", size=1, queue=16, memory_limit=1 << 30)


class Remembered:
    """An LRU of what each description text read to: its Description or its DescriptionError."""

    def __init__(self, size: int):
        self.size, self.items, self.lock = size, OrderedDict(), threading.Lock()

    def get(self, key: str):
        with self.lock:
            if key in self.items:
                self.items.move_to_end(key)
                return self.items[key]
        return None

    def put(self, key: str, value) -> None:
        with self.lock:
            self.items[key] = value
            while len(self.items) > self.size:
                self.items.popitem(last=False)


_known = Remembered(REMEMBERED)
_presets: dict[str, robots.Description] = {}


def _key(data: dict) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def preset(name: str) -> robots.Description:
    """A preset's description (the course's own text: read once per process, on the caller's thread)."""
    if name not in _presets:
        _presets[name] = robots.robot(name)
    return _presets[name]


def _answer(found):
    if isinstance(found, DescriptionError):
        raise found
    return found


async def description(spec: str | dict) -> robots.Description:
    """The validated robot of a preset name or a description's JSON; raises DescriptionError naming the field.

    Busy (the readers' queue is full) goes up to the route as 503 + Retry-After.
    """
    if isinstance(spec, str):
        if spec not in robots.PRESETS:
            return robots.robot(spec)  # the unknown-preset error, with the list of presets
        if spec in _presets:
            return _presets[spec]
        return await asyncio.to_thread(preset, spec)  # its checks (Newton-Euler's M at 9 q) take 10-100 ms
    if not isinstance(spec, dict):
        raise DescriptionError("robot", "must be an object (a description) or a preset name", spec)
    key = _key(spec)
    found = _known.get(key)
    if found is not None:
        return _answer(found)
    try:
        # robots.robot itself is the job: the workers' forkserver imported it already, where a function
        # of this module would import the whole API into a cold worker (seconds on a loaded machine).
        found = await pool().run(robots.robot, spec, time_limit=READ_SECONDS)
    except DescriptionError as error:
        found = error
    except TimeLimit as stopped:
        field = stopped.partial or "robot"
        found = DescriptionError(
            field,
            f"reading this entry was stopped after {READ_SECONDS:g} s of CPU: use a simpler expression",
        )
    _known.put(key, found)
    if isinstance(found, robots.Description):  # its pages link it by its normalized token: known too
        _known.put(_key(share.shared_part(found.source)), found)
    return _answer(found)


async def shared(token: str) -> robots.Description:
    """The validated robot of a shared link's token; raises DescriptionError naming 'd' or the field."""
    return await description(share.decode_json(token))  # the token's own checks are cheap and bounded


async def with_values(d: robots.Description, overrides: dict[str, float] | None) -> robots.Description:
    """The robot at overridden parameter values, checked as a description's own values are (in a
    worker: Newton-Euler's M at sampled q); raises DescriptionError naming `values.<name>`."""
    if not overrides:
        return d
    key = json.dumps([d.key, sorted(d.values.items()), sorted(overrides.items())], separators=(",", ":"))
    found = _known.get(key)
    if found is None:
        try:
            found = await pool().run(robots.checked_values, d, overrides, time_limit=READ_SECONDS)
        except DescriptionError as error:
            found = error
        _known.put(key, found)
    return _answer(found)


def remembered(spec: str | dict) -> robots.Description:
    """From any thread: the robot `description` read already (else read here, bounded by the parser's rules)."""
    if isinstance(spec, str):
        return preset(spec) if spec in robots.PRESETS else robots.robot(spec)
    key = _key(spec)
    found = _known.get(key)
    if found is None:
        try:
            found = robots.robot(spec)
        except DescriptionError as error:
            found = error
        _known.put(key, found)
    return _answer(found)


def remembered_token(token: str) -> robots.Description:
    """From any thread: the robot of a token read already by `shared`."""
    return remembered(share.decode_json(token))
