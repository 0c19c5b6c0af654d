"""The lab of any robot: drawn from the compiled frames, reached by preset or shared link, never crashed.

Real server process and the headless Viser client (tests.viser_client); the kinematics the scene draws
are checked against the numeric Newton-Euler frames, an independent route from the DH table.
"""

import math
import re
import time

import httpx
import numpy as np
import pytest
import viser
import websockets.sync.client
from websockets.exceptions import ConnectionClosed

from app import robots
from app.lab.robot_panel import JointRanges, reach_of
from app.lab.robot_scene import RobotDrawing
from app.lab.wire import SUBPROTOCOL
from app.robots import share
from app.robots.newton_euler import NewtonEuler
from tests.viser_client import ViserClient

CELL = re.compile(r"<td[^>]*>([^<]*)</td>")


def matrix_readout(client: ViserClient) -> np.ndarray:
    """The M(q) table of the readout, as numbers (units stripped)."""
    html = client.text_containing("id='robot-M'")
    table = html.split("id='robot-M'", 1)[1].split("</table>", 1)[0]
    rows = [CELL.findall(row) for row in table.split("</tr>") if "<td" in row]
    return np.array([[float(cell.split()[0]) for cell in row] for row in rows])


def slider_labels(client: ViserClient) -> list[str]:
    return [e["props"]["label"] for e in list(client.gui.values()) if e["type"] == "GuiSliderMessage"]


# -- the scene's kinematics ----------------------------------------------------------------------


@pytest.mark.parametrize("name", ["3R", "PRP", "3R-spatial", "RPP-cylindrical"])
def test_compiled_frames_are_the_dh_chain(name):
    d = robots.robot(name)
    f, ne = robots.compiled(d), NewtonEuler(d)
    rng = np.random.default_rng(7)
    qs = rng.uniform(-1.5, 1.5, (5, d.n))
    frames = f.frames(qs, d.values)
    assert frames.shape == (5, d.n + 1, 4, 4)
    for q, T in zip(qs, frames, strict=True):
        assert np.allclose(T, np.array(ne.frames(q)), atol=1e-12)
        assert np.allclose(f.tool(q, d.values), ne.tool_position(q), atol=1e-12)
        for i, link in enumerate(d.links):  # the centre of mass, from its coordinates in frame i+1
            local = np.array([float(e.xreplace(d.numeric_values())) for e in link.com])
            assert np.allclose(f.coms(q, d.values)[i], T[i + 1][:3, :3] @ local + T[i + 1][:3, 3])


@pytest.fixture(scope="module")
def local_viser():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.mark.parametrize("name", ["PRP", "3R-spatial"])
def test_drawn_tool_is_where_newton_euler_puts_it(local_viser, name):
    d = robots.robot(name)
    f = robots.compiled(d)
    reach = reach_of(f, d)
    drawing = RobotDrawing(
        local_viser.scene, d, f, reach, [r[:2] for r in JointRanges.of(d.joint_types, reach).q]
    )
    tool = local_viser.scene.get_handle_by_name(f"/robot/f{d.n}/tool")
    for q in np.random.default_rng(3).uniform(-1, 1, (5, d.n)):
        drawing.set_pose(q)
        last = drawing.nodes[d.n]
        R = viser.transforms.SO3(np.asarray(last.wxyz)).as_matrix()
        drawn = R @ np.asarray(tool.position) + np.asarray(last.position)
        assert np.allclose(drawn, NewtonEuler(d).tool_position(q), atol=1e-6)


# -- through the app's port ----------------------------------------------------------------------


def test_3R_lab_has_a_slider_per_joint_and_M_follows_q2(live_server):
    d = robots.robot("3R")
    f = robots.compiled(d)
    with ViserClient(live_server.url + "/lab/robot/3R/", timeout=60) as c:
        c.wait_for_gui("q3 (rad)")
        joints = [label for label in slider_labels(c) if re.fullmatch(r"q\d+ \(.*\)", label)]
        assert joints == ["q1 (rad)", "q2 (rad)", "q3 (rad)"]
        c.wait_until(lambda: "id='robot-M'" in c.text_containing("id='robot-M'"))
        before = matrix_readout(c)
        q = np.array([c.value("q1 (rad)"), 1.3, c.value("q3 (rad)")])
        c.set_value("q2 (rad)", 1.3)
        expected = f.M(q, d.values)
        assert not np.allclose(expected, before, rtol=1e-2)  # the move must show
        c.wait_until(lambda: np.allclose(matrix_readout(c), expected, rtol=1e-3, atol=1e-4))


def test_a_shared_PRP_gets_its_own_lab(live_server):
    description = robots.preset("PRP") | {"name": "My PRP"}
    description["parameters"] = {**description["parameters"], "l3": 0.35}
    token = share.encode(description)
    response = httpx.get(f"{live_server.url}/lab/robot/?d={token}", timeout=60)
    assert response.status_code == 307
    location = response.headers["location"]
    assert location == f"/lab/robot/d/{token}/"
    assert httpx.get(live_server.url + location, timeout=60).status_code == 200
    with ViserClient(live_server.url + location, timeout=60) as c:
        c.wait_for_gui("l3 (m)")
        assert [s for s in slider_labels(c) if re.fullmatch(r"q\d+ \(.*\)", s)] == [
            "q1 (m)",
            "q2 (rad)",
            "q3 (m)",
        ]
        assert c.value("l3 (m)") == pytest.approx(0.35)
        assert "My PRP" in c.text_containing("My PRP")


def test_hostile_slider_values_never_show_nan(live_server):
    with ViserClient(live_server.url + "/lab/robot/PRP/", timeout=60) as c:
        c.wait_for_gui("m2 (kg)")
        c.wait_until(lambda: "id='robot-M'" in c.text_containing("id='robot-M'"))
        for label, value in (
            ("q2 (rad)", float("nan")),
            ("q1 (m)", 1e300),
            ("m2 (kg)", -5.0),
            ("g0 (m/s²)", float("-inf")),
        ):
            c.set_value(label, value)
        c.set_value("q̇2 (rad/s)", 4.0)  # last, so the readout below is after every hostile value
        c.wait_until(lambda: "4 rad/s" in c.text_containing("id='robot-M'"))
        shown = " ".join(c.texts()).lower()
        assert "nan" not in shown and "inf" not in shown and "traceback" not in shown
    assert "Traceback" not in live_server.new_log()


BAD_DESCRIPTION = robots.preset("PRP") | {"links": [{"mass": -1}, {"mass": "m2"}, {"mass": "m3"}]}


@pytest.mark.parametrize(
    ("path", "status", "field"),
    [
        ("/lab/robot/?d=not*base64", 422, "d"),
        ("/lab/robot/?d=QUJD", 422, "d"),  # base64 of 'ABC', not zlib
        ("/lab/robot/d/QUJD/", 422, "d"),
        (f"/lab/robot/d/{share.encode(BAD_DESCRIPTION)}/", 422, "links"),
        ("/lab/robot/", 422, "d"),
        ("/lab/robot/9R/", 404, "robot"),
    ],
)
def test_bad_robot_links_get_a_clear_error(live_server, path, status, field):
    response = httpx.get(live_server.url + path, timeout=30)
    assert response.status_code == status
    assert response.json()["detail"][0]["loc"][1] == field
    page = httpx.get(live_server.url + path, headers={"accept": "text/html"}, timeout=30)
    assert page.status_code == status and "This robot has no lab" in page.text


def test_bad_robot_socket_is_closed_with_the_reason(live_server):
    url = live_server.url.replace("http", "ws") + "/lab/robot/d/QUJD"
    with (
        websockets.sync.client.connect(url, subprotocols=[SUBPROTOCOL], open_timeout=30) as ws,
        pytest.raises(ConnectionClosed) as closed,
    ):
        ws.recv(timeout=30)
    assert closed.value.rcvd.code == 1008
    assert closed.value.rcvd.reason.startswith("d: ")
    assert "Traceback" not in live_server.new_log()


def test_joint_ranges_cover_the_robot():
    ranges = JointRanges.of("RP", 0.8)
    assert ranges.q[0][:2] == (-3.14, 3.14) and ranges.q[1][1] == pytest.approx(0.8)
    assert all(lo < default < hi for lo, hi, _, default in ranges.q + ranges.dq + ranges.ddq)
    assert math.isclose(reach_of(robots.compiled(robots.robot("3R")), robots.robot("3R")), 1.2)


def test_exercise_type_panels_show_what_the_solvers_compute(live_server):
    from app.robots.exercises.min_time import min_motion_time
    from app.robots.exercises.momentum import momentum_integral
    from app.robots.exercises.motion import motion

    d = robots.robot("3R")
    with ViserClient(live_server.url + "/lab/robot/3R/", timeout=60) as c:
        c.wait_for_gui("compute T*")
        c.set_value("q2(s)", "0.4 + 1.2*(3*s^2 - 2*s^3)")
        c.set_value("τmax,1 (N m)", 80.0)
        time.sleep(0.5)  # the inputs land before the click (one connection, but separate callbacks)
        c.click("compute T*")
        path = motion(d, [c.value(f"q{i}(s)") for i in (1, 2, 3)], "s")
        T_star = min_motion_time(d, path, [80.0, 100.0, 100.0]).T_star
        assert T_star is not None
        c.wait_until(lambda: f"T* = {T_star:.4g} s" in c.text_containing("T* ="))
        c.set_value("q3(t)", "0.5 - t")
        time.sleep(0.5)
        c.click("compute h")
        q = motion(d, [c.value(f"q{i}(t)") for i in (1, 2, 3)], "t")
        h = momentum_integral(d, q, c.value("T (s)")).h
        c.wait_until(lambda: f"{h[2]:.4g} kg m²" in c.text_containing("h = "))
        c.set_value("q1(t)", "sin(")  # a typing slip: a message, not a crash
        time.sleep(0.5)
        c.click("compute h")
        c.wait_until(lambda: "⚠ q(t)[0]: an expression in t" in c.text_containing("q(t)[0]"))
