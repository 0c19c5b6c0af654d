"""The robot lab of a description with a base, a payload and joint friction (a real server and a real
websocket client): its readouts are /api/robots/dynamics' numbers, friction in tau and not in c, and the
scene's frames are where the chain puts them in the world frame."""

import httpx
import numpy as np

from app import robots
from app.robots import share
from app.robots.newton_euler import NewtonEuler
from tests.lab.test_robot_lab import matrix_readout
from tests.lab.test_robot_lab_exercises import last_position
from tests.lab.test_robot_lab_numeric import joint_state, vector_readout
from tests.robots.test_robots_friction import ROBOTS
from tests.viser_client import ViserClient


def loaded_2r() -> dict:
    data = {**ROBOTS["2R named"]}
    data["payloads"] = [{"link": 2, "mass": 1.5, "at": [0, 0.05, 0]}]
    data["base"] = {"rotation": ["pi/2", 0, 0], "translation": [0.1, 0, 0.8]}
    data["gravity"] = [0, 0, "-g0"]
    return data


def test_the_lab_of_a_robot_with_a_base_payload_and_friction(live_server):
    description = loaded_2r()
    response = httpx.get(f"{live_server.url}/lab/robot/?d={share.encode(description)}", timeout=60)
    assert response.status_code == 307
    location = response.headers["location"]

    def dynamics(q, dq, ddq) -> dict:
        body = {"robot": description, "q": q, "dq": dq, "ddq": ddq}
        answer = httpx.post(f"{live_server.url}/api/robots/dynamics", json=body, timeout=120)
        assert answer.status_code == 200, answer.text
        return answer.json()

    with ViserClient(live_server.url + location, timeout=120) as c:
        c.wait_for_gui("q2 (rad)")
        c.set_value("q̇2 (rad/s)", 1.5)
        c.wait_until(lambda: "1.5 rad/s" in c.text_containing("id='robot-M'"))
        q, dq, ddq = joint_state(c, 2)
        expected = dynamics(q, dq, ddq)
        np.testing.assert_allclose(matrix_readout(c), expected["M"], rtol=1e-3, atol=1e-4)
        for ident, key in (("robot-c", "c"), ("robot-g", "g"), ("robot-tau", "tau")):
            np.testing.assert_allclose(vector_readout(c, ident), expected[key], rtol=1e-3, atol=1e-4)
        # friction is in tau, not in c: tau - (M ddq + c + g) is F_v dq + F_c sign(dq)
        rest = (
            np.array(expected["tau"])
            - np.array(expected["M"]) @ ddq
            - expected["c"]
            - np.array(expected["g"])
        )
        fv, fc = np.array([0.3, 0.2]), np.array([0.5, 0.4])
        np.testing.assert_allclose(rest, fv * dq + fc * np.sign(dq), atol=1e-9)
        frames = NewtonEuler(robots.robot(description)).frames(np.array(q))
        c.wait_until(
            lambda: (
                (p := last_position(c, "/robot/f2")) is not None
                and np.allclose(p, frames[2][:3, 3], atol=1e-6)
            )
        )
        assert abs(frames[0][2, 3] - 0.8) < 1e-12  # frame 0 is lifted by the base
        text = " ".join(c.texts()).lower()
        assert "nan" not in text and "traceback" not in text
    assert "Traceback" not in live_server.new_log()
