"""No text a user types stalls the server: hostile robots and motions are refused with a 4xx naming the
field while /api/health keeps answering within 200 ms, and SIGTERM still stops the server.

Real `rplab serve` processes; /api/health is polled from a thread while each bad request runs.
"""

import json
import os
import signal
import socket
import subprocess
import threading
import time
from pathlib import Path

import httpx
import pytest

from app import robots
from app.robots import share
from tests.check.test_check_hostile import descendants
from tests.conftest import LiveServer

HEALTH_WITHIN = (
    0.2  # s: the loop must answer /api/health this fast throughout (beyond the machine's own delay)
)
TOWER = "cos(exp(exp(20)))"  # evalf of exp(exp(20)) never returns
SIN_38 = "sin(" * 38 + "t" + ")" * 38  # 38 nested sines: 31 000 nodes once differentiated twice
ATAN_30 = "atan(" * 30 + "s" + ")" * 30


def tower_robot() -> dict:
    """The 2R preset with the tower as joint 1's DH angle."""
    data = robots.preset("2R")
    data["joints"][0]["theta"] = TOWER
    return data


def small_tower_robot() -> dict:
    """A minimal 2R with the tower: its shared link is the short one a student would click."""
    return {
        "joints": [{"type": "R", "a": 1, "theta": TOWER}, {"type": "R", "a": 1}],
        "links": [{"mass": 1, "inertia": {"zz": 1}}, {"mass": 1, "inertia": {"zz": 1}}],
    }


class PatientServer(LiveServer):
    """A live server given longer to start: on a loaded shared machine its imports alone take a minute."""

    def _wait_ready(self, timeout: float = 240.0) -> None:
        super()._wait_ready(timeout)


class HealthWatch:
    """Polls /api/health from a thread and keeps the slowest answer (a failure counts as infinitely slow).

    `allowed` is HEALTH_WITHIN plus twice the slowest of 40 polls made just before, with nothing else
    sent: on a shared machine at load 20 a process waits 0.1-0.3 s for a core whatever it does (on
    a quiet one this is about HEALTH_WITHIN), while the stall this guards against lasted seconds to
    minutes.
    """

    def __init__(self, url: str):
        self.url, self.slowest, self.polls = url, 0.0, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        with httpx.Client(timeout=5.0) as client:
            idle = []
            for _ in range(40):
                start = time.monotonic()
                client.get(self.url + "/api/health")
                idle.append(time.monotonic() - start)
        self.allowed = HEALTH_WITHIN + 2 * max(idle)

    @property
    def kept_up(self) -> bool:
        return self.polls > 0 and self.slowest < self.allowed

    def _run(self) -> None:
        with httpx.Client(timeout=5.0) as client:
            while not self._stop.is_set():
                start = time.monotonic()
                try:
                    ok = client.get(self.url + "/api/health").status_code == 200
                except httpx.HTTPError:
                    ok = False
                took = time.monotonic() - start if ok else float("inf")
                self.slowest, self.polls = max(self.slowest, took), self.polls + 1
                self._stop.wait(0.05)

    def __enter__(self) -> "HealthWatch":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        deadline = time.monotonic() + 10  # at least one poll ends after the request (a fast answer too)
        while self.polls < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        self._stop.set()
        self._thread.join(timeout=10)


def send(method: str, url: str, **kwargs) -> httpx.Response:
    """A request as a client should send it: again after Retry-After while the server answers 503
    (a worker still starting on a loaded machine), for at most two minutes."""
    deadline = time.monotonic() + 120
    while True:
        r = httpx.request(method, url, timeout=40, **kwargs)
        if r.status_code != 503 or time.monotonic() > deadline:
            return r
        time.sleep(float(r.headers.get("Retry-After", "1")))


@pytest.fixture(scope="module")
def server():
    s = PatientServer(lab=True)
    yield s
    s.stop()


def test_a_tower_angle_in_the_model_route_is_refused_and_health_keeps_answering(server):
    with HealthWatch(server.url) as watch:
        r = send("POST", f"{server.url}/api/robots/model", json={"robot": tower_robot()})
    assert r.status_code == 422, r.text[:300]
    loc = r.json()["detail"][0]["loc"]
    assert loc[:5] == ["body", "robot", "joints", 0, "theta"], loc
    assert watch.kept_up, (watch.slowest, watch.allowed)


def test_the_short_shared_link_of_a_tower_is_a_422_page_and_health_keeps_answering(server):
    token = share.encode(small_tower_robot())
    assert len(f"/robots/custom?d={token}") < 200  # the short link a student would click
    with HealthWatch(server.url) as watch:
        r = send("GET", f"{server.url}/robots/custom", params={"d": token})
    assert r.status_code == 422, r.text[:300]
    assert "joints[0].theta" in r.text
    assert watch.kept_up, (watch.slowest, watch.allowed)


def test_the_lab_address_of_a_tower_is_refused_and_health_keeps_answering(server):
    token = share.encode(tower_robot())
    with HealthWatch(server.url) as watch:
        r = send("GET", f"{server.url}/lab/robot/", params={"d": token}, follow_redirects=True)
    assert r.status_code == 422, r.text[:300]
    assert r.json()["detail"][0]["loc"] == ["path", "joints", 0, "theta"], r.text
    assert watch.kept_up, (watch.slowest, watch.allowed)


@pytest.mark.parametrize(
    ("route", "body"),
    [
        ("/api/robots/momentum-integral", {"robot": "2R", "q": [SIN_38, "t"], "constants": {}, "T": 1.0}),
        ("/api/robots/min-time", {"robot": "2R", "q": [ATAN_30, "s"], "tau_max": [60, 25]}),
    ],
    ids=["sin^38 momentum", "atan^30 min-time"],
)
def test_a_motion_whose_derivatives_blow_up_is_refused_and_health_keeps_answering(server, route, body):
    with HealthWatch(server.url) as watch:
        r = send("POST", server.url + route, json=body)
    assert r.status_code == 422, r.text[:300]
    assert r.json()["detail"][0]["loc"] == ["body", "q", 0], r.text
    assert watch.kept_up, (watch.slowest, watch.allowed)


def test_a_task_trajectory_whose_derivatives_blow_up_is_refused_and_health_keeps_answering(server):
    body = {
        "robot": "3R",
        "q": [0.3, 0.5, -0.4],
        "tasks": [{"task": "position", "components": ["x", "y"], "trajectory": [SIN_38, "0.3"]}],
        "scheme": "pseudoinverse",
        "T": 1.0,
        "rate": 100.0,
    }
    with HealthWatch(server.url) as watch:
        r = send("POST", server.url + "/api/robots/redundancy/simulate", json=body)
    assert r.status_code == 422, r.text[:300]
    assert r.json()["detail"][0]["loc"] == ["body", "tasks", 0, "trajectory", 0], r.text
    assert watch.kept_up, (watch.slowest, watch.allowed)


def heavy_robot() -> dict:
    """A legal 4R estimated costly (seconds of a worker to derive): three-term polynomials in every centre
    of mass."""
    data = robots.preset("4R")
    for i, link in enumerate(data["links"], 1):
        for name in (f"u{i}", f"v{i}", f"w{i}"):
            data["parameters"][name] = 0.01 * (i + 1)
        link["com"] = [
            f"dc{i} - l{i} + u{i}*v{i} - w{i}",
            f"u{i} - v{i} + w{i} + dc{i}",
            f"w{i}*u{i} + v{i} - u{i}",
        ]
        link["inertia"] = {"xx": f"I{i} + u{i}", "yy": f"I{i} + v{i}", "zz": f"I{i} + w{i} + u{i}*v{i}"}
    return data


def cpu_seconds_below(pid: int) -> float:
    """CPU seconds used by the processes below pid (the server's workers), from /proc."""
    total = 0.0
    for child in descendants(pid):
        try:
            fields = Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return total


def test_four_clients_fetching_the_cached_4r_model_leave_health_answering(server):
    url = f"{server.url}/api/robots/model"
    first = httpx.post(url, json={"robot": "4R"}, timeout=120)  # derived (or loaded) and kept
    assert first.status_code == 200
    answers = []
    with HealthWatch(server.url) as watch:
        threads = [
            threading.Thread(target=lambda: answers.append(httpx.post(url, json={"robot": "4R"}, timeout=60)))
            for _ in range(4)
        ]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=90)
    assert [a.json() for a in answers] == [first.json()] * 4
    assert watch.kept_up, (watch.slowest, watch.allowed)


def test_sigterm_stops_the_server_within_seconds_while_a_heavy_job_runs():
    s = PatientServer(lab=False)
    sockets = []
    try:
        for robot in (heavy_robot(), tower_robot()):
            body = json.dumps({"robot": robot}).encode()
            head = (
                f"POST /api/robots/model HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                f"Content-Length: {len(body)}\r\n\r\n"
            ).encode()
            sock = socket.create_connection(("127.0.0.1", s.port), timeout=5)
            sock.sendall(head + body)
            sockets.append(sock)
        # Wait (deadline 60 s) until a worker process has worked on the derivation for a second, or
        # until the loop no longer answers (the stall this test exists for).
        base, deadline = cpu_seconds_below(s.process.pid), time.monotonic() + 60
        while time.monotonic() < deadline and cpu_seconds_below(s.process.pid) < base + 1.0:
            try:
                s.get("/api/health", timeout=2)
            except httpx.HTTPError:
                break
            time.sleep(0.1)
        start = time.monotonic()
        s.process.send_signal(signal.SIGTERM)
        try:
            s.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            pytest.fail("the server did not stop within 15 s of SIGTERM")
        assert time.monotonic() - start < 6.0, time.monotonic() - start
    finally:
        for sock in sockets:
            sock.close()
        s.stop()


def test_the_lab_s_use_t_star_button_is_admitted_and_stopped_at_the_solvers_limit():
    """ "use T = T*" solves as every folder does: admitted, in a worker process, with the routes' limit
    (here 0.005 s of CPU, below the 0.02 s this 5R's T* takes in a worker that has imported everything,
    0.15 s in a fresh one); it used to run unbounded in the tab's callback and set T."""
    from tests.lab.test_robot_lab_numeric import planar_5r
    from tests.viser_client import ViserClient

    s = PatientServer(env={"RPLAB_SOLVE_SECONDS": "0.005"})
    try:
        with ViserClient(f"{s.url}/lab/robot/d/{share.encode(planar_5r())}/", timeout=90) as c:
            c.wait_for_gui("use T = T*")
            before = c.value("duration T (s), t = s T")
            c.click("use T = T*")
            message = c.wait_until(lambda: c.text_containing("⚠"), timeout=120)
            # stopped at its limit, or (a loaded machine gave it no CPU within 3 times that) as overloaded
            stopped = "stopped after 0.005 s" in message and "use a simpler expression" in message
            assert stopped or "overloaded" in message, message
            assert c.value("duration T (s), t = s T") == before
        assert "Traceback" not in s.log()
    finally:
        s.stop()
