"""Seconds of solver work stay bounded: /api/robots/momentum-integral and /api/robots/pd-gravity stop
at their bound with a 422 naming the field and the rule.

A real server process, with a short time limit (RPLAB_SOLVE_SECONDS).
"""

import httpx
import numpy as np
import pytest

from tests.conftest import LiveServer
from tests.test_robot_lab_numeric import planar_5r

LIMIT = 3  # s of CPU per solve on the short-limit server


@pytest.fixture(scope="module")
def short_limit():
    server = LiveServer(env={"RPLAB_SOLVE_SECONDS": str(LIMIT)})
    yield server
    server.stop()


def test_a_fast_motion_over_a_long_time_is_a_422_on_t_not_minutes_of_quadrature(short_limit):
    body = {"robot": "4R", "q": ["sin(50*t)"] * 4, "T": 999.0}
    answer = httpx.post(f"{short_limit.url}/api/robots/momentum-integral", json=body, timeout=120)
    assert answer.status_code in (422, 503), answer.text[:500]
    if answer.status_code == 503:  # the machine could not give the quadrature its CPU time
        assert "overloaded" in answer.json()["detail"] and answer.headers["Retry-After"]
        return
    (error,) = answer.json()["detail"]
    assert error["loc"] == ["body", "T"]
    assert "too fast for this duration: shorten T or slow q(t)" in error["msg"]
    # the same motion over a short time is answered as before
    body["T"] = 0.5
    answer = httpx.post(f"{short_limit.url}/api/robots/momentum-integral", json=body, timeout=120)
    assert answer.status_code == 200, answer.text[:500]
    h, running = np.array(answer.json()["h"]), np.array(answer.json()["running"])
    np.testing.assert_allclose(h, running[-1], rtol=1e-4, atol=1e-6)  # quadrature against Simpson


def test_a_long_pd_gravity_simulation_of_a_5r_stops_at_the_time_limit(short_limit):
    n = 5
    body = {
        "robot": planar_5r(),
        "q_d": [0.6] * n,
        "KP": [100.0] * n,
        "KD": [20.0] * n,
        "q0": [0.0] * n,
        "duration": 20.0,
    }
    answer = httpx.post(f"{short_limit.url}/api/robots/pd-gravity", json=body, timeout=120)
    assert answer.status_code in (422, 503), answer.text[:500]
    if answer.status_code == 503:
        assert "overloaded" in answer.json()["detail"] and answer.headers["Retry-After"]
        return
    (error,) = answer.json()["detail"]
    assert error["loc"] == ["body", "gains"]
    assert f"stopped after {LIMIT} s" in error["msg"] and "shorten the duration" in error["msg"]
