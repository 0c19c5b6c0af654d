"""The Viser 3D lab: one small Viser server per lab (all five exercises, or one), one session per tab.

Users never see these servers' ports: FastAPI serves Viser's client under ``/lab/`` and proxies the
websocket (``app.lab.routes``), and the servers refuse anyone else (``app.lab.internal``). One
animation thread ticks every playing tab at about 30 Hz. The lab knows nothing of classroom mode:
the classroom (``app.lab.classroom``) composes labs through ``add_server`` and its ``seed`` hook.
"""

import asyncio
import contextlib
import io
import logging
import threading
import time
import warnings
from collections.abc import Callable, Iterator

import viser

from app.lab import internal, viser_threads
from app.lab.robot_panel import RobotLab
from app.lab.session import PANELS, Session
from app.lab.tab import Tab
from app.settings import Settings

log = logging.getLogger("rplab.lab")
viser_threads.install()  # before any server: its buffers are made with it

# The labs served: path name -> exercises it offers. "all" is /lab/, "ex4" is /lab/ex4/.
LABS: dict[str, tuple[int, ...]] = {"all": tuple(PANELS), **{f"ex{n}": (n,) for n in PANELS}}
ROBOT_LAB = (
    "robot"  # any described robot: /lab/robot/<preset>/, /lab/robot/d/<token>/ (app.services.lab_address)
)
TICK_HZ = 30.0
# Collapsible, medium panel: the 3D view keeps most of the frame. The brand colour is the page's
# accent, dark enough for white button text (8:1; Viser's default blue is 3.5:1).
THEME = {
    "control_layout": "collapsible",
    "control_width": "medium",
    "show_logo": False,
    "show_share_button": False,
    "brand_color": (11, 79, 138),
}


class Lab:
    """The running lab: Viser servers by name, the sessions of connected tabs, the animation thread."""

    def __init__(self, settings: Settings):
        self.settings = settings
        self._lock = threading.Lock()
        self.sessions: dict[tuple[str, int], Tab] = {}
        self._departed: set[tuple[str, int]] = set()
        self.servers: dict[str, viser.ViserServer] = {}
        self._seeds: dict[str, Callable[[], dict | None]] = {}
        self._stop = threading.Event()
        for name, exercises in LABS.items():
            self.add_server(name, exercises)
        self.add_server(ROBOT_LAB, (), session=_robot_lab)
        self._ticker = threading.Thread(target=self._run_ticker, name="rplab-lab-ticker", daemon=True)
        self._ticker.start()

    def add_server(
        self,
        name: str,
        exercises: tuple[int, ...],
        seed: Callable[[], dict | None] | None = None,
        session: Callable[[viser.ViserServer, viser.ClientHandle], Tab] | None = None,
    ) -> viser.ViserServer:
        """Start one more lab server; each new tab on it starts from seed() when given (classroom mode).

        `session` makes a new tab's session (default: the exam's exercises `exercises`).
        """
        port = self.settings.lab_port + len(self.servers) if self.settings.lab_port else 0
        server = quiet_viser_server(port)
        server.gui.configure_theme(**THEME)
        if seed is not None:
            self._seeds[name] = seed
        self._wire(server, name, session or (lambda _server, client: Session(client, exercises)))
        self.servers[name] = server
        return server

    def _wire(self, server: viser.ViserServer, name: str, make_session: Callable) -> None:
        @server.on_client_connect
        def _connected(client: viser.ClientHandle) -> None:
            if not internal.admitted(server, client.client_id):
                return  # a direct connection to the internal port: no session, ever
            key = (name, client.client_id)
            session = make_session(server, client)
            seed = self._seeds.get(name)
            session.build(seed() if seed is not None else None)
            # Registered once built and seeded, so no one reads a half-made tab. Connect and disconnect
            # callbacks run concurrently on the pool: the tab may be gone already.
            with self._lock:
                gone = key in self._departed or self._stop.is_set()
                if gone:
                    self._departed.discard(key)
                else:
                    self.sessions[key] = session
            if gone:
                session.close()

        @server.on_client_disconnect
        def _disconnected(client: viser.ClientHandle) -> None:
            key = (name, client.client_id)
            with self._lock:
                session = self.sessions.pop(key, None)
                if session is None:
                    self._departed.add(key)
            if session is not None:
                session.close()

    def port(self, name: str) -> int:
        """The internal port of lab `name` (for the websocket proxy only)."""
        return self.servers[name].get_port()

    def session_count(self) -> int:
        with self._lock:
            return len(self.sessions)

    def sessions_of(self, name: str) -> list[Session]:
        """The live sessions of lab `name`, oldest first."""
        with self._lock:
            return [session for (lab, _), session in self.sessions.items() if lab == name]

    def _run_ticker(self) -> None:
        period = 1.0 / TICK_HZ
        last = time.monotonic()
        next_tick = last + period
        # Ticks keep to a fixed schedule (waiting `period` after the work would run slower than 30 Hz
        # with many tabs); after a slow tick the schedule restarts rather than queueing catch-up ticks.
        while not self._stop.wait(max(0.0, next_tick - time.monotonic())):
            now = time.monotonic()
            next_tick = max(next_tick + period, now)
            dt, last = min(now - last, 0.25), now
            with self._lock:
                sessions = list(self.sessions.values())
            for session in sessions:
                try:
                    session.tick(dt)
                except Exception:  # one tab's bug must not stop every tab's animation
                    log.exception("lab animation tick failed")

    def stop(self) -> None:
        """Stop the animation thread and every Viser server (idempotent)."""
        self._stop.set()
        if self._ticker.is_alive() and self._ticker is not threading.current_thread():
            self._ticker.join(timeout=2.0)
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for session in sessions:
            session.close()
        for server in self.servers.values():
            with contextlib.redirect_stdout(io.StringIO()):
                server.stop()


def _robot_lab(server: viser.ViserServer, client: viser.ClientHandle) -> RobotLab:
    """A tab of the robot lab: its robot is named by the path its relay connected with."""
    return RobotLab(client, internal.connection_path(server, client.client_id))


def quiet_viser_server(port: int = 0) -> viser.ViserServer:
    """A Viser server on 127.0.0.1, its banner out of the log, admitting only this process's relays."""
    with contextlib.redirect_stdout(io.StringIO()), uvloop_policy():
        return internal.guard(viser.ViserServer(host="127.0.0.1", port=port, verbose=False))


@contextlib.contextmanager
def uvloop_policy() -> Iterator[None]:
    """uvloop's event-loop policy while a Viser server starts: its thread's loop is then uvloop's.

    Every pose or readout the animation thread sets wakes that loop; asyncio's loop answers each
    wake-up with a write to its self-pipe (a system call per message, a third of the ticker's time
    with 50 tabs), where uvloop folds wake-ups that arrive before the loop runs into one.
    """
    try:
        import uvloop
    except ImportError:  # Windows: plain asyncio
        yield
        return
    previous = asyncio.get_event_loop_policy()
    asyncio.set_event_loop_policy(uvloop.EventLoopPolicy())
    try:
        yield
    finally:
        asyncio.set_event_loop_policy(previous)


def start_lab(settings: Settings) -> Lab:
    """Start the lab's Viser servers on 127.0.0.1 (free ports unless settings.lab_port is given)."""
    # A tab can close between a tick's look-up and its write; Viser then drops the message and warns.
    # That race is expected (sessions are released on the disconnect callback right after), not a fault.
    warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning)
    return Lab(settings)
