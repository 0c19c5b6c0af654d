"""The lab's redundancy folder: the circle it simulates is the simulation route's (a kinematic scheme and a
dynamic one, its joint speed charted), and the self-motion moves the joints while the tool stays where it is.

The self-motion solver is checked against its definition (J n = 0, the tool held) on its own; the folder
through a real server process and a real websocket client, its charts read off the wire.
"""

import time

import httpx
import numpy as np
import pytest

from app import robots
from app.robots.redundancy.kinematics import chain
from app.robots.redundancy.self_motion import null_direction, self_motion
from app.robots.redundancy.tasks import Task, evaluate
from tests.lab.test_robot_lab_exercises import SETTLE, series
from tests.viser_client import ViserClient

XY = Task("position", ("x", "y"))


@pytest.mark.parametrize(("name", "q0"), [("3R", [0.3, 0.5, -0.4]), ("4R", [0.2, 0.5, 0.6, 0.4])])
def test_self_motion_keeps_the_tool_and_moves_the_joints(name, q0):
    c = chain(robots.robot(name))
    path = self_motion(c, XY, q0, 1.0, 200)
    tool = np.array([evaluate(c, XY, q).value for q in path])
    assert np.abs(tool - tool[0]).max() < 1e-4  # the tool stays where it was
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert steps.sum() == pytest.approx(1.0, rel=1e-3)  # lambda is the joints' path length
    for q in path[::20]:  # each step is along the null space of J
        J = evaluate(c, XY, q).J
        n = null_direction(J)
        assert np.linalg.norm(J @ n) < 1e-10 and np.linalg.norm(n) == pytest.approx(1.0)


def test_a_robot_without_redundancy_has_no_self_motion():
    c = chain(robots.robot("2R"))
    with pytest.raises(ValueError, match="no self-motion"):
        self_motion(c, XY, [0.3, 0.5], 0.5, 10)


def test_the_lab_circle_is_the_routes_and_sns_keeps_its_bounds(live_server):
    with ViserClient(f"{live_server.url}/lab/robot/3R/", timeout=60) as c:
        c.wait_for_gui("simulate the circle")
        c.set_value("scheme", "SNS: saturate in the null space (bound)")
        c.set_value("SNS bound |q̇i| (rad/s or m/s)", 0.6)
        c.set_value("circle radius (m)", 0.2)
        time.sleep(SETTLE)
        c.click("simulate the circle")
        title = "q̇(t) of the scheme (dashed: the SNS bounds)"
        data = c.wait_until(lambda: series(c, title), timeout=120)
        q0 = [c.value(f"q{i} (rad)") for i in range(1, 4)]
        tool = evaluate(chain(robots.robot("3R")), XY, q0).value
        x, y = (float(v) for v in tool)
        circle = [f"{x!r} + 0.2*(cos(2*pi/4*t) - 1)", f"{y!r} + 0.2*sin(2*pi/4*t)"]
        body = {
            "robot": "3R",
            "q": q0,
            "tasks": [{"task": "position", "components": ["x", "y"], "trajectory": circle}],
            "scheme": "sns",
            "limits": {"dq_min": [-0.6] * 3, "dq_max": [0.6] * 3},
            "T": 4.0,
            "rate": 200.0,
        }
        route = httpx.post(f"{live_server.url}/api/robots/redundancy/simulate", json=body, timeout=120)
        assert route.status_code == 200, route.text[:300]
        route = route.json()
        np.testing.assert_allclose(data[0], route["t"])
        np.testing.assert_allclose(np.array(data[1:4]).T, route["dq"], rtol=1e-7, atol=1e-9)
        assert np.abs(np.array(data[1:4])).max() <= 0.6 + 1e-9  # SNS never exceeds a bound
        np.testing.assert_allclose(data[4], 0.6)
        speed_title = "‖q̇(t)‖, the joint speed (min ‖τ‖²'s null-space motion grows)"
        np.testing.assert_allclose(series(c, speed_title)[1], route["dq_norm"], rtol=1e-7, atol=1e-9)
        # a dynamic scheme: its torque drives the robot's dynamics, the joint speed charted as the route's
        c.set_value("scheme", "dynamic: min ‖τ‖², the torque norm")
        c.set_value("duration T (s)", 0.5)  # the whipping is fast: 0.5 s shows it, and costs less
        time.sleep(SETTLE)
        c.click("simulate the circle")
        speed = c.wait_until(
            lambda: (s := series(c, speed_title)) is not None and abs(s[0][-1] - 0.5) < 1e-9 and s,
            timeout=120,
        )
        body |= {"scheme": "min-torque", "weight": "identity", "T": 0.5}
        del body["limits"]
        torque = httpx.post(f"{live_server.url}/api/robots/redundancy/simulate", json=body, timeout=120)
        assert torque.status_code == 200, torque.text[:300]
        np.testing.assert_allclose(speed[1], torque.json()["dq_norm"], rtol=1e-6, atol=1e-9)
        # the self-motion: the joints move along the null space, the tool stays
        c.click("self-motion at the sliders' q")
        q_of_lambda = c.wait_until(lambda: series(c, "q(λ) along the self-motion"), timeout=120)
        drift = c.wait_until(lambda: series(c, "‖r(q(λ)) − r(q(0))‖, the tool held"))
        assert (
            np.abs(np.array(q_of_lambda[1:])).max() > 0.1 + np.abs(q0).max() or np.ptp(q_of_lambda[1]) > 0.5
        )
        assert np.max(drift[1]) < 1e-1  # ...and the tool does not (mm)
    assert "Traceback" not in live_server.new_log()
