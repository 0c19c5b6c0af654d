"""The Control folder's collision sub-folder: r(t) is the engine's momentum residual for the same loop
and push, the detection readout is the engine's, and the push is drawn as an arrow at its point while
it acts (scrubbed inside the push, then after it); a model error's residual crossing before the push
is a false alarm, and a push from T on is refused.

A real server process and a real websocket client (tests.viser_client), the charts and the arrow read
off the wire; the engine is called here on the same inputs, built from its own pieces.
"""

import time

import numpy as np

from app import robots
from app.lab.controls import fmt
from app.lab.panels import Motion
from app.robots.control.laws import computed_torque, constant_reference, gain_matrix
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.control.residual import Push, detect, residuals
from app.robots.redundancy.kinematics import chain, point
from tests.lab.test_robot_lab_exercises import SETTLE, buttons, labels, series
from tests.viser_client import ViserClient

R_CHART = "r(t), the momentum residual (dashed: ±threshold)"
EXT_CHART = "τ_ext(t) = Jᵀ F, what r follows"


def arrow(c: ViserClient) -> tuple[np.ndarray | None, bool]:
    """The push arrow's last points (tail, head) and whether it is shown."""
    points, shown = None, False
    with c._cond:
        for m in c.messages:
            if m.get("name") != "/robot/push":
                continue
            if m["type"] == "ArrowMessage":
                points, shown = m["props"]["points"], True
            elif m["type"] == "SceneNodeUpdateMessage" and "points" in m["updates"]:
                points = m["updates"]["points"]
            elif m["type"] == "SetSceneNodeVisibilityMessage":
                shown = m["visible"]
    return (None if points is None else np.asarray(points, dtype=float).reshape(-1, 3)), shown


def test_the_residual_follows_the_push_and_the_arrow_is_drawn_where_it_acts(live_server):
    d = robots.robot("3R")
    n = d.n
    with ViserClient(f"{live_server.url}/lab/robot/3R/", timeout=60) as c:
        c.wait_for_gui("simulate the push")
        c.set_value("law", "computed torque")
        c.wait_until(lambda: c.value("Kp,1 (1/s²)") == 25.0)
        c.set_value(labels(c, "e(0), each joint")[0], 0.0)  # a loop at rest on its set point
        c.set_value("factor on that mass in the model", 1.0)
        T = 3.0
        c.set_value("T, closed loop (s)", T)
        link, F, t0, duration, K_O, threshold = 2, np.array([0.0, 30.0, 0.0]), 1.0, 0.6, 15.0, 2.0
        c.set_value("pushed link", str(link))
        for axis, value in zip("xyz", F, strict=True):
            c.set_value(f"F{axis} (N)", float(value))
        c.set_value("push starts at (s)", t0)
        c.set_value("push lasts (s)", duration)
        c.set_value("K_O, residual gain (1/s)", K_O)
        c.set_value(labels(c, "threshold on |r_j|")[0], threshold)
        time.sleep(SETTLE)
        c.click("simulate the push")
        r_data = c.wait_until(lambda: series(c, R_CHART), timeout=120)
        ext_data = c.wait_until(lambda: series(c, EXT_CHART))

        q_d = np.array([c.value(f"q{i} (rad)") for i in range(1, n + 1)])
        p = plant(d)
        law = computed_torque(
            p, constant_reference(q_d), gain_matrix([25.0] * n, n, "Kp"), gain_matrix([10.0] * n, n, "Kd")
        )
        ch = chain(d)
        push = Push(link, np.zeros(3), F, t0, duration)
        observer = residuals(p, K_O * np.eye(n), 10.0, q_d, np.zeros(n))
        out = simulate(
            p,
            law,
            q_d,
            None,
            T,
            len(r_data[0]),
            external=push.external(ch),
            observer=observer.observer(),
            breaks=push.breaks,
        )
        r, sigma = observer.of(out)
        np.testing.assert_allclose(r_data[0], out.t)
        np.testing.assert_allclose(np.array(r_data[1 : n + 1]).T, r, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(r_data[n + 1], threshold)
        np.testing.assert_allclose(r_data[n + 2], -threshold)
        np.testing.assert_allclose(np.array(ext_data[1 : n + 1]).T, out.tau_ext, rtol=1e-9, atol=1e-9)
        assert np.abs(r[:, link:]).max() < 1e-6 < np.abs(r[:, :link]).max()  # no joint past the link sees it
        found = detect(out.t, r, sigma, [threshold] * n, np.inf)
        assert found.time is not None and found.detected == (1, 2)
        shown = c.wait_until(lambda: c.text_containing("collision-detected"))
        assert fmt(found.time, "s") in shown and "link 2 or one further out" in shown

        # paused and scrubbed inside the push: the arrow ends at the pushed point, along F
        players = [(u, label) for u, label in buttons(c) if label in ("Play", "Pause")]
        mine = [u for u, label in players if label == "Pause"]
        assert len(mine) == 1  # the collision loop plays once simulated
        c.send({"type": "GuiUpdateMessage", "uuid": mine[0], "updates": {"value": True}})
        c.wait_until(lambda: [label for u, label in buttons(c) if u == mine[0]] == ["Play"])
        inside = t0 + duration / 2
        c.set_value("t, collision (s)", inside)
        k = Motion(out.t, out.q).index(inside)
        at = point(ch, out.q[k], link, np.zeros(3)).p
        c.wait_until(lambda: (a := arrow(c))[1] and np.allclose(a[0][1], at, atol=1e-5))
        tail, head = arrow(c)[0]
        np.testing.assert_allclose(np.cross(head - tail, F), 0.0, atol=1e-5)
        assert np.dot(head - tail, F) > 0
        # after the push: no arrow
        c.set_value("t, collision (s)", t0 + duration + 0.3)
        c.wait_until(lambda: not arrow(c)[1])

        # another folder's motion takes the robot: the arrow goes, and comes back with this motion
        c.set_value("t, collision (s)", inside)
        c.wait_until(lambda: arrow(c)[1])
        before = {u for u, label in buttons(c) if label == "Pause"}
        c.click("simulate the closed loop")
        c.wait_until(lambda: not arrow(c)[1], timeout=120)
        other = c.wait_until(lambda: [u for u, label in buttons(c) if label == "Pause" and u not in before])
        c.send({"type": "GuiUpdateMessage", "uuid": other[0], "updates": {"value": True}})  # pause it
        c.wait_until(lambda: [label for u, label in buttons(c) if u == other[0]] == ["Play"])
        c.set_value("t, collision (s)", inside - 0.05)
        c.wait_until(lambda: (a := arrow(c))[1] and np.allclose(a[0][1], at, atol=0.5))
    assert "Traceback" not in live_server.new_log()


def test_a_model_error_is_a_false_alarm_and_a_push_after_T_is_refused(live_server):
    d = robots.robot("2R")
    n, mass, factor = d.n, "m2", 0.5
    T, t0, threshold, K_O = 2.0, 1.5, 1.0, 20.0
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("simulate the push")
        c.set_value("law", "computed torque")
        c.wait_until(lambda: c.value("Kp,1 (1/s²)") == 25.0)
        c.set_value(labels(c, "e(0), each joint")[0], 0.0)  # at rest on its set point: only the model moves r
        c.set_value("model error on", mass)
        c.set_value("factor on that mass in the model", factor)
        c.set_value("T, closed loop (s)", T)
        c.set_value("push starts at (s)", t0)
        c.set_value("K_O, residual gain (1/s)", K_O)
        c.set_value(labels(c, "threshold on |r_j|")[0], threshold)
        time.sleep(SETTLE)
        c.click("simulate the push")
        r_data = c.wait_until(lambda: series(c, R_CHART), timeout=120)

        # the engine's residual on the wrong model, before any push: it crosses the threshold anyway
        q_d = np.array([c.value(f"q{i} (rad)") for i in range(1, n + 1)])
        p, model = plant(d), plant(d, {mass: factor * d.values[mass]})
        gains = gain_matrix([25.0] * n, n, "Kp"), gain_matrix([10.0] * n, n, "Kd")
        law = computed_torque(model, constant_reference(q_d), *gains)
        push = Push(n, np.zeros(3), np.array([0.0, 20.0, 0.0]), t0, 0.5)
        observer = residuals(model, K_O * np.eye(n), 10.0, q_d, np.zeros(n))
        out = simulate(
            p,
            law,
            q_d,
            None,
            T,
            len(r_data[0]),
            push.external(chain(d)),
            observer=observer.observer(),
            breaks=push.breaks,
        )
        r, sigma = observer.of(out)
        np.testing.assert_allclose(np.array(r_data[1 : n + 1]).T, r, rtol=1e-6, atol=1e-6)
        found = detect(out.t, r, sigma, [threshold] * n, np.inf, push.breaks)
        assert found.time is not None and found.time < t0
        shown = c.wait_until(lambda: c.text_containing("collision-detected"))
        assert "a false alarm" in shown and fmt(found.time, "s") in shown and "background:#fff3cd" in shown

        # a push from T on acts on no sample of the loop: refused, not reported as missed
        c.set_value("push starts at (s)", T)
        time.sleep(SETTLE)
        c.click("simulate the push")
        refused = c.wait_until(lambda: c.text_containing("⚠ push start: "))
        assert fmt(T, "s") in refused
        assert series(c, R_CHART) is None
    assert "Traceback" not in live_server.new_log()
