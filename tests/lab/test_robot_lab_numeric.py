"""A robot too large to derive symbolically (a planar 5R) gets a lab: its scene, joint sliders and live
M(q), c, g, τ by the Newton-Euler route of POST /api/robots/dynamics, and a plain note about Y a;
its page embeds that lab.

Real server process, real websocket client (tests.viser_client), the route's JSON as the reference.
"""

import copy
import re
import time

import httpx
import numpy as np
import pytest

from app import robots
from app.lab.controls import fmt
from app.robots import share
from app.robots.exercises.equilibria import pd_gravity_compensation
from app.robots.exercises.min_time import inverse_dynamics
from app.robots.exercises.momentum import momentum_integral
from app.robots.exercises.motion import motion
from app.robots.exercises.optimal_velocity import optimal_velocity
from app.robots.newton_euler import NewtonEuler, NewtonEulerRobot
from tests.lab.test_robot_lab import matrix_readout, slider_labels
from tests.lab.test_robot_lab_exercises import SETTLE, joint_texts, labels, last_position, series
from tests.viser_client import ViserClient

NUMBER = re.compile(r"(-?\d+(?:\.\d+)?(?:e[-+]?\d+)?) (?:N m|N)\b")


def planar_5r() -> dict:
    """The 4R preset with a fifth link, each centre of mass offset by u_i v_i - w_i along the link and
    u_i - v_i + w_i across it (offsets zero at these values): beyond the symbolic derivation, whose
    kinetic energy would multiply more than a million pairs of terms (the plain 5R derives in seconds)."""
    d = copy.deepcopy(robots.preset("4R")) | {"name": "Planar 5R (numeric)"}
    d["joints"].append({"type": "R", "alpha": 0, "a": "l5", "d": 0, "theta": 0})
    d["links"].append({"mass": "m5", "com": ["dc5 - l5", 0, 0], "inertia": {"zz": "I5"}})
    d["parameters"] |= {"l5": 0.2, "dc5": 0.1, "m5": 1.0, "I5": 0.0033}
    for i, link in enumerate(d["links"], 1):
        link["com"] = [f"dc{i} - l{i} + u{i}*v{i} - w{i}", f"u{i} - v{i} + w{i}", 0]
        d["parameters"] |= {f"u{i}": 0.0, f"v{i}": 0.0, f"w{i}": 0.0}
    return d


def vector_readout(client: ViserClient, ident: str) -> np.ndarray:
    html = client.text_containing(f"id='{ident}'")
    inside = html.split(f"id='{ident}'>", 1)[1].split("</span>", 1)[0]
    return np.array([float(x) for x in NUMBER.findall(inside)])


def joint_state(client: ViserClient, n: int) -> tuple[list[float], list[float], list[float]]:
    return (
        [client.value(f"q{i} (rad)") for i in range(1, n + 1)],
        [client.value(f"q̇{i} (rad/s)") for i in range(1, n + 1)],
        [client.value(f"q̈{i} (rad/s²)") for i in range(1, n + 1)],
    )


def test_a_5r_has_no_symbolic_model_but_the_batched_newton_euler_is_its_dynamics():
    d = robots.robot(planar_5r())
    with pytest.raises(robots.Intractable):
        robots.model(d)
    ne, chain = NewtonEulerRobot(d), NewtonEuler(d)
    q, dq, ddq = np.random.default_rng(5).uniform(-1, 1, (3, 7, d.n))
    M = ne.M(q, d.values)
    assert M.shape == (7, 5, 5)
    for k in range(7):  # one state at a time is the same algorithm, state by state
        np.testing.assert_allclose(M[k], chain.M(q[k]), atol=1e-12)
        np.testing.assert_allclose(
            ne.tau(q, dq, ddq, d.values)[k], chain.tau(q[k], dq[k], ddq[k]), atol=1e-12
        )
        # tau = M ddq + c + g, and M is symmetric positive definite
        np.testing.assert_allclose(
            chain.tau(q[k], dq[k], ddq[k]), M[k] @ ddq[k] + chain.c(q[k], dq[k]) + chain.g(q[k]), atol=1e-10
        )
        np.testing.assert_allclose(M[k], M[k].T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(M[k]) > 0)
    assert ne.plane_normal(d.values) == 2  # it moves in the (x0, y0) plane
    assert (
        NewtonEulerRobot(robots.robot("3R-spatial")).plane_normal(robots.robot("3R-spatial").values) is None
    )


def test_a_5r_gets_a_working_numeric_lab(live_server):
    description = planar_5r()
    token = share.encode(description)
    response = httpx.get(f"{live_server.url}/lab/robot/?d={token}", timeout=60)
    assert response.status_code == 307
    location = response.headers["location"]
    assert httpx.get(live_server.url + location, timeout=60).status_code == 200

    def dynamics(q, dq, ddq) -> dict:
        body = {"robot": description, "q": q, "dq": dq, "ddq": ddq}
        answer = httpx.post(f"{live_server.url}/api/robots/dynamics", json=body, timeout=60)
        assert answer.status_code == 200
        assert answer.json()["method"] == "newton-euler"
        return answer.json()

    with ViserClient(live_server.url + location, timeout=60) as c:
        c.wait_for_gui("q5 (rad)")
        assert [s for s in slider_labels(c) if re.fullmatch(r"q\d+ \(.*\)", s)] == [
            f"q{i} (rad)" for i in range(1, 6)
        ]
        c.wait_until(lambda: "id='robot-M'" in c.text_containing("id='robot-M'"))
        shown = matrix_readout(c)
        expected = dynamics(*joint_state(c, 5))
        assert shown.shape == (5, 5)
        np.testing.assert_allclose(shown, expected["M"], rtol=1e-3, atol=1e-4)
        for ident, key in (("robot-c", "c"), ("robot-g", "g"), ("robot-tau", "tau")):
            np.testing.assert_allclose(vector_readout(c, ident), expected[key], rtol=1e-3, atol=1e-4)
        note = c.text_containing("too large to derive symbolically")
        assert "Newton–Euler" in note and "Y a" in note
        assert "numeric (Newton–Euler)" in c.text_containing("Planar 5R")
        assert "exercise types below" in note  # they compute on Newton-Euler's numbers too
        assert c.find("compute h") is not None

        c.set_value("q2 (rad)", 1.3)  # a joint slider moves: M follows, to the route's numbers there
        q, dq, ddq = joint_state(c, 5)
        moved = dynamics(q, dq, ddq)
        assert not np.allclose(moved["M"], shown, rtol=1e-2)
        c.wait_until(lambda: np.allclose(matrix_readout(c), moved["M"], rtol=1e-3, atol=1e-4))
        # the scene is drawn from the same kinematics: frame 5 where the chain puts it
        frames = NewtonEuler(robots.robot(description)).frames(np.array(q))
        c.wait_until(
            lambda: (
                (p := last_position(c, "/robot/f5")) is not None
                and np.allclose(p, frames[5][:3, 3], atol=1e-6)
            )
        )
        c.set_value("q̇3 (rad/s)", 4.0)
        c.wait_until(lambda: "4 rad/s" in c.text_containing("id='robot-M'"))
        text = " ".join(c.texts()).lower()
        assert "nan" not in text and "traceback" not in text
    assert "Traceback" not in live_server.new_log()


def test_a_5r_page_embeds_its_numeric_lab(live_server):
    description = planar_5r()
    token = share.encode(description)
    page = httpx.get(f"{live_server.url}/robots/custom?d={token}", timeout=60)
    assert page.status_code == 200
    text = page.text
    src = re.search(r'<iframe title="3D lab of this robot" src="([^"]+)"', text)
    assert src is not None and src.group(1).startswith("/lab/robot/?d=")
    embedded = share.decode(src.group(1).split("?d=", 1)[1])
    assert embedded.key == robots.robot(description).key  # the lab of this very robot
    lab = httpx.get(live_server.url + src.group(1), timeout=60, follow_redirects=True)
    assert lab.status_code == 200
    assert "too large to derive symbolically" in text and "Newton–Euler" in text
    assert "<svg" in text  # the figure, drawn from its own kinematics
    assert "/api/robots/dynamics" in text


def test_a_dh_angle_that_is_not_a_multiple_of_half_pi_gets_a_numeric_lab_too(live_server):
    arm = robots.preset("2R") | {"name": "2R leaning out (alpha1 = pi/3)"}
    arm["joints"][0]["alpha"] = "pi/3"  # sin(pi/3) is irrational: refused symbolically
    with pytest.raises(robots.Intractable):
        robots.model(robots.robot(arm))
    location = f"/lab/robot/d/{share.encode(arm)}/"
    with ViserClient(live_server.url + location, timeout=60) as c:
        c.wait_until(lambda: "id='robot-M'" in c.text_containing("id='robot-M'"))
        assert "spatial · numeric (Newton–Euler)" in c.text_containing("leaning out")
        q = [c.value("q1 (rad)"), c.value("q2 (rad)")]
        body = {"robot": arm, "q": q, "dq": [0, 0], "ddq": [0, 0]}
        expected = httpx.post(f"{live_server.url}/api/robots/dynamics", json=body, timeout=60).json()
        np.testing.assert_allclose(matrix_readout(c), expected["M"], rtol=1e-3, atol=1e-4)
    assert "Traceback" not in live_server.new_log()


def test_a_5r_lab_has_the_exercise_folders_and_they_compute(live_server):
    """Each exercise folder of a robot too large to derive answers with its solver's numbers (Newton-Euler's
    model through app.robots.dynamics), and h says its closed form needs a derivable robot."""
    description = planar_5r()
    d = robots.robot(description)
    with ViserClient(f"{live_server.url}/lab/robot/d/{share.encode(description)}/", timeout=90) as c:
        c.wait_for_gui("compute h")
        q = np.array(joint_state(c, d.n)[0])
        c.click("compute h")
        p = c.wait_until(lambda: series(c, "p(t) = M(q) q̇"))
        r = momentum_integral(d, motion(d, joint_texts(c, d.n, "t"), "t"), c.value("T (s)"), samples=201)
        np.testing.assert_allclose(np.array(p[1 : d.n + 1]).T, r.p, rtol=1e-12, atol=1e-12)
        c.wait_for_text("h = ∫", "no closed form: it needs a derivable robot")

        c.click("compute q̇* at the sliders' q")
        c.wait_until(lambda: c.text_containing("q̇* ="))
        v = optimal_velocity(d, q, 1, [c.value("c1 (p1 fixed)")])
        c.wait_for_text("q̇* =", f"T = {fmt(v.kinetic_energy, 'J')}")

        c.click("compute T*")
        tau1 = c.wait_until(lambda: series(c, "τ1(t) at T and ±τmax,1"))
        path = motion(d, joint_texts(c, d.n, "s"), "s")
        expected = inverse_dynamics(d, path, c.value("duration T (s), t = s T"), samples=201)
        np.testing.assert_allclose(tau1[1], expected["tau"][:, 0], rtol=1e-12, atol=1e-9)
        assert "T* =" in c.text_containing("T* =")

        c.click("find them (all joints free)")
        c.wait_until(lambda: "g(q) = 0 at q" in c.text_containing("g(q) = 0"))

        c.set_value("duration of the regulation (s)", 0.5)
        time.sleep(SETTLE)
        c.click("simulate")
        c.wait_until(lambda: series(c, "q(t) converging to q_d"), timeout=90)
        q_d = [c.value(label) for label in labels(c, "q_d,")]
        KP = [c.value(label) for label in labels(c, "KP,")]
        KD = [c.value(label) for label in labels(c, "KD,")]
        route = pd_gravity_compensation(d, q_d, KP, KD, q, None, 0.5, 201)
        c.wait_for_text("regulation-error", f"{route.final_error:.4g}")
    assert "Traceback" not in live_server.new_log()
