"""A lab's messages pushed from Viser's thread pool wake the loop's sender without touching the
loop's asyncio.Event from the pool thread (not thread-safe: "deque mutated during iteration")."""

import asyncio
import threading

import viser
from viser._messages import RunJavascriptMessage
from viser.infra._async_message_buffer import AsyncMessageBuffer

import app.lab  # noqa: F401  (installs the loop-only events, as the server does)
from app.lab.viser_threads import LoopOnlyEvent


def running_loop() -> tuple[asyncio.AbstractEventLoop, threading.Thread]:
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()
    return loop, thread


def test_a_set_from_another_thread_leaves_the_event_alone_and_a_push_still_wakes_the_loop():
    loop, thread = running_loop()
    try:
        buffer = AsyncMessageBuffer(loop, persistent_messages=False)
        assert isinstance(buffer.message_event, LoopOnlyEvent)
        buffer.message_event.set()  # from this (foreign) thread: Viser's unsafe direct call
        assert not buffer.message_event.is_set()

        async def woken() -> bool:
            await buffer.message_event.wait()
            return True

        waiter = asyncio.run_coroutine_threadsafe(woken(), loop)
        buffer.push(RunJavascriptMessage(source=""))  # as a pool thread pushes
        assert waiter.result(timeout=30)  # the scheduled set() on the loop woke it
    finally:
        loop.call_soon_threadsafe(loop.stop)
        thread.join(timeout=30)
        loop.close()


def test_a_lab_servers_buffers_are_loop_only():
    server = app.lab.internal.guard(viser.ViserServer(host="127.0.0.1", port=0, verbose=False))
    try:
        assert isinstance(server._websock_server.get_message_buffer().message_event, LoopOnlyEvent)
    finally:
        server.stop()
