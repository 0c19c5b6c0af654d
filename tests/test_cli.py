"""The `rplab serve` command: a real process that derives the model, says how long it took, serves."""

import re

import httpx

from tests.conftest import LiveServer


def test_serve_answers_health_and_reports_derivation_time():
    server = LiveServer(lab=False)
    try:
        assert httpx.get(server.url + "/api/health").json() == {"status": "ok"}
        assert httpx.get(server.url + "/").status_code == 200
        assert re.search(r"deriving the model .* done in \d+\.\d+ s", server.log())
    finally:
        server.stop()
    assert server.process.returncode is not None
