"""The followers' stream: one Viser connection to the room, each of its frames sent to every follower.

Viser encodes (msgpack + zstd) every window once per connection, so 200 followers connected to Viser
would cost 200 encodings per frame (notes/viser.md section 3). The hub is instead the room server's
only client: its frames are passed on byte for byte, so a follower costs one socket write per frame.

A follower arriving late needs the room's current state first. Viser replays it to every new
connection and then marks the end of the replay with a ReplayDoneMessage, so a newcomer is served by
a private connection until that marker, while the hub already holds back the live frames for it;
those are sent right after. Frames that both carry are only state set twice (poses, contents), which
the client applies idempotently, and nothing is lost.
"""

import asyncio
import collections
import contextlib
import logging

import msgspec
import websockets
import zstandard
from fastapi import WebSocket
from starlette.websockets import WebSocketDisconnect, WebSocketState

from app.lab import internal
from app.lab.wire import CAMERA, SUBPROTOCOL

log = logging.getLogger("rplab.classroom")

MAX_HELD_FRAMES = 600  # live frames held for a newcomer during its replay (about 20 s at 30 Hz)
REPLAY_TIMEOUT = 15.0  # s

# The hub sends a camera report (wire.CAMERA): it makes the hub a Viser client, whose per-client
# messages (the camera framing of a new exercise) then reach every follower.


def message_types(frame: bytes) -> list[str]:
    """The types of the messages in one Viser frame ([u64 len][u64 zlen][zstd msgpack][buffers])."""
    inner_len = int.from_bytes(frame[0:8], "little")
    zstd_len = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + zstd_len], max_output_size=inner_len)
    window = msgspec.msgpack.decode(inner)
    return [m.get("type", "") for m in window.get("messages", ()) if isinstance(m, dict)]


class Follower:
    """One follower's socket: frames held while it replays, then written as the hub receives them."""

    def __init__(self, ws: WebSocket):
        self.ws = ws
        self.live = False
        self.held: collections.deque[bytes] = collections.deque()
        self.dropped = asyncio.Event()
        self.frames = 0
        self.bytes = 0

    async def push(self, frame: bytes) -> None:
        if self.dropped.is_set():
            return
        if not self.live:
            if len(self.held) >= MAX_HELD_FRAMES:
                self.dropped.set()
            else:
                self.held.append(frame)
            return
        await self._send(frame)

    async def go_live(self) -> None:
        """Send what the hub held back during the replay, then take frames as they come."""
        while self.held and not self.dropped.is_set():
            await self._send(self.held.popleft())
        self.live = True

    async def _send(self, frame: bytes) -> None:
        try:
            await self.ws.send_bytes(frame)
        except (RuntimeError, WebSocketDisconnect, OSError):
            self.dropped.set()
            return
        # uvicorn writes without waiting, so a follower that cannot keep up only queues bytes in its own
        # socket; uvicorn's keep-alive ping (20 s) then closes it, bounding that queue, and the
        # browser reconnects and replays.
        self.frames += 1
        self.bytes += len(frame)


class Hub:
    """The room's single Viser connection and the followers it feeds (runs on the web server's loop)."""

    def __init__(self, port: int):
        self.port = port
        self.followers: set[Follower] = set()
        self._task: asyncio.Task | None = None
        self._connected = asyncio.Event()

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    async def ensure_running(self) -> None:
        """Connect to the room server unless connected (the first follower starts the hub)."""
        if self._task is None or self._task.done():
            self._connected = asyncio.Event()
            self._task = asyncio.create_task(self._run())
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._connected.wait(), timeout=REPLAY_TIMEOUT)

    async def _run(self) -> None:
        try:
            async with websockets.connect(
                self.url,
                subprotocols=[SUBPROTOCOL],
                max_size=None,
                compression=None,
                open_timeout=5,
                additional_headers=internal.headers(),
            ) as upstream:
                await upstream.send(msgspec.msgpack.encode(CAMERA))
                self._connected.set()
                async for frame in upstream:
                    if isinstance(frame, bytes):
                        for follower in tuple(self.followers):
                            await follower.push(frame)
        except (OSError, websockets.ConnectionClosed, websockets.InvalidHandshake, TimeoutError):
            pass
        finally:
            self._connected.set()
            for follower in tuple(self.followers):
                follower.dropped.set()  # the room closed (server stop): followers reconnect later

    async def serve(self, ws: WebSocket, receive_paced, intake) -> None:
        """Serve one follower until it leaves: replay, then live frames; its own messages are discarded."""
        await self.ensure_running()
        await ws.accept(subprotocol=SUBPROTOCOL)
        follower = Follower(ws)
        self.followers.add(follower)  # from now on the hub holds live frames for it
        tasks: list[asyncio.Task] = []
        try:
            if not await self._replay(follower):
                return
            await follower.go_live()

            async def discard_incoming() -> None:
                # A follower changes nothing: read (paced) only to notice when it leaves.
                with contextlib.suppress(WebSocketDisconnect, RuntimeError):
                    while await receive_paced(ws, intake) is not None:
                        pass

            tasks = [asyncio.create_task(discard_incoming()), asyncio.create_task(follower.dropped.wait())]
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        finally:
            self.followers.discard(follower)
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            if ws.client_state == WebSocketState.CONNECTED:
                with contextlib.suppress(RuntimeError, WebSocketDisconnect, OSError):
                    await ws.close(code=1013 if follower.dropped.is_set() else 1000)

    async def _replay(self, follower: Follower) -> bool:
        """The room's current state through a private connection, up to Viser's end-of-replay marker."""
        try:
            async with asyncio.timeout(REPLAY_TIMEOUT):
                async with websockets.connect(
                    self.url,
                    subprotocols=[SUBPROTOCOL],
                    max_size=None,
                    compression=None,
                    open_timeout=5,
                    additional_headers=internal.headers(),
                ) as private:
                    async for frame in private:
                        if not isinstance(frame, bytes):
                            continue
                        await follower.ws.send_bytes(frame)
                        if "ReplayDoneMessage" in message_types(frame):
                            return True
        except (OSError, websockets.ConnectionClosed, websockets.InvalidHandshake, TimeoutError):
            log.warning("a follower's replay failed")
        except (RuntimeError, WebSocketDisconnect):
            pass  # the follower left during its replay
        return False

    async def close(self) -> None:
        """Close the room connection and drop every follower (server shutdown)."""
        if self._task is not None and not self._task.done():
            self._task.cancel()
            await asyncio.gather(self._task, return_exceptions=True)

    def counts(self) -> dict[str, int]:
        return {"followers": sum(1 for f in self.followers if f.live)}
