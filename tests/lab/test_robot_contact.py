"""The Control folder's contact sub-folder: f(t) is the engine's impedance loop against the same wall,
the readout's steady state is the engine's closed form (and the simulation ends there), the wall is
drawn where it is, and a robot that is not square says why it has no contact.

A real server process and a real websocket client (tests.viser_client), the chart and the wall read off
the wire; the engine is called here on the same inputs, built from its own pieces.
"""

import time

import numpy as np
from viser.transforms import SO3

from app import robots
from app.lab.controls import fmt
from app.robots.control import interaction as I
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from tests.lab.test_robot_lab_exercises import SETTLE, buttons, series
from tests.viser_client import ViserClient

F_CHART = "f(t), the wall's normal force (dashed: steady state)"


def last(c: ViserClient, kind: str, name: str) -> dict | None:
    """The last message of this type about the scene node `name`."""
    with c._cond:
        return next((m for m in reversed(c.messages) if m["type"] == kind and m.get("name") == name), None)


def wall_shown(c: ViserClient) -> bool | None:
    """Whether the wall was last sent shown (None: never hidden nor shown since it was drawn)."""
    shown = last(c, "SetSceneNodeVisibilityMessage", "/robot/wall")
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
        assert fmt(steady.normal_force, "N") in c.text_containing("contact-steady")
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
    # a robot whose tool has fewer components than joints: no contact, and why
    with ViserClient(f"{live_server.url}/lab/robot/3R/", timeout=60) as c:
        said = c.wait_until(lambda: c.text_containing("No contact here"))
        assert "interaction control here is for the square case" in said
        assert c.find("simulate the contact") is None
    assert "Traceback" not in live_server.log()
