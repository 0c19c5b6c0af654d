"""A real `rplab serve` process: 200 concurrent requests across the routes, and /docs in Chromium offline."""

from concurrent.futures import ThreadPoolExecutor
from urllib.parse import urlsplit

import httpx
import numpy as np
import pytest

from app.exercises import ex1, ex2, ex3, ex4, ex5
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.exercises.trajectory import Trajectory
from app.robots.exercises.optimal_velocity import optimal_velocity_general
from tests.conftest import LiveServer

pytestmark = pytest.mark.live


@pytest.fixture(scope="module")
def server():
    live = LiveServer(lab=False)
    yield live
    live.stop()
    assert live.process.poll() is not None


def request_for(i: int, rng: np.random.Generator) -> tuple[str, str, dict | None, object]:
    """The i-th request of the mix: (method, path, body, check of the answer's JSON)."""
    robot = {"m2": float(rng.uniform(1, 5)), "l1": float(rng.uniform(0.3, 0.8))}
    plant = Robot(**DEFAULT_ROBOT.as_dict() | robot)
    q = rng.uniform(-1, 1, 2).tolist()
    q[1] = abs(q[1]) + 0.1  # clear of the singularity q2 = -l2
    dq, ddq = rng.uniform(-1, 1, 2).tolist(), rng.uniform(-1, 1, 2).tolist()
    traj = {
        "a": float(rng.uniform(-1, 1)),
        "b": float(rng.uniform(0.1, 1)),
        "k": 0.4,
        "T": float(rng.uniform(0.5, 3)),
    }
    kind = i % 11

    def close(answer, expected) -> bool:
        return np.allclose(answer, expected, rtol=1e-9, atol=1e-12)

    if kind == 0:
        return "GET", "/api/health", None, lambda a: a == {"status": "ok"}
    if kind == 1:
        return "GET", "/api/robot", None, lambda a: a["robot"] == DEFAULT_ROBOT.as_dict()
    if kind == 2:
        return "GET", "/api/ex1/model", None, lambda a: a["r"] == 3 and len(a["steps"]) > 10
    if kind == 3:
        expected = ex1.dynamics(plant, q, dq, ddq)
        body = {"robot": robot, "q": q, "dq": dq, "ddq": ddq}
        return (
            "POST",
            "/api/ex1/dynamics",
            body,
            lambda a: close(a["tau"], expected.tau) and close(a["Y"], expected.Y),
        )
    if kind == 4:
        h = ex2.momentum_integral(plant, Trajectory(**traj))
        return (
            "POST",
            "/api/ex2/momentum-integral",
            {"robot": robot, "trajectory": traj},
            lambda a: close(a["h"], h),
        )
    if kind == 5:
        dq_star = ex3.optimal_velocity(plant, q, 1.5)
        body = {"robot": robot, "q": q, "c": 1.5}
        return "POST", "/api/ex3/optimal-velocity", body, lambda a: close(a["dq_star"], dq_star)
    if kind == 6:
        A = rng.normal(size=(4, 4))
        M = (A @ A.T + 4 * np.eye(4)).tolist()
        expected = optimal_velocity_general(M, 2, [1.0, -1.0])
        body = {"M": M, "na": 2, "c": [1.0, -1.0]}
        return "POST", "/api/ex3/optimal-velocity/general", body, lambda a: close(a["dq_star"], expected)
    if kind == 7:
        tau, _ = ex4.control_torque(plant, ex4.Gains(), ex4.Task(), q, dq, [-1.0, 0.0])
        body = {"robot": robot, "q": q, "dq": dq, "F": [-1.0, 0.0]}
        return "POST", "/api/ex4/control-torque", body, lambda a: close(a["tau"], tau)
    if kind == 8:
        sim = ex4.simulate(plant, ex4.Gains(), ex4.Task(), ex4.Wall(), [0.0, 0.3], [0.0, 0.0], 0.5, 0.002)
        body = {"robot": robot, "duration": 0.5, "dt": 0.002}
        return "POST", "/api/ex4/simulate", body, lambda a: close(a["x"], sim.x) and close(a["tau"], sim.tau)
    if kind == 9:
        best = ex5.min_motion_time(plant, traj["a"], traj["b"], traj["k"], 3.0)
        body = {"robot": robot, "trajectory": {k: traj[k] for k in "abk"}, "tau_max1": 3.0}
        return "POST", "/api/ex5/min-time", body, lambda a: close(a["T_star"], best.T_star)
    _, tau = ex5.inverse_dynamics(plant, Trajectory(**traj), 51)
    body = {"robot": robot, "trajectory": traj, "samples": 51}
    return "POST", "/api/ex5/inverse-dynamics", body, lambda a: close(a["tau1"], tau[:, 0])


def test_200_concurrent_requests_all_answer_correctly(server):
    rng = np.random.default_rng(7)
    plan = [request_for(i, rng) for i in range(190)]
    # Ten bad requests in the mix: each must be a 422 naming its field, and the server must stay up.
    bad = [("POST", "/api/ex5/inverse-dynamics", {"samples": 10**9}, ["body", "samples"])] * 5
    bad += [
        ("POST", "/api/ex4/control-torque", {"q": [0.0, -0.2], "dq": [0, 0], "F": [0, 0]}, ["body", "q"])
    ] * 5

    with httpx.Client(base_url=server.url, timeout=60.0) as http:

        def send(method: str, path: str, body: dict | None) -> httpx.Response:
            return http.request(method, path, json=body)

        with ThreadPoolExecutor(max_workers=16) as pool:
            good = [pool.submit(send, m, p, b) for m, p, b, _ in plan]
            wrong = [pool.submit(send, m, p, b) for m, p, b, _ in bad]
            answers = [f.result() for f in good]
            refusals = [f.result() for f in wrong]

        for (_, path, body, check), answer in zip(plan, answers, strict=True):
            assert answer.status_code == 200, (path, answer.text)
            assert check(answer.json()), (path, body)
        for (_, path, _, loc), refusal in zip(bad, refusals, strict=True):
            assert refusal.status_code == 422, (path, refusal.text)
            assert refusal.json()["detail"][0]["loc"] == loc
        assert http.get("/api/health").json() == {"status": "ok"}
    assert "Traceback" not in server.log()


@pytest.mark.browser
def test_docs_render_offline_in_chromium(server, browser, artifacts):
    """Swagger UI at /docs lists every route while every request to another host is refused."""
    context = browser.new_context()
    foreign: list[str] = []

    def only_this_server(route):
        if urlsplit(route.request.url).netloc == urlsplit(server.url).netloc:
            route.continue_()
        else:
            foreign.append(route.request.url)
            route.abort()

    context.route("**/*", only_this_server)
    page = context.new_page()
    page.goto(server.url + "/docs")
    page.wait_for_selector(".opblock-summary-path", timeout=20_000)
    paths = set(page.locator(".opblock-summary-path").all_inner_texts())
    page.screenshot(path=str(artifacts / "api-docs.png"), full_page=False)
    context.close()
    expected = {
        "/api/health",
        "/api/robot",
        "/api/ex1/model",
        "/api/ex1/dynamics",
        "/api/ex2/momentum-integral",
        "/api/ex3/optimal-velocity",
        "/api/ex3/optimal-velocity/general",
        "/api/ex4/control-torque",
        "/api/ex4/simulate",
        "/api/ex5/inverse-dynamics",
        "/api/ex5/min-time",
    }
    assert expected <= {p.replace("\u200b", "").strip() for p in paths}, paths
    assert foreign == []
