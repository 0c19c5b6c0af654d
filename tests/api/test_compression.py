"""gzip of whole bodies done once per distinct body (app.compression), streamed bodies as before."""

import zlib

from fastapi.testclient import TestClient
from starlette.applications import Starlette
from starlette.responses import PlainTextResponse, StreamingResponse
from starlette.routing import Route

from app.compression import LARGEST_KEPT, Kept, KeptGZip
from app.main import create_app
from app.settings import Settings

TEXT = {"a": "rplab " * 2000, "b": "robot " * 3000}


def gunzip(data: bytes) -> bytes:
    return zlib.decompress(data, 16 + zlib.MAX_WBITS)


def small_app() -> tuple[KeptGZip, TestClient]:
    async def text(request):
        return PlainTextResponse(TEXT[request.path_params["key"]])

    async def stream(request):  # noqa: ARG001 - a Starlette endpoint's signature
        async def pieces():
            for _ in range(3):
                yield TEXT["a"].encode()

        return StreamingResponse(pieces(), media_type="text/plain")

    inner = Starlette(routes=[Route("/text/{key}", text), Route("/stream", stream)])
    middleware = KeptGZip(inner, minimum_size=1024)
    return middleware, TestClient(middleware)


def raw_get(client: TestClient, path: str):
    # The raw bytes as sent: httpx would otherwise decode the gzip itself.
    with client.stream("GET", path, headers={"Accept-Encoding": "gzip"}) as response:
        return response, b"".join(response.iter_raw())


def test_a_body_sent_again_is_the_gzip_kept_of_it_and_decodes_to_it():
    middleware, client = small_app()
    first, first_bytes = raw_get(client, "/text/a")
    again, again_bytes = raw_get(client, "/text/a")
    assert first.headers["content-encoding"] == again.headers["content-encoding"] == "gzip"
    assert gunzip(first_bytes) == gunzip(again_bytes) == TEXT["a"].encode()
    assert int(again.headers["content-length"]) == len(again_bytes)
    assert list(middleware.kept.gzipped) == [TEXT["a"].encode()]
    _, other = raw_get(client, "/text/b")
    assert gunzip(other) == TEXT["b"].encode() and len(middleware.kept.gzipped) == 2


def test_a_streamed_body_is_compressed_as_it_goes_and_not_kept():
    middleware, client = small_app()
    response, data = raw_get(client, "/stream")
    assert response.headers["content-encoding"] == "gzip"
    assert gunzip(data) == TEXT["a"].encode() * 3
    assert not middleware.kept.gzipped


def test_a_client_without_gzip_gets_the_body_itself():
    _, client = small_app()
    response = client.get("/text/a", headers={"Accept-Encoding": "identity"})
    assert "content-encoding" not in response.headers and response.text == TEXT["a"]


def test_the_kept_bytes_stay_under_their_limit_oldest_out_first():
    kept = Kept(limit=100)
    for key in (b"1" * 30, b"2" * 30, b"3" * 30):
        kept.keep(key, b"g" * 10)
    assert list(kept.gzipped) == [b"2" * 30, b"3" * 30] and kept.used == 80
    kept.keep(b"x" * (LARGEST_KEPT + 1), b"g")
    assert kept.used == 80


def test_the_exam_page_gzipped_twice_decodes_to_the_page():
    with TestClient(create_app(Settings(lab=False))) as client:
        plain = client.get("/", headers={"Accept-Encoding": "identity"}).content
        for _ in range(2):
            response, data = raw_get(client, "/")
            assert response.headers["content-encoding"] == "gzip" and gunzip(data) == plain
