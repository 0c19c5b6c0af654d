"""Seconds of solver work stay bounded and off the tab: the robot lab's PD + gravity simulation runs
admitted among the exercise solvers' jobs, with their time limit, and a newer request supersedes an
older one; /api/robots/momentum-integral and /api/robots/pd-gravity stop at their bound with a 422
naming the field and the rule.

Real server processes (one with a short time limit, RPLAB_SOLVE_SECONDS), real websocket clients.
"""

import time

import httpx
import numpy as np
import pytest

from app import robots
from app.robots import share
from app.robots.exercises.equilibria import pd_gravity_compensation
from tests.conftest import LiveServer
from tests.lab.test_robot_lab import matrix_readout
from tests.lab.test_robot_lab_exercises import SETTLE, labels, series
from tests.lab.test_robot_lab_numeric import joint_state, planar_5r
from tests.viser_client import ViserClient

LIMIT = 3  # s of CPU per solve on the short-limit server
# Gains of a 5R regulation that simulates for seconds past LIMIT (20 s of a barely damped oscillation at
# ~410 rad/s: some 300 000 evaluations, 6 s of CPU here) yet under the solver's cap on evaluations
FAST_KP, FAST_KD = 700.0, 1e-3
TABS = 33  # one more than Viser's 32 callback threads, and more than the admission's 2 running + 8 waiting
SIMULATING = "simulating…"


@pytest.fixture(scope="module")
def short_limit():
    server = LiveServer(env={"RPLAB_SOLVE_SECONDS": str(LIMIT)})
    yield server
    server.stop()


def regulation_status(c: ViserClient) -> str:
    """The status line below the "simulate" button."""
    entries = list(c.gui.values())
    for k, entry in enumerate(entries):
        if entry["type"] == "GuiButtonMessage" and entry["props"].get("label") == "simulate":
            return entries[k + 1]["props"].get("content", "")
    return ""


def answered(c: ViserClient) -> str:
    """The status line once it says something other than "simulating…"."""
    status = regulation_status(c)
    return status if status and SIMULATING not in status else ""


def lab_url(server: LiveServer, description: dict) -> str:
    return f"{server.url}/lab/robot/d/{share.encode(description)}/"


def readout_follows(c: ViserClient, server: LiveServer, description: dict, n: int) -> None:
    """Move joint 2 and wait for M(q) in the readout to be the route's M there."""
    c.set_value("q2 (rad)", round(float(c.value("q2 (rad)")) + 0.5, 2))
    body = dict(zip(("q", "dq", "ddq"), joint_state(c, n), strict=True))
    expected = httpx.post(
        f"{server.url}/api/robots/dynamics", json={"robot": description, **body}, timeout=60
    ).json()
    c.wait_until(lambda: np.allclose(matrix_readout(c), expected["M"], rtol=1e-3, atol=1e-4), timeout=30)


def test_a_5r_tab_answers_its_controls_while_it_simulates_and_the_newest_request_wins(short_limit):
    description = planar_5r()
    d = robots.robot(description)
    with ViserClient(lab_url(short_limit, description), timeout=90) as c:
        c.wait_for_gui("simulate")
        c.wait_until(lambda: "id='robot-M'" in c.text_containing("id='robot-M'"))
        # 20 s of a barely damped, fast oscillation: some 300 000 evaluations, seconds past the limit
        for i in range(1, d.n + 1):
            c.set_value(f"KP,{i} (N m/rad)", FAST_KP)
            c.set_value(f"KD,{i} (N m s/rad)", FAST_KD)
        c.set_value("duration of the regulation (s)", 20.0)
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: SIMULATING in regulation_status(c))
        # another control is answered while the simulation runs (Viser's callbacks are not held by it)
        readout_follows(c, short_limit, description, d.n)
        # Still simulating, or (a loaded machine took longer to answer than the limit) stopped at it.
        status = regulation_status(c)
        assert SIMULATING in status or f"stopped after {LIMIT} s" in status, status

        # a newer request supersedes it: its answer is the solver's, from the sliders' q as they are now
        c.set_value("duration of the regulation (s)", 0.5)
        time.sleep(SETTLE)
        c.click("simulate")
        data = c.wait_until(lambda: series(c, "q(t) converging to q_d"), timeout=90)
        q0 = joint_state(c, d.n)[0]
        q_d = [c.value(label) for label in labels(c, "q_d,")]
        KP = [c.value(label) for label in labels(c, "KP,")]
        KD = [c.value(label) for label in labels(c, "KD,")]
        answer = pd_gravity_compensation(d, q_d, KP, KD, q0, None, 0.5, 201)
        np.testing.assert_allclose(np.array(data[1 : d.n + 1]).T, answer.q, rtol=1e-9, atol=1e-12)
        shown = answered(c)
        assert f"{answer.final_error:.4g}" in shown
        # and stays: the older one, had it not been stopped, would have ended by now at its time limit
        # (LIMIT s of CPU, at most 3 x LIMIT s of wall time) and said so
        time.sleep(3 * LIMIT + 2)
        assert regulation_status(c) == shown
        assert data[0][-1] == series(c, "q(t) converging to q_d")[0][-1] == 0.5

        # a request too long for the limit ends with a clear message, not minutes later
        c.set_value("duration of the regulation (s)", 20.0)
        time.sleep(SETTLE)
        c.click("simulate")
        ended = c.wait_until(lambda: answered(c) if answered(c) != shown else "", timeout=3 * LIMIT + 60)
        assert f"stopped after {LIMIT} s" in ended or "overloaded" in ended, ended
        assert "shorten the duration" in ended or "try again" in ended.lower()
        assert series(c, "q(t) converging to q_d") is None
    assert "Traceback" not in short_limit.log()


def test_a_room_of_tabs_simulating_at_once_gets_busy_answers_and_every_tab_stays_responsive(short_limit):
    """More tabs than Viser has callback threads press "simulate" on a 5R at once: the admission takes
    ten, the others are told the server is busy, and a slider of the first tab is still answered."""
    description = planar_5r()
    n = robots.robot(description).n
    url = lab_url(short_limit, description)
    tabs = []
    try:
        for _ in range(TABS):
            tabs.append(ViserClient(url, timeout=120).connect())
        for c in tabs:
            c.wait_for_gui("simulate")
            c.set_value("duration of the regulation (s)", 20.0)
        time.sleep(SETTLE)
        for c in tabs:
            c.click("simulate")
        deadline = time.monotonic() + 60
        statuses = []
        while time.monotonic() < deadline:
            statuses = [regulation_status(c) for c in tabs]
            if all(statuses) and any("busy" in s for s in statuses):
                break
            time.sleep(0.1)
        busy = [s for s in statuses if "busy" in s]
        # an admitted tab is simulating, or already stopped at its limit: on a loaded machine the last
        # tabs' clicks reach the server seconds after the first ones, which LIMIT s of CPU can outlast
        admitted = (SIMULATING, f"stopped after {LIMIT} s", "overloaded")
        assert busy and all("busy" in s or any(a in s for a in admitted) for s in statuses), [
            s for s in statuses if SIMULATING not in s and "busy" not in s
        ]
        assert "try again" in busy[0]
        readout_follows(tabs[0], short_limit, description, n)
    finally:
        for c in tabs:
            c.close()
    assert "Traceback" not in short_limit.log()


def test_the_lab_s_momentum_folder_stops_at_the_time_limit_with_the_route_s_message(short_limit):
    """h of a fast motion over a long time on a 5R (Newton-Euler's M at each of ~43 000 quadrature
    points): the folder says it stopped at the limit, on T, as the route does, and stays usable."""
    description = planar_5r()
    d = robots.robot(description)
    with ViserClient(lab_url(short_limit, description), timeout=90) as c:
        c.wait_for_gui("compute h")
        for i in range(1, d.n + 1):
            c.set_value(f"q{i}(t)", "sin(50*t)")
        c.set_value("T (s)", 999.0)
        time.sleep(SETTLE)
        c.click("compute h")
        c.wait_until(lambda: "computing…" in c.text_containing("computing…"))
        readout_follows(c, short_limit, description, d.n)  # the tab answers meanwhile
        message = c.wait_until(
            lambda: c.text_containing("shorten T or slow q(t)") or c.text_containing("overloaded"),
            timeout=3 * LIMIT + 60,
        )
        assert f"T: the computation was stopped after {LIMIT} s" in message or "overloaded" in message
        assert series(c, "p(t) = M(q) q̇") is None
        c.set_value("T (s)", 0.5)  # a short time is answered
        time.sleep(SETTLE)
        c.click("compute h")
        c.wait_until(lambda: series(c, "p(t) = M(q) q̇"), timeout=90)
        assert "h = ∫" in c.text_containing("h = ∫")
    assert "Traceback" not in short_limit.log()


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
        "KP": [FAST_KP] * n,
        "KD": [FAST_KD] * n,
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
