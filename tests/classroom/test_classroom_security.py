"""Classroom mode against an attacker on the same machine or the same Wi-Fi.

Real `rplab serve --classroom` processes; the attacks are real websockets and HTTP requests.
"""

import re
import subprocess
import time
from pathlib import Path

import httpx
import msgspec
import pytest
import websockets.sync.client
from websockets.exceptions import ConnectionClosed, InvalidStatus

from app.lab.wire import CAMERA, SUBPROTOCOL
from tests.classroom.test_classroom import EX5, follower, plain, presenter_url, secret_of
from tests.conftest import LiveServer
from tests.viser_client import ViserClient

INJECTION = "<img src=x onerror=alert(1)>"


def listening_ports(pid: int) -> set[int]:
    """TCP ports this process listens on, read from /proc (its sockets' inodes in /proc/net/tcp)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = fd.readlink().as_posix()
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


@pytest.fixture(scope="module")
def room():
    server = LiveServer("--classroom", "--host", "127.0.0.1")
    yield server
    server.stop()


def test_a_local_process_cannot_drive_the_shared_session_through_an_internal_port(room):
    internal = listening_ports(room.process.pid) - {room.port}
    assert len(internal) >= 9, internal  # six labs, present, explore, room
    with ViserClient(presenter_url(room) + "lab/") as p, follower(room) as f:
        p.wait_for_gui("exercise")
        f.wait_until(lambda: f.text_containing("classroom-status"))
        for port in sorted(internal):
            with websockets.sync.client.connect(
                f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=5
            ) as intruder:
                # sends until the server hangs up: the loop is the one statement that raises
                with pytest.raises(ConnectionClosed) as closed:  # noqa: PT012
                    intruder.send(msgspec.msgpack.encode(CAMERA))
                    while True:  # whatever it would say, the server hangs up first
                        intruder.send(
                            msgspec.msgpack.encode(
                                {"type": "GuiUpdateMessage", "uuid": "x", "updates": {"value": 1}}
                            )
                        )
                        intruder.recv(timeout=5)
                assert closed.value.rcvd is not None and closed.value.rcvd.code == 1008, port
        # Still one presenter (ours), and the intruders never became lab sessions anywhere.
        status = room.get("/classroom/status").json()
        assert status["presenters"] == 1 and status["explorers"] == 0, status
        assert "following" in plain(f.text_containing("classroom-status")).lower()
    assert "Traceback" not in room.log()


def test_an_option_outside_the_list_is_refused_and_nothing_unescaped_reaches_a_follower(room):
    with ViserClient(presenter_url(room) + "lab/") as p, follower(room) as f:
        p.wait_for_gui("exercise")
        p.set_value("exercise", EX5)
        p.wait_for_gui("speed")
        f.wait_until(lambda: "Ex. 5" in f.text_containing("classroom-status"))
        p.set_value("speed", INJECTION)  # a dropdown value no option has, sent as a browser would
        p.set_value("exercise", INJECTION)
        time.sleep(1.0)  # several sync ticks
        status = f.wait_until(
            lambda: (s := f.text_containing("classroom-status")) and "playing at" in s and s
        )
        assert "playing at 1×" in status  # an unknown speed is shown, and played, as 1×
        assert not any("<img" in t for t in f.texts())
        p.set_value("speed", "2×")
        f.wait_until(lambda: "playing at 2×" in f.text_containing("classroom-status"))
    assert "Traceback" not in room.log()


def test_the_presenters_secret_leaves_the_address_bar_for_an_http_only_cookie(room):
    secret = secret_of(room)
    login = httpx.get(presenter_url(room), follow_redirects=False)
    assert login.status_code == 303 and login.headers["location"] == "/classroom/presenter/"
    cookie = login.headers["set-cookie"]
    assert cookie.startswith(f"rplab_presenter={secret};")
    for attribute in ("HttpOnly", "Path=/classroom/presenter", "SameSite=strict"):
        assert attribute.lower() in cookie.lower(), cookie
    assert "secure" not in cookie.lower()  # plain HTTP here: a Secure cookie would never come back
    assert login.headers["cache-control"] == "no-store"
    jar = {"rplab_presenter": secret}
    page = httpx.get(room.url + "/classroom/presenter/", cookies=jar)
    assert page.status_code == 200 and secret not in page.text and "src='lab/'" in page.text
    assert httpx.get(room.url + "/classroom/presenter/lab/", cookies=jar).status_code == 200
    for wrong in ({}, {"rplab_presenter": secret[:-1]}, {"rplab_presenter": ""}):
        assert httpx.get(room.url + "/classroom/presenter/", cookies=wrong).status_code == 403
        assert httpx.get(room.url + "/classroom/presenter/lab/", cookies=wrong).status_code == 403
    with ViserClient(
        room.url + "/classroom/presenter/lab/", headers={"Cookie": f"rplab_presenter={secret}"}
    ) as p:
        p.wait_for_gui("exercise")
    ws = room.url.replace("http", "ws") + "/classroom/presenter/lab"
    for headers in (None, {"Cookie": "rplab_presenter=nope"}):
        with pytest.raises(InvalidStatus) as refused:
            websockets.sync.client.connect(ws, subprotocols=[SUBPROTOCOL], additional_headers=headers)
        assert refused.value.response.status_code == 403


@pytest.fixture(scope="module")
def certificate(tmp_path_factory) -> tuple[Path, Path]:
    """A self-signed certificate for 127.0.0.1, made as the README tells a lecturer to."""
    folder = tmp_path_factory.mktemp("tls")
    cert, key = folder / "cert.pem", folder / "key.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-keyout", str(key)]
        + ["-out", str(cert), "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True,
        capture_output=True,
    )
    return cert, key


def test_serve_with_certfile_and_keyfile_speaks_https_only(certificate):
    cert, key = certificate
    server = LiveServer(
        "--classroom", "--host", "127.0.0.1", "--certfile", str(cert), "--keyfile", str(key), ca=cert
    )
    try:
        assert server.get("/api/health").json() == {"status": "ok"}
        url = presenter_url(server)
        assert url.startswith(f"https://127.0.0.1:{server.port}/classroom/presenter/")
        assert re.search(r"Students open\s+https://", server.log())
        login = httpx.get(url, verify=server.ssl_context(), follow_redirects=False, timeout=30)
        assert "secure" in login.headers["set-cookie"].lower()  # the cookie never travels in clear
        with pytest.raises(httpx.HTTPError):  # nothing answers in clear text on that port
            httpx.get(f"http://127.0.0.1:{server.port}/api/health", timeout=3)
        with ViserClient(
            server.url + "/lab/ex5/", ssl=server.ssl_context()
        ) as tab:  # the lab's websocket: wss://
            tab.wait_for_gui("T (s)")
    finally:
        server.stop()


def test_serve_refuses_half_a_certificate(certificate):
    cert, _ = certificate
    out = subprocess.run(
        [*LiveServer.command(), "--certfile", str(cert)], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 2 and "both --certfile and --keyfile" in out.stderr
