"""The server's log: one handler for everything, with repeated messages rate-limited (issue 13).

A flood of identical errors (a client sending thousands of broken requests, the accept loop out of
file descriptors) must not become a flood of log lines: each kind of message (logger, template,
exception type, the first line of the message) gets BURST lines per WINDOW seconds; the next line after a quiet spell says how
many were left out.
"""

import copy
import logging
import threading
import time

BURST = 5  # lines of one kind per window
WINDOW = 60.0  # seconds


class RateLimit(logging.Filter):
    """Let through at most `burst` records of a kind per `window` seconds, then count the rest."""

    def __init__(self, burst: int = BURST, window: float = WINDOW):
        super().__init__()
        self.burst, self.window = burst, window
        self._kinds: dict[tuple, list] = {}  # kind -> [window start, lines let through, suppressed]
        self._lock = threading.Lock()

    def filter(self, record: logging.LogRecord) -> bool:
        # The first line of the template: asyncio puts a changing socket repr on the lines after it.
        first_line = str(record.msg).partition("\n")[0][:100]
        kind = (record.name, first_line, record.exc_info[0] if record.exc_info else None)
        now = time.monotonic()
        with self._lock:
            state = self._kinds.get(kind)
            if state is None or now - state[0] > self.window:
                suppressed = state[2] if state else 0
                if len(self._kinds) > 10_000:  # many distinct kinds: forget the old ones
                    self._kinds.clear()
                self._kinds[kind] = [now, 1, 0]
                if suppressed:
                    record.msg = (
                        f"{record.getMessage()} [{suppressed} more like this were left out of the log]"
                    )
                    record.args = ()
                return True
            if state[1] < self.burst:
                state[1] += 1
                return True
            state[2] += 1
            return False


def log_config() -> dict:
    """uvicorn's logging configuration, its handlers rate-limited and also serving every other logger."""
    from uvicorn.config import LOGGING_CONFIG

    config = copy.deepcopy(LOGGING_CONFIG)
    config["filters"] = {"rate_limit": {"()": RateLimit}}
    for handler in config["handlers"].values():
        handler["filters"] = ["rate_limit"]
    config["root"] = {"handlers": ["default"], "level": "WARNING"}
    return config
