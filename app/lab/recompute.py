"""A tab's recomputation, coalesced: the latest value wins.

Slider moves arrive faster than a solve finishes. While one tab's solve runs, newer requests only
mark the tab dirty; the thread already working computes again with the latest values, so a tab
never queues stale solves and never runs two at once.
"""

import contextlib
import threading
from collections.abc import Iterator


class Coalesced:
    """The recompute loop of a lab tab; a tab defines `_recompute_once` and a `closed` flag."""

    closed: bool

    def __init__(self) -> None:
        self._work_lock = threading.Lock()  # guards the three flags below only
        self._dirty = self._working = False
        self._suspended = 0

    @contextlib.contextmanager
    def suspended(self) -> Iterator[None]:
        """Controls changed inside this block only mark the tab dirty; the caller recomputes after."""
        with self._work_lock:
            self._suspended += 1
        try:
            yield
        finally:
            with self._work_lock:
                self._suspended -= 1

    def request_recompute(self) -> None:
        """Mark the tab dirty; become its worker unless one is running (latest value wins)."""
        with self._work_lock:
            self._dirty = True
            if self._working or self._suspended:
                return
            self._working = True
        while True:
            with self._work_lock:
                if not self._dirty or self.closed:
                    self._working = False
                    return
                self._dirty = False
            self._recompute_once()

    def _recompute_once(self) -> None:
        raise NotImplementedError
