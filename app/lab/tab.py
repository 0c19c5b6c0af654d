"""One browser tab's lab, whatever it shows: created on connect, released on disconnect.

Every lab type (the exam's exercises, any described robot) is a Tab that writes only its folders: the
tab owns the lock, the life (build, close), the player, the recompute loop, the status line that
refuses a setting, and the tick that poses the robot while playing.

Viser runs sync callbacks concurrently on a thread pool, so every tab guards its state with one
re-entrant lock and a `closed` flag: once closed, nothing touches its handles (writes would only
warn). A dragged slider fires many callbacks; they only mark the tab dirty, and whichever callback
finds no recomputation running becomes the tab's single worker and recomputes until the tab is
clean again, always from the controls' latest values (app.lab.recompute). The solvers run outside
the lock, so the animation keeps ticking; their result is shown under it.
"""

import html
import logging
import threading
from typing import Protocol

import viser

from app.errors import NoSolutionError, ParameterError
from app.lab.controls import Player, fit_panel
from app.lab.recompute import Coalesced

log = logging.getLogger("rplab.lab")

EXPECTED_ERRORS = (NoSolutionError, ParameterError)


def warning(message: str) -> str:
    """A plain message in a lab's panel, as HTML."""
    return (
        "<div role='status' style='background:#fff3cd;color:#664d03;border:1px solid #e0c36a;"
        f"padding:6px 8px;border-radius:4px;font-size:0.85em'>⚠ {html.escape(message, quote=False)}</div>"
    )


class StatusLine:
    """A panel's status line: hidden, or a warning (the last valid result stays on screen beside it)."""

    def __init__(self, gui: viser.GuiApi):
        self.handle = gui.add_html("", visible=False)

    def show(self, message: str | None) -> None:
        """Show `message` as a warning; None hides the line."""
        if message is None:
            if self.handle.visible:
                self.handle.visible = False
            return
        self.handle.content = warning(message)
        self.handle.visible = True


class Recomputed(Protocol):
    """What the recompute loop serves: the solvers' call and the status line that refuses a setting."""

    status: StatusLine

    def compute(self) -> object: ...


class Tab(Coalesced):
    """The lab of one connected client: a lab type defines its folders, its computation and its pose."""

    def __init__(self, client: viser.ClientHandle):
        self.client = client
        self.lock = threading.RLock()
        self.closed = False
        Coalesced.__init__(self)
        self.player: Player | None = None
        self.folders: list = []  # folders that play motions of their own: tick(dt), stop(), playbacks
        self._was_playing: dict[int, bool] = {}  # each player's state at the last tick (0: the tab's)

    # -- what a lab type defines
    def _build(self, seed: dict | None) -> bool:
        """The scene and GUI (under the lock, recomputation suspended); False if there is nothing to show."""
        raise NotImplementedError

    def recomputed(self) -> Recomputed | None:
        """What the recompute loop serves now (None: nothing); a result for another one is stale."""
        raise NotImplementedError

    def apply(self, result) -> str | None:
        """Show a computed result (under the lock); a warning to show beside it, or None."""
        raise NotImplementedError

    def motion(self) -> object | None:
        """The tab's played motion, None before one was computed."""
        raise NotImplementedError

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot at time t of the tab's motion (under the lock)."""
        raise NotImplementedError

    def frame_camera(self) -> None:
        """Put the robot in view."""
        raise NotImplementedError

    def _defaults(self) -> None:
        """Every control back to its default (under the lock, recomputation suspended)."""
        raise NotImplementedError

    # -- the life: built on connect, closed on disconnect
    def build(self, seed: dict | None = None) -> None:
        """Create this tab's scene and GUI (on connect), from `seed` (a snapshot) if given; compute once.

        Building and seeding happen under one hold of the lock, so a control the browser moves
        meanwhile is applied after the seed, not overwritten by it. A tab that already left is skipped.
        """
        with self.lock:
            if self.closed:
                return
            with self.suspended():
                if not self._build(seed):
                    return
            self.frame_camera()
            fit_panel(self.client)  # the 3D view keeps most of the frame
        self.request_recompute()

    def close(self) -> None:
        """The client left: stop touching its handles; the folders' solves end at their next step, unseen."""
        with self.lock:
            self.closed = True
            self.player = None
            for folder in self.folders:
                folder.stop()

    def add_player(self, gui: viser.GuiApi) -> Player:
        """The tab's player: play, pause, scrub, speed and loop over the tab's motion."""
        self.player = Player(gui, self.lock, self._seek)
        return self.player

    def add_reset(self, gui: viser.GuiApi) -> None:
        """The button that puts every control back to its default."""
        gui.add_button("Reset to defaults", icon=viser.Icon.REFRESH).on_click(lambda _e: self.reset())

    def reset(self) -> None:
        """Every control back to its default, the motion at t = 0, then one recomputation."""
        with self.lock:
            if self.closed:
                return
            with self.suspended():
                self._defaults()
                if self.player is not None:
                    self.player.t = 0.0
        self.request_recompute()

    # -- recomputation, coalesced (latest value wins)
    def _recompute_once(self) -> None:
        target = self.recomputed()
        if target is None:
            return
        result, refusal = None, None
        try:
            result = target.compute()  # solvers only; outside the lock so animation keeps ticking
        except EXPECTED_ERRORS as e:
            refusal = str(e)
        except Exception as e:  # a bug must not crash the tab: say so in the panel and log it
            log.exception("lab recomputation failed")
            refusal = f"This setting could not be computed ({type(e).__name__}: {e})."
        with self.lock:
            if self.closed or target is not self.recomputed():
                return
            if refusal is not None:
                target.status.show(refusal)
                return
            target.status.show(self.apply(result))
        # Sent now rather than in Viser's next 1/60 s window: the user is waiting for this readout.
        self.client.flush()

    # -- animation
    def _seek(self, t: float) -> None:
        if not self.closed and self.motion() is not None:
            self.show(t, force=True)

    def playbacks(self) -> list:
        """The folders' players of their own motions."""
        return [p for folder in self.folders for p in folder.playbacks]

    def folder_playing(self) -> bool:
        """True while a folder's motion plays (it holds the robot)."""
        return any(p.playing for p in self.playbacks())

    def _one_player_at_a_time(self) -> None:
        """The player started since the last tick pauses the others: they all pose the same robot."""
        if self.player is None:
            return
        players = [self.player, *(p.player for p in self.playbacks())]
        playing = [p.playing for p in players]
        if sum(playing) > 1:
            started = [i for i, now in enumerate(playing) if now and not self._was_playing.get(i, False)]
            keep = started[-1] if started else playing.index(True)
            for i, p in enumerate(players):
                if playing[i] and i != keep:
                    p.toggle()
        self._was_playing = {i: p.playing for i, p in enumerate(players)}

    def _held_to_pose(self) -> bool:
        """Take the lock if it is free (never waits) and there is a motion to pose; False: not taken."""
        if not self.lock.acquire(blocking=False):
            return False
        if self.closed or self.player is None or self.motion() is None:
            self.lock.release()
            return False
        return True

    def tick(self, dt: float) -> None:
        """Advance this tab's motion (or a folder's) by dt seconds; skipped if the tab is busy (never blocks)."""
        if not self._held_to_pose():
            return
        try:
            if self.folders:  # only then is there another player to pause
                self._one_player_at_a_time()
            assert self.player is not None  # held to pose: there is one
            if self.player.advance(dt):
                self.show(self.player.t)
            for folder in self.folders:
                folder.tick(dt)
        finally:
            self.lock.release()

    def show_at(self, t: float) -> None:
        """Pose this tab at time t of another clock (classroom followers); never blocks."""
        if not self._held_to_pose():
            return
        try:
            assert self.player is not None  # held to pose: there is one
            self.player.t = t
            self.show(t)
        finally:
            self.lock.release()
