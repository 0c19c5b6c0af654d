"""The Control folder's contact sub-folder: f(t) is the engine's impedance or admittance loop against the
same wall (and the admittance's reference x_r), the readout's steady state is the engine's closed form
(and the simulation ends there), the wall is drawn where it is; under the hybrid law the surface's
normal force and the tool's tangential velocity are the engine's constrained loop, which meets F_n and
v_t, its constraints are the engine's text and the surface is drawn under the tool; a singular J says
why there is no contact, and one met on the way is said of v_t, not of the regular start; a redundant
3R presses as the engine's loop with its self-motion damped; and a model error in the controller makes
the admittance's tool stray from x_r as the engine's law says.

A real server process and a real websocket client (tests.viser_client), the chart and the wall read off
the wire; the engine is called here on the same inputs, built from its own pieces.
"""

import time
from html import escape

import numpy as np
from viser.transforms import SO3

from app import robots
from app.lab.controls import fmt
from app.robots.control import constraints as H
from app.robots.control import interaction as I
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from tests.lab.test_robot_lab_exercises import SETTLE, buttons, chart, drawable, played_on_the_robot, series
from tests.viser_client import ViserClient

F_CHART = "f(t), the wall's normal force (dashed: steady state)"


def last(c: ViserClient, kind: str, name: str) -> dict | None:
    """The last message of this type about the scene node `name`."""
    with c._cond:
        return next((m for m in reversed(c.messages) if m["type"] == kind and m.get("name") == name), None)


def wall_shown(c: ViserClient, name: str = "/robot/wall") -> bool | None:
    """Whether the wall (or the surface) was last sent shown (None: never hidden nor shown since drawn)."""
    shown = last(c, "SetSceneNodeVisibilityMessage", name)
    return None if shown is None else bool(shown["visible"])


def test_the_tool_presses_on_the_wall_as_the_engine_says(live_server):
    d = robots.robot("2R")
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("simulate the contact")
        distance, Ke, De, M_d, D_d, K_d, depth, T = 0.04, 3000.0, 5.0, 1.5, 70.0, 400.0, 0.1, 4.0
        for label, value in (
            ("wall from the tool, toward the base (m)", distance),
            ("K_e, wall stiffness (N/m)", Ke),
            ("D_e, wall damping (N s/m)", De),
            ("M_d, target mass (kg)", M_d),
            ("D_d, target damping (N s/m)", D_d),
            ("K_d, target stiffness (N/m)", K_d),
            ("x_d past the tool (m)", depth),
            ("T, closed loop (s)", T),
        ):
            c.set_value(label, value)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        f_data = c.wait_until(lambda: series(c, F_CHART), timeout=120)

        q0 = np.array([c.value(f"q{i} (rad)") for i in (1, 2)])
        p, space = plant(d), I.tool_space(d)
        x0 = space.position(q0)
        inward = -x0 / np.linalg.norm(x0)
        w = I.wall(x0 + distance * inward, -inward, Ke, De, 2)
        target = I.impedance([M_d] * 2, [D_d] * 2, [K_d] * 2, x0 + depth * inward, None, 2, "measured")
        sensor, external = I.contact(space, w)
        law = I.impedance_law(p, space, target, sensor, w, q0)
        out = simulate(
            p, law, q0, None, T, len(f_data[0]), external=external, omega=I.world_omega(p, space, w, q0)
        )
        f = np.array([np.linalg.norm(sensor(q, dq)) for q, dq in zip(out.q, out.dq, strict=True)])
        np.testing.assert_allclose(f_data[0], out.t)
        np.testing.assert_allclose(f_data[1], f, rtol=1e-6, atol=1e-6)
        steady = I.steady_state(target, w)
        # series springs: K_d Ke / (K_d + Ke) times the depth of x_d past the wall
        assert abs(steady.normal_force - K_d * Ke / (K_d + Ke) * (depth - distance)) < 1e-9
        np.testing.assert_allclose(f_data[2], steady.normal_force)
        assert abs(f[-1] - steady.normal_force) < 1e-3 * steady.normal_force  # it ends at rest there
        c.wait_for_text("contact-steady", fmt(steady.normal_force, "N"))
        # the wall drawn: a thin plate through its point, its local z along the wall's normal
        box = c.wait_until(lambda: last(c, "BoxMessage", "/robot/wall"))
        width, _, thickness = np.asarray(box["props"]["dimensions"], dtype=float)
        assert thickness < 0.05 * width
        turn = c.wait_until(lambda: last(c, "SetOrientationMessage", "/robot/wall"))
        R = SO3(np.asarray(turn["wxyz"], dtype=float)).as_matrix()
        np.testing.assert_allclose(R[:2, 2], -inward, atol=1e-6)
        at = c.wait_until(lambda: last(c, "SetPositionMessage", "/robot/wall"))
        np.testing.assert_allclose(np.asarray(at["position"])[:2], w.point, atol=1e-6)
        # the lab's own motion takes the robot: the wall goes; scrubbed, the contact shows it again
        players = [u for u, label in buttons(c) if label in ("Play", "Pause")]
        lab_player, contact_player = players[0], players[-1]
        c.send({"type": "GuiUpdateMessage", "uuid": lab_player, "updates": {"value": True}})
        c.wait_until(lambda: [label for u, label in buttons(c) if u == contact_player] == ["Play"])
        c.wait_until(lambda: wall_shown(c) is False)
        c.send({"type": "GuiUpdateMessage", "uuid": lab_player, "updates": {"value": True}})  # pause it
        c.wait_until(lambda: [label for u, label in buttons(c) if u == lab_player] == ["Play"])
        c.set_value("t, contact (s)", T / 2)
        c.wait_until(lambda: wall_shown(c) is True)
    # a redundant arm (3 joints, the tool's x and y): the engine's loop with its self-motion damped
    d = robots.robot("3R")
    with ViserClient(f"{live_server.url}/lab/robot/3R/", timeout=60) as c:
        c.wait_for_gui("simulate the contact")
        c.set_value("T, closed loop (s)", 1.0)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        f_data = c.wait_until(lambda: series(c, F_CHART), timeout=120)
        q0 = np.array([c.value(f"q{i} (rad)") for i in (1, 2, 3)])
        p, space = plant(d), I.tool_space(d, task=("x", "y"))
        x0 = space.position(q0)
        inward = -x0 / np.linalg.norm(x0)
        distance, Ke, De, M_d, D_d, K_d, depth = (
            c.value(label)
            for label in (
                "wall from the tool, toward the base (m)",
                "K_e, wall stiffness (N/m)",
                "D_e, wall damping (N s/m)",
                "M_d, target mass (kg)",
                "D_d, target damping (N s/m)",
                "K_d, target stiffness (N/m)",
                "x_d past the tool (m)",
            )
        )
        w = I.wall(x0 + distance * inward, -inward, Ke, De, 2)
        target = I.impedance([M_d] * 2, [D_d] * 2, [K_d] * 2, x0 + depth * inward, None, 2, "measured")
        sensor, external = I.contact(space, w)
        law = I.impedance_law(p, space, target, sensor, w, q0)
        out = simulate(
            p, law, q0, None, 1.0, len(f_data[0]), external=external, omega=I.world_omega(p, space, w, q0)
        )
        f = np.array([np.linalg.norm(sensor(q, dq)) for q, dq in zip(out.q, out.dq, strict=True)])
        np.testing.assert_allclose(f_data[1], f, rtol=1e-6, atol=1e-6)
        assert f.max() > 0.0  # it reached the wall
    assert "Traceback" not in live_server.new_log()


ADMITTANCE = "admittance: x_r tracked by an inner position loop"
HYBRID = "hybrid force/velocity on a rigid surface"
X_R_CHART = "δ(t), depth into the wall of the tool and of x_r (dashed)"
SURFACE_FORCE_CHART = "f(t), the surface's normal force on the tool (dashed: F_n)"
V_T_CHART = "v_t(t), the tool's velocity along the surface (dashed: the set v_t)"


def joints(c: ViserClient) -> np.ndarray:
    return np.array([c.value(f"q{i} (rad)") for i in (1, 2)])


def test_the_admittance_reference_and_the_force_are_the_engines(live_server):
    d = robots.robot("2R")
    distance, Ke, De, M_d, D_d, K_d, depth, KP, KD, T = (
        0.03,
        2500.0,
        5.0,
        1.0,
        60.0,
        300.0,
        0.09,
        900.0,
        60.0,
        2.0,
    )
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("simulate the contact")
        c.set_value("contact law", ADMITTANCE)
        for label, value in (
            ("wall from the tool, toward the base (m)", distance),
            ("K_e, wall stiffness (N/m)", Ke),
            ("D_e, wall damping (N s/m)", De),
            ("M_d, target mass (kg)", M_d),
            ("D_d, target damping (N s/m)", D_d),
            ("K_d, target stiffness (N/m)", K_d),
            ("x_d past the tool (m)", depth),
            ("K_P, admittance's inner position loop (1/s²)", KP),
            ("K_D, admittance's inner position loop (1/s)", KD),
            ("T, closed loop (s)", T),
        ):
            c.set_value(label, value)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        depths = c.wait_until(lambda: series(c, X_R_CHART), timeout=120)
        f_data = c.wait_until(lambda: series(c, F_CHART))
        assert series(c, V_T_CHART) is None  # the hybrid law's charts stay hidden

        # the engine's admittance law, built here from its pieces
        q0 = joints(c)
        p, space = plant(d), I.tool_space(d)
        x0 = space.position(q0)
        inward = -x0 / np.linalg.norm(x0)
        w = I.wall(x0 + distance * inward, -inward, Ke, De, 2)
        target = I.impedance([M_d] * 2, [D_d] * 2, [K_d] * 2, x0 + depth * inward, None, 2, "measured")
        sensor, external = I.contact(space, w)
        law = I.admittance_law(p, space, target, KP * np.eye(2), KD * np.eye(2), sensor, w, q0, None)
        out = simulate(
            p, law, q0, None, T, len(f_data[0]), external=external, omega=I.world_omega(p, space, w, q0)
        )
        f = np.array([np.linalg.norm(sensor(q, dq)) for q, dq in zip(out.q, out.dq, strict=True)])
        np.testing.assert_allclose(f_data[0], out.t)
        np.testing.assert_allclose(f_data[1], f, rtol=1e-6, atol=1e-6)
        x_r = out.z[:, :2]
        np.testing.assert_allclose(depths[2], (w.point - x_r) @ w.normal, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(
            depths[1], [(w.point - space.position(q)) @ w.normal for q in out.q], rtol=1e-6, atol=1e-9
        )
        # at rest the reference and the tool meet, pressing with the series springs' force
        steady = I.steady_state(target, w)
        assert abs(steady.normal_force - K_d * Ke / (K_d + Ke) * (depth - distance)) < 1e-9
        assert abs(f[-1] - steady.normal_force) < 1e-2 * steady.normal_force
        # the inner loop starts on x_r at its velocity: with the exact model its error stays zero, so the
        # tool is at x_r all along, whatever K_P and K_D
        np.testing.assert_allclose(depths[1], depths[2], atol=1e-6 * (depth - distance))
        c.wait_for_text("contact-steady", fmt(steady.normal_force, "N"))

        # a model error (the Control folder's: m2 doubled in the controller's model) is what the inner
        # gains correct: the tool strays from x_r, as the engine's law on that model says
        c.set_value("model error on", "m2")
        c.set_value("factor on that mass in the model", 2.0)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        wrong = c.wait_until(
            lambda: (s := series(c, X_R_CHART)) is not None and not np.array_equal(s[1], depths[1]) and s,
            timeout=120,
        )
        model = plant(d, {"m2": 2.0 * d.values["m2"]})
        law = I.admittance_law(model, space, target, KP * np.eye(2), KD * np.eye(2), sensor, w, q0, None)
        out = simulate(
            p, law, q0, None, T, len(wrong[0]), external=external, omega=I.world_omega(p, space, w, q0)
        )
        tool = np.array([(w.point - space.position(q)) @ w.normal for q in out.q])
        np.testing.assert_allclose(wrong[1], tool, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(wrong[2], (w.point - out.z[:, :2]) @ w.normal, rtol=1e-6, atol=1e-9)
        stray = float(np.abs(tool - wrong[2]).max())
        assert stray > 1e-3 * (depth - distance)
        assert c.wait_until(lambda: fmt(stray, "m") in c.text_containing("contact-stray"))
    assert "Traceback" not in live_server.new_log()


def test_the_hybrid_law_presses_with_F_n_and_slides_at_v_t_on_the_surface(live_server):
    d = robots.robot("2R")
    F_n, v_t, K_v, T = 12.0, 0.04, 8.0, 1.0
    with ViserClient(f"{live_server.url}/lab/robot/2R/", timeout=60) as c:
        c.wait_for_gui("simulate the contact")
        c.set_value("contact law", HYBRID)
        c.set_value("F_n, hybrid: normal force pressed (N)", F_n)
        c.set_value("v_t, hybrid: speed toward the base (m/s)", v_t)
        c.set_value("K_v, hybrid: velocity gain (1/s)", K_v)
        c.set_value("T, closed loop (s)", T)
        c.set_value("K_e, wall stiffness (N/m)", -5.0)  # crafted, and the wall's: the hybrid law reads it not
        time.sleep(SETTLE)
        c.click("simulate the contact")
        force = c.wait_until(lambda: series(c, SURFACE_FORCE_CHART), timeout=120)
        speed = c.wait_until(lambda: series(c, V_T_CHART))
        assert series(c, F_CHART) is None  # the wall's chart stays hidden

        # the engine's hybrid law on the surface through the tool and the base: its normal is the direction
        # to the tool turned by +90 degrees, its tangent the direction to the tool, slid along toward the base
        q0 = joints(c)
        p, space = plant(d), I.tool_space(d)
        x0 = space.position(q0)
        u = x0 / np.linalg.norm(x0)
        s = H.surface(x0, [-u[1], u[0]], 2)
        np.testing.assert_allclose(s.tangents[:, 0], u, atol=1e-12)
        task = H.hybrid(F_n, [-v_t], [K_v], 2)
        law = H.hybrid_law(p, space, s, task)
        out = simulate(p, law, q0, np.zeros(2), T, len(force[0]), H.constraint_torque(p, space, s, law))
        f = [H.multiplier(p, space, s, q, dq, tau) for q, dq, tau in zip(out.q, out.dq, out.tau, strict=True)]
        v = [s.tangents[:, 0] @ (space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True)]
        np.testing.assert_allclose(force[0], out.t)
        np.testing.assert_allclose(force[1], f, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(force[2], F_n)
        assert drawable(chart(c, SURFACE_FORCE_CHART))  # f is F_n to 1e-8: uPlot's own range draws nothing
        np.testing.assert_allclose(speed[1], v, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(speed[2], -v_t)
        # what the law guarantees with an exact model: f = F_n, and v' = K_v (v_t - v) from rest
        np.testing.assert_allclose(f, F_n, rtol=1e-4)
        np.testing.assert_allclose(v, -v_t * (1 - np.exp(-K_v * out.t)), atol=2e-3 * v_t)
        # the task's natural and artificial constraints, as the engine states them
        natural = c.text_containing("hybrid-natural")
        for k in H.task_constraints(s, F_n, task.v_t, space.names):
            assert escape(k.text) in natural
        # the surface drawn under the tool: its local z along the normal
        box = c.wait_until(lambda: last(c, "BoxMessage", "/robot/surface"))
        width, _, thickness = np.asarray(box["props"]["dimensions"], dtype=float)
        assert thickness < 0.05 * width
        turn = c.wait_until(lambda: last(c, "SetOrientationMessage", "/robot/surface"))
        R = SO3(np.asarray(turn["wxyz"], dtype=float)).as_matrix()
        np.testing.assert_allclose(R[:2, 2], s.normal, atol=1e-6)
        at = np.asarray(c.wait_until(lambda: last(c, "SetPositionMessage", "/robot/surface"))["position"])
        assert abs((at[:2] - x0) @ s.normal + thickness / 2) < 1e-6  # its top face through the tool
        played_on_the_robot(c, d, "t, contact (s)", out.t, out.q, SURFACE_FORCE_CHART)

        # sliding fast for long, the tool leaves the arm's reach: J turns singular on the way, which the
        # note says of v_t, not of the start q0, which is regular
        c.set_value("v_t, hybrid: speed toward the base (m/s)", 0.5)
        c.set_value("T, closed loop (s)", 5.0)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        away = c.wait_until(lambda: c.text_containing("singular Jacobian on its way"), timeout=120)
        assert "⚠ v_t: " in away
        assert series(c, SURFACE_FORCE_CHART) is None
        # the arm stretched along x (q = 0): J's first row is zero, the folder's note says so, no crash
        c.set_value("q1 (rad)", 0.0)
        c.set_value("q2 (rad)", 0.0)
        time.sleep(SETTLE)
        c.click("simulate the contact")
        c.wait_until(lambda: "⚠ q0: " in c.text_containing("Jacobian is singular here"), timeout=60)
        assert series(c, SURFACE_FORCE_CHART) is None
        c.wait_until(lambda: wall_shown(c, "/robot/surface") is False)
        # reset: the law and its inputs back, nothing charted
        c.click("reset the control folder")
        c.wait_until(lambda: c.value("contact law") == "impedance, F measured (fed back)")
        c.wait_until(lambda: c.value("K_e, wall stiffness (N/m)") == 2000.0)
        c.wait_until(lambda: c.value("F_n, hybrid: normal force pressed (N)") == 10.0)
    assert "Traceback" not in live_server.new_log()
