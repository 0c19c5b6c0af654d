"""How the presenter's state reaches every worker: in-process (one worker), or through Redis.

The worker whose lab holds the presenter's tab publishes its snapshot every tick (30 Hz, a few
hundred bytes); every worker, that one included, takes the freshest snapshot of the presenter who
connected last and mirrors it in its own shared session for its own followers. A presenter unheard
of for ``presence_s`` is away. Each worker also reports its counts (followers, explorers, presenters,
connections) once a second, so the student count and the connection cap hold for the whole course.

``LocalBus`` is the embedded default: no Redis, one process, exactly the in-process classroom.
``RedisBus`` uses Redis pub/sub for the state and two hashes, updated by Lua scripts (atomic on the
Redis server), for the counts and the connection cap. Redis going away never stops a worker: its
followers see "reconnecting", its cap falls back to its own count, and it subscribes again when
Redis is back.

Whatever a worker publishes is sealed (``app.lab.classroom.seal``: an HMAC under a key derived from the
presenter's secret, with a sequence and a send time); a message that does not verify, or a replay,
is dropped and counted, so a program that reaches Redis without the secret cannot drive the room.
"""

import contextlib
import hashlib
import json
import logging
import os
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from app.lab.classroom.seal import Sealer
from app.lab.classroom.state import clean_snapshot

log = logging.getLogger("rplab.classroom")

COUNT_KEYS = ("followers", "explorers", "presenters")
BEAT_S = 1.0  # s between a worker's count reports
STALE_S = 5.0  # s after which a silent worker's counts and connections no longer count
RETRY_S = 0.5  # s between attempts to reach Redis again


@dataclass
class Heard:
    """A presenter's snapshot as a bus received it."""

    worker: str
    since: float  # when that presenter's tab connected (wall clock of its worker)
    snap: dict
    at: float  # when this bus received it (monotonic)


class Bus:
    """The in-process bus (one worker): what is published is what is driving."""

    presence_s = 0.1  # a presenter gone for three ticks is away
    shared = False
    dropped = 0  # messages refused (unsealed, forged, stale or replayed); none in-process

    def __init__(self) -> None:
        self.worker = f"{socket.gethostname()}:{os.getpid()}"
        self.connected = True
        self._heard: Heard | None = None
        self._lock = threading.Lock()
        # Set by the classroom: this worker's counts and its open connections.
        self.reporter: Callable[[], tuple[dict[str, int], int]] = lambda: ({}, 0)

    def publish(self, since: float, snap: dict) -> None:
        """The local presenter's snapshot (called every tick while one is connected)."""
        self._hear(self.worker, since, snap)

    def _hear(self, worker: str, since: float, snap: dict) -> None:
        now = time.monotonic()
        with self._lock:
            current = self._heard
            newest = current is None or (since, worker) >= (current.since, current.worker)
            if newest or now - current.at > self.presence_s:
                self._heard = Heard(worker, since, snap, now)

    def driving(self) -> dict | None:
        """The snapshot of the presenter who drives, or None when no presenter was heard lately."""
        with self._lock:
            heard = self._heard
        if heard is None or time.monotonic() - heard.at > self.presence_s:
            return None
        return heard.snap

    def totals(self) -> tuple[dict[str, int], int]:
        """Counts and open connections of the whole course (here: this process)."""
        return self.reporter()

    # The gate's interface; the Redis bus counts against the limit.
    def take_place(self, limit: int) -> bool:  # noqa: ARG002
        return True  # the process's own gate is the whole course's

    def leave_place(self) -> None:
        pass

    def close(self) -> None:
        pass


# KEYS: beats, counts, conns. ARGV: worker, counts JSON, connections, stale ms. Returns every live
# worker's counts JSON and connections. Redis' own clock decides who is stale (no clock skew).
_BEAT = """
local t = redis.call('TIME')
local ms = tonumber(t[1]) * 1000 + math.floor(tonumber(t[2]) / 1000)
redis.call('HSET', KEYS[1], ARGV[1], ms)
redis.call('HSET', KEYS[2], ARGV[1], ARGV[2])
redis.call('HSET', KEYS[3], ARGV[1], ARGV[3])
local beats = redis.call('HGETALL', KEYS[1])
for i = 1, #beats, 2 do
  if ms - tonumber(beats[i + 1]) > tonumber(ARGV[4]) then
    redis.call('HDEL', KEYS[1], beats[i])
    redis.call('HDEL', KEYS[2], beats[i])
    redis.call('HDEL', KEYS[3], beats[i])
  end
end
return {redis.call('HVALS', KEYS[2]), redis.call('HVALS', KEYS[3])}
"""

# KEYS: beats, conns. ARGV: worker, limit. 1 if a place was taken, 0 if the course is full.
_ENTER = """
local total = 0
for _, v in ipairs(redis.call('HVALS', KEYS[2])) do total = total + tonumber(v) end
if total >= tonumber(ARGV[2]) then return 0 end
local t = redis.call('TIME')
redis.call('HSETNX', KEYS[1], ARGV[1], tonumber(t[1]) * 1000)
redis.call('HINCRBY', KEYS[2], ARGV[1], 1)
return 1
"""


class RedisBus(Bus):
    """The bus through Redis: many workers, on one machine or many."""

    presence_s = 1.5  # a presenter's worker publishes 30 times a second
    shared = True

    def __init__(self, url: str, secret: str, password: str = ""):
        import redis
        from redis.backoff import NoBackoff
        from redis.retry import Retry

        super().__init__()
        self.connected = False
        self._redis = redis
        # Short timeouts and no retries: a missing Redis must cost a tick, not stall the room.
        # A password in the URL wins over `password` (redis-py's rule).
        self.client = redis.Redis.from_url(
            url,
            socket_timeout=0.5,
            socket_connect_timeout=0.5,
            retry=Retry(NoBackoff(), 0),
            **({"password": password} if password else {}),
        )
        self._sealer = Sealer(secret)
        self._refused_logged = float("-inf")
        ns = "rplab:" + hashlib.sha256(secret.encode()).hexdigest()[:16]
        self.channel = f"{ns}:state"
        self.keys = {"beats": f"{ns}:beats", "counts": f"{ns}:counts", "conns": f"{ns}:conns"}
        self._beat = self.client.register_script(_BEAT)
        self._enter = self.client.register_script(_ENTER)
        self._totals: tuple[dict[str, int], int] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._listen, name="rplab-classroom-redis", daemon=True)
        self._thread.start()

    # -- the presenter's state
    def publish(self, since: float, snap: dict) -> None:
        if not self.connected:
            return
        payload = self._sealer.seal({"worker": self.worker, "since": since, "snap": snap})
        try:
            self.client.publish(self.channel, payload)
        except self._redis.RedisError:
            self.connected = False  # the listener notices too and reconnects

    @property
    def dropped(self) -> int:
        return self._sealer.dropped

    def _receive(self, data: bytes) -> None:
        message = self._sealer.open(data)
        if message is None:
            now = time.monotonic()
            if now - self._refused_logged > 60.0:  # one line a minute, whatever the flood
                self._refused_logged = now
                log.warning(
                    "classroom: refused unsigned, forged or replayed bus messages (%d so far)", self.dropped
                )
            return
        try:
            worker, since = str(message["worker"]), float(message["since"])
        except (ValueError, KeyError, TypeError):
            return
        snap = clean_snapshot(message.get("snap"))
        if snap is not None:
            self._hear(worker, since, snap)

    def _listen(self) -> None:
        while not self._stop.is_set():
            pubsub = self.client.pubsub(ignore_subscribe_messages=True)
            try:
                pubsub.subscribe(self.channel)
                self._report()
                if not self.connected:
                    log.warning("classroom: connected to Redis")
                self.connected = True
                next_beat = time.monotonic() + BEAT_S
                while not self._stop.is_set():
                    message = pubsub.get_message(timeout=0.1)
                    if message is not None and message.get("type") == "message":
                        self._receive(message["data"])
                    if time.monotonic() >= next_beat:
                        self._report()
                        next_beat = time.monotonic() + BEAT_S
            except (self._redis.RedisError, OSError) as e:
                if self.connected:
                    log.warning("classroom: Redis unreachable (%s); reconnecting", type(e).__name__)
                self.connected = False
                self._totals = None
            finally:
                with contextlib.suppress(self._redis.RedisError, OSError):
                    pubsub.close()
            self._stop.wait(RETRY_S)

    # -- counts and the connection cap
    def _report(self) -> None:
        counts, connections = self.reporter()
        per_worker, conns = self._beat(
            keys=[self.keys["beats"], self.keys["counts"], self.keys["conns"]],
            args=[self.worker, json.dumps(counts), connections, int(STALE_S * 1000)],
        )
        total = dict.fromkeys(COUNT_KEYS, 0)
        for raw in per_worker:
            try:
                worker_counts = json.loads(raw)
            except ValueError:
                continue
            for key in COUNT_KEYS:
                value = worker_counts.get(key, 0)
                total[key] += value if isinstance(value, int) else 0
        self._totals = (total, sum(int(c) for c in conns))

    def totals(self) -> tuple[dict[str, int], int]:
        """The course's counts as of the last report (this worker's own while Redis is away)."""
        return self._totals if self._totals is not None and self.connected else self.reporter()

    def take_place(self, limit: int) -> bool:
        """Take a place in the course-wide cap; True without Redis (the worker's own cap holds)."""
        if not self.connected:
            return True
        try:
            return bool(self._enter(keys=[self.keys["beats"], self.keys["conns"]], args=[self.worker, limit]))
        except self._redis.RedisError:
            self.connected = False
            return True

    def leave_place(self) -> None:
        if not self.connected:
            return  # the next report writes this worker's true count
        try:
            self.client.hincrby(self.keys["conns"], self.worker, -1)
        except self._redis.RedisError:
            self.connected = False

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        try:
            for key in self.keys.values():
                self.client.hdel(key, self.worker)
        except self._redis.RedisError:
            pass
        self.client.close()


class SharedGate:
    """The connection cap of the whole course: this worker's gate, then a place in Redis."""

    def __init__(self, local, bus: Bus):
        self.local = local
        self.bus = bus
        self.limit = local.limit

    def enter(self, *args, **kwargs) -> bool:
        if not self.local.enter(*args, **kwargs):
            return False
        if self.bus.take_place(self.limit):
            return True
        self.local.leave(*args, **kwargs)
        return False

    def leave(self, *args, **kwargs) -> None:
        self.local.leave(*args, **kwargs)
        self.bus.leave_place()

    @property
    def count(self) -> int:
        """Open connections in the whole course (this worker's while Redis is away)."""
        _, connections = self.bus.totals()
        return max(connections, self.local.count) if self.bus.connected else self.local.count

    def __getattr__(self, name: str):
        return getattr(self.local, name)  # anything else the proxy asks of its gate
