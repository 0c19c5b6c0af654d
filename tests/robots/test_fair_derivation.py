"""One student cannot starve robot derivation for everyone: heavy robots derive in a lane of their own,
and within a lane the clients' jobs are taken in turn, so a classmate's small new robot is answered
while one client's many robots wait.

A real `rplab serve` process; the clients are told apart by their source address (127.0.0.2 and
127.0.0.3: every 127/8 address is the loopback). Robots are made new for each run (a random
coefficient in their shape), so neither memory nor the disk cache already holds their models.
"""

import random
import threading
import time

import httpx
import pytest

from app import robots
from tests.check.test_untrusted_text import PatientServer, heavy_robot

A, B = "127.0.0.2", "127.0.0.3"


@pytest.fixture(scope="module")
def server():
    s = PatientServer(lab=False)
    yield s
    s.stop()


def client(address: str) -> httpx.Client:
    return httpx.Client(transport=httpx.HTTPTransport(local_address=address), timeout=180)


def new_small_robot(tag: int) -> dict:
    """A 2R never derived before: its first centre of mass has a coefficient drawn for this run."""
    data = robots.preset("2R")
    data["links"][0]["com"] = [f"dc1 - {tag}/{10**9}*l1", 0, 0]
    data["name"] = f"small {tag}"
    return data


def new_heavy_robot(tag: int) -> dict:
    data = heavy_robot()
    data["links"][0]["com"][0] += f" + {tag}/{10**9}*l1"
    data["name"] = f"heavy {tag}"
    return data


class Requests:
    """Requests sent at once from threads, each answer kept with the moment it arrived."""

    def __init__(self):
        self.answers: dict[str, tuple[int, float]] = {}
        self.threads: list[threading.Thread] = []

    def send(self, name: str, http: httpx.Client, url: str, body: dict) -> None:
        def run() -> None:
            try:
                status = http.post(url, json=body).status_code
            except httpx.HTTPError:
                status = -1
            self.answers[name] = (status, time.monotonic())

        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        self.threads.append(thread)

    def wait_for_a_refusal(self, timeout: float) -> None:
        """Poll (with a deadline) until one request was answered 503: its lane is full."""
        deadline = time.monotonic() + timeout
        while not any(status == 503 for status, _ in self.answers.values()):
            assert time.monotonic() < deadline, self.answers
            time.sleep(0.05)

    def join(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        for thread in self.threads:
            thread.join(max(0.0, deadline - time.monotonic()))


def test_within_a_lane_a_classmate_s_robot_is_taken_before_one_client_s_backlog(server):
    tags = random.sample(range(1, 10**6), 7)
    url = f"{server.url}/api/robots/model"
    requests = Requests()
    with client(A) as a, client(B) as b:
        for k, tag in enumerate(tags[:6]):
            requests.send(f"a{k}", a, url, {"robot": new_small_robot(tag)})
        requests.wait_for_a_refusal(timeout=120)  # A's share of the lane is full: one runs, two wait
        sent = time.monotonic()
        requests.send("b", b, url, {"robot": new_small_robot(tags[6])})
        requests.join(timeout=170)
    answers = requests.answers
    assert answers["b"][0] == 200, answers
    b_done = answers["b"][1]
    a_done = [when for name, (status, when) in answers.items() if name != "b" and status == 200]
    # B's job is taken as soon as the job running when it arrived ends: not behind A's waiting ones
    assert sum(sent < when < b_done for when in a_done) <= 1, answers
    assert any(when > b_done for when in a_done), answers


def test_a_small_new_robot_is_derived_while_one_client_s_heavy_robots_wait(server):
    tags = random.sample(range(1, 10**6), 4)
    url = f"{server.url}/api/robots/model"
    requests = Requests()
    with client(A) as a, client(B) as b:
        for k, tag in enumerate(tags[:3]):
            requests.send(f"heavy {k}", a, url, {"robot": new_heavy_robot(tag)})
        requests.wait_for_a_refusal(timeout=120)  # the heavy lane is full: one runs, one waits
        start = time.monotonic()
        small = b.post(url, json={"robot": new_small_robot(tags[3])})
        small_done = time.monotonic()
        assert small.status_code == 200, small.text[:300]
        assert small.json()["n"] == 2
        assert all(when > small_done for status, when in requests.answers.values() if status != 503)
        print(f"small robot derived in {small_done - start:.1f} s beside the heavy lane")
    # the heavy jobs end with the server (SIGTERM kills their workers)
