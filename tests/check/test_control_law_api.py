"""POST /api/check with a control law, and GET /api/check/laws, through the real app and its judging
processes: verdicts, mistakes named, and every bad request a 422 naming its field, never a 500."""

import time

import pytest
from fastapi.testclient import TestClient

from app.check.control_law import LAWS
from app.check.pool import BUDGET, pool
from app.grammar.parser import MAX_DEPTH, MAX_LENGTH
from app.main import create_app
from app.settings import Settings


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c
    pool().close()  # the judging processes this module started


def post(client, **body) -> tuple[int, dict]:
    r = client.post("/api/check", json={"quantity": "tau", **body})
    return r.status_code, r.json()


def test_the_laws_are_listed_with_their_names_and_reading(client):
    listing = client.get("/api/check/laws").json()
    assert [law["name"] for law in listing["laws"]] == list(LAWS)
    assert {"M", "C", "Kp", "Kd", "Lambda"} <= set(listing["matrices"])
    assert {"e", "de", "s", "dq_r", "ddq_r", "g_d"} <= set(listing["vectors"])
    assert any("M*x, never x*M" in rule for rule in listing["reading"])


def test_a_right_law_is_judged_right_at_a_chosen_n(client):
    status, verdict = post(client, law="computed-torque", n=3, answer="M*(ddq_d + Kd*de + Kp*e) + c + g")
    assert status == 200, verdict
    assert verdict["correct"] and verdict["law"] == "computed-torque" and verdict["n"] == 3
    assert verdict["decided_by"] == "numeric" and verdict["checks"]["numeric"]["sizes"] == [3]


def test_a_mistake_is_named_in_the_verdict(client):
    status, verdict = post(client, law="pd-gravity", answer="Kp*e - Kd*dq")
    assert status == 200
    assert not verdict["correct"] and verdict["mistakes"] == ["missing_term"]
    assert "gravity compensation g is missing" in verdict["feedback"]
    status, verdict = post(client, law="computed-torque", answer="(ddq_d + Kd*de + Kp*e)*M + c + g")
    assert verdict["mistakes"] == ["matrix_side"]


@pytest.mark.parametrize(
    ("body", "field", "rule"),
    [
        ({"law": "bang-bang", "answer": "Kp*e"}, "law", "unknown_law"),
        ({"law": "pd-gravity", "answer": "Kp*e + gravity"}, "answer", "unknown_name"),
        ({"law": "pd-gravity", "answer": "Kp*e +"}, "answer", "incomplete"),
        ({"law": "pd-gravity", "quantity": "M11", "answer": "Kp*e"}, "quantity", "unknown_quantity"),
        ({"law": "pd-gravity", "answer": "M^999999*e"}, "answer", "max_exponent"),
        (
            {"law": "pd-gravity", "answer": "(" * (MAX_DEPTH + 5) + "e" + ")" * (MAX_DEPTH + 5)},
            "answer",
            "max_depth",
        ),
        ({"law": "pd-gravity", "answer": "9^9^9^9*e"}, "answer", "max_exponent"),
        ({"law": "pd-gravity", "answer": "exp(exp(exp(9)))*e"}, "answer", "max_growth"),
    ],
)
def test_bad_laws_and_answers_are_422_naming_the_field(client, body, field, rule):
    started = time.monotonic()
    status, answer = post(client, **body)
    took = time.monotonic() - started
    assert status == 422, answer
    assert answer["detail"][0]["loc"] == ["body", field] and answer["detail"][0]["ctx"]["rule"] == rule
    print(f"{rule}: refused in {took * 1000:.0f} ms")


@pytest.mark.parametrize(
    "body",
    [
        {"law": "pd-gravity", "exercise": 1, "answer": "Kp*e"},
        {"law": "pd-gravity", "robot": "2R", "answer": "Kp*e"},
        {"exercise": 1, "quantity": "M11", "n": 2, "answer": "1"},
        {"law": "pd-gravity", "n": 0, "answer": "Kp*e"},
        {"law": "pd-gravity", "answer": "e" * (MAX_LENGTH + 1)},
    ],
)
def test_a_body_breaking_the_schema_is_422(client, body):
    status, answer = post(client, **body)
    assert status == 422, answer


def test_a_hostile_law_never_hangs_the_server(client):
    """Deep products and long sums within the limits are judged or refused within the checker's budget."""
    answers = [
        "*".join(["M"] * 60) + "*e",
        " + ".join(["M^64*Kp^64*e"] * 50),
        "(M*(M*(M*(M*(M*(M*(M*(M*(M*(M*e))))))))))^-1",
        "M^-1^-1^-1*e",
        "1/(M - M)*e",
        "e/0",
        "M^64*M^64*M^64*M^64*Kp^64*Kp^64*Kd^64*Kd^64*e",  # overflows to inf: no difference to report
        "sqrt(-1)*e",
    ]
    for text in answers:
        started = time.monotonic()
        status, verdict = post(client, law="computed-torque", answer=text)
        assert status in (200, 422), (text, verdict)
        if status == 200:
            assert not verdict["correct"]
        # the judging process is stopped at its budget: a generous bound on the wall time under load
        assert time.monotonic() - started < 10 * BUDGET + 10, text
    assert client.get("/api/health").status_code == 200
