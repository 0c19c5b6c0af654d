"""The 3D lab through the app's public port: real server process, real websockets, real Viser."""

import math
import re
import time
from pathlib import Path

import httpx
import numpy as np
import pytest
import viser
import websockets.sync.client
from websockets.exceptions import ConnectionClosed, InvalidStatus

from app.exercises import ex4, ex5, rp
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.lab.geometry import RobotScene, plane_to_world
from app.lab.panels import Chart
from tests.conftest import LiveServer
from tests.viser_client import ViserClient

T_STAR = re.compile(r"T\* = ([-+0-9.e]+) s")


def plain(html: str) -> str:
    return re.sub(r"<[^>]+>", "", html).replace("&lt;", "<").replace("&gt;", ">")


def feasibility(client: ViserClient) -> str:
    return plain(client.text_containing("T* ="))


# -- the scene follows the solvers' kinematics ---------------------------------------------------


@pytest.fixture(scope="module")
def local_viser():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.mark.parametrize("plane", ["vertical", "horizontal"])
def test_drawn_end_effector_is_where_the_kinematics_put_it(local_viser, plane):
    rng = np.random.default_rng(4)
    scene = RobotScene(local_viser.scene, plane, DEFAULT_ROBOT)
    for _ in range(20):
        robot = Robot(l1=rng.uniform(0.1, 1.0), l2=rng.uniform(0.0, 0.5))
        q = rng.uniform([-math.pi, -0.5], [math.pi, 1.0])
        scene.set_robot(robot)
        scene.set_pose(q)
        expected = plane_to_world(plane, rp.end_effector(robot, q))
        assert np.allclose(scene.end_effector_world(), expected, atol=1e-6)


def test_a_chart_resends_its_data_only_when_the_shaded_time_moves(local_viser):
    chart = Chart(local_viser.gui, "test", [("y", "#000")])
    chart.MARK_PERIOD = 0.0  # every mark is due: only the shading decides
    x = np.linspace(0.0, 1.0, 11)
    chart.set_data(x, [x**2], 0.0)
    sent = chart.handle.data
    chart.mark(0.05)  # still only the first sample shaded
    assert chart.handle.data is sent
    chart.mark(0.55)
    assert chart.handle.data is not sent
    assert np.count_nonzero(chart.handle.data[-1]) == 6
    chart.handle.remove()


# -- serving -------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", ["/lab/", "/lab/ex1/", "/lab/ex2/", "/lab/ex3/", "/lab/ex4/", "/lab/ex5/"])
def test_lab_pages_are_viser_clients_that_can_be_framed(live_server, path):
    response = httpx.get(live_server.url + path)
    assert response.status_code == 200
    assert "<html" in response.text.lower()
    assert "x-frame-options" not in response.headers
    assert "frame-ancestors" not in response.headers.get("content-security-policy", "")


def test_each_lab_page_is_titled_for_what_it_shows(live_server):
    for path, title in (
        ("/lab/ex2/", "3D lab · Exercise 2 · momentum integral · rplab"),
        ("/lab/", "3D lab · all five exercises · rplab"),
        ("/lab/robot/3R/", "3D lab · a robot from its DH table · rplab"),
    ):
        assert f"<title>{title}</title>" in httpx.get(live_server.url + path).text, path


def test_unknown_lab_is_404_and_its_socket_is_refused(live_server):
    assert httpx.get(live_server.url + "/lab/ex9/").status_code == 404
    url = live_server.url.replace("http", "ws") + "/lab/ex9"
    with (
        pytest.raises((ConnectionClosed, InvalidStatus)),
        websockets.sync.client.connect(url, subprotocols=[f"viser-v{viser.__version__}"]) as ws,
    ):
        ws.recv(timeout=5)


# -- one tab -------------------------------------------------------------------------------------


def test_ex5_T_slider_moves_the_feasibility_readout_as_the_solver_says(live_server):
    with ViserClient(live_server.url + "/lab/ex5/") as c:
        c.wait_for_gui("T (s)")
        c.wait_until(lambda: T_STAR.search(feasibility(c)))
        tau_max = c.value("τmax,1 (N m)")
        a, b, k = (c.value(f"{n} ({u})") for n, u in (("a", "rad"), ("b", "rad"), ("k", "m")))
        expected = ex5.min_motion_time(DEFAULT_ROBOT, a, b, k, tau_max).T_star
        for T in (0.5 * expected, 1.5 * expected):
            c.set_value("T (s)", T)
            text = c.wait_until(lambda T=T: (t := feasibility(c)) and f"T = {T:.4g} s" in t and t)
            assert float(T_STAR.search(text).group(1)) == pytest.approx(expected, rel=1e-3)
            assert ("INFEASIBLE" in text) == (T < expected)
        # The button sets T = T* and the warning goes away.
        c.set_value("T (s)", 0.5 * expected)
        c.wait_until(lambda: "INFEASIBLE" in feasibility(c))
        c.click("use T = T*")
        c.wait_until(lambda: "feasible," in feasibility(c))
        assert c.value("T (s)") == pytest.approx(expected, rel=1e-9)


def test_ex5_robot_parameters_reach_the_solver(live_server):
    with ViserClient(live_server.url + "/lab/ex5/") as c:
        c.wait_for_gui("m2 (kg)")
        c.wait_until(lambda: T_STAR.search(feasibility(c)))
        tau_max = c.value("τmax,1 (N m)")
        a, b, k = (c.value(f"{n} ({u})") for n, u in (("a", "rad"), ("b", "rad"), ("k", "m")))
        assert c.find("g0 (m/s²)") is None  # a horizontal plane has no gravity to set
        c.set_value("m2 (kg)", 7.5)
        expected = ex5.min_motion_time(DEFAULT_ROBOT.replace(m2=7.5), a, b, k, tau_max).T_star
        assert expected != pytest.approx(
            ex5.min_motion_time(DEFAULT_ROBOT, a, b, k, tau_max).T_star, rel=1e-2
        )
        text = c.wait_until(
            lambda: (m := T_STAR.search(feasibility(c))) and abs(float(m.group(1)) / expected - 1) < 1e-3
        )
        assert text


def test_hostile_values_never_show_nan_and_singular_setting_is_a_plain_message(live_server):
    with ViserClient(live_server.url + "/lab/ex4/") as c:
        c.wait_for_gui("q2(0) (m)")
        c.wait_until(lambda: "equilibrium" in c.text_containing("equilibrium"))
        c.set_value("q2(0) (m)", -DEFAULT_ROBOT.l2)  # the singularity det J = 0
        message = c.wait_until(lambda: plain(c.text_containing("⚠")))
        assert "singular" in message
        c.set_value("q2(0) (m)", 0.1)
        c.set_value("Kd (N/m)", float("nan"))  # a client may send anything; the panel clamps or ignores it
        c.set_value("Fd (N)", 1e9)
        eq = ex4.equilibrium(ex4.Gains(), ex4.Task(Fd=30.0), ex4.Wall())  # Fd clamped to its slider's max
        text = c.wait_until(
            lambda: (t := plain(c.text_containing("equilibrium"))) and f"{eq.x:.4g} m" in t and t
        )
        assert "nan" not in text.lower() and "inf" not in text.lower()
        assert not any("Traceback" in t for t in c.texts())
    assert "Traceback" not in live_server.new_log()


def test_a_value_outside_a_sliders_range_comes_back_as_the_value_used(live_server):
    """The tab's box shows what the lab uses: a value sent outside the range returns clamped."""
    with ViserClient(live_server.url + "/lab/ex4/") as c:
        uuid = c.wait_for_gui("Fd (N)")
        c.wait_until(lambda: "equilibrium" in c.text_containing("equilibrium"))
        props = c.gui[uuid]["props"]
        for sent, used in ((100.0, props["max"]), (-3.0, props["min"])):
            c.set_value("Fd (N)", sent)
            c.wait_until(lambda used=used: c.value("Fd (N)") == used)
            eq = ex4.equilibrium(ex4.Gains(), ex4.Task(Fd=used), ex4.Wall())
            c.wait_until(lambda eq=eq: f"{eq.x:.4g} m" in plain(c.text_containing("equilibrium")))


def test_all_labs_build_and_the_chooser_switches_exercise(live_server):
    with ViserClient(live_server.url + "/lab/") as c:
        c.wait_for_gui("exercise")
        c.wait_for_gui("q̈1 (rad/s²)")  # Exercise 1 first
        c.set_value("exercise", "Ex. 4 · force/impedance control")
        c.wait_for_gui("Kd (N/m)")
        c.wait_until(lambda: c.find("q̈1 (rad/s²)") is None)
        c.set_value("exercise", "Ex. 5 · minimum time")
        c.wait_until(lambda: T_STAR.search(feasibility(c)))


# -- two tabs ------------------------------------------------------------------------------------


def test_two_tabs_are_independent(live_server):
    with ViserClient(live_server.url + "/lab/ex5/") as a, ViserClient(live_server.url + "/lab/ex5/") as b:
        for c in (a, b):
            c.wait_until(lambda c=c: T_STAR.search(feasibility(c)))
        before_b = feasibility(b)
        T_b = b.value("T (s)")
        a.set_value("T (s)", 0.3)
        a.wait_until(lambda: "INFEASIBLE" in feasibility(a))
        time.sleep(0.5)  # give any leak time to arrive
        assert b.value("T (s)") == T_b
        assert feasibility(b) == before_b
        assert "INFEASIBLE" not in feasibility(b)


# -- many tabs come and go -----------------------------------------------------------------------


def _status(pid: int) -> tuple[int, int]:
    """(threads, resident memory in kB) of a process."""
    fields = dict(line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines())
    return int(fields["Threads"]), int(fields["VmRSS"].split()[0])


def _cycle(server: LiveServer, path: str, label: str) -> None:
    with ViserClient(server.url + path, timeout=30) as c:
        c.wait_for_gui(label)
        c.wait_for_gui("Reset to defaults")


LABS = [
    ("/lab/", "exercise"),
    ("/lab/ex1/", "q1 (rad)"),
    ("/lab/ex2/", "T (s)"),
    ("/lab/ex3/", "c (kg m²/s)"),
]
LABS += [("/lab/ex4/", "Kd (N/m)"), ("/lab/ex5/", "τmax,1 (N m)")]


@pytest.mark.timeout(300)
def _settled(server: LiveServer, below: tuple[int, int] | None, seconds: float = 20) -> tuple[int, int]:
    """(threads, RSS) once the disconnects are processed (asynchronously): the first reading within
    `below`'s margins (+4 threads, +40 MB), or the last one when the deadline passes."""
    deadline = time.monotonic() + seconds
    while True:
        threads, rss = _status(server.process.pid)
        if below is not None and threads <= below[0] + 4 and rss <= below[1] + 40_000:
            return threads, rss
        if time.monotonic() > deadline:
            return threads, rss
        time.sleep(0.5)


def test_200_connect_disconnect_cycles_leave_no_trace():
    # A leak grows with the cycles; a pool that grows to its bound under load (a slow machine runs more
    # disconnects at once) does not. So the second hundred cycles are compared with the first.
    server = LiveServer()
    try:
        for i in range(24):  # warm up: every lab, the thread pools, the caches
            _cycle(server, *LABS[i % len(LABS)])
        for i in range(100):
            _cycle(server, *LABS[i % len(LABS)])
        after_100 = _settled(server, None, seconds=2)
        for i in range(100):
            _cycle(server, *LABS[i % len(LABS)])
        threads, rss = _settled(server, after_100)
        assert threads <= after_100[0] + 4, (after_100, threads)
        assert rss <= after_100[1] + 40_000, (after_100, rss)  # kB
        log = server.log()
        assert "Traceback" not in log
    finally:
        server.stop()


@pytest.mark.parametrize(
    ("lab", "keys"), [("ex1", ("Y12", "Y22")), ("ex4", ("wall_force",)), ("ex5", ("tau2",))]
)
def test_each_lab_says_where_the_printed_solution_differs(live_server, lab, keys):
    from app import printed

    why = {d.quantity: d.explanation for d in printed.differences()} | {
        r.key: r.text for r in printed.REMARKS
    }
    with ViserClient(live_server.url + f"/lab/{lab}/") as c:
        note = c.wait_until(lambda: c.text_containing("Printed solution:"))
        for key in keys:
            assert why[key].split(":")[0] in plain(note)
