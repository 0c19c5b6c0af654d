"""A robot's first numeric use compiles its model, and /api/health keeps answering within 200 ms meanwhile.

Compiling (lambdify's printed source, the straight-line functions) runs in a worker process; the
server only loads the finished code. A fresh robot each run (a tool point of its own, so no cache
has it), a real `rplab serve` process, /api/health polled from a thread.
"""

import uuid

from app import robots
from tests.check.test_untrusted_text import HealthWatch, PatientServer, send


def fresh(name: str) -> dict:
    """The preset with a tool point of its own: a shape (and so a model) no cache has seen."""
    data = robots.preset(name)
    data["tool"] = [round(0.05 + uuid.uuid4().int % 10_000 / 1e6, 6), 0, 0]
    return data


def test_health_answers_while_a_fresh_robot_is_compiled_for_its_dynamics():
    server = PatientServer(lab=False)
    try:
        for preset in ("3R", "3R-spatial"):  # a fresh 4R takes 20-40 s to derive at load 10
            robot = fresh(preset)
            n = len(robot["joints"])
            body = {"robot": robot, "q": [0.1] * n, "dq": [0.2] * n, "ddq": [0.3] * n}
            with HealthWatch(server.url) as watch:
                r = send("POST", server.url + "/api/robots/dynamics", json=body)
            assert r.status_code == 200, r.text
            assert r.json()["method"] == "symbolic"
            print(
                f"{preset}: health's slowest answer {watch.slowest * 1000:.0f} ms (allowed {watch.allowed * 1000:.0f} ms)"
            )
            assert watch.kept_up, (preset, watch.slowest, watch.allowed)
    finally:
        server.stop()
