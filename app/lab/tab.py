"""One browser tab's lab, whatever it shows: created on connect, released on disconnect.

Every lab type (the exam's exercises, any described robot) is a Tab that writes only its folders
(`Folder`, its exercise parts) and where they go: the tab owns the lock, the life (build, close), the
player, the recompute loop, the status line that refuses a setting, the tick that poses the robot
while playing, the reset and the snapshot of its controls.

Viser runs sync callbacks concurrently on a thread pool, so every tab guards its state with one
re-entrant lock and a `closed` flag: once closed, nothing touches its handles (writes would only
warn). A dragged slider fires many callbacks; they only mark their folder stale and the tab dirty,
and whichever callback finds no recomputation running becomes the tab's single worker and
recomputes the stale folders until the tab is clean again, always from the controls' latest values
(app.lab.recompute). The solvers run outside the lock, so the animation keeps ticking; their
result is shown under it.
"""

import html
import logging
import threading
from collections.abc import Iterable, Sequence

import viser

from app.errors import NoSolutionError, ParameterError
from app.lab.controls import Player, Slider, fit_panel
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


class Folder:
    """An exercise part of a lab tab, the one way to write one: its controls, computation and pose.

    A folder is built by its constructor (tab, gui) into the GUI container current there, under the
    tab's lock. One that `computes` has a status line; its controls call `tab.request_recompute(self)`
    (its `slider`s do), and the tab's loop calls `compute()` outside the lock and `apply()` under it.
    The tab's player plays the first folder's `motion`; a folder may play motions of its own
    (`playbacks`, advanced by `tick`). A folder may hold others (`parts`, its sub-folders in the
    panel): the tab stops, ticks, resets and snapshots every folder of that tree, each on its own.
    Every method but `compute` runs under the tab's lock.
    """

    title: str = ""  # what it is called in the panel (the exam lab's chooser lists these)
    computes: bool = False  # recomputed by the tab's loop whenever its controls move
    status: StatusLine | None = None  # where a refused setting is said (a folder that computes)
    motion: object | None = None  # what the tab's player plays; None: nothing (yet)
    playbacks: Sequence = ()  # motions it plays with players of its own, set by its constructor
    sliders: Sequence[Slider] = ()  # the controls that the tab's reset and snapshots go through
    parts: Sequence["Folder"] = ()  # its sub-folders, in the panel's order, set by its constructor

    def __init__(self, tab: "Tab", gui: viser.GuiApi):
        self.tab, self.gui = tab, gui
        self.sliders: list[Slider] = []
        if self.computes:
            self.status = StatusLine(gui)  # first: a refusal is read before the controls
        self.build()

    def build(self) -> None:
        """Add the folder's controls, readouts and charts to its GUI container."""
        raise NotImplementedError

    def slider(self, label: str, lo: float, hi: float, step: float, default: float) -> Slider:
        """A slider of this folder: moving it recomputes the folder."""
        s = Slider(self.gui, label, lo, hi, step, default, lambda: self.tab.request_recompute(self))
        self.sliders.append(s)
        return s

    def compute(self) -> object:
        """Read the controls and call the solvers (no lock held); may raise NoSolutionError or ParameterError."""
        raise NotImplementedError  # asked of a folder that computes only

    def apply(self, result) -> str | None:
        """Show a computed result; a warning to show beside it, or None."""
        raise NotImplementedError

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot at time t of the folder's motion (force: every readout now, not paced)."""

    def tick(self, dt: float) -> None:
        """Advance the folder's own played motions (its playbacks) by dt seconds."""
        for playback in self.playbacks:
            playback.tick(dt)

    def posed(self) -> None:
        """Every played motion has ticked: hide what the folder drew for a pose the robot has left."""

    def clear(self) -> None:
        """Its own inputs back to their defaults and no answer shown (a reset button's, its own or a parent's)."""

    def defaults(self) -> None:
        """Its controls back to their defaults (the tab's reset, recomputation suspended)."""
        for s in self.sliders:
            s.reset()

    def values(self) -> dict[str, float | bool | str]:
        """Every control's current value by its label (classroom mirroring and seeding)."""
        return {s.handle.label: s.read() for s in self.sliders}

    def load(self, values: dict) -> None:
        """Set the controls named in `values` (clamped to their ranges; unknown labels ignored)."""
        for s in self.sliders:
            value = values.get(s.handle.label)
            if isinstance(value, int | float) and not isinstance(value, bool):
                s.set(value)

    def stop(self) -> None:
        """The tab is closing: end the folder's solves at their next step, unseen."""

    def remove(self) -> None:
        """The folder leaves a tab that stays: remove the scene nodes only it added."""


def tree(folders: Iterable[Folder]) -> list[Folder]:
    """The folders and their parts, each before its parts, in the panel's order."""
    return [f for folder in folders for f in (folder, *tree(folder.parts))]


class Tab(Coalesced):
    """The lab of one connected client: a lab type builds its scene and its folders."""

    def __init__(self, client: viser.ClientHandle):
        self.client = client
        self.lock = threading.RLock()
        self.closed = False
        Coalesced.__init__(self)
        self.player: Player | None = None
        self.folders = []
        self._stale_lock = threading.Lock()  # guards the two below only
        self._stale: set[Folder] = set()  # folders whose controls moved since their last compute
        self._all_stale = False  # every folder that computes (a build, a reset, a restore)
        self._was_playing: dict[int, bool] = {}  # each player's state at the last tick (0: the tab's)

    @property
    def folders(self) -> list[Folder]:
        """The tab's folders, in the panel's order (their parts are in `tree`)."""
        return self._folders

    @folders.setter
    def folders(self, folders: Sequence[Folder]) -> None:
        self._folders = list(folders)
        self._tree = tree(self._folders)
        # Kept with the folders so that a tick scans no folder with nothing of its own to play.
        self._playing_folders = [folder for folder in self._tree if folder.playbacks]

    # -- what a lab type defines
    def _build(self, seed: dict | None) -> bool:
        """The scene, GUI and folders (under the lock, recomputation suspended); False: nothing to show.

        The tab then loads `seed` into them.
        """
        raise NotImplementedError

    def frame_camera(self) -> None:
        """Put the robot in view."""

    def _defaults(self) -> None:
        """Every control back to its default (under the lock, recomputation suspended)."""
        for folder in self._tree:
            folder.defaults()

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
                if seed:
                    self._load(seed)
            self.frame_camera()
            fit_panel(self.client)  # the 3D view keeps most of the frame
        self.request_recompute()

    def close(self) -> None:
        """The client left: stop touching its handles; the folders' solves end at their next step, unseen."""
        with self.lock:
            self.closed = True
            self.player = None
            for folder in self._tree:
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

    # -- snapshots: what classroom mode mirrors and seeds (control values, player)
    def snapshot(self) -> dict | None:
        """Every folder's control values and the player's state; None before build."""
        with self.lock:
            if self.closed or not self.folders:
                return None
            snap: dict = {"values": {k: v for folder in self._tree for k, v in folder.values().items()}}
            if self.player is not None:
                snap["player"] = self.player.state()
            return snap

    def restore(self, snap: dict) -> None:
        """Take over snap's control values and player state, then recompute once."""
        with self.lock:
            if self.closed:
                return
            with self.suspended():
                self._load(snap)
        self.request_recompute()

    def _load(self, snap: dict) -> None:
        """Set the folders' controls and the player from a snapshot (under the lock, suspended)."""
        values = snap.get("values") or {}
        for folder in self._tree:
            folder.load(values)
        if self.player is not None and isinstance(snap.get("player"), dict):
            self.player.load(snap["player"])

    # -- recomputation, coalesced (latest value wins)
    def request_recompute(self, folder: Folder | None = None) -> None:
        """Mark `folder` (None: every folder that computes) stale; recompute unless a worker runs."""
        with self._stale_lock:
            if folder is None:
                self._all_stale = True
            else:
                self._stale.add(folder)
        Coalesced.request_recompute(self)

    def _stale_folders(self) -> list[Folder]:
        """The folders to compute now, in the panel's order; none is stale after."""
        with self._stale_lock:
            stale, everything = self._stale, self._all_stale
            self._stale, self._all_stale = set(), False
        # The list is replaced whole under the lock, never changed in place: reading it needs no lock.
        return [f for f in self._tree if f.computes and (everything or f in stale)]

    def _recompute_once(self) -> None:
        for folder in self._stale_folders():
            self._recompute(folder)

    def _recompute(self, folder: Folder) -> None:
        result, refusal = None, None
        try:
            result = folder.compute()  # solvers only; outside the lock so animation keeps ticking
        except EXPECTED_ERRORS as e:
            refusal = str(e)
        except Exception as e:  # a bug must not crash the tab: say so in the panel and log it
            log.exception("lab recomputation failed")
            refusal = f"This setting could not be computed ({type(e).__name__}: {e})."
        with self.lock:
            if self.closed or folder not in self._tree:  # a replaced folder's result is stale
                return
            assert folder.status is not None  # a folder that computes has one
            folder.status.show(refusal if refusal is not None else folder.apply(result))
        # Sent now rather than in Viser's next 1/60 s window: the user is waiting for this readout.
        self.client.flush()

    # -- animation
    def motion(self) -> object | None:
        """The motion the tab's player plays: its first folder's that has one."""
        for folder in self.folders:
            if folder.motion is not None:
                return folder.motion
        return None

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot at time t of the tab's motion (under the lock)."""
        for folder in self.folders:
            folder.show(t, force)

    def _seek(self, t: float) -> None:
        if not self.closed and self.motion() is not None:
            self.show(t, force=True)

    def playbacks(self) -> list:
        """The folders' players of their own motions."""
        return [p for folder in self._playing_folders for p in folder.playbacks]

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
            if self._playing_folders:  # only then is there another player to pause
                self._one_player_at_a_time()
            assert self.player is not None  # held to pose: there is one
            if self.player.advance(dt):
                self.show(self.player.t)
            for folder in self._playing_folders:
                folder.tick(dt)
            for folder in self._tree:
                folder.posed()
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
