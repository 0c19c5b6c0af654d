"""POST /api/check and GET /api/check/quantities through the real app (docs/api.md)."""

import pytest
from fastapi.testclient import TestClient

from app.check.pool import pool
from app.main import create_app
from app.quantities import quantities
from app.settings import Settings

# What each exercise asks the student for, per exercise: every one must be checkable.
REQUIRED = {
    1: {
        "M11",
        "M12",
        "M22",
        "c1",
        "c2",
        "g1",
        "g2",
        "a1",
        "a2",
        "a3",
        "Y11",
        "Y12",
        "Y13",
        "Y21",
        "Y22",
        "Y23",
    },
    2: {"h1", "h2"},
    3: {"dq1_star", "dq2_star"},
    4: {"x_eq", "y_eq", "J11", "J12", "J21", "J22", "detJ"},
    5: {"tau1", "tau2", "T_star"},
}


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(Settings(lab=False))) as c:
        yield c
    pool().close()  # the judging processes this module started


@pytest.fixture(scope="module")
def listing(client) -> dict:
    response = client.get("/api/check/quantities")
    assert response.status_code == 200
    return response.json()


def post(client, exercise: int, quantity: str, answer) -> tuple[int, dict]:
    r = client.post("/api/check", json={"exercise": exercise, "quantity": quantity, "answer": answer})
    return r.status_code, r.json()


def test_quantities_lists_every_required_name_per_exercise(listing) -> None:
    listed = {e["exercise"]: {q["name"] for q in e["quantities"]} for e in listing["exercises"]}
    for exercise, names in REQUIRED.items():
        assert names <= listed[exercise], exercise
    for exercise in listing["exercises"]:
        for q in exercise["quantities"]:
            assert q["meaning"] and q["symbol"] and q["example"]
            assert set(q["symbols"]) <= set(listing["syntax"]["symbols"])
            assert q["symbols"] == quantities()[q["name"]].symbols
    assert listing["syntax"]["shorthand"] == {"s1": "sin(q1)", "c1": "cos(q1)"}
    assert set(listing["syntax"]["functions"]) == {
        *("sin", "cos", "tan", "sec", "csc", "cot", "atan", "atan2", "sinh", "cosh", "tanh"),
        *("sqrt", "exp", "ln", "abs", "sign"),
    }


def test_every_example_answer_is_judged_correct(client, listing) -> None:
    for exercise in listing["exercises"]:
        for q in exercise["quantities"]:
            status, body = post(client, exercise["exercise"], q["name"], q["example"])
            assert status == 200, body
            assert body["correct"] is True, (q["name"], body)
            assert body["decided_by"] in ("symbolic", "numeric")
            assert body["checks"]["numeric"]["agreed"] is True


def test_a_wrong_answer_gets_feedback(client) -> None:
    status, body = post(client, 5, "tau2", "-m2*b*pi^2/T^2*(l1*cos(pi*t/T) + k*sin(pi*t/T)^2)")
    assert status == 200
    assert body["correct"] is False
    assert body["mistakes"][0] == "printed_solution"
    assert body["decided_by"] == "numeric"
    assert "printed solution" in body["feedback"]
    status, body = post(client, 1, "g2", "m2*g0*c1")
    assert body["correct"] is False and body["mistakes"] == ["sign"]
    assert body["answer_read_as"] == "g0*m2*cos(q1)"


def test_a_quantity_of_another_exercise_is_a_422(client) -> None:
    status, body = post(client, 3, "M11", "m2")
    assert status == 422
    error = body["detail"][0]
    assert error["loc"] == ["body", "quantity"]
    assert error["ctx"]["rule"] == "unknown_quantity"
    assert error["ctx"]["allowed"] == ["dq1_star", "dq2_star"]


def test_a_syntax_error_is_a_422_with_column_and_rule(client) -> None:
    status, body = post(client, 1, "M11", "I1 + m2/2q2")
    assert status == 422
    error = body["detail"][0]
    assert error["loc"] == ["body", "answer"]
    assert error["ctx"] == {"rule": "ambiguous", "column": 10}
    assert "column 10" in error["msg"] and "a/(b*c)" in error["msg"]
    status, body = post(client, 1, "M11", "I1 + theta")
    assert status == 422
    assert "q1" in body["detail"][0]["ctx"]["allowed"]


@pytest.mark.parametrize(
    "payload",
    [
        {"exercise": 6, "quantity": "M11", "answer": "m2"},
        {"exercise": 0, "quantity": "M11", "answer": "m2"},
        {"exercise": "one", "quantity": "M11", "answer": "m2"},
        {"exercise": 1, "quantity": "M11"},
        {"exercise": 1, "quantity": "M11", "answer": 3},
        {"exercise": 1, "quantity": "M11", "answer": None},
        {"exercise": 1, "answer": "m2"},
    ],
)
def test_malformed_bodies_are_422(client, payload) -> None:
    r = client.post("/api/check", json=payload)
    assert r.status_code == 422
    assert r.json()["detail"]


def test_the_routes_are_in_the_openapi_schema(client) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    assert "post" in paths["/api/check"]
    assert "get" in paths["/api/check/quantities"]
