"""A compute route reading its body straight from the bytes (BodyOnce) answers as FastAPI's reading does."""

import asyncio

import pytest
from fastapi.testclient import TestClient

from app.api import ex2, ex5
from app.main import create_app
from app.settings import Settings

ROUTES = ("/api/ex2/momentum-integral", "/api/ex5/inverse-dynamics")

# Bodies where a JSON reader might differ from json.loads then pydantic: numbers JSON writes one way
# and Python another, repeated keys, literals only Python reads, encodings, refusals of every kind.
BODIES = [
    b'{"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2}, "samples": 11}',
    b'{"trajectory": {"T": 2.5e0, "a": -0.0}, "samples": 11.0}',
    b'{"trajectory": {"T": 1.0}, "trajectory": {"T": 3.0}, "samples": 5, "samples": 7}',
    b'{"trajectory": {"T": 0.1000000000000000055511151231257827021181583404541015625}, "samples": 3}',
    b'{"robot": {"m1": 1e-400, "m2": 2}, "samples": 3}',
    b'{"robot": {"I1": 0, "I2": 0, "dc1": 0}, "samples": 3}',
    b'{"trajectory": {"T": NaN}}',
    b'{"trajectory": {"T": Infinity}}',
    b'{"trajectory": {"T": 1e400}}',
    b'{"trajectory": {"T": 1.}}',
    b'{"trajectory": {"T": .5}}',
    b'{"trajectory": {"T": 01}}',
    b'{"trajectory": {"T": +1}}',
    b'{"trajectory": {"T": "2"}}',
    b'{"trajectory": {"T": true}}',
    b'{"samples": ' + b"9" * 400 + b"}",
    b'{"s\\u0061mples": 3}',
    b'{"Samples": 3}',
    b'{"samples": 3, "x": "\\ud800"}',
    b'\xef\xbb\xbf{"samples": 3}',
    b'{"samples": 3}\n ',
    b'{"samples": 3} x',
    b'{"samples": 3',
    b"",
    b"[]",
    b"null",
    b'{"x": ' + b"[" * 3000 + b"]" * 3000 + b"}",
    b'{"samples": 3, "robot": {"\xff": 1}}',
]


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False)), raise_server_exceptions=False) as c:
        yield c


@pytest.mark.parametrize("path", ROUTES)
def test_every_body_answers_as_fastapis_own_reading_answers_it(client, path):
    for body in BODIES:
        # A content type with a parameter is left to FastAPI's own reading of the body.
        fast, own = (
            client.post(path, content=body, headers={"content-type": kind})
            for kind in ("application/json", "application/json; charset=utf-8")
        )
        assert (fast.status_code, fast.content) == (own.status_code, own.content), body[:80]


def test_only_the_routes_of_one_body_argument_and_a_response_of_their_own_read_the_bytes():
    def route(router, path):
        return next(r for r in router.routes if r.path == path)

    assert route(ex2.router, ROUTES[0]).reads_bytes
    assert route(ex5.router, ROUTES[1]).reads_bytes
    assert not route(ex5.router, "/api/ex5/min-time").reads_bytes  # answered in a thread, by its model


def asgi_answer(app, path: str, content_type: bytes, messages: list[dict]) -> tuple:
    """The status, body and raised error's type an ASGI app gives a POST whose body arrives as these messages."""
    sent: list[dict] = []
    pending = list(messages)

    async def receive() -> dict:
        return pending.pop(0) if pending else {"type": "http.disconnect"}

    async def send(message: dict) -> None:
        sent.append(message)

    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": "POST",
        "scheme": "http",
        "path": path,
        "raw_path": path.encode(),
        "query_string": b"",
        "root_path": "",
        "headers": [(b"host", b"testserver"), (b"content-type", content_type)],
        "client": ("127.0.0.1", 50000),
        "server": ("testserver", 80),
        "state": {},
    }
    raised = None
    try:
        asyncio.run(app(scope, receive, send))
    except Exception as error:  # a client gone mid-body
        raised = type(error).__name__
    status = next((m["status"] for m in sent if m["type"] == "http.response.start"), None)
    return status, b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body"), raised


@pytest.mark.parametrize("path", ROUTES)
def test_a_body_in_pieces_or_cut_short_answers_as_fastapis_own_reading_answers_it(client, path):
    """The bytes read from the ASGI messages themselves: a body sent in pieces is one body, and a client
    gone before its end (or a body limit refusing it) is left to FastAPI's reading, as it arrived."""
    body = b'{"trajectory": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2}}'
    pieces = [body[:7], body[7:30], body[30:]]
    in_pieces = [{"type": "http.request", "body": p, "more_body": i < 2} for i, p in enumerate(pieces)]
    cut_short = [{"type": "http.request", "body": body[:30], "more_body": True}, {"type": "http.disconnect"}]
    whole = client.post(path, content=body, headers={"content-type": "application/json"})
    assert whole.status_code == 200
    for messages, expected in ((in_pieces, (200, whole.content, None)), (cut_short, None)):
        fast, own = (
            asgi_answer(client.app, path, kind, messages)
            for kind in (b"application/json", b"application/json; charset=utf-8")
        )
        assert fast == own
        if expected is not None:
            assert fast == expected
