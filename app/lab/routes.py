"""The lab through the app's own port: Viser's client page under /lab/... and its websocket proxied.

Viser's client derives its websocket URL from its page path (page /lab/ex5/ -> ws /lab/ex5), so the
path names the lab: /lab/ offers all five exercises, /lab/ex1/ ... /lab/ex5/ one each. The proxy
forwards the ``viser-v...`` subprotocol (Viser rejects a connection without it) and the binary frames
both ways; the internal Viser ports never reach the user.
"""

import asyncio
import contextlib
import gzip
from functools import cache
from pathlib import Path

import viser
import websockets
from fastapi import APIRouter, HTTPException, Request, WebSocket
from fastapi.responses import Response
from starlette.websockets import WebSocketDisconnect, WebSocketState

router = APIRouter()

VISER_INDEX = Path(viser.__file__).parent / "client" / "build" / "index.html"
LAB_NAMES = ("all", "ex1", "ex2", "ex3", "ex4", "ex5")
NOT_RUNNING = "The 3D lab is not running (the server was started with --no-lab)."


@cache
def _client_page() -> tuple[bytes, bytes]:
    """Viser's self-contained client page, plain and gzipped (read once)."""
    page = VISER_INDEX.read_bytes()
    return page, gzip.compress(page, compresslevel=6)


def _page(request: Request) -> Response:
    if getattr(request.app.state, "lab", None) is None:
        raise HTTPException(status_code=503, detail=NOT_RUNNING)
    plain, zipped = _client_page()
    headers = {"Cache-Control": "no-cache"}
    if "gzip" in request.headers.get("accept-encoding", ""):
        headers["Content-Encoding"] = "gzip"
        return Response(zipped, media_type="text/html; charset=utf-8", headers=headers)
    return Response(plain, media_type="text/html; charset=utf-8", headers=headers)


@router.get("/lab/", include_in_schema=False)
def lab_all(request: Request) -> Response:
    """The lab with all five exercises (choose one in the panel)."""
    return _page(request)


@router.get("/lab/{name}/", include_in_schema=False)
def lab_one(name: str, request: Request) -> Response:
    """The lab of one exercise, e.g. /lab/ex4/ (the exam page embeds these)."""
    if name not in LAB_NAMES or name == "all":
        raise HTTPException(status_code=404, detail=f"No lab named {name!r}; use ex1 ... ex5.")
    return _page(request)


@router.websocket("/lab")
async def lab_all_socket(ws: WebSocket) -> None:
    await _proxy(ws, "all")


@router.websocket("/lab/{name}")
async def lab_one_socket(ws: WebSocket, name: str) -> None:
    await _proxy(ws, name if name != "all" else "")


async def _proxy(ws: WebSocket, name: str) -> None:
    """Relay one browser tab's websocket to the Viser server of lab `name`, frames unchanged."""
    lab = getattr(ws.app.state, "lab", None)
    if lab is None or name not in LAB_NAMES:
        await ws.close(code=1008, reason=NOT_RUNNING if lab is None else f"no lab named {name!r}")
        return
    protocols = list(ws.scope.get("subprotocols", []))
    try:
        upstream = await websockets.connect(
            f"ws://127.0.0.1:{lab.port(name)}",
            subprotocols=protocols or None,
            max_size=None,
            compression=None,
            open_timeout=5,
        )
    except (OSError, websockets.InvalidHandshake, TimeoutError):
        await ws.close(code=1011, reason="the lab is unavailable")
        return
    try:
        await ws.accept(subprotocol=upstream.subprotocol)
        tasks = [
            asyncio.create_task(_to_upstream(ws, upstream)),
            asyncio.create_task(_to_client(ws, upstream)),
        ]
        try:
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
    finally:
        await upstream.close()
        if ws.client_state == WebSocketState.CONNECTED:
            with contextlib.suppress(RuntimeError, WebSocketDisconnect, OSError):
                await ws.close()


async def _to_upstream(ws: WebSocket, upstream) -> None:
    """Browser -> Viser, until the browser leaves."""
    with contextlib.suppress(websockets.ConnectionClosed, WebSocketDisconnect, RuntimeError):
        while True:
            message = await ws.receive()
            if message["type"] == "websocket.disconnect":
                return
            data = message.get("bytes")
            await upstream.send(data if data is not None else message.get("text", ""))


async def _to_client(ws: WebSocket, upstream) -> None:
    """Viser -> browser, until Viser closes (server stop) or the browser is gone."""
    with contextlib.suppress(websockets.ConnectionClosed, WebSocketDisconnect, RuntimeError, OSError):
        async for data in upstream:
            if isinstance(data, bytes):
                await ws.send_bytes(data)
            else:
                await ws.send_text(data)
