"""The `rplab serve` command: a real process that answers first, says so only then, and warms up after."""

import re
import subprocess
import sys
import time

import httpx
import pytest

from app import ROOT
from app.exercises import ex1
from app.exercises.rp import DEFAULT_ROBOT
from tests.conftest import ARTIFACTS, LiveServer, free_port

OPEN_LINE = re.compile(r"rplab: open (http://127\.0\.0\.1:\d+/) in a browser")
DYNAMICS = {"q": [0.1, 0.3], "dq": [0.2, -0.1], "ddq": [1.0, 0.5]}


def test_serve_answers_health_and_reports_derivation_time():
    server = LiveServer(lab=False)
    try:
        assert httpx.get(server.url + "/api/health").json() == {"status": "ok"}
        assert httpx.get(server.url + "/", timeout=120).status_code == 200
        assert re.search(
            r"warmed up in \d+\.\d+ s \(model (derived|loaded from \S+) in \d+\.\d+ s\)", server.log()
        )
    finally:
        server.stop()
    assert server.process.returncode is not None


def test_open_in_a_browser_is_printed_only_once_the_port_answers():
    """Each round reads the output first, then asks: once the line is out, the page must answer."""
    port = free_port()
    ARTIFACTS.mkdir(exist_ok=True)
    log_path = ARTIFACTS / f"announce-{port}.log"
    with open(log_path, "w") as log:
        process = subprocess.Popen(
            [sys.executable, "-m", "app", "serve", "--port", str(port)],
            cwd=ROOT,
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    try:
        said = answered = False
        deadline = time.monotonic() + 120
        while not (said and answered) and time.monotonic() < deadline:
            assert process.poll() is None, log_path.read_text()
            said = said or OPEN_LINE.search(log_path.read_text()) is not None
            try:
                answered = httpx.get(f"http://127.0.0.1:{port}/", timeout=2.0).status_code == 200
            except httpx.HTTPError:
                answered = False
            assert answered or not said, f"said ready while refusing connections:\n{log_path.read_text()}"
            time.sleep(0.02)
        assert said and answered, log_path.read_text()
        assert OPEN_LINE.search(log_path.read_text()).group(1) == f"http://127.0.0.1:{port}/"
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
            raise


def test_pages_labs_and_routes_asked_during_warm_up_wait_and_answer_right():
    """Asked the moment the health check answers, before the warm-up is done: never an error."""
    server = LiveServer(warm=False)  # returns as soon as /api/health answers
    try:
        with httpx.Client(base_url=server.url, timeout=180) as client:
            dynamics = client.post("/api/ex1/dynamics", json=DYNAMICS)
            page = client.get("/")
            lab = client.get("/lab/ex5/")
        assert dynamics.status_code == 200, dynamics.text
        tau = ex1.dynamics(DEFAULT_ROBOT, *(DYNAMICS[k] for k in ("q", "dq", "ddq"))).tau
        assert dynamics.json()["tau"] == pytest.approx(list(tau), rel=1e-12)
        assert page.status_code == 200 and "Exercise 5" in page.text
        assert lab.status_code == 200
        assert "Traceback" not in server.log()
    finally:
        server.stop()


def test_an_app_that_cannot_start_exits_instead_of_answering_health_forever():
    port = free_port()
    code = (
        "import uvicorn\n"
        "from app.starting import StartingApp\n"
        "def build():\n"
        "    raise RuntimeError('no model today')\n"
        f"uvicorn.run(StartingApp(build), port={port}, log_level='warning')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 3, out.stderr
    assert "the app could not start" in out.stderr and "no model today" in out.stderr
