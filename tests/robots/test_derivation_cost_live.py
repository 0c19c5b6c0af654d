"""A six-joint robot derived on request in a real server (a LiveServer given longer to start): the
derivation, the check of M(q) and the printing of every step run in worker processes, so /api/health
keeps answering throughout."""

import copy
import json
import time

import httpx
import pytest

from bench.pinocchio_robot import puma_like
from tests.check.test_untrusted_text import HealthWatch, PatientServer


@pytest.fixture(scope="module")
def server():
    s = PatientServer(lab=False, env={"RPLAB_NO_CACHE": "1"})  # derived afresh, not loaded from disk
    yield s
    s.stop()


def patient_post(url: str, body: dict) -> httpx.Response:
    """POST as a client should, again after Retry-After while the server answers 503 (a worker still
    starting), and waiting minutes for the answer: the derivation and printing take 10-60 s under load."""
    deadline = time.monotonic() + 300
    while True:
        r = httpx.post(url, json=body, timeout=300)
        if r.status_code != 503 or time.monotonic() > deadline:
            return r
        time.sleep(float(r.headers.get("Retry-After", "1")))


def test_the_puma_like_6r_is_derived_on_request_and_health_keeps_answering(server):
    robot = copy.deepcopy(puma_like()) | {"name": "PUMA-like 6R, derived on request"}
    with HealthWatch(server.url) as watch:
        r = patient_post(f"{server.url}/api/robots/model", {"robot": robot})
    assert r.status_code == 200, r.text[:300]
    body = json.loads(r.text)
    assert body["n"] == 6 and not body["planar"] and body["r"] > 0
    keys = {st["key"] for st in body["steps"]}
    assert {"M", "C6", "tau", "Y", "J", "T06"} <= keys and all(st["latex"] for st in body["steps"])
    # M(q)'s check gave up on a proof within its budget and says it only sampled
    assert "sampled" in body["positive_definite"], body["positive_definite"]
    assert watch.kept_up, (watch.slowest, watch.allowed)
