"""A cap on request bodies (docs/api.md, "Errors"): 413, reading no further than the limit.

A body announced larger than the limit is refused before any of it is read; a body sent without a
length (chunked) is counted as it arrives and refused as soon as it passes the limit, so a 200 MB
string costs the server at most the limit in memory, never the whole.
"""

import orjson
from starlette.types import ASGIApp, Message, Receive, Scope, Send


def too_large_message(limit: int) -> str:
    return (
        f"The request body is larger than this server's limit of {limit} bytes; "
        "send less (the limit is set by rplab serve --max-body-bytes)."
    )


class BodyLimit:
    """ASGI middleware: HTTP requests whose body passes `limit` bytes get 413 and go no further."""

    def __init__(self, app: ASGIApp, limit: int):
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = _content_length(scope)
        if declared is not None and declared > self.limit:
            await self._refuse(send)
            return
        received = 0
        refused = False

        async def counted_receive() -> Message:
            nonlocal received, refused
            if refused:
                return {"type": "http.disconnect"}
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.limit:
                    refused = True
                    await self._refuse(send)
                    return {"type": "http.disconnect"}  # the app stops reading; the rest stays unread
            return message

        async def guarded_send(message: Message) -> None:
            if not refused:  # after the 413 the app's own answer (to a "disconnect") goes nowhere
                await send(message)

        try:
            await self.app(scope, counted_receive, guarded_send)
        except Exception:
            if not refused:
                raise

    async def _refuse(self, send: Send) -> None:
        body = orjson.dumps({"detail": too_large_message(self.limit)})
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                    (b"connection", b"close"),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})


def _content_length(scope: Scope) -> int | None:
    """The declared body length; a malformed one counts as too large (-> 413, nothing read)."""
    for name, value in scope.get("headers", []):
        if name == b"content-length":
            return int(value) if value.isdigit() and len(value) < 20 else 1 << 62
    return None
