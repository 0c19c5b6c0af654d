"""Viser's message buffers woken only from Viser's own event loop.

A lab session builds its scene and answers its sliders on Viser's thread pool, and every message it
sends goes through ``AsyncMessageBuffer.push``, which calls ``asyncio.Event.set()`` on the spot, from
that pool thread, before it also schedules the same ``set()`` on the loop with
``call_soon_threadsafe``. ``asyncio.Event`` is not thread-safe: the foreign ``set()`` iterates the
event's waiters while the loop may be adding one, and a lab under load died building its scene with
"RuntimeError: deque mutated during iteration". Ignoring the foreign call loses nothing: the
scheduled ``set()`` that follows it (or ends the atomic block) wakes the loop's consumer.
"""

import asyncio
import functools

from viser.infra._async_message_buffer import AsyncMessageBuffer


class LoopOnlyEvent(asyncio.Event):
    """An event whose ``set()`` takes effect only when called on the loop it belongs to."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        super().__init__()
        self.home = loop

    def set(self) -> None:
        try:
            running = asyncio.get_running_loop()
        except RuntimeError:
            running = None
        if running is self.home:
            super().set()


def install() -> None:
    """Give every message buffer Viser makes from now on a LoopOnlyEvent (once per process)."""
    if getattr(AsyncMessageBuffer.__init__, "loop_only", False):
        return
    original = AsyncMessageBuffer.__init__

    @functools.wraps(original)
    def __init__(self: AsyncMessageBuffer, *args, **kwargs) -> None:
        original(self, *args, **kwargs)
        self.message_event = LoopOnlyEvent(self.event_loop)

    __init__.loop_only = True  # type: ignore[attr-defined]
    AsyncMessageBuffer.__init__ = __init__  # type: ignore[method-assign]
