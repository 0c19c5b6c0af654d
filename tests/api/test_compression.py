"""Brotli and gzip of whole bodies done once per distinct body (app.compression), streamed bodies as before."""

import zlib

import brotli
import pytest
from fastapi.testclient import TestClient
from starlette.applications import Starlette
from starlette.responses import JSONResponse, PlainTextResponse, StreamingResponse
from starlette.routing import Route

from app.compression import (
    ANSWER_BROTLI_QUALITY,
    ANSWER_GZIP_LEVEL,
    BROTLI_QUALITY,
    LARGEST_KEPT,
    Kept,
    KeptCompression,
    accepted,
)
from app.main import create_app
from app.settings import Settings

TEXT = {"a": "rplab " * 2000, "b": "robot " * 3000}


def gunzip(data: bytes) -> bytes:
    return zlib.decompress(data, 16 + zlib.MAX_WBITS)


def small_app() -> tuple[KeptCompression, TestClient]:
    async def text(request):
        return PlainTextResponse(TEXT[request.path_params["key"]])

    async def stream(request):  # noqa: ARG001 - a Starlette endpoint's signature
        async def pieces():
            for _ in range(3):
                yield TEXT["a"].encode()

        return StreamingResponse(pieces(), media_type="text/plain")

    async def answer(request):  # noqa: ARG001 - a Starlette endpoint's signature
        return JSONResponse({"tau": [i / 7 for i in range(2000)]})

    inner = Starlette(routes=[Route("/text/{key}", text), Route("/stream", stream), Route("/answer", answer)])
    middleware = KeptCompression(inner, minimum_size=1024)
    return middleware, TestClient(middleware)


def raw_get(client: TestClient, path: str, accept: str = "gzip"):
    # The raw bytes as sent: httpx would otherwise decode the gzip itself.
    with client.stream("GET", path, headers={"Accept-Encoding": accept}) as response:
        return response, b"".join(response.iter_raw())


def test_a_body_sent_again_is_the_gzip_kept_of_it_and_decodes_to_it():
    middleware, client = small_app()
    first, first_bytes = raw_get(client, "/text/a")
    again, again_bytes = raw_get(client, "/text/a")
    assert first.headers["content-encoding"] == again.headers["content-encoding"] == "gzip"
    assert gunzip(first_bytes) == gunzip(again_bytes) == TEXT["a"].encode()
    assert int(again.headers["content-length"]) == len(again_bytes)
    assert list(middleware.kept.compressed) == [TEXT["a"].encode()]
    _, other = raw_get(client, "/text/b")
    assert gunzip(other) == TEXT["b"].encode() and len(middleware.kept.compressed) == 2


def test_a_streamed_body_is_compressed_as_it_goes_and_not_kept():
    middleware, client = small_app()
    response, data = raw_get(client, "/stream")
    assert response.headers["content-encoding"] == "gzip"
    assert gunzip(data) == TEXT["a"].encode() * 3
    assert not middleware.kept.compressed


def test_a_client_without_gzip_gets_the_body_itself():
    _, client = small_app()
    response = client.get("/text/a", headers={"Accept-Encoding": "identity"})
    assert "content-encoding" not in response.headers and response.text == TEXT["a"]


def test_the_kept_bytes_stay_under_their_limit_oldest_out_first():
    kept = Kept(limit=100)
    for key in (b"1" * 30, b"2" * 30, b"3" * 30):
        kept.keep(key, b"g" * 10)
    assert list(kept.compressed) == [b"2" * 30, b"3" * 30] and kept.used == 80
    kept.keep(b"x" * (LARGEST_KEPT + 1), b"g")
    assert kept.used == 80


def test_the_exam_page_gzipped_twice_decodes_to_the_page_and_brotli_is_smaller():
    with TestClient(create_app(Settings(lab=False))) as client:
        plain = client.get("/", headers={"Accept-Encoding": "identity"}).content
        for _ in range(2):
            response, data = raw_get(client, "/")
            assert response.headers["content-encoding"] == "gzip" and gunzip(data) == plain
        response, smaller = raw_get(client, "/", "gzip, br")
        assert response.headers["content-encoding"] == "br" and brotli.decompress(smaller) == plain
        assert len(smaller) < len(data)


def test_a_client_that_accepts_brotli_gets_it_kept_once_and_it_decodes_to_the_body():
    middleware, client = small_app()
    first, first_bytes = raw_get(client, "/text/a", "gzip, deflate, br")
    again, again_bytes = raw_get(client, "/text/a", "gzip, deflate, br")
    assert first.headers["content-encoding"] == again.headers["content-encoding"] == "br"
    assert brotli.decompress(first_bytes) == brotli.decompress(again_bytes) == TEXT["a"].encode()
    assert int(again.headers["content-length"]) == len(again_bytes)
    assert list(middleware.kept_brotli.compressed) == [TEXT["a"].encode()] and not middleware.kept.compressed
    assert "accept-encoding" in first.headers["vary"].lower()


def test_a_streamed_body_in_brotli_is_compressed_as_it_goes_and_not_kept():
    middleware, client = small_app()
    response, data = raw_get(client, "/stream", "br")
    assert response.headers["content-encoding"] == "br"
    assert brotli.decompress(data) == TEXT["a"].encode() * 3
    assert not middleware.kept_brotli.compressed


@pytest.mark.parametrize(
    ("header", "codings"),
    [
        ("gzip, deflate, br, zstd", {"gzip", "deflate", "br", "zstd"}),
        ("br;q=0, gzip;q=0.8", {"gzip"}),  # q=0: not acceptable
        ("GZIP ; q=1.0", {"gzip"}),
        ("br;q=x", {"br"}),  # a malformed weight is not a refusal
        ("", set()),
    ],
)
def test_accept_encoding_is_read_with_its_weights(header, codings):
    assert accepted([(b"accept-encoding", header.encode())]) == codings


def test_brotli_refused_by_its_weight_gets_gzip():
    _, client = small_app()
    response, data = raw_get(client, "/text/a", "br;q=0, gzip")
    assert response.headers["content-encoding"] == "gzip" and gunzip(data) == TEXT["a"].encode()


def test_a_json_answer_is_compressed_at_the_fast_level_and_a_page_at_the_thorough_one():
    # An answer is compressed anew for each new question, a page once for all its visitors.
    _, client = small_app()
    plain = client.get("/answer", headers={"Accept-Encoding": "identity"}).content
    _, brotli_answer = raw_get(client, "/answer", "br")
    _, gzip_answer = raw_get(client, "/answer", "gzip")
    _, brotli_text = raw_get(client, "/text/a", "br")
    assert brotli_answer == brotli.compress(plain, quality=ANSWER_BROTLI_QUALITY)
    assert gzip_answer[10:] == zlib.compress(plain, ANSWER_GZIP_LEVEL, -zlib.MAX_WBITS) + gzip_answer[-8:]
    assert brotli_text == brotli.compress(TEXT["a"].encode(), quality=BROTLI_QUALITY)
    assert ANSWER_BROTLI_QUALITY < BROTLI_QUALITY and gunzip(gzip_answer) == plain
