"""Sealed bus messages: an HMAC from the classroom's secret, a sequence and a send time in each.

Any program that can reach Redis can read and publish on the classroom's channel; only a worker that
knows the presenter's secret can seal a message the others take. The key is HMAC-SHA256 of a fixed
label under the secret (a derived key: the secret itself never keys anything else), the sequence
(nanoseconds, strictly increasing per sender) drops a replayed message while its sender is heard, and
the send time drops one older than ``MAX_AGE_S`` (a replay after the sender is gone).
"""

import hashlib
import hmac
import json
import threading
import time

LABEL = b"rplab classroom bus"
MAX_AGE_S = 10.0  # s: well above a tick and NTP-synchronised clocks' skew, far below a lesson
MAC_HEX = 64  # SHA-256, in hex


def bus_key(secret: str) -> bytes:
    """The bus's signing key, derived from the presenter's secret."""
    return hmac.new(secret.encode("utf-8"), LABEL, hashlib.sha256).digest()


class Sealer:
    """Seals what one worker publishes and opens what it receives (thread-safe)."""

    def __init__(self, secret: str, clock=time.time):
        self._key = bus_key(secret)
        self._clock = clock
        self._lock = threading.Lock()
        self._sent = 0
        self._last: dict[str, tuple[int, float]] = {}  # sender -> (its last sequence, when heard)
        self.dropped = 0

    def _mac(self, body: bytes) -> bytes:
        return hmac.new(self._key, body, hashlib.sha256).hexdigest().encode()

    def seal(self, message: dict) -> bytes:
        """`message` with its sender's sequence and send time, then its MAC in front."""
        with self._lock:
            self._sent = max(self._sent + 1, time.time_ns())
            seq = self._sent
        body = json.dumps({**message, "seq": seq, "sent": self._clock()}, separators=(",", ":")).encode()
        return self._mac(body) + b"." + body

    def open(self, data: bytes | str) -> dict | None:
        """The message if its MAC verifies, it is fresh and newer than its sender's last; else None (counted)."""
        message = self._verified(data.encode() if isinstance(data, str) else data)
        if message is None:
            with self._lock:
                self.dropped += 1
        return message

    def _verified(self, data: bytes) -> dict | None:
        mac, dot, body = data[:MAC_HEX], data[MAC_HEX : MAC_HEX + 1], data[MAC_HEX + 1 :]
        if dot != b"." or not hmac.compare_digest(mac, self._mac(body)):
            return None
        try:
            message = json.loads(body)
            sender, seq, sent = str(message["worker"]), int(message["seq"]), float(message["sent"])
        except (ValueError, KeyError, TypeError):
            return None
        now = self._clock()
        if not abs(now - sent) <= MAX_AGE_S:
            return None
        with self._lock:
            last = self._last.get(sender)
            if last is not None and seq <= last[0]:
                return None
            self._last[sender] = (seq, now)
            if len(self._last) > 64:  # a sender unheard of this long can replay nothing fresh (skew included)
                self._last = {k: v for k, v in self._last.items() if now - v[1] <= 3 * MAX_AGE_S}
        return message
