"""The seed exam's routes as a user calls them: the requests whose answers are recorded.

The exam's five exercises are to move onto the general engine with every answer unchanged to a user;
`python -m tests.exam.exam_requests` records what the routes answer now (tests/exam/recorded/), and
tests/exam/test_recorded_responses.py asks them again and compares.
"""

import json
from pathlib import Path

RECORDED = Path(__file__).parent / "recorded" / "responses.json"

HEAVY = {"l1": 0.7, "l2": 0.3, "dc1": 0.4, "m1": 8.0, "m2": 4.5, "I1": 0.3, "I2": 0.12, "g0": 9.81}
FLAT = {**HEAVY, "g0": 0.0}
TRAJECTORY = {"a": 0.2, "b": 0.6, "k": 0.8, "T": 2.0}
GAINS = {"Md": 2.0, "Dd": 30.0, "Kd": 100.0, "KD": 40.0, "KP": 400.0}

# (method, path, body or None); bad bodies too: their 422 texts are part of what a user sees
REQUESTS: list[tuple[str, str, dict | None]] = [
    ("GET", "/api/robot", None),
    ("GET", "/api/ex1/model", None),
    ("GET", "/api/check/quantities", None),
    ("POST", "/api/ex1/dynamics", {"q": [0.3, 0.9], "dq": [0.5, -0.2], "ddq": [1.0, 0.4]}),
    ("POST", "/api/ex1/dynamics", {"robot": HEAVY, "q": [-1.2, 0.1], "dq": [2.0, 1.5], "ddq": [-0.3, 2.2]}),
    ("POST", "/api/ex1/dynamics", {"robot": {"m1": -1}, "q": [0, 1], "dq": [0, 0], "ddq": [0, 0]}),
    ("POST", "/api/ex2/momentum-integral", {"trajectory": TRAJECTORY}),
    (
        "POST",
        "/api/ex2/momentum-integral",
        {"robot": HEAVY, "trajectory": {"a": -0.5, "b": 1.1, "k": 0.35, "T": 3.5}},
    ),
    ("POST", "/api/ex2/momentum-integral", {"trajectory": {"a": 0, "b": -1, "k": 1, "T": 1}}),
    ("POST", "/api/ex3/optimal-velocity", {"q": [0.4, 0.7], "c": 2.0}),
    ("POST", "/api/ex3/optimal-velocity", {"robot": HEAVY, "q": [1.3, 0.05], "c": 0.25}),
    (
        "POST",
        "/api/ex3/optimal-velocity/general",
        {"M": [[3.0, 0.5, 0.1], [0.5, 2.0, 0.2], [0.1, 0.2, 1.0]], "na": 1, "c": [1.5]},
    ),
    ("POST", "/api/ex3/optimal-velocity/general", {"M": [[2.0, 0.3], [0.3, 1.0]], "na": 1, "c": [-0.7]}),
    ("POST", "/api/ex3/optimal-velocity/general", {"M": [[1.0, 2.0], [2.0, 1.0]], "na": 1, "c": [1.0]}),
    (
        "POST",
        "/api/ex4/control-torque",
        {
            "gains": GAINS,
            "Fd": 5.0,
            "xE": 0.9,
            "yE": 0.0,
            "q": [0.2, 0.6],
            "dq": [0.1, -0.3],
            "F": [-2.0, 0.5],
        },
    ),
    (
        "POST",
        "/api/ex4/control-torque",
        {
            "robot": HEAVY,
            "gains": GAINS,
            "Fd": 12.0,
            "xE": 1.1,
            "yE": 0.2,
            "q": [-0.4, 0.9],
            "dq": [0.0, 0.0],
            "F": [0.0, 0.0],
        },
    ),
    (
        "POST",
        "/api/ex4/simulate",
        {
            "gains": GAINS,
            "Fd": 5.0,
            "xE": 0.9,
            "yE": 0.0,
            "wall": {"stiffness": 2000.0, "damping": 20.0},
            "q0": [0.0, 0.5],
            "dq0": [0.0, 0.0],
            "duration": 1.0,
            "dt": 0.01,
        },
    ),
    ("POST", "/api/ex5/inverse-dynamics", {"trajectory": TRAJECTORY, "samples": 11}),
    (
        "POST",
        "/api/ex5/inverse-dynamics",
        {"robot": FLAT, "trajectory": {"a": 0.1, "b": 0.9, "k": 0.5, "T": 1.5}, "samples": 7},
    ),
    ("POST", "/api/ex5/min-time", {"trajectory": {"a": 0.2, "b": 0.6, "k": 0.8}, "tau_max1": 10.0}),
    (
        "POST",
        "/api/ex5/min-time",
        {"robot": HEAVY, "trajectory": {"a": -0.3, "b": 1.4, "k": 0.45}, "tau_max1": 3.0},
    ),
    ("POST", "/api/ex5/min-time", {"trajectory": {"a": 0.2, "b": 0.6, "k": 0.8}, "tau_max1": 0}),
    ("POST", "/api/check", {"exercise": 1, "quantity": "M11", "answer": "I1 + I2 + m1*dc1^2 + m2*q2^2"}),
    ("POST", "/api/check", {"exercise": 5, "quantity": "T_star", "answer": "1.23"}),
]


def ask(client, method: str, path: str, body: dict | None) -> dict:
    """The status and JSON body a user gets for one request."""
    r = client.request(method, path, json=body) if body is not None else client.request(method, path)
    return {"status": r.status_code, "body": r.json()}


def record() -> None:
    """Ask every request of this stack and write the answers (run by hand, never by a test)."""
    from fastapi.testclient import TestClient

    from app.main import create_app
    from app.settings import Settings

    with TestClient(create_app(Settings(lab=False))) as client:
        answers = [{"request": [m, p, b], **ask(client, m, p, b)} for m, p, b in REQUESTS]
    RECORDED.write_text(json.dumps(answers, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    record()
