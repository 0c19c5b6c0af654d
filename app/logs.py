"""The server's log: one handler for everything, repeated messages rate-limited, long lines cut.

A flood of identical errors (a client sending thousands of broken requests, the accept loop out of
file descriptors) must not become a flood of log lines: each kind of message (logger, template,
exception type, the first line of the message) gets BURST lines per WINDOW seconds; the next line after a quiet spell says how
many were left out. Python warnings (numpy's, from a user's motion) come through the same log as one
short line each, never the source line Python would print under them (for a generated function,
its whole body); and no line of the log is longer than MAX_LINE characters.
"""

import copy
import logging
import threading
import time
import warnings

from uvicorn.logging import AccessFormatter, DefaultFormatter

BURST = 5  # lines of one kind per window
WINDOW = 60.0  # seconds
MAX_LINE = 1000  # characters in one line of the log; the rest is cut and its length said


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


def cap_lines(text: str, limit: int = MAX_LINE) -> str:
    """Every line of `text` cut to `limit` characters, saying how many were cut."""
    if len(text) <= limit:
        return text
    return "\n".join(
        line if len(line) <= limit else f"{line[:limit]} [{len(line) - limit} more characters cut]"
        for line in text.split("\n")
    )


class CappedFormatter(DefaultFormatter):
    """uvicorn's formatter, each line of a record cut to MAX_LINE characters."""

    def format(self, record: logging.LogRecord) -> str:
        return cap_lines(super().format(record))


class CappedAccessFormatter(AccessFormatter):
    """uvicorn's access-log formatter, each line cut to MAX_LINE characters."""

    def format(self, record: logging.LogRecord) -> str:
        return cap_lines(super().format(record))


# warnings.showwarning's signature.
def _log_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ARG001
    # The message goes into the template, so that each kind of warning is rate-limited on its own.
    text = f"{category.__name__}: {message}".replace("%", "%%")
    logging.getLogger("py.warnings").warning(f"{text} (%s:%s)", filename, lineno)


def route_warnings() -> None:
    """Python warnings to the rate-limited log, one line each, without their source line."""
    warnings.showwarning = _log_warning


def configure_worker_log() -> None:
    """In a worker process (its stderr is the server's log): the same capped, rate-limited log."""
    import logging.config

    logging.config.dictConfig(log_config())
    route_warnings()


def log_config() -> dict:
    """uvicorn's logging configuration, its handlers rate-limited and also serving every other logger."""
    from uvicorn.config import LOGGING_CONFIG

    config = copy.deepcopy(LOGGING_CONFIG)
    config["formatters"]["default"]["()"] = CappedFormatter
    config["formatters"]["access"]["()"] = CappedAccessFormatter
    config["filters"] = {"rate_limit": {"()": RateLimit}}
    for handler in config["handlers"].values():
        handler["filters"] = ["rate_limit"]
    config["root"] = {"handlers": ["default"], "level": "WARNING"}
    return config
