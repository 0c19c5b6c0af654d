"""Bounded load: a cap on open lab connections and a cap on each connection's incoming messages.

A classroom shares one process (one core, the GIL) among every tab, so neither the number of tabs nor
one tab's message rate may grow without bound. Each connection's incoming messages pass two budgets:

* a *read* budget: beyond it the proxy stops reading, so TCP back-pressure slows the sender itself
  (uvicorn pauses reading from a socket until the app has taken the last message); a sender that
  stays above it for seconds is disconnected;
* a *forward* budget, smaller: while it is exhausted the proxy keeps only the latest message per
  control (key = message type and GUI element), so a held-down arrow key costs the lab a few
  recomputations per second and its final value still arrives.
"""

import threading
import time

import msgspec

from app.settings import MAX_CONNECTIONS

FORWARD_BURST_SECONDS = 2.0  # a connection may save up this many seconds of its forward budget
READ_FACTOR = 4.0  # messages/s read per connection = READ_FACTOR x FORWARD_RATE
MAX_HELD = 256  # distinct controls held back per connection; more are dropped
FLOOD_SECONDS = 5.0  # a sender over its read budget this long without a break is disconnected


class TokenBucket:
    """`rate` tokens per second, at most `burst` saved up (one token = one message)."""

    def __init__(self, rate: float, burst: float):
        self.rate = float(rate)
        self.burst = float(burst)
        self.tokens = float(burst)
        self.last = time.monotonic()

    def _refill(self) -> None:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.last) * self.rate)
        self.last = now

    def take(self) -> bool:
        """Spend one token if there is one."""
        self._refill()
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False

    def delay(self) -> float:
        """Seconds until the next token (0 if one is there now)."""
        self._refill()
        return 0.0 if self.tokens >= 1.0 else (1.0 - self.tokens) / self.rate

    def reserve(self) -> float:
        """Spend one token, going into debt if needed; return how long to wait to pay it back."""
        self._refill()
        self.tokens -= 1.0
        return 0.0 if self.tokens >= 0.0 else -self.tokens / self.rate


class Intake:
    """One connection's read budget: a sender that stays above it for FLOOD_SECONDS is cut off.

    No browser does that (a dragged slider sends about 60 messages/s); without the cut-off a flooder's
    unread backlog would keep its connection, and its lab, busy long after it stopped.
    """

    def __init__(self, rate: float):
        read_rate = rate * READ_FACTOR
        self.bucket = TokenBucket(read_rate, read_rate * FORWARD_BURST_SECONDS)
        self.over_since: float | None = None

    def pause(self) -> float | None:
        """Seconds to wait before reading the next message; None once the sender is cut off."""
        wait = self.bucket.reserve()
        if wait <= 0.0:
            self.over_since = None
            return 0.0
        now = time.monotonic()
        if self.over_since is None:
            self.over_since = now
        elif now - self.over_since > FLOOD_SECONDS:
            return None
        return wait


def message_key(data: bytes | str) -> tuple:
    """What a newer message replaces: the same kind of message to the same GUI element."""
    if isinstance(data, bytes):
        try:
            message = msgspec.msgpack.decode(data)
        except msgspec.DecodeError:
            message = None
        if isinstance(message, dict):
            uuid = message.get("uuid", "")
            kind = message.get("type", "")
            return (kind if isinstance(kind, str) else "", uuid if isinstance(uuid, str) else "")
    return ("?", id(data))  # unknown: never merged with another message


class ConnectionGate:
    """At most `limit` connections at a time across every lab and classroom socket of one process,
    and at most `per_address` of them from one client address (0: no per-address cap).

    The per-address cap keeps one machine from taking every place with idle sockets; a classroom
    behind NAT shows one address for everyone, so there it must be raised (--max-connections-per-address).
    """

    def __init__(self, limit: int = MAX_CONNECTIONS, per_address: int = 0):
        self.limit = int(limit)
        self.per_address = int(per_address)
        self._count = 0
        self._by_address: dict[str, int] = {}
        self._lock = threading.Lock()

    def enter(self, address: str | None = None) -> bool:
        """Take a place; False when the room (or this address's share of it) is full."""
        with self._lock:
            if self._count >= self.limit:
                return False
            if address is not None:
                held = self._by_address.get(address, 0)
                if self.per_address and held >= self.per_address:
                    return False
                self._by_address[address] = held + 1
            self._count += 1
            return True

    def leave(self, address: str | None = None) -> None:
        with self._lock:
            self._count = max(self._count - 1, 0)
            if address is not None and address in self._by_address:
                self._by_address[address] -= 1
                if self._by_address[address] <= 0:
                    del self._by_address[address]

    def refusal(self, address: str | None = None) -> str:
        """Why a connection was refused, as a sentence for its user."""
        with self._lock:
            mine = self._by_address.get(address, 0) if address is not None else 0
        if self.per_address and mine >= self.per_address:
            return ADDRESS_FULL.format(limit=self.per_address)
        return ROOM_FULL.format(limit=self.limit)

    @property
    def count(self) -> int:
        with self._lock:
            return self._count


ROOM_FULL = (
    "The room is full: {limit} people are connected, the most this server accepts. "
    "Please try again in a moment."
)
ADDRESS_FULL = (
    "Too many lab connections from your address ({limit}, the most this server accepts from one "
    "address). Close a tab and try again; behind a shared address (a classroom's NAT), ask the "
    "lecturer to raise rplab serve --max-connections-per-address."
)
CAMERA_GRACE_SECONDS = 2.0  # a tab's first camera report waited for before a stand-in is reported
