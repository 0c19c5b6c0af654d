"""The classroom itself: the shared session, the servers around it, the thread that keeps it in step."""

import contextlib
import html
import io
import logging
import threading
import time

from app.lab import internal, quiet_viser_server
from app.lab.classroom.bus import Bus, RedisBus, SharedGate
from app.lab.classroom.hub import Hub
from app.lab.classroom.mirror import BroadcastClient, LatestWorker
from app.lab.classroom.state import clean_snapshot
from app.lab.controls import fmt
from app.lab.proxy import gate
from app.lab.session import PANELS, Session
from app.settings import Settings

log = logging.getLogger("rplab.classroom")

TICK_HZ = 30.0
RESYNC_S = 0.15  # s of drift between the shared clock and the presenter's before it jumps
CHART_PERIOD = 1.0  # s between the followers' chart time marks (a mark resends the chart: ~10 KB)
ALL = tuple(PANELS)

# The play and pause signs drawn, not typed: U+23F8 (pause) is in none of the fonts a classroom PC
# may have (it showed as an empty box); an inline SVG in the text's colour needs no font.
_ICON = (
    "<svg aria-hidden='true' width='0.8em' height='0.8em' viewBox='0 0 10 10' fill='currentColor' "
    "style='vertical-align:-0.05em;margin-right:0.3em'>{}</svg>"
)
PLAY_ICON = _ICON.format("<path d='M1.5 0.5 9.5 5 1.5 9.5z'/>")
PAUSE_ICON = _ICON.format(
    "<rect x='1.5' y='0.5' width='2.5' height='9'/><rect x='6' y='0.5' width='2.5' height='9'/>"
)


def controls_of(snap: dict) -> tuple:
    """What a change of needs a recomputation of the shared session: all but the clock."""
    player = dict(snap.get("player") or {})
    player.pop("t", None)
    return (
        snap.get("exercise"),
        tuple(sorted((snap.get("values") or {}).items())),
        tuple(sorted(player.items())),
    )


class Classroom:
    """The shared session, the servers around it and the thread that keeps it in step."""

    def __init__(self, lab, settings: Settings, bus: Bus | None = None):
        if not settings.classroom_secret:
            raise ValueError("classroom mode needs the presenter's secret (Settings.classroom_secret)")
        self.lab = lab
        self.secret = settings.classroom_secret
        self.settings = settings
        self.bus = bus or Bus()
        self._presenter: Session | None = None
        self._since = 0.0
        self.room = quiet_viser_server()
        self.room.gui.configure_theme(control_layout="fixed", control_width="large", show_logo=False)
        self._hub_client = None

        @self.room.on_client_connect
        def _connected(client) -> None:
            # Only the hub introduces itself (replays never do); a direct connection is refused.
            if internal.admitted(self.room, client.client_id):
                self._hub_client = client

        self.status = self.room.gui.add_html(self._status_html(None, False))
        self._broadcast = BroadcastClient(self.room, lambda: self._hub_client)
        self.shared = Session(self._broadcast, ALL)
        self.shared.build()
        self._tidy()
        lab.add_server("present", ALL, seed=self.snapshot)
        lab.add_server("explore", ALL, seed=self.snapshot)
        self.hub = Hub(self.room.get_port())
        self._worker = LatestWorker("rplab-classroom-worker")
        self._applied: tuple | None = None
        self._shown_t: float | None = None
        self._status_key: tuple | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rplab-classroom-sync", daemon=True)
        self._thread.start()

    # -- state
    def snapshot(self) -> dict | None:
        """The shared session's exercise, control values and clock (seeds new presenter/explore tabs)."""
        return self.shared.snapshot()

    def presenter(self) -> Session | None:
        """The presenter's tab that drives: the most recently connected one."""
        sessions = self.lab.sessions_of("present")
        return sessions[-1] if sessions else None

    def local_counts(self) -> dict[str, int]:
        """Followers, explorers and presenters of this worker."""
        return {
            **self.hub.counts(),
            "explorers": len(self.lab.sessions_of("explore")),
            "presenters": len(self.lab.sessions_of("present")),
        }

    def counts(self) -> dict[str, int]:
        """Followers, explorers and presenters of the whole course (every worker on the bus)."""
        return self.bus.totals()[0]

    # -- keeping in step
    def _run(self) -> None:
        period = 1.0 / TICK_HZ
        last = next_tick = time.monotonic()
        while not self._stop.wait(max(0.0, next_tick - time.monotonic())):
            now = time.monotonic()
            next_tick = max(next_tick + period, now - period)  # a fixed 30 Hz grid; never a burst
            dt, last = min(now - last, 0.25), now
            try:
                self._sync(dt)
            except Exception:  # the room must keep running whatever one update did
                log.exception("classroom sync failed")

    def _sync(self, dt: float) -> None:
        self._publish_presenter()
        snap = self.bus.driving()
        if snap is None:
            self.shared.tick(dt)  # no presenter (or no bus): the shared session plays on
            self._show_status(self.shared.snapshot(), presenter=False)
            return
        controls = controls_of(snap)
        if controls != self._applied:
            self._applied = controls
            self._worker.submit(lambda: self._apply(snap))
        self._follow_clock(snap.get("player") or {}, dt)
        self._show_status(snap, presenter=True)

    def _publish_presenter(self) -> None:
        """This worker's presenter tab, if any, onto the bus (which every worker's room follows)."""
        presenter = self.presenter()
        if presenter is not self._presenter:
            self._presenter, self._since = presenter, time.time()  # the latest presenter drives
        snap = clean_snapshot(presenter.snapshot()) if presenter is not None else None
        if snap is not None:
            self.bus.publish(self._since, snap)

    def _follow_clock(self, player: dict, dt: float) -> None:
        """Pose the shared session at the presenter's time, on this thread's steady 30 Hz grid.

        While both play, the shared session runs its own clock (so followers get a frame every tick
        even when the presenter's ticker beats against this one) and jumps to the presenter's time
        when the two differ by more than RESYNC_S (a seek, a change of speed, a loop).
        """
        t = player.get("t")
        if not isinstance(t, int | float):
            return
        own = self.shared.player
        if player.get("playing") and own is not None and own.playing:
            self.shared.tick(dt)
            if abs(own.t - t) > RESYNC_S:
                self.shared.show_at(float(t))
        elif t != self._shown_t:
            self.shared.show_at(float(t))
        self._shown_t = t

    def _apply(self, snap: dict) -> None:
        """Take over the presenter's exercise and controls (on the worker: recomputing may take a while)."""
        self.shared.restore(snap)
        self._tidy()

    def _tidy(self) -> None:
        """Drop the folders only shadows went into; slow the followers' chart marks."""
        self._broadcast.gui.prune_empty_folders()
        folder = self.shared.folder
        for chart in folder.charts if folder is not None else ():
            chart.MARK_PERIOD = CHART_PERIOD

    def _show_status(self, snap: dict | None, presenter: bool) -> None:
        player = (snap or {}).get("player") or {}
        playing = bool(player.get("playing"))
        key = (
            (snap or {}).get("exercise"),
            presenter,
            self.bus.connected,
            playing,
            player.get("speed"),
            player.get("loop"),
            None if playing else round(float(player.get("t", 0.0)), 2),
        )
        if key != self._status_key:
            self._status_key = key
            self.status.content = self._status_html(snap, presenter, self.bus.connected)

    @staticmethod
    def _status_html(snap: dict | None, presenter: bool, connected: bool = True) -> str:
        """The followers' status line; every value in it comes validated and escaped."""
        if not connected:
            who = "Reconnecting to the classroom … the lesson plays on here meanwhile"
        elif presenter:
            who = "Following the presenter"
        else:
            who = "The presenter is away: the lesson plays on"
        parts = [f"<b>{who}</b>"]
        snap = clean_snapshot(snap)
        if snap:
            parts.append(html.escape(PANELS[snap["exercise"]].title, quote=False))
            player = snap.get("player")
            if player:
                if player["playing"]:
                    loop = " · loop" if player["loop"] else ""
                    parts.append(PLAY_ICON + html.escape(f"playing at {player['speed']}{loop}", quote=False))
                else:
                    parts.append(
                        PAUSE_ICON + html.escape(f"paused at t = {fmt(player['t'], 's')}", quote=False)
                    )
        return (
            "<div id='classroom-status' style='background:#e7f5ff;border:1px solid #74c0fc;color:#1864ab;"
            "padding:6px 8px;border-radius:4px;font-size:0.85em'>" + " · ".join(parts) + "</div>"
        )

    def stop(self) -> None:
        """Stop the sync thread, the worker, the bus and the room server (idempotent)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._worker.stop()
        self.bus.close()
        self.shared.close()
        with contextlib.redirect_stdout(io.StringIO()):
            self.room.stop()


def start_classroom(app, lab, settings: Settings) -> Classroom:
    """Wrap the running lab in a classroom; with settings.redis_url, one classroom for every worker."""
    if settings.redis_url:
        bus = RedisBus(settings.redis_url, settings.classroom_secret, settings.redis_password)
    else:
        bus = Bus()
    classroom = Classroom(lab, settings, bus)
    local = gate(app)
    bus.reporter = lambda: (classroom.local_counts(), local.count)
    if bus.shared:
        app.state.gate = SharedGate(local, bus)  # the cap and the count hold for the whole course
    return classroom
