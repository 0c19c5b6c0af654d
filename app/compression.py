"""Brotli or gzip for text responses, each distinct body compressed once: pages are the same bytes for
every visitor.

Starlette's GZipMiddleware compresses every response anew: the exam page (300 kB) costs about 7 ms of
CPU at level 9 per visit, the largest single cost of serving it. Here a whole body (one message, no
streaming) is compressed once and its compressed bytes kept, by the body itself, in a bounded cache per
encoding. A browser that accepts Brotli (every current one, over HTTPS and on localhost) gets it: a
fifth to a quarter fewer bytes than gzip's best for the pages and scripts, which a classroom's shared
link downloads once per student.
"""

from collections import OrderedDict

import anyio.to_thread
import brotli
from starlette.middleware.gzip import GZipMiddleware, GZipResponder, IdentityResponder
from starlette.types import Message, Receive, Scope, Send

# Brotli's quality 5 compresses the exam page in a few ms and still beats gzip -9; 11 would take about
# a second of CPU for the first visitor of each page.
BROTLI_QUALITY = 5
# A JSON answer is compressed again for every new question (a new trajectory is a new body), where a
# page is compressed once for all its visitors: a 58 kB Ex. 5 answer took 3.2 ms in Brotli 5 and 5.5 ms
# in gzip 9, ten times its computing. The fastest levels send 6-13 % more bytes for a seventh of that.
ANSWER_BROTLI_QUALITY = 1
ANSWER_GZIP_LEVEL = 1

KEPT_BYTES = 32 * 1024 * 1024  # bodies and their gzip together, least recently sent dropped first
LARGEST_KEPT = 4 * 1024 * 1024  # a larger body is compressed each time, as before


class Kept:
    """Bodies -> their compressed bytes (one encoding per Kept), at most KEPT_BYTES of both in all."""

    def __init__(self, limit: int = KEPT_BYTES) -> None:
        self.limit, self.used = limit, 0
        self.compressed: OrderedDict[bytes, bytes] = OrderedDict()

    def get(self, body: bytes) -> bytes | None:
        found = self.compressed.get(body)
        if found is not None:
            self.compressed.move_to_end(body)
        return found

    def keep(self, body: bytes, compressed: bytes) -> None:
        if len(body) > LARGEST_KEPT or body in self.compressed:
            return
        self.compressed[body] = compressed
        self.used += len(body) + len(compressed)
        while self.used > self.limit:
            old, old_compressed = self.compressed.popitem(last=False)
            self.used -= len(old) + len(old_compressed)


def is_answer(start: Message) -> bool:
    """Whether a response (its http.response.start message) is a JSON answer."""
    return any(
        name == b"content-type" and value.startswith(b"application/json") for name, value in start["headers"]
    )


class KeptGZipResponder(GZipResponder):
    """GZipResponder that takes a whole body's gzip from `kept` (or compresses it and keeps it)."""

    kept: Kept

    async def apply_compression(self, body: bytes, *, more_body: bool) -> bytes:
        if more_body or self._compressor is not None:  # streamed: compressed piece by piece
            return await super().apply_compression(body, more_body=more_body)
        gzipped = self.kept.get(body)
        if gzipped is None:
            if is_answer(self.initial_message):
                self.compresslevel = ANSWER_GZIP_LEVEL
            gzipped = await super().apply_compression(body, more_body=False)
            self.kept.keep(body, gzipped)
        return gzipped


class KeptBrotliResponder(IdentityResponder):
    """Brotli of a whole body from `kept` (or compressed once and kept); a streamed body piece by piece."""

    content_encoding = "br"
    kept: Kept
    thread_minimum_size: int

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._stream: brotli.Compressor | None = None

    async def apply_compression(self, body: bytes, *, more_body: bool) -> bytes:
        if more_body or self._stream is not None:  # streamed: compressed piece by piece, not kept
            if self._stream is None:
                self._stream = brotli.Compressor(quality=BROTLI_QUALITY)
            out = self._stream.process(body)
            return out + (self._stream.flush() if more_body else self._stream.finish())
        compressed = self.kept.get(body)
        if compressed is None:
            quality = ANSWER_BROTLI_QUALITY if is_answer(self.initial_message) else BROTLI_QUALITY
            if len(body) >= self.thread_minimum_size:  # a large page's first visit: off the event loop
                compressed = await anyio.to_thread.run_sync(_brotli, body, quality)
            else:
                compressed = _brotli(body, quality)
            self.kept.keep(body, compressed)
        return compressed


def _brotli(body: bytes, quality: int) -> bytes:
    return brotli.compress(body, quality=quality)


def accepted(headers: list[tuple[bytes, bytes]]) -> set[str]:
    """The content codings an Accept-Encoding header accepts (those given q=0 refused)."""
    codings = set()
    for name, value in headers:
        if name != b"accept-encoding":
            continue
        for item in value.decode("latin-1").split(","):
            coding, *params = (part.strip() for part in item.split(";"))
            q = next((p[2:] for p in params if p.startswith("q=")), "1")
            try:
                refused = float(q) == 0
            except ValueError:
                refused = False
            if coding and not refused:
                codings.add(coding.lower())
    return codings


class KeptCompression(GZipMiddleware):
    """Brotli where the client accepts it, else gzip, each whole body compressed once (see above)."""

    def __init__(self, app, minimum_size: int = 1024, compresslevel: int = 9) -> None:
        super().__init__(app, minimum_size=minimum_size, compresslevel=compresslevel)
        self.kept = Kept()
        self.kept_brotli = Kept()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        codings = accepted(scope["headers"])
        responder: IdentityResponder
        if "br" in codings:
            responder = KeptBrotliResponder(
                self.app, self.minimum_size, exclude_content_types=self.exclude_content_types
            )
            responder.kept, responder.thread_minimum_size = self.kept_brotli, self.thread_minimum_size
        elif "gzip" in codings:
            responder = KeptGZipResponder(
                self.app,
                self.minimum_size,
                compresslevel=self.compresslevel,
                thread_minimum_size=self.thread_minimum_size,
                exclude_content_types=self.exclude_content_types,
            )
            responder.kept = self.kept
        else:
            responder = IdentityResponder(
                self.app, self.minimum_size, exclude_content_types=self.exclude_content_types
            )
        await responder(scope, receive, send)
