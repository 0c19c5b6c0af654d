"""The answer checker through POST /api/check on a real `rplab serve` process: no false accept, what students
type, feedback that names the mistake, the grammar route, and huge numbers answered 422 at once."""

import json
import threading
import time

import httpx
import pytest

from tests.conftest import LiveServer

pytestmark = pytest.mark.live


@pytest.fixture(scope="module")
def server():
    live = LiveServer(lab=False)
    yield live
    live.stop()


def post(server, exercise: int, quantity: str, answer: str) -> httpx.Response:
    body = json.dumps({"exercise": exercise, "quantity": quantity, "answer": answer})
    return httpx.post(
        server.url + "/api/check", content=body, headers={"Content-Type": "application/json"}, timeout=30
    )


def test_the_issue_false_accept_is_rejected_saying_where(server) -> None:
    r = post(server, 4, "detJ", "(-l2-q2)*sqrt(xE/yE)*sqrt(yE)/sqrt(xE)")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["correct"] is False and body["mistakes"] == ["domain"]
    assert "xE > 0 and yE < 0" in body["feedback_ascii"]
    assert "det J" in body["feedback"] and "√" in body["feedback"]


@pytest.mark.parametrize(
    ("exercise", "quantity", "answer"),
    [
        (1, "M22", "m2(s1^2 + c1^2)"),
        (1, "c1", "2m2 q2 dq1 dq2"),
        (1, "M11", "I1 + I2 + m1 dc1² + m2(l1² + q2²)"),
        (1, "g2", "\u2212m2·g0·cos(q1)"),
        (4, "x_eq", "xE + Fd/Kd + 0e-4"),
        (5, "T_star", "π sqrt(b(I1 + m1 dc1^2 + I2 + m2(l1^2 + k^2))/tau_max1)"),
    ],
)
def test_what_students_type_is_read(server, exercise: int, quantity: str, answer: str) -> None:
    r = post(server, exercise, quantity, answer)
    assert r.status_code == 200, r.text
    assert r.json()["correct"] is True, r.json()["feedback"]


def test_a_rounded_pi_is_named_and_symbols_are_shown(server) -> None:
    r = post(server, 5, "T_star", "3.14*sqrt(b*(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))/tau_max1)")
    body = r.json()
    assert body["correct"] is False and body["mistakes"] == ["rounding"]
    assert "3.14 for pi" in body["feedback_ascii"] and "3.14 for π" in body["feedback"]


def test_a_syntax_error_points_at_the_column_and_says_what_to_type(server) -> None:
    r = post(server, 1, "M22", "m2/2q2")
    assert r.status_code == 422
    error = r.json()["detail"][0]
    assert error["ctx"]["rule"] == "ambiguous" and error["ctx"]["column"] == 5
    assert "a/(b*c)" in error["msg"]


@pytest.mark.parametrize(
    "answer",
    [
        "sqrt((10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40+1)",
        "(10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40",
    ],
)
def test_huge_numbers_are_a_422_while_the_server_keeps_answering(server, answer: str) -> None:
    health: list[int] = []
    stop = threading.Event()

    def poll() -> None:
        while not stop.is_set():
            health.append(httpx.get(server.url + "/api/health", timeout=10).status_code)
            time.sleep(0.02)

    poller = threading.Thread(target=poll)
    poller.start()
    try:
        responses = [post(server, 1, "M11", answer) for _ in range(5)]
    finally:
        stop.set()
        poller.join()
    for r in responses:
        assert r.status_code == 422, r.text
        assert r.json()["detail"][0]["ctx"]["rule"] == "max_number"
    assert health and set(health) == {200}
    assert "Traceback" not in server.log()


def test_the_grammar_is_served_and_linked_from_the_answer_boxes(server) -> None:
    r = httpx.get(server.url + "/api/check/grammar", timeout=10)
    assert r.status_code == 200
    g = r.json()
    assert "1e-4" in {x["answer"] for x in g["examples"]["accepted"]}
    assert "log" in g["refused_names"]
    page = httpx.get(server.url + "/", timeout=30).text
    assert page.count('href="/checker/"') == 5  # one per exercise's answer boxes: the grammar as a page
    checker = httpx.get(server.url + "/checker/", timeout=30)
    assert checker.status_code == 200 and "1e-4" in checker.text
