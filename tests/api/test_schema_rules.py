"""The OpenAPI schema states the rules the server enforces: each rule below is checked
both ways, against the server (422 naming the field, or an answer) and against /openapi.json itself
(a JSON Schema 2020-12 validator over the component), so the two cannot drift apart unnoticed."""

import jsonschema_rs
import pytest

from app import check as checker
from app import robots
from app.api.check import robot_quantity_names


@pytest.fixture(scope="module")
def openapi(client) -> dict:
    return client.get("/openapi.json").json()


def schema_accepts(openapi: dict, path: str, body: dict) -> bool:
    """Whether the request body schema of POST `path` in /openapi.json accepts `body`."""
    ref = openapi["paths"][path]["post"]["requestBody"]["content"]["application/json"]["schema"]
    root = {**ref, "components": openapi["components"]}
    return jsonschema_rs.Draft202012Validator(root).is_valid(body)


STATE = {"q": [0.1, 0.2, 0.3], "dq": [0.0, 0.0, 0.0], "ddq": [0.0, 0.0, 0.0]}
CONTROL = {
    "robot": "2R",
    "q0": [0.1, -0.2],
    "T": 0.5,
    "controller": {"law": "pd-gravity", "Kp": [25, 25], "Kd": [10, 10]},
    "reference": {"q_d": [0.3, 0.1]},
    "samples": 11,
}
CASES = [
    # (route, body, accepted, the field a refusal names)
    ("/api/robots/dynamics", {"robot": "3R", **STATE}, True, None),
    ("/api/robots/dynamics", {"robot": "3R", **STATE, "q": [0.1, 0.2]}, False, None),
    ("/api/robots/dynamics", {"robot": "3R", **STATE, "values": {"m3": 2.0}}, True, None),
    ("/api/robots/dynamics", {"robot": "3R", **STATE, "values": {"m4": 2.0}}, False, "values"),
    ("/api/robots/dynamics", {"robot": "3R", **STATE, "values": {"m3": 1e-12}}, False, "values"),
    ("/api/robots/optimal-velocity", {"robot": "3R", "q": [0, 0, 0], "na": 2, "c": [1, 2]}, True, None),
    ("/api/robots/optimal-velocity", {"robot": "3R", "q": [0, 0, 0], "na": 2, "c": [1]}, False, None),
    ("/api/robots/optimal-velocity", {"robot": "3R", "q": [0, 0, 0], "na": 3, "c": [1, 2, 3]}, False, None),
    ("/api/robots/equilibria", {"robot": "2R", "q": [0, 0], "free": [2]}, True, None),
    ("/api/robots/equilibria", {"robot": "2R", "q": [0, 0], "free": [3]}, False, "free"),
    ("/api/robots/equilibria", {"robot": "2R", "q": [0, 0], "free": [1, 1]}, False, "free"),
    ("/api/robots/equilibria", {"robot": "2R", "q": [0, 0], "free": [1.0]}, True, None),
    (
        "/api/robots/pd-gravity",
        {"robot": "2R", "q_d": [0, 0], "KP": [5, 5], "KD": [1, 1], "q0": [0, 0]},
        True,
        None,
    ),
    (
        "/api/robots/pd-gravity",
        {"robot": "2R", "q_d": [0, 0], "KP": [5], "KD": [1, 1], "q0": [0, 0]},
        False,
        "KP",
    ),
    (
        "/api/robots/pd-gravity",
        {"robot": "2R", "q_d": [0], "KP": [5], "KD": [1], "q0": [0], "duration": 1e-300},
        False,
        "duration",
    ),
    ("/api/robots/min-time", {"robot": "2R", "q": ["s", "s"], "tau_max": [50, 50], "T": 1e-300}, False, "T"),
    (
        "/api/robots/min-time",
        {"robot": "2R", "q": ["s", "s"], "tau_max": [50, 50], "constants": {"l1": 1}},
        False,
        None,
    ),
    (
        "/api/robots/min-time",
        {"robot": "2R", "q": ["k*s", "s"], "tau_max": [50, 50], "constants": {"k": 1}},
        True,
        None,
    ),
    # The path is q or a standard profile, one of the two; a null q is neither (the fuzzer sent it).
    ("/api/robots/min-time", {"robot": "2R", "q": None, "tau_max": [50, 50]}, False, "q"),
    ("/api/robots/min-time", {"robot": "2R", "tau_max": [50, 50]}, False, "q"),
    (
        "/api/robots/min-time",
        {
            "robot": "2R",
            "q": None,
            "profile": {"shape": "cubic", "start": [0, 0], "end": [1, 1]},
            "tau_max": [50, 50],
        },
        True,
        None,
    ),
    (
        "/api/robots/momentum-integral",
        {"robot": "2R", "q": ["t", "0"], "T": 1, "constants": {"sin": 1}},
        False,
        None,
    ),
    (
        "/api/robots/momentum-integral",
        {"robot": "2R", "q": ["t", "0"], "T": 1, "constants": {"1x": 1}},
        False,
        None,
    ),
    ("/api/robots/model", {"robot": "4R"}, True, None),
    ("/api/check", {"robot": "2R", "quantity": "M22", "answer": "I2 + m2*dc2^2"}, True, None),
    ("/api/check", {"robot": "2R", "quantity": "M33", "answer": "0"}, False, "quantity"),
    ("/api/check", {"robot": "3R", "quantity": "tau3", "answer": "0"}, True, None),
    ("/api/robots/control/simulate", {**CONTROL}, True, None),
    ("/api/robots/control/simulate", {**CONTROL, "q0": [0.1]}, False, "q0"),
    ("/api/robots/control/simulate", {**CONTROL, "disturbance": [1, 2, 3]}, False, "disturbance"),
    ("/api/robots/control/simulate", {**CONTROL, "reference": {"q_d": [0.1]}}, False, "reference"),
    ("/api/robots/control/simulate", {**CONTROL, "model_values": {"m3": 2.0}}, False, "model_values"),
    ("/api/robots/control/simulate", {**CONTROL, "model_values": {"m2": 2.0}}, True, None),
    ("/api/robots/control/simulate", {**CONTROL, "T": 1e-300}, False, "T"),
]


@pytest.mark.parametrize(("path", "body", "accepted", "field"), CASES)
def test_the_schema_states_what_the_server_enforces(client, openapi, path, body, accepted, field):
    response = client.post(path, json=body)
    assert response.status_code in (200, 422), response.text[:300]
    assert (response.status_code == 200) is accepted, response.text[:300]
    assert schema_accepts(openapi, path, body) is accepted
    if field is not None:
        assert field in response.json()["detail"][0]["loc"], response.text[:300]


def description(n: int) -> dict:
    rows = [{"type": "R", "a": "l"} for _ in range(n)]
    links = [{"mass": "m", "com": ["-l/2", 0, 0], "inertia": {"zz": "J"}} for _ in range(n)]
    return {"joints": rows, "links": links, "parameters": {"l": 0.3, "m": 1.0, "J": 0.01}}


@pytest.mark.parametrize("n", [1, 5])
def test_a_description_s_joint_count_ties_the_other_fields(client, openapi, n):
    body = {"robot": description(n), "q": [0.1] * n, "dq": [0.0] * n, "ddq": [0.0] * n}
    assert client.post("/api/robots/dynamics", json=body).status_code == 200
    assert schema_accepts(openapi, "/api/robots/dynamics", body)
    short = {**body, "ddq": [0.0] * (n + 1)}
    assert client.post("/api/robots/dynamics", json=short).status_code == 422
    assert not schema_accepts(openapi, "/api/robots/dynamics", short)
    rows_and_links = {"robot": {**description(n), "links": description(n + 1)["links"]}}
    assert client.post("/api/robots/share", json=rows_and_links).status_code == 422
    assert not schema_accepts(openapi, "/api/robots/share", rows_and_links)


def test_five_joints_have_a_symbolic_model_and_seven_none_as_the_schema_says(client, openapi):
    """The symbolic limits are the derivation's sizes, not a joint count: a plain 5R derives; the
    description's own limit (6 joints) is the schema's."""
    five = {"robot": description(5)}
    response = client.post("/api/robots/model", json=five)
    assert response.status_code == 200, response.text[:300]
    assert schema_accepts(openapi, "/api/robots/model", five)
    seven = {"robot": description(7)}
    response = client.post("/api/robots/model", json=seven)
    # the robot field is a preset's name or a description: pydantic names the branch it tried
    assert response.status_code == 422
    assert response.json()["detail"][0]["loc"] == ["body", "robot", "description", "joints"]
    assert not schema_accepts(openapi, "/api/robots/model", seven)


@pytest.mark.parametrize("name", ["2R", "3R", "4R"])
def test_robot_quantity_names_are_the_checker_s(name):
    model = robots.model(robots.robot(name))
    assert robot_quantity_names(model.n) == list(checker.robot_quantities(model))


def test_a_strongly_overdamped_target_is_simulated_not_refused(client):
    # KD = 1e6 made cosh(w t) overflow in the closed form (w t ~ 1e5 at t = 0.2 s): a NaN, then a 422
    body = {"gains": {"KD": 999999.0}, "duration": 0.2, "dt": 0.001}
    response = client.post("/api/ex4/simulate", json=body)
    assert response.status_code == 200, response.text[:300]
    y = response.json()["y"]
    assert abs(y[-1] - y[0]) < 1e-3  # the y loop barely moves in 0.2 s when KD / KP = 1e4 s
