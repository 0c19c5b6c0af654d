"""A hostile or just crowded room, each attack in a small fast version against a real server.

Every test asserts that the attack gets a clear 4xx/503 (never a 500), that /api/health still
answers meanwhile, and that the server's log holds no traceback. Timings are in bench/crowd.py.
"""

import json
import os
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import msgspec
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from app.check.pool import BUDGET
from app.lab.wire import CAMERA, SUBPROTOCOL
from tests.check.test_check_hostile import runaway_answer
from tests.conftest import LiveServer
from tests.viser_client import ViserClient

pytestmark = [pytest.mark.live, pytest.mark.timeout(180)]

BODY_LIMIT = 64 * 1024
HTTP_CAP = 60
PER_ADDRESS = 4
COSTLY = "sqrt((10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40+1)"  # 51 characters that cost ~30 s before parse() bounded each exact number
HUGE = "(10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40"
M11 = "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"


@pytest.fixture(scope="module")
def server():
    live = LiveServer(
        "--max-body-bytes",
        str(BODY_LIMIT),
        "--max-http-connections",
        str(HTTP_CAP),
        "--max-connections-per-address",
        str(PER_ADDRESS),
    )
    yield live
    live.stop()


def healthy(server, timeout: float = 5.0) -> bool:
    return httpx.get(server.url + "/api/health", timeout=timeout).status_code == 200


def no_traceback(server) -> None:
    log = server.log()
    assert "Traceback" not in log, log[-3000:]


def check(server, answer: str, quantity: str = "M11", timeout: float = 30.0) -> httpx.Response:
    body = {"exercise": 1, "quantity": quantity, "answer": answer}
    return httpx.post(server.url + "/api/check", json=body, timeout=timeout)


def raw_post(server, path: str, body: bytes) -> httpx.Response:
    return httpx.post(
        server.url + path, content=body, headers={"content-type": "application/json"}, timeout=30
    )


def post_paths(server) -> list[str]:
    schema = httpx.get(server.url + "/openapi.json", timeout=10).json()
    return [path for path, ops in schema["paths"].items() if "post" in ops]


def health_during(server, work) -> list[int]:
    """Status codes of /api/health polled while `work()` runs in a thread."""
    codes: list[int] = []
    worker = threading.Thread(target=work)
    worker.start()
    while worker.is_alive():
        codes.append(httpx.get(server.url + "/api/health", timeout=5).status_code)
        time.sleep(0.05)
    worker.join()
    return codes


# 1. answer text that burns CPU ------------------------------------------------------------------


def test_a_costly_answer_is_bounded_and_health_keeps_answering(server) -> None:
    answers = [COSTLY] + [f"sqrt((10^30)^40*(10^30)^4{i}+1)" for i in range(5)]
    responses: list[httpx.Response] = []
    codes = health_during(
        server, lambda: responses.extend(ThreadPoolExecutor(6).map(lambda a: check(server, a), answers))
    )
    assert codes and set(codes) == {200}
    for r in responses:
        assert r.status_code in (200, 422, 503), r.text[:300]
        if r.status_code == 422:
            assert r.json()["detail"][0]["loc"] == ["body", "answer"]
    no_traceback(server)


# 2. no 500 from any input ---------------------------------------------------------------------


def test_deep_nesting_is_a_422_on_every_post_route(server) -> None:
    deep_list = b"[" * 5000 + b"]" * 5000
    deep_object = b'{"a":' * 900 + b"1" + b"}" * 900
    for path in post_paths(server):
        for body in (deep_list, deep_object, b'{"q": ' + deep_list + b"}"):
            r = raw_post(server, path, body)
            assert r.status_code == 422, (path, r.status_code, r.text[:300])
            assert len(r.content) < 20_000, (path, len(r.content))
    assert healthy(server)
    no_traceback(server)


def test_a_lone_surrogate_is_a_422_everywhere(server) -> None:
    for path in post_paths(server):
        for body in (
            b'{"answer": "\\ud800", "quantity": "\\udfff", "exercise": 1}',
            b'{"q": ["\\ud800", 1]}',
        ):
            r = raw_post(server, path, body)
            assert r.status_code == 422, (path, r.status_code, r.text[:300])
            r.json()  # valid JSON in UTF-8
    no_traceback(server)


def test_a_huge_integer_answer_is_not_a_500(server) -> None:
    r = check(server, HUGE)
    assert r.status_code in (200, 422), r.text[:300]
    no_traceback(server)


def test_echoed_input_is_truncated(server) -> None:
    long = "x" * 15_000
    r = httpx.post(server.url + "/api/ex1/dynamics", json={"q": [long, 1.0], "extra": [long] * 3}, timeout=10)
    assert r.status_code == 422
    assert len(r.content) < 5_000, len(r.content)
    assert "15000 characters" in r.text


# 3. a body limit, 413 before reading past it ------------------------------------------------


def test_a_body_over_the_limit_is_a_413_unread(server) -> None:
    big = json.dumps({"exercise": 1, "quantity": "M11", "answer": "x" * (4 * BODY_LIMIT)}).encode()
    r = raw_post(server, "/api/check", big)
    assert r.status_code == 413
    assert str(BODY_LIMIT) in r.json()["detail"]
    # Without a declared length (chunked), it is cut off once past the limit.
    chunks = iter([big[i : i + 8192] for i in range(0, len(big), 8192)])
    r = httpx.post(server.url + "/api/check", content=chunks, headers={"content-type": "application/json"})
    assert r.status_code == 413
    # A body just under the limit is read as usual.
    r = httpx.post(server.url + "/api/check", json={"exercise": 1, "quantity": "M11", "answer": M11})
    assert r.status_code == 200
    assert healthy(server)
    no_traceback(server)


# 4. admission control ----------------------------------------------------------------------------


def test_a_crowd_of_checks_gets_verdicts_or_an_immediate_503(server) -> None:
    answers = [f"m2*q2^2 + {i}*I1" for i in range(60)]  # distinct: no help from the cache
    with ThreadPoolExecutor(60) as pool:
        responses = list(pool.map(lambda a: check(server, a), answers))
    codes = [r.status_code for r in responses]
    assert set(codes) <= {200, 503}, [r.text[:200] for r in responses if r.status_code not in (200, 503)]
    assert 200 in codes
    assert 503 in codes  # 60 at once is more than the pool's workers and queue
    for r in responses:
        if r.status_code == 503:
            assert int(r.headers["retry-after"]) >= 1
            assert "busy" in r.json()["detail"] or "overloaded" in r.json()["detail"]
    assert healthy(server)
    no_traceback(server)


def test_identical_checks_are_judged_once(server) -> None:
    # A runaway answer holds a worker for the whole budget: without the cache, 40 identical ones
    # could not all get the same answer (the pool holds 2 running + 16 waiting, the rest get 503
    # at once); with it, they share one judgement.
    runaway = runaway_answer()
    # (On a machine too busy to give it its second of CPU, a judgement stopped at its wall-time cap
    # is not cached: the requests waiting then share its outcome, a 503 "overloaded" or what it had
    # found, and the next ones share a fresh judgement, which may have found more. One judgement of
    # this answer at a time, each at least BUDGET long: no more outcomes than budgets that passed.)
    start = time.monotonic()
    with ThreadPoolExecutor(40) as pool:
        responses = list(pool.map(lambda _: check(server, runaway), range(40)))
    rounds = 1 + int((time.monotonic() - start) / BUDGET)
    assert not [r for r in responses if r.status_code == 503 and "busy" in r.text]  # never queue-full
    assert {r.status_code for r in responses} <= {200, 503}
    outcomes = {r.text for r in responses if r.status_code == 200}
    assert len(outcomes) <= 1 or len(outcomes) < rounds, (rounds, outcomes)
    no_traceback(server)


def test_wrong_model_simulations_run_in_the_bounded_pool(server) -> None:
    body = {
        "gains": {"Md": 2, "Dd": 60, "Kd": 500, "KD": 20, "KP": 100},
        "Fd": 5,
        "xE": 0.6,
        "yE": -0.3,
        "wall": {"stiffness": 2000, "damping": 20},
        "q0": [0.0, 0.2],
        "dq0": [0.0, 0.0],
        "duration": 4.0,
        "dt": 0.001,
        "belief": {"m2": 7.5},
    }
    post = lambda _: httpx.post(server.url + "/api/ex4/simulate", json=body, timeout=60)  # noqa: E731
    responses: list[httpx.Response] = []
    codes = health_during(server, lambda: responses.extend(ThreadPoolExecutor(30).map(post, range(30))))
    assert set(codes) == {200}
    assert {r.status_code for r in responses} <= {200, 503}
    assert any(r.status_code == 200 and len(r.json()["t"]) == 4001 for r in responses)
    no_traceback(server)


def test_a_crowd_of_newton_euler_simulations_is_admitted_a_few_at_a_time(server) -> None:
    """A 5R (too large to derive) regulated for 4 s with high gains and almost no damping: some 40 000
    evaluations of its numeric dynamics, seconds of CPU each. Twenty at once get answers or an immediate
    503 + Retry-After, never a filled thread pool."""
    from tests.lab.test_robot_lab_numeric import planar_5r

    body = {
        "robot": planar_5r(),
        "q_d": [0.2] * 5,
        "KP": [400.0] * 5,
        "KD": [1e-3] * 5,
        "q0": [0.0] * 5,
        "duration": 4.0,  # each admitted one runs to its end: 10 s of it cost the test minutes
        "samples": 11,
    }
    post = lambda _: httpx.post(server.url + "/api/robots/pd-gravity", json=body, timeout=300)  # noqa: E731
    assert post(0).status_code == 200  # the robot is now known to need Newton-Euler: no derivation job
    responses: list[httpx.Response] = []
    codes = health_during(server, lambda: responses.extend(ThreadPoolExecutor(20).map(post, range(20))))
    assert set(codes) == {200}
    statuses = [r.status_code for r in responses]
    assert set(statuses) <= {200, 503}, [r.text for r in responses if r.status_code not in (200, 503)]
    busy = [r for r in responses if r.status_code == 503]
    assert len(busy) >= 20 - 10, statuses  # 2 running + 8 waiting at most
    assert all(r.headers["retry-after"].isdigit() for r in busy)
    assert any(r.status_code == 200 and len(r.json()["t"]) == 11 for r in responses)
    no_traceback(server)


# 5. websockets: per-address cap -------------------------------------------------------------------


def lab_socket(server, path: str = "/lab/ex4"):
    return connect(f"ws://127.0.0.1:{server.port}{path}", subprotocols=[SUBPROTOCOL], open_timeout=10)


def test_one_address_cannot_take_every_place(server) -> None:
    sockets = [lab_socket(server) for _ in range(PER_ADDRESS)]
    try:
        with pytest.raises(InvalidStatus) as refused:
            lab_socket(server)
        assert refused.value.response.status_code == 503
        assert b"from your address" in refused.value.response.body
    finally:
        for ws in sockets:
            ws.close()
    time.sleep(0.5)
    with lab_socket(server) as ws:  # places are given back
        ws.send(msgspec.msgpack.encode(CAMERA))
    no_traceback(server)


# 6. slowloris ------------------------------------------------------------------------------------


def open_fds(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/fd"))


def test_half_sent_requests_cannot_exhaust_connections(server) -> None:
    half_open = []
    try:
        for _ in range(500):
            s = socket.create_connection(("127.0.0.1", server.port))
            s.sendall(b"GET /api/health HTTP/1.1\r\nHost: x\r\nX-Slow: ")
            half_open.append(s)
        assert healthy(server)  # the oldest half-sent requests make room
        assert open_fds(server.process.pid) < HTTP_CAP + 200
    finally:
        for s in half_open:
            s.close()
    assert healthy(server)
    no_traceback(server)


def test_a_half_sent_request_is_closed_at_the_header_deadline(server) -> None:
    # Nothing else connects meanwhile, so only the header deadline (10 s) can close this socket.
    s = socket.create_connection(("127.0.0.1", server.port))
    s.sendall(b"GET /api/health HTTP/1.1\r\nHost: x\r\n")
    s.settimeout(30)
    start = time.monotonic()
    assert s.recv(100) == b""  # closed by the server, no answer
    assert 5 < time.monotonic() - start < 25
    s.close()
    no_traceback(server)


# 8. Ex. 4 with a wrong model in the lab, 9. malformed lab frames ---------------------------------


MALFORMED = [
    b"",
    b"\x00\x01\x02",
    b"\xc1",  # never used in msgpack
    msgspec.msgpack.encode([1, 2, 3]),
    msgspec.msgpack.encode({"no": "type"}),
    msgspec.msgpack.encode({"type": "NoSuchMessage"}),
    msgspec.msgpack.encode({"type": "GuiUpdateMessage"}),
    msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": 5, "updates": []}),
    msgspec.msgpack.encode({"type": "ViewerCameraMessage", "wxyz": "north"}),
    msgspec.msgpack.encode({"type": "SceneNodeRemoveMessage", "name": "/"}),  # a server's message
]


def test_malformed_lab_frames_write_nothing_to_the_log(server) -> None:
    with ViserClient(f"{server.url}/lab/ex4/") as tab:
        uuid = tab.wait_for_gui("controller's m2 (× true m2)")
        bad_updates = [
            {"value": "heavy"},
            {"value": [1, 2]},
            {"value": None},
            {"value": float("nan")},
            {"label": "pwned"},
            {"nonexistent": 1},
        ]
        for _ in range(3):
            for frame in MALFORMED:
                tab._ws.send(frame)
            tab._ws.send("a text frame")
            for updates in bad_updates:
                tab.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": updates})
        # Moving the controller's model (the RK4-free adaptive run) still works after all that.
        for value in (0.6, 1.4, 1.8):
            tab.set_value("controller's m2 (× true m2)", value)
        tab.wait_until(lambda: tab.value("controller's m2 (× true m2)") == 1.8)
    time.sleep(1.0)
    assert healthy(server)
    no_traceback(server)
