"""The HTTP server against slow bodies, oversized headers and log floods, on real `rplab serve`s.

Every attack is a small, bounded version of a hostile visitor's (loopback only): slow bodies that
would hold every connection, unfinished multi-megabyte headers, requests that make numpy warn and
handshakes of another Viser version. The limits are app.server's and app.logs'.
"""

import contextlib
import json
import socket
import time

import httpx
import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from app import server as limits
from app.lab.wire import SUBPROTOCOL
from app.logs import MAX_LINE
from tests.conftest import LiveServer

pytestmark = [pytest.mark.live, pytest.mark.timeout(240)]

HTTP_CAP = 60
M11 = "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"


class PatientServer(LiveServer):
    """A live server given longer to start: on a loaded 2-core machine (load 12-18) start-up took
    35-65 s, past LiveServer's 60 s, while these tests' own deadlines are about the attack."""

    def _wait_ready(self, timeout: float = 180.0) -> None:
        super()._wait_ready(timeout)


@pytest.fixture(scope="module")
def server():
    live = PatientServer("--max-http-connections", str(HTTP_CAP), lab=False)
    yield live
    live.stop()


@pytest.fixture(scope="module")
def roomy():
    """A server whose connection cap is above what the unfinished headers may take together."""
    live = PatientServer("--max-http-connections", "2000", lab=False)
    yield live
    live.stop()


def health(server) -> int:
    return httpx.get(server.url + "/api/health", timeout=5).status_code


def no_traceback(server) -> None:
    log = server.log()
    assert "Traceback" not in log, log[-3000:]


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def post_head(length: int, path: str = "/api/check") -> bytes:
    return (
        f"POST {path} HTTP/1.1\r\nHost: x\r\ncontent-type: application/json\r\n"
        f"content-length: {length}\r\n\r\n".encode()
    )


def answer_of(s: socket.socket, timeout: float) -> bytes:
    """What the server sends until it closes the socket (or `timeout` passes)."""
    s.settimeout(timeout)
    data = b""
    try:
        while chunk := s.recv(65536):
            data += chunk
    except (TimeoutError, ConnectionResetError):
        pass
    return data


# slow bodies ---------------------------------------------------------------------------------------


def test_slow_bodies_cannot_hold_every_connection(server) -> None:
    """Twice the cap of POSTs whose bodies come a byte a second: health is answered throughout."""
    slow: list[socket.socket] = []
    codes: list[int] = []
    try:
        for _ in range(2 * HTTP_CAP):
            s = socket.create_connection(("127.0.0.1", server.port))
            s.sendall(post_head(1000) + b"{")
            slow.append(s)
        deadline = time.monotonic() + 12  # past the body grace: the deadline also closes them now
        while time.monotonic() < deadline:
            for s in slow:
                with contextlib.suppress(OSError):  # closed by the server
                    s.send(b" ")
            codes.append(health(server))
            time.sleep(1.0)  # the attacker's pace: one byte a second
        answers = [answer_of(s, 0.2) for s in slow]
    finally:
        for s in slow:
            s.close()
    assert codes and set(codes) == {200}, codes
    assert sum(a.startswith(b"HTTP/1.1 408") for a in answers) >= HTTP_CAP, [a[:40] for a in answers]
    no_traceback(server)


def test_a_body_below_the_minimum_rate_gets_408_after_its_grace(server) -> None:
    s = socket.create_connection(("127.0.0.1", server.port))
    try:
        s.sendall(post_head(1000) + b"{")
        start = time.monotonic()
        s.settimeout(1.0)
        answer = b""
        while time.monotonic() - start < limits.BODY_GRACE + 15 and not answer:
            try:
                s.send(b" ")  # 1 byte/s, far below the minimum rate
                answer = s.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                break
        waited = time.monotonic() - start
    finally:
        s.close()
    assert answer.startswith(b"HTTP/1.1 408"), answer[:200]
    assert b"bytes/s" in answer
    assert limits.BODY_GRACE - 1 < waited < limits.BODY_GRACE + 10, waited
    assert health(server) == 200
    no_traceback(server)


def test_a_slow_but_steady_body_is_answered(server) -> None:
    """30 kB at 6 kB/s (well above the minimum rate, past the grace time) gets its verdict."""
    body = json.dumps({"exercise": 1, "quantity": "M11", "answer": M11}).encode()
    body += b" " * (30_000 - len(body))  # JSON allows trailing whitespace
    s = socket.create_connection(("127.0.0.1", server.port))
    try:
        s.sendall(post_head(len(body)))
        start = time.monotonic()
        for i in range(0, len(body), 3000):
            s.sendall(body[i : i + 3000])
            time.sleep(0.5)  # the client's pace
        answer = answer_of(s, 30)
        assert time.monotonic() - start > 4
    finally:
        s.close()
    assert answer.startswith(b"HTTP/1.1 200"), answer[:300]
    assert b'"correct":true' in answer.replace(b" ", b"")


# header size ---------------------------------------------------------------------------------------


def get_with_header(server, size: int) -> bytes:
    s = socket.create_connection(("127.0.0.1", server.port))
    try:
        s.sendall(
            b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * size + b"\r\nConnection: close\r\n\r\n"
        )
        return answer_of(s, 10)
    finally:
        s.close()


def test_headers_over_the_cap_get_431(server) -> None:
    assert get_with_header(server, 20_000).startswith(b"HTTP/1.1 200")
    refused = get_with_header(server, 2 * limits.MAX_HEADER_BYTES)  # one packet, complete
    assert refused.startswith(b"HTTP/1.1 431"), refused[:200]
    assert str(limits.MAX_HEADER_BYTES).encode() in refused
    assert health(server) == 200
    no_traceback(server)


def test_unfinished_huge_headers_do_not_take_memory(roomy) -> None:
    """100 connections each sending an 8 MB header that never ends: RSS stays put, each gets 431."""
    pid = roomy.process.pid
    before = rss_mb(pid)
    chunk = b"a" * 256 * 1024
    sockets = []
    peak = before
    refused = 0
    try:
        for _ in range(100):
            s = socket.create_connection(("127.0.0.1", roomy.port))
            s.settimeout(2.0)
            s.sendall(b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Big: ")
            sockets.append(s)
        open_ = list(sockets)
        for _ in range(8 * 4):  # 32 x 256 kB = 8 MB each
            for s in list(open_):
                try:
                    s.sendall(chunk)
                except OSError:  # reset or timed out: the server stopped reading this one
                    open_.remove(s)
            peak = max(peak, rss_mb(pid))
            if not open_:
                break
        for s in sockets:
            refused += answer_of(s, 0.5).startswith(b"HTTP/1.1 431")
    finally:
        for s in sockets:
            s.close()
    assert peak - before < 100, (before, peak)
    assert refused >= 90, refused
    assert health(roomy) == 200
    no_traceback(roomy)


def test_unfinished_headers_together_are_capped(roomy) -> None:
    """Each under the per-request cap, together over the total: the ones past it get 503."""
    piece = b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 30_000
    count = limits.MAX_PENDING_HEADER_BYTES // len(piece) + 100
    sockets = []
    try:
        for _ in range(count):
            s = socket.create_connection(("127.0.0.1", roomy.port))
            s.sendall(piece)
            sockets.append(s)
        assert health(roomy) == 200  # a complete request's head is never counted against the total
        answers = [answer_of(s, 0.05) for s in sockets[-150:]]
    finally:
        for s in sockets:
            s.close()
    busy = [a for a in answers if a.startswith(b"HTTP/1.1 503")]
    assert len(busy) >= 90, [a[:40] for a in answers[:5]]
    assert b"unfinished requests" in busy[0] and b"retry-after: 5" in busy[0]
    no_traceback(roomy)


# log floods ----------------------------------------------------------------------------------------


def longest_line(text: str) -> int:
    return max((len(line) for line in text.splitlines()), default=0)


def test_singular_motions_are_refused_by_joint_and_leave_the_log_short(roomy) -> None:
    """Motions singular at s = 1/2 once made numpy warn in long generated functions, a line per request;
    now the path is refused where it runs to the pole, before any torque is computed from it."""
    start = len(roomy.log())
    for i in range(12):
        terms = " + ".join(f"{k + i}*s^{k}" for k in range(2, 14))
        body = {"robot": "2R", "q": [f"1/(s - 1/2) + {terms}", f"s + {i}/7"], "tau_max": [60, 25]}
        r = httpx.post(roomy.url + "/api/robots/min-time", json=body, timeout=60)
        assert r.status_code == 422, r.text[:300]
        (error,) = r.json()["detail"]
        assert error["loc"] == ["body", "q", 0] and "not finite" in error["msg"], error
    added = roomy.log()[start:]
    assert len(added) < 3000, (len(added), added[:1500])
    assert longest_line(added) <= MAX_LINE + 40
    no_traceback(roomy)


def test_handshakes_of_another_viser_version_write_nothing(roomy_lab) -> None:
    start = len(roomy_lab.log())
    codes = set()
    for _ in range(100):
        try:
            with connect(
                f"ws://127.0.0.1:{roomy_lab.port}/lab/ex4", subprotocols=["viser-v0.0.1"], open_timeout=10
            ) as ws:
                ws.recv(timeout=10)
        except ConnectionClosed as closed:
            codes.add(closed.rcvd.code if closed.rcvd else None)
        except InvalidStatus as refused:
            codes.add(refused.response.status_code)
    assert codes == {1002}, codes  # what Viser's client reads as "version mismatch: reload"
    added = roomy_lab.log()[start:]
    assert len(added) < 500, added[:1500]
    with connect(
        f"ws://127.0.0.1:{roomy_lab.port}/lab/ex4", subprotocols=[SUBPROTOCOL], open_timeout=10
    ) as ws:
        assert ws.subprotocol == SUBPROTOCOL  # the right version still gets its lab
    no_traceback(roomy_lab)


@pytest.fixture(scope="module")
def roomy_lab():
    live = PatientServer()
    yield live
    live.stop()
