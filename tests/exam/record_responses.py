"""The seed exam's routes as a user calls them, and a recording of what they answer.

The exam's five exercises move onto the general engine with every answer unchanged to a user:
`python -m tests.exam.record_responses` asks every request below of the app in this process and
writes tests/exam/recorded_responses.json; tests/exam/test_recorded_responses.py asks them again
and compares. The bodies are the contract's examples, the defaults (an empty body), other values
(a heavy arm, a balanced link dc1 = 0, a horizontal plane g0 = 0, other states and trajectories) and
every kind of refusal (schema 422s and the solvers' own), whose texts are part of what a user sees.
"""

import json
from pathlib import Path

RECORDED = Path(__file__).parent / "recorded_responses.json"

HEAVY = {"l1": 0.7, "l2": 0.3, "dc1": 0.4, "m1": 8.0, "m2": 4.5, "I1": 0.3, "I2": 0.12, "g0": 9.81}
FLAT = {**HEAVY, "g0": 0.0}
BALANCED = {"dc1": 0.0}
TRAJECTORY = {"a": 0.2, "b": 0.6, "k": 0.8, "T": 2.0}
GAINS = {"Md": 2.0, "Dd": 30.0, "Kd": 100.0, "KD": 40.0, "KP": 400.0}
STATE = {"q": [0.3, 0.9], "dq": [0.5, -0.2], "ddq": [1.0, 0.4]}
TORQUE = {
    "gains": GAINS,
    "Fd": 5.0,
    "xE": 0.9,
    "yE": 0.0,
    "q": [0.2, 0.6],
    "dq": [0.1, -0.3],
    "F": [-2.0, 0.5],
}
SIMULATION = {
    "gains": GAINS,
    "Fd": 5.0,
    "xE": 0.9,
    "yE": 0.0,
    "wall": {"stiffness": 2000.0, "damping": 20.0},
    "q0": [0.0, 0.5],
    "dq0": [0.0, 0.0],
    "duration": 0.5,
    "dt": 0.01,
}
SHAPE = {"a": 0.2, "b": 0.6, "k": 0.8}

Request = tuple[str, str, dict | None]


def _dynamics() -> list[Request]:
    route = "/api/ex1/dynamics"
    good = [
        STATE,
        {"q": [0.4, 0.3], "dq": [0.5, -0.2], "ddq": [1.0, 0.5]},  # the contract's example
        {"robot": HEAVY, "q": [-1.2, 0.1], "dq": [2.0, 1.5], "ddq": [-0.3, 2.2]},
        {"robot": BALANCED, **STATE},
        {"robot": FLAT, "q": [2.5, 1.7], "dq": [-3.0, 0.25], "ddq": [0.0, -4.0]},
        {"robot": {"m2": 0.5, "I1": 0.0, "I2": 0.0}, "q": [0.0, 0.0], "dq": [0.0, 0.0], "ddq": [0.0, 0.0]},
        {"q": [1e3, -2.0], "dq": [10.0, 5.0], "ddq": [-7.5, 3.25]},
    ]
    bad = [
        {"robot": {"m1": -1}, "q": [0, 1], "dq": [0, 0], "ddq": [0, 0]},
        {"robot": {"I1": 0, "I2": 0, "dc1": 0}, **STATE},
        {"robot": {"l1": 0}, **STATE},
        {"robot": {"g0": 1e12}, **STATE},
        {"robot": {"mass": 3}, **STATE},
        {"q": [0.3, 0.9, 1.0], "dq": [0.5, -0.2], "ddq": [1.0, 0.4]},
        {"q": [0.3, "x"], "dq": [0.5, -0.2], "ddq": [1.0, 0.4]},
        {"dq": [0.5, -0.2], "ddq": [1.0, 0.4]},
        {"q": [1e300, 0.0], "dq": [0.5, -0.2], "ddq": [1.0, 0.4]},
    ]
    return [("POST", route, body) for body in good + bad]


def _momentum() -> list[Request]:
    route = "/api/ex2/momentum-integral"
    good = [
        {},
        {"trajectory": TRAJECTORY},
        {"robot": HEAVY, "trajectory": {"a": -0.5, "b": 1.1, "k": 0.35, "T": 3.5}},
        {"robot": BALANCED, "trajectory": TRAJECTORY},
        {"robot": FLAT, "trajectory": {"a": 3.0, "b": 0.05, "k": 2.0, "T": 0.5}},
        {"trajectory": {"b": 2.5, "T": 60.0}},
    ]
    bad = [
        {"trajectory": {"a": 0, "b": -1, "k": 1, "T": 1}},
        {"trajectory": {"k": 0}},
        {"trajectory": {"T": 0}},
        {"trajectory": {"a": "x"}},
        {"robot": {"m2": 0}, "trajectory": TRAJECTORY},
        {"trajectory": TRAJECTORY, "samples": 3},
    ]
    return [("POST", route, body) for body in good + bad]


def _optimal_velocity() -> list[Request]:
    route, general = "/api/ex3/optimal-velocity", "/api/ex3/optimal-velocity/general"
    rp = [
        {"q": [0.4, 0.7], "c": 2.0},
        {"robot": HEAVY, "q": [1.3, 0.05], "c": 0.25},
        {"robot": BALANCED, "q": [-2.0, 1.5], "c": 7.0},
        {"q": [0.0, 0.0], "c": 1e-3},
        {"q": [0.4, 0.7], "c": 0},
        {"q": [0.4], "c": 1.0},
        {"q": [0.4, 0.7]},
        {"robot": {"I2": -0.1}, "q": [0.4, 0.7], "c": 1.0},
    ]
    any_m = [
        {"M": [[3.0, 0.5, 0.1], [0.5, 2.0, 0.2], [0.1, 0.2, 1.0]], "na": 1, "c": [1.5]},
        {"M": [[3.0, 0.5, 0.1], [0.5, 2.0, 0.2], [0.1, 0.2, 1.0]], "na": 2, "c": [1.5, -0.5]},
        {"M": [[2.0, 0.3], [0.3, 1.0]], "na": 1, "c": [-0.7]},
        {"M": [[1.0, 2.0], [2.0, 1.0]], "na": 1, "c": [1.0]},
        {"M": [[1.0, 0.2], [0.3, 1.0]], "na": 1, "c": [1.0]},
        {"M": [[2.0, 0.3], [0.3, 1.0]], "na": 2, "c": [1.0, 1.0]},
        {"M": [[2.0, 0.3], [0.3, 1.0]], "na": 1, "c": [1.0, 2.0]},
        {"M": [[2.0]], "na": 1, "c": [1.0]},
    ]
    return [("POST", route, body) for body in rp] + [("POST", general, body) for body in any_m]


def _control() -> list[Request]:
    torque, simulate = "/api/ex4/control-torque", "/api/ex4/simulate"
    torques = [
        TORQUE,
        {
            "robot": HEAVY,
            **TORQUE,
            "Fd": 12.0,
            "xE": 1.1,
            "yE": 0.2,
            "q": [-0.4, 0.9],
            "dq": [0.0, 0.0],
            "F": [0.0, 0.0],
        },
        {"robot": FLAT, **TORQUE, "gains": {"Md": 0.5}},
        {**TORQUE, "gains": {"Md": 0}},
        {**TORQUE, "q": [0.2]},
    ]
    simulations = [
        SIMULATION,
        {"robot": FLAT, **SIMULATION, "wall": {"stiffness": 500.0, "damping": 0.0}, "duration": 0.2},
        {**SIMULATION, "dt": 0.0},
        {**SIMULATION, "duration": -1.0},
        {**SIMULATION, "wall": {"stiffness": 0}},
        # a wrong model in the controller: the loop is integrated, not in closed form
        {**SIMULATION, "belief": {"m2": 4.5}},
        {"robot": HEAVY, **SIMULATION, "belief": {**HEAVY, "m2": 3.0, "I1": 0.2}, "duration": 0.3},
    ]
    return [("POST", torque, body) for body in torques] + [("POST", simulate, body) for body in simulations]


def _inverse_dynamics() -> list[Request]:
    route, min_time = "/api/ex5/inverse-dynamics", "/api/ex5/min-time"
    tau = [
        {},
        {"trajectory": TRAJECTORY, "samples": 11},
        {"robot": FLAT, "trajectory": {"a": 0.1, "b": 0.9, "k": 0.5, "T": 1.5}, "samples": 7},
        {"robot": HEAVY, "trajectory": {"a": -1.0, "b": 0.3, "k": 1.2, "T": 4.0}, "samples": 2},
        {"robot": BALANCED, "trajectory": TRAJECTORY, "samples": 33},
        {"trajectory": TRAJECTORY, "samples": 1},
        {"trajectory": TRAJECTORY, "samples": 100_001},
        {"trajectory": TRAJECTORY, "samples": 2.5},
        {"trajectory": {"b": 0}, "samples": 11},
    ]
    times = [
        {"trajectory": SHAPE, "tau_max1": 10.0},
        {"robot": HEAVY, "trajectory": {"a": -0.3, "b": 1.4, "k": 0.45}, "tau_max1": 3.0},
        {"robot": BALANCED, "trajectory": {**SHAPE, "T": 5.0}, "tau_max1": 0.5},
        {"robot": FLAT, "trajectory": {"a": 1.0, "b": 0.01, "k": 3.0}, "tau_max1": 250.0},
        {"trajectory": SHAPE, "tau_max1": 0},
        {"trajectory": {"a": 0.2, "b": 0.6}, "tau_max1": 10.0},
        {"trajectory": SHAPE},
    ]
    return [("POST", route, body) for body in tau] + [("POST", min_time, body) for body in times]


REQUESTS: list[Request] = [
    ("GET", "/api/robot", None),
    ("GET", "/api/ex1/model", None),
    *_dynamics(),
    *_momentum(),
    *_optimal_velocity(),
    *_control(),
    *_inverse_dynamics(),
]


def ask(client, method: str, path: str, body: dict | None) -> dict:
    """The status and JSON body a user gets for one request."""
    r = client.request(method, path, json=body) if body is not None else client.request(method, path)
    return {"status": r.status_code, "body": r.json()}


def record() -> None:
    """Ask every request of the app as it is and write the answers (run by hand, never by a test)."""
    from fastapi.testclient import TestClient

    from app.main import create_app
    from app.settings import Settings

    with TestClient(create_app(Settings(lab=False))) as client:
        answers = [{"request": [m, p, b], **ask(client, m, p, b)} for m, p, b in REQUESTS]
    note = "every answer in full (no array is subsampled); written by tests/exam/record_responses.py"
    lines = ",\n".join(json.dumps(a, sort_keys=True, separators=(",", ":")) for a in answers)
    RECORDED.write_text(f'{{"note": {json.dumps(note)},\n"answers": [\n{lines}\n]}}\n')


if __name__ == "__main__":
    record()
