"""Many workers, one classroom: `rplab serve --workers 2 [--classroom --redis URL]`, real processes.

A real Debian `redis-server` on a free port, started and stopped by the tests; the workers are told
apart by the X-Rplab-Worker header (their pid) of every response and websocket handshake.
"""

import json
import socket
import statistics
import subprocess
import time
from pathlib import Path

import httpx
import pytest
import redis as redis_client
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from app.lab.wire import SUBPROTOCOL
from tests.classroom.test_classroom import EX5, feasibility, follower, plain, presenter_url
from tests.conftest import LiveServer, free_port, program
from tests.viser_client import ViserClient


class Redis:
    """A throwaway redis-server on 127.0.0.1 (no persistence), restartable on the same port."""

    def __init__(self, *options: str) -> None:
        self.program = program("redis-server", "classroom mode across workers")
        self.port = free_port()
        self.url = f"redis://127.0.0.1:{self.port}"
        self.options = options  # extra redis-server options (an ACL file, say)
        self.process: subprocess.Popen | None = None
        self.start()

    def start(self) -> None:
        self.process = subprocess.Popen(
            [
                self.program,
                "--port",
                str(self.port),
                "--bind",
                "127.0.0.1",
                "--save",
                "",
                "--appendonly",
                "no",
                *self.options,
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                if redis_client.Redis(port=self.port, socket_timeout=1).ping():
                    return
            except (redis_client.AuthenticationError, redis_client.ResponseError):
                return  # it answers, and wants a user and password
            except redis_client.RedisError:
                pass
            time.sleep(0.05)
        raise RuntimeError("redis-server did not start")

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()  # as a crash would: no goodbye to the clients
            self.process.wait(timeout=10)


@pytest.fixture(scope="module")
def redis():
    server = Redis()
    yield server
    server.stop()


def worker_of(response_headers) -> str:
    return response_headers["x-rplab-worker"]


def parent_of(pid: str) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def health_pids(server: LiveServer, tries: int = 200) -> set[str]:
    """The workers that answered /api/health (each answer checked), asking until two answered."""
    seen: set[str] = set()
    for _ in range(tries):
        r = server.get("/api/health")
        assert r.json() == {"status": "ok"}
        seen.add(r.headers["x-rplab-worker"])
        if len(seen) == 2:
            break
    return seen


def test_two_workers_share_one_port_and_each_tab_is_its_own():
    server = LiveServer("--workers", "2", "--max-connections", "100")
    tabs: list[ViserClient] = []
    try:
        pids = health_pids(server)
        assert len(pids) == 2 and all(parent_of(pid) == server.process.pid for pid in pids)
        for _ in range(50):
            tabs.append(ViserClient(server.url + "/lab/ex5/").connect())
        landed = {worker_of(t.response_headers) for t in tabs}
        assert landed == pids, landed  # the 50 tabs are spread over both workers
        for t in tabs:
            t.wait_for_gui("T (s)")
        for i, t in enumerate(tabs):  # every tab gets its own T ...
            t.set_value("T (s)", round(0.5 + 0.05 * i, 2))
        for i, t in enumerate(tabs):  # ... and shows its own T*, whatever the others did
            T = round(0.5 + 0.05 * i, 2)
            t.wait_until(lambda t=t, T=T: f"T = {T:.4g} s" in feasibility(t), timeout=60)
        assert all(not t.closed.is_set() for t in tabs)
        assert "Traceback" not in server.log()
    finally:
        for t in tabs:
            t.close()
        server.stop()
    for pid in pids:  # the workers ended with their parent
        assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text()


def test_classroom_with_two_workers_needs_redis():
    out = subprocess.run(
        [*LiveServer.command(), "--classroom", "--workers", "2"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 2 and "needs --redis" in out.stderr and "Redis" in out.stderr


@pytest.fixture(scope="module")
def course(redis):
    server = LiveServer(
        "--classroom", "--host", "127.0.0.1", "--workers", "2", "--redis", redis.url, "--max-connections", "8"
    )
    yield server
    server.stop()


def spread_followers(server: LiveServer, presenter_worker: str, n: int = 4) -> list[ViserClient]:
    """n followers, half of them (at least one) on the worker that does not hold the presenter's tab."""
    want_other = max(n // 2, 1)
    followers: list[ViserClient] = []
    for _ in range(60):
        f = follower(server).connect()
        other = worker_of(f.response_headers) != presenter_worker
        on_other = sum(worker_of(x.response_headers) != presenter_worker for x in followers)
        if (other and on_other < want_other) or (not other and len(followers) - on_other < n - want_other):
            followers.append(f)
        else:
            f.close()
        if len(followers) == n:
            return followers
    raise AssertionError("the followers never reached both workers")


def status_of(f: ViserClient) -> str:
    return plain(f.text_containing("classroom-status"))


def test_followers_on_the_other_worker_follow_the_presenter_within_200_ms(course):
    with ViserClient(presenter_url(course) + "lab/") as p:
        p.wait_for_gui("exercise")
        p.set_value("exercise", EX5)
        p.wait_for_gui("Pause")
        p.click("Pause")
        p.wait_for_gui("Play")
        followers = spread_followers(course, worker_of(p.response_headers))
        try:
            for f in followers:
                f.wait_until(lambda f=f: "paused" in status_of(f) and "Following" in status_of(f))
            delays = []
            for t in (0.25, 0.5, 0.75, 1.0, 1.25):
                start = time.monotonic()
                p.set_value("t (s)", t)
                for f in followers:
                    f.wait_until(lambda f=f, t=t: f"paused at t = {t:g} s" in status_of(f))
                delays.append(time.monotonic() - start)
            print(f"presenter -> every follower on both workers: {[round(d * 1e3) for d in delays]} ms")
            assert statistics.median(delays) <= 0.2, delays
            p.set_value("T (s)", 1.7)  # a recomputation on every worker, not only a clock
            for f in followers:
                f.wait_until(lambda f=f: "T = 1.7 s" in feasibility(f))
            # One count and one cap for the course: every worker tells the same totals (each reports
            # once a second; on a loaded machine a report can come late, so each answer may take a while).
            expected = {"followers": len(followers), "presenters": 1, "connections": len(followers)}
            for _ in range(6):
                deadline = time.monotonic() + 10
                while True:
                    status = course.get("/classroom/status").json()
                    if {k: status[k] for k in expected} == expected or time.monotonic() > deadline:
                        break
                    time.sleep(0.2)
                assert {k: status[k] for k in expected} == expected, status
            extra = [follower(course).connect() for _ in range(8 - len(followers))]
            time.sleep(1.5)
            refused = set()
            for _ in range(12):  # the course is full, whichever worker is asked
                with pytest.raises(InvalidStatus) as full:
                    websockets.sync.client.connect(
                        course.url.replace("http", "ws") + "/classroom/follow", subprotocols=[SUBPROTOCOL]
                    )
                assert full.value.response.status_code == 503
                refused.add(full.value.response.headers["x-rplab-worker"])
            assert len(refused) == 2, refused
            for f in extra:
                f.close()
        finally:
            for f in followers:
                f.close()
    assert "Traceback" not in course.log()


def test_a_forged_snapshot_from_a_plain_redis_client_changes_no_follower(course, redis):
    with ViserClient(presenter_url(course) + "lab/") as p:
        p.wait_for_gui("exercise")
        p.set_value("exercise", EX5)
        p.wait_for_gui("T (s)")
        followers = spread_followers(course, worker_of(p.response_headers), n=2)
        intruder = redis_client.Redis.from_url(redis.url)
        try:
            for f in followers:
                f.wait_until(lambda f=f: "Following" in status_of(f) and EX5 in status_of(f))
            # What any local program can do: find the channel, and publish the newest-looking snapshot.
            (channel,) = [c for c in intruder.pubsub_channels("rplab:*") if c.endswith(b":state")]
            forged = json.dumps(
                {"worker": "intruder", "since": time.time() + 1e6, "snap": {"exercise": 2, "values": {}}}
            )
            sent = 200
            for _ in range(sent):  # for 2 s or more, three times the presenter's rate
                assert intruder.publish(channel, forged) >= 2  # both workers heard it ...
                for f in followers:
                    assert EX5 in status_of(f) and "momentum" not in status_of(f)  # ... and took none
                time.sleep(0.01)
            deadline = time.monotonic() + 10
            refused = {}
            while len(refused) < 2 or min(refused.values()) < sent:  # each worker dropped each one, counted
                assert time.monotonic() < deadline, refused
                r = course.get("/classroom/status")
                refused[worker_of(r.headers)] = r.json()["refused_bus_messages"]
        finally:
            intruder.close()
            for f in followers:
                f.close()
    assert "refused unsigned, forged or replayed bus messages" in course.log()


def test_losing_redis_shows_reconnecting_and_the_room_recovers(course, redis):
    with ViserClient(presenter_url(course) + "lab/") as p:
        p.wait_for_gui("exercise")
        p.set_value("exercise", EX5)
        p.wait_for_gui("T (s)")
        followers = spread_followers(course, worker_of(p.response_headers), n=2)
        try:
            for f in followers:
                f.wait_until(lambda f=f: "Following" in status_of(f))
            redis.stop()
            for f in followers:
                f.wait_until(lambda f=f: "Reconnecting" in status_of(f), timeout=10)
            assert course.get("/api/health").status_code == 200  # nothing stalls meanwhile ...
            assert course.process.poll() is None and len(health_pids(course)) == 2  # ... or crashes
            p.set_value("T (s)", 2.2)  # the presenter goes on: it reaches the room once Redis is back
            redis.start()
            for f in followers:
                f.wait_until(lambda f=f: "Following" in status_of(f), timeout=15)
                f.wait_until(lambda f=f: "T = 2.2 s" in feasibility(f), timeout=15)
            assert not any(f.closed.is_set() for f in followers)
        finally:
            for f in followers:
                f.close()
    log = course.log()
    assert "Traceback" not in log
    assert "Redis unreachable" in log and "connected to Redis" in log


def test_health_answers_while_redis_is_down_from_the_start():
    # Bound but never listening: connecting is refused, and no socket of the server's own (its
    # internal Viser port is ephemeral too) can take the port and answer the Redis client.
    hold = socket.socket()
    hold.bind(("127.0.0.1", 0))
    port = hold.getsockname()[1]
    server = LiveServer("--classroom", "--host", "127.0.0.1", "--redis", f"redis://127.0.0.1:{port}")
    try:
        assert server.get("/api/health").status_code == 200
        with follower(server) as f:
            f.wait_until(lambda: "Reconnecting" in status_of(f), timeout=10)
        assert httpx.get(server.url + "/classroom/").status_code == 200
        assert "Traceback" not in server.log()
    finally:
        server.stop()
        hold.close()
