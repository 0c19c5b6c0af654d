"""The classroom's bus through a real redis-server: only sealed, fresh, new messages drive the room.

A plain Redis client stands for any program on the machine that reaches Redis without the presenter's
secret: it reads the channel and publishes forged, foreign-keyed, stale and replayed snapshots.
"""

import json
import re
import threading
import time

import pytest
import redis as redis_client
import yaml

from app import ROOT
from app.__main__ import REDIS_PASSWORD_ENV
from app.lab.classroom.bus import RedisBus
from app.lab.classroom.seal import MAX_AGE_S, Sealer
from tests.classroom.test_classroom import EX5, follower, plain, presenter_url
from tests.classroom.test_scale_out import Redis
from tests.conftest import LiveServer
from tests.viser_client import ViserClient

SECRET = "the presenter's secret of this test"


@pytest.fixture(scope="module")
def redis():
    server = Redis()
    yield server
    server.stop()


def wait_for(condition, timeout: float = 10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


class Presenter:
    """A worker's bus that publishes its presenter's snapshot at 30 Hz, as the classroom's sync thread does."""

    def __init__(self, url: str, exercise: int):
        self.bus = RedisBus(url, SECRET)
        self.snap = {"exercise": exercise, "values": {"T (s)": 1.5}}
        self.since = time.time()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        wait_for(lambda: self.bus.connected)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(1 / 30):
            self.bus.publish(self.since, self.snap)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.bus.close()


@pytest.fixture
def room(redis):
    presenter = Presenter(redis.url, exercise=5)
    follower = RedisBus(redis.url, SECRET)
    wait_for(lambda: (follower.driving() or {}).get("exercise") == 5)
    yield presenter, follower
    follower.close()
    presenter.close()


def captured(redis: Redis, channel: str) -> bytes:
    """One message as any client subscribed to the channel reads it."""
    sub = redis_client.Redis.from_url(redis.url).pubsub(ignore_subscribe_messages=True)
    sub.subscribe(channel)
    try:
        message = wait_for(lambda: sub.get_message(timeout=0.1))
        return message["data"]
    finally:
        sub.close()


def flood(redis: Redis, channel: str, payload: bytes, count: int = 150) -> int:
    """Publish `payload` `count` times at about 100 Hz (three times the presenter's rate)."""
    client = redis_client.Redis.from_url(redis.url)
    for _ in range(count):
        assert client.publish(channel, payload) >= 2  # the presenter's bus and the follower's heard it
        time.sleep(0.01)
    client.close()
    return count


def all_dropped(follower: RedisBus, before: int, count: int) -> None:
    """Every message of the flood reached the follower, and each was dropped and counted."""
    wait_for(lambda: follower.dropped - before >= count)


def still_driven_by_the_presenter(follower: RedisBus, seconds: float = 0.5) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        assert (follower.driving() or {}).get("exercise") == 5, follower.driving()
        time.sleep(0.02)


def test_a_forged_snapshot_from_a_plain_client_drives_nothing_and_is_counted(redis, room):
    presenter, follower = room
    assert captured(redis, follower.channel)  # the channel is readable by anyone who reaches Redis
    forged = json.dumps(
        {"worker": "intruder", "since": time.time() + 1e6, "snap": {"exercise": 2, "values": {}}}
    )
    before = follower.dropped
    sent = flood(redis, follower.channel, forged.encode())
    still_driven_by_the_presenter(follower)
    all_dropped(follower, before, sent)


def test_a_snapshot_sealed_under_another_secret_or_altered_drives_nothing(redis, room):
    presenter, follower = room
    foreign = Sealer("not the presenter's secret").seal(
        {"worker": "intruder", "since": time.time() + 1e6, "snap": {"exercise": 2, "values": {}}}
    )
    genuine = captured(redis, follower.channel)
    altered = genuine.replace(b'"exercise":5', b'"exercise":2').replace(b'"since":', b'"since":9')
    assert altered != genuine
    before = follower.dropped
    sent = sum(flood(redis, follower.channel, payload, count=75) for payload in (foreign, altered))
    still_driven_by_the_presenter(follower)
    all_dropped(follower, before, sent)


def test_a_replayed_genuine_message_drives_nothing(redis, room):
    presenter, follower = room
    presenter.snap = {"exercise": 2, "values": {}}
    old = wait_for(lambda: (m := captured(redis, follower.channel)) and b'"exercise":2' in m and m)
    presenter.snap = {"exercise": 5, "values": {"T (s)": 1.5}}
    wait_for(lambda: (follower.driving() or {}).get("exercise") == 5)
    before = follower.dropped
    sent = flood(redis, follower.channel, old)  # the presenter's own words, sealed, from a moment ago
    still_driven_by_the_presenter(follower)
    all_dropped(follower, before, sent)


def test_a_stale_sealed_message_is_dropped_after_its_sender_is_gone():
    then = time.time() - 2 * MAX_AGE_S
    old = Sealer(SECRET, clock=lambda: then).seal(
        {"worker": "gone", "since": then, "snap": {"exercise": 2, "values": {}}}
    )
    fresh = Sealer(SECRET)
    assert fresh.open(old) is None and fresh.dropped == 1  # a receiver that never heard "gone" before
    now = Sealer(SECRET).seal({"worker": "here", "since": 0.0, "snap": {}})
    assert fresh.open(now)["worker"] == "here"


def compose_redis_options(password: str) -> list[str]:
    """deploy/compose.yaml's redis-server options (its ACL), with `password` for the variable."""
    command = yaml.safe_load((ROOT / "deploy" / "compose.yaml").read_text())["services"]["redis"]["command"]
    assert command[0] == "redis-server"
    return [re.sub(r"\$\{RPLAB_REDIS_PASSWORD[^}]*\}", password, part) for part in command[1:]]


def test_the_deploy_files_redis_acl_admits_the_classroom_and_no_one_else():
    server = Redis(*compose_redis_options("bus-password"))
    try:
        for user, password in ((None, None), ("default", ""), ("rplab", "wrong")):
            with pytest.raises(redis_client.AuthenticationError):
                redis_client.Redis(port=server.port, username=user, password=password).ping()
        # The classroom as deployed: the user in the URL, its password from the environment.
        room = LiveServer(
            "--classroom",
            "--host",
            "127.0.0.1",
            "--redis",
            server.url.replace("redis://", "redis://rplab@"),
            env={REDIS_PASSWORD_ENV: "bus-password"},
        )
        try:
            with ViserClient(presenter_url(room) + "lab/") as p, follower(room) as f:
                p.wait_for_gui("exercise")
                p.set_value("exercise", EX5)
                f.wait_until(
                    lambda: "Following the presenter" in plain(f.text_containing("classroom-status"))
                )
                f.wait_until(lambda: EX5 in plain(f.text_containing("classroom-status")))
                # The counts' scripts ran: each worker reports its counts about once a second, so the
                # totals are read again until they show both tabs (or the deadline passes).
                deadline = time.monotonic() + 60
                status = room.get("/classroom/status").json()
                while not (status["presenters"] == 1 and status["followers"] == 1):
                    assert time.monotonic() < deadline, status
                    time.sleep(0.2)
                    status = room.get("/classroom/status").json()
            log = room.log()
            assert "connected to Redis" in log and "NOPERM" not in log and "Traceback" not in log
        finally:
            room.stop()
    finally:
        server.stop()
