"""Classroom mode: a real `rplab serve --classroom --host 127.0.0.1`, real websockets, loopback only."""

import asyncio
import base64
import concurrent.futures
import json
import re
import time

import httpx
import numpy as np
import pytest
import viser
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from app.exercises import ex2, ex5
from app.exercises.rp import DEFAULT_ROBOT
from app.exercises.trajectory import Trajectory
from app.lab.classroom.pages import presenter_refused_page
from app.lab.geometry import prismatic_position, revolute_wxyz
from app.lab.panels import Motion
from app.lab.panels.ex5 import SAMPLES
from app.services import access
from app.settings import Settings
from bench.classroom import swarm
from tests.conftest import LiveServer
from tests.viser_client import ViserClient

EX5 = "Ex. 5 · minimum time"
SUBPROTOCOL = f"viser-v{viser.__version__}"
T_STAR = re.compile(r"T\* = ([-+0-9.e]+) s")


def plain(html: str) -> str:
    return re.sub(r"<[^>]+>", "", html).replace("&lt;", "<").replace("&gt;", ">")


def feasibility(client: ViserClient) -> str:
    return plain(client.text_containing("T* ="))


def presenter_url(server: LiveServer) -> str:
    return re.search(r"presenter \(keep it to yourself\): (\S+)", server.log()).group(1)


def secret_of(server: LiveServer) -> str:
    return presenter_url(server).rstrip("/").rsplit("/", 1)[1]


def ws_url(server: LiveServer, path: str) -> str:
    return server.url.replace("http", "ws") + path


def last(client: ViserClient, kind: str, name: str) -> dict | None:
    """The latest message of this type for this scene node."""
    with client._cond:
        return next(
            (m for m in reversed(client.messages) if m["type"] == kind and m.get("name") == name), None
        )


@pytest.fixture(scope="module")
def room():
    server = LiveServer("--classroom", "--host", "127.0.0.1")
    yield server
    server.stop()


@pytest.fixture
def presenter(room):
    """The presenter's lab, showing Exercise 5 (every test starts from its defaults)."""
    with ViserClient(presenter_url(room) + "lab/") as p:
        p.wait_for_gui("exercise")
        p.set_value("exercise", EX5)
        p.wait_until(lambda: T_STAR.search(feasibility(p)) and p.find("Reset to defaults"))
        p.click("Reset to defaults")
        if p.find("Play"):  # a previous test paused the shared session
            p.click("Play")
            p.wait_for_gui("Pause")
        p.wait_until(lambda: "T = 2 s" in feasibility(p))
        yield p


def follower(room) -> ViserClient:
    """A follower's tab (connect it, or use it in a with block)."""
    return ViserClient(room.url + "/classroom/follow/")


# -- the presenter drives, every follower mirrors ------------------------------------------------


def test_presenter_moves_T_and_every_follower_gets_the_new_pose_and_T_star(room, presenter):
    followers = [follower(room).connect() for _ in range(3)]
    try:
        p = presenter
        p.click("Pause")
        p.wait_for_gui("Play")
        p.set_value("t (s)", 0.6)
        a, b, k, tau_max = (p.value(x) for x in ("a (rad)", "b (rad)", "k (m)", "τmax,1 (N m)"))
        expected = ex5.min_motion_time(DEFAULT_ROBOT, a, b, k, tau_max).T_star
        for T in (0.5 * expected, 1.3 * expected):
            p.set_value("T (s)", T)
            traj = Trajectory(a, b, k, p.value("T (s)"))
            t, _ = ex5.inverse_dynamics(DEFAULT_ROBOT, traj, SAMPLES)
            q, _ = ex2.joint_trajectory(traj, t)
            q_now = q[Motion(t, q).index(0.6)]
            wxyz, position = revolute_wxyz(q_now[0]), prismatic_position(DEFAULT_ROBOT, q_now[1])

            def posed(f, wxyz=wxyz) -> bool:
                o, s = (
                    last(f, "SetOrientationMessage", "/plane/j1"),
                    last(f, "SetPositionMessage", "/plane/j1/j2"),
                )
                return bool(o and s and np.allclose(o["wxyz"], wxyz, atol=1e-6))

            for f in followers:
                text = f.wait_until(lambda f=f, T=T: (x := feasibility(f)) and f"T = {T:.4g} s" in x and x)
                assert float(T_STAR.search(text).group(1)) == pytest.approx(expected, rel=1e-3)
                assert ("INFEASIBLE" in text) == (T < expected)
                f.wait_until(lambda f=f, posed=posed: posed(f))
                shown = last(f, "SetPositionMessage", "/plane/j1/j2")["position"]
                assert np.allclose(shown, position, atol=1e-6)
                assert "paused at t = 0.6 s" in plain(f.text_containing("classroom-status"))
    finally:
        for f in followers:
            f.close()


def test_followers_see_no_control_and_their_messages_change_nothing(room, presenter):
    p = presenter
    p.set_value("T (s)", 1.7)
    watcher, intruder = follower(room).connect(), follower(room).connect()
    try:
        for f in (watcher, intruder):
            f.wait_until(lambda f=f: "T = 1.7 s" in feasibility(f))
        # The shared session's GUI holds display elements only: nothing a Viser client could update.
        kinds = {e["type"] for e in intruder.gui.values()}
        assert kinds <= {"GuiFolderMessage", "GuiHtmlMessage", "GuiMarkdownMessage", "GuiUplotMessage"}, kinds
        readonly = [plain(t) for t in intruder.texts() if "rp-readonly" in t]  # the values, read-only
        assert "T (s)1.70" in readonly, readonly
        # The intruder tries every element it sees and every presenter control (learned out of band).
        targets = list(intruder.gui) + list(p.gui)
        for uuid in targets:
            for updates in ({"value": 0.3}, {"content": "HACKED"}, {"label": "HACKED"}, {"disabled": False}):
                intruder.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": updates})
        intruder.send({"type": "GuiUpdateMessage", "uuid": p.find("use T = T*"), "updates": {"value": True}})
        time.sleep(1.5)  # give any leak time to arrive
        assert p.value("T (s)") == pytest.approx(1.7)
        for c in (p, watcher, intruder):
            assert "T = 1.7 s" in feasibility(c)
            assert not any("HACKED" in t for t in c.texts())
            assert not any(e["props"].get("label") == "HACKED" for e in c.gui.values())
        assert not intruder.closed.is_set()  # ignored, not crashed
    finally:
        watcher.close()
        intruder.close()


# -- the secret ----------------------------------------------------------------------------------


def test_wrong_or_missing_secret_gets_403_and_nothing_else(room):
    secret = secret_of(room)
    assert len(base64.urlsafe_b64decode(secret + "=" * (-len(secret) % 4))) * 8 >= 128
    near_miss = secret[:-1] + ("A" if secret[-1] != "A" else "B")
    for path in (
        f"/classroom/presenter/{near_miss}/",
        f"/classroom/presenter/{near_miss}/lab/",
        f"/classroom/presenter/{near_miss}",
        "/classroom/presenter/",
        "/classroom/presenter",
        "/classroom/presenter//lab/",
        f"/classroom/presenter/{secret}/lab",  # the socket's path, asked as a page
    ):
        r = httpx.get(room.url + path, follow_redirects=False)
        # The one page that says what to do, the same for every refusal: it tells nothing of the secret.
        assert (r.status_code, r.text) == (403, presenter_refused_page()), path
    for path in (
        f"/classroom/presenter/{near_miss}/lab",
        "/classroom/presenter",
        "/classroom/presenter/x/y/lab",
    ):
        with pytest.raises(InvalidStatus) as refused:
            websockets.sync.client.connect(ws_url(room, path), subprotocols=[SUBPROTOCOL], open_timeout=5)
        assert refused.value.response.status_code in (403, 404), path
        assert refused.value.response.body in (b"", None) or b"presenter" not in refused.value.response.body
    # The right secret opens the page (with the students' QR code) and the lab.
    page = httpx.get(presenter_url(room), follow_redirects=True)
    assert page.status_code == 200 and page.headers["referrer-policy"] == "no-referrer"
    assert str(page.url) == room.url + "/classroom/presenter/"  # the secret left the address
    students = access.students_url(room.url)
    assert students in page.text and access.qr_svg(students) in page.text
    assert secret not in page.text  # the frame's src is relative
    with ViserClient(presenter_url(room) + "lab/") as p:
        p.wait_for_gui("exercise")
    # Nothing a student receives carries the secret, and no log line but the printed URL does.
    assert secret not in httpx.get(room.url + "/classroom/").text
    assert secret not in httpx.get(room.url + "/classroom/status").text
    with follower(room) as f:
        f.wait_until(lambda: f.text_containing("classroom-status"))
        assert not any(secret in t for t in f.texts())
    assert room.log().count(secret) == 1


# -- follow, explore, follow ---------------------------------------------------------------------


def test_a_follower_explores_from_the_presenters_values_and_comes_back(room, presenter):
    p = presenter
    p.set_value("T (s)", 2.4)
    p.set_value("k (m)", 0.55)
    page = httpx.get(room.url + "/classroom/")
    assert page.status_code == 200
    assert "id='follow'" in page.text and "id='explore'" in page.text and "/classroom/follow/" in page.text
    script = httpx.get(room.url + "/static/classroom/students.js")
    assert script.status_code == 200 and "/classroom/explore/" in script.text

    with follower(room) as f:
        f.wait_until(lambda: "T = 2.4 s" in feasibility(f))
    with ViserClient(room.url + "/classroom/explore/") as e:
        e.wait_for_gui("T (s)")  # its own lab, on the presenter's exercise ...
        e.wait_until(
            lambda: e.value("T (s)") == pytest.approx(2.4) and e.value("k (m)") == pytest.approx(0.55)
        )
        assert e.value("exercise") == EX5
        e.set_value("T (s)", 0.3)  # ... where the student's changes stay the student's
        e.wait_until(lambda: "INFEASIBLE" in feasibility(e))
        time.sleep(0.5)
        assert p.value("T (s)") == pytest.approx(2.4)
        assert "INFEASIBLE" not in feasibility(p)
    with follower(room) as f:  # back to following: the presenter's session again
        f.wait_until(lambda: "T = 2.4 s" in feasibility(f))
        assert "INFEASIBLE" not in feasibility(f)


# -- load ----------------------------------------------------------------------------------------


def test_a_flood_of_slider_messages_does_not_slow_the_room(room, presenter):
    """20 followers count frames while one explorer and one follower each send 1000 messages/s."""
    presenter.set_value("T (s)", 2.0)  # playing (the fixture reset it)
    seconds = 4.0
    floods = [(ws_url(room, "/classroom/explore"), "T (s)"), (ws_url(room, "/classroom/follow"), None)]
    # On a thread of its own: another test's browser may own this thread's event loop.
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        job = pool.submit(asyncio.run, swarm(ws_url(room, "/classroom/follow"), 20, 3.0, seconds, floods))
        result = job.result(timeout=60)
    assert result["error_count"] == 0, result["errors"]
    assert result["followers"] == 20
    assert min(result["flood_rates"]) > 500  # the floods really were floods
    # A sanity check on counts, not a timing assertion: the room plays at 30 frames/s.
    assert result["fps_min"] * seconds >= 0.5 * 30 * seconds, result
    assert "Traceback" not in room.log()


@pytest.mark.usefixtures("presenter")  # the lab at Exercise 5's defaults
def test_latest_slider_value_wins_when_a_client_sends_faster_than_its_budget(room):
    with ViserClient(room.url + "/classroom/explore/") as e:
        e.wait_for_gui("T (s)")
        uuid = e.find("T (s)")
        values = np.linspace(0.5, 4.0, 400)
        for v in values:  # far beyond the 60 messages/s budget, in one burst
            e.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": float(v)}})
        final = round(float(values[-1]), 2)
        e.wait_until(lambda: f"T = {final:.4g} s" in feasibility(e))


def test_beyond_the_cap_the_room_is_full_politely_and_the_presenter_still_gets_in():
    server = LiveServer("--classroom", "--host", "127.0.0.1", "--max-connections", "2")
    try:
        with follower(server) as a, ViserClient(server.url + "/classroom/explore/") as b:
            a.wait_until(lambda: a.text_containing("classroom-status"))
            b.wait_for_gui("exercise")
            status = httpx.get(server.url + "/classroom/status").json()
            assert (status["connections"], status["max_connections"]) == (2, 2)
            page = httpx.get(server.url + "/classroom/")
            assert page.status_code == 503 and "The room is full" in page.text
            for path in ("/classroom/follow", "/classroom/explore", "/lab/ex5"):
                with pytest.raises(InvalidStatus) as full:
                    websockets.sync.client.connect(ws_url(server, path), subprotocols=[SUBPROTOCOL])
                assert full.value.response.status_code == 503
                assert b"The room is full" in full.value.response.body
            with ViserClient(presenter_url(server) + "lab/") as p:
                p.wait_for_gui("exercise")
        deadline = time.monotonic() + 10
        while (
            httpx.get(server.url + "/classroom/status").json()["connections"] and time.monotonic() < deadline
        ):
            time.sleep(0.1)
        assert httpx.get(server.url + "/classroom/").status_code == 200  # places free again
    finally:
        server.stop()


# -- addresses, secrets, settings (no network traffic) -------------------------------------------


def test_network_address_is_read_from_the_interfaces_and_only_used_when_asked():
    assert access.bind_host(None, classroom=False) == "127.0.0.1"
    assert access.bind_host("127.0.0.1", classroom=True) == "127.0.0.1"
    found = access.network_address()  # `ip -j addr` of this machine: no packet sent
    assert access.bind_host(None, classroom=True) == (found or "127.0.0.1")
    if found is not None:
        assert not found.startswith("127.") and found.count(".") == 3
    interfaces = json.loads(
        '[{"ifname":"lo","flags":["LOOPBACK","UP"],"addr_info":[{"family":"inet","local":"127.0.0.1","scope":"host"}]},'
        '{"ifname":"wg","flags":["UP"],"addr_info":[{"family":"inet","local":"8.8.4.4","scope":"global"}]},'
        '{"ifname":"down","flags":["BROADCAST"],"addr_info":[{"family":"inet","local":"10.9.9.9","scope":"global"}]},'
        '{"ifname":"eth0","flags":["UP"],"addr_info":[{"family":"inet","local":"192.168.1.20","scope":"global"}]}]'
    )
    assert access.pick_address(interfaces) == "192.168.1.20"  # up, not loopback, private first
    assert access.pick_address(interfaces[:1]) is None
    assert access.url_host("::1") == "[::1]"


def test_secret_is_fresh_long_compared_exactly_and_kept_out_of_repr():
    a, b = access.new_secret(), access.new_secret()
    assert a != b and len(base64.urlsafe_b64decode(a + "=" * (-len(a) % 4))) >= 16
    assert access.is_presenter(a, a)
    for wrong in (b, a[:-1], a + "x", "", None, a.upper() if a.upper() != a else a.lower()):
        assert not access.is_presenter(wrong, a)
    assert not access.is_presenter("", "")
    assert a not in repr(Settings(classroom=True, classroom_secret=a))


def test_every_exercise_the_presenter_opens_is_mirrored(room, presenter):
    from app.lab.session import PANELS

    control = {1: "q̈1 (rad/s²)", 2: "k (m)", 3: "c (kg m²/s)", 4: "Kd (N/m)", 5: "τmax,1 (N m)"}
    with follower(room) as f:
        for number in (1, 2, 3, 4, 5):
            title = PANELS[number].title
            presenter.set_value("exercise", title)
            f.wait_until(lambda title=title: title in f.text_containing("classroom-status"))
            f.wait_until(
                lambda n=number: any(control[n] in plain(t) for t in f.texts() if "rp-readonly" in t)
            )
            others = [c for m, c in control.items() if m != number and c not in ("k (m)",)]
            assert not any(c in plain(t) for t in f.texts() if "rp-readonly" in t for c in others)
    assert "Traceback" not in room.log()
