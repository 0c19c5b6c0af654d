"""One browser tab's lab: its scene, its panel, its player; created on connect, released on disconnect.

Viser runs sync callbacks concurrently on a thread pool, so every tab guards its state with one lock.
A dragged slider fires many callbacks; they only mark the tab dirty, and whichever callback finds no
recomputation running becomes the tab's single worker and recomputes until the tab is clean again,
always from the sliders' latest values. So the latest value wins and no backlog builds up.
"""

import logging
import threading

import viser

from app.errors import NoSolutionError, ParameterError
from app.lab.controls import Player, fit_panel
from app.lab.geometry import RobotScene, set_camera
from app.lab.panels import Panel
from app.lab.panels.ex1 import Ex1Panel
from app.lab.panels.ex2 import Ex2Panel
from app.lab.panels.ex3 import Ex3Panel
from app.lab.panels.ex4 import Ex4Panel
from app.lab.panels.ex5 import Ex5Panel
from app.lab.recompute import Coalesced
from app.robot import DEFAULT_ROBOT

log = logging.getLogger("rplab.lab")

PANELS: dict[int, type[Panel]] = {1: Ex1Panel, 2: Ex2Panel, 3: Ex3Panel, 4: Ex4Panel, 5: Ex5Panel}
EXPECTED_ERRORS = (NoSolutionError, ParameterError)


class Session(Coalesced):
    """The lab of one connected client, showing one exercise at a time."""

    def __init__(self, client: viser.ClientHandle, exercises: tuple[int, ...]):
        self.client = client
        self.exercises = exercises
        self.lock = threading.RLock()
        self.closed = False
        Coalesced.__init__(self)
        self.panel: Panel | None = None
        self.player: Player | None = None
        self._folder = None

    def build(self, seed: dict | None = None) -> None:
        """Create this tab's scene and GUI (on connect), from `seed` (a snapshot) if given.

        Building and seeding happen under one hold of the lock, so a control the browser moves
        meanwhile is applied after the seed, not overwritten by it. A tab that already left is skipped.
        """
        with self.lock:
            if self.closed:
                return
            exercises = self.exercises
            start = seed.get("exercise") if seed and seed.get("exercise") in exercises else exercises[0]
            first = PANELS[start]
            self.scene = RobotScene(self.client.scene, first.plane, DEFAULT_ROBOT)
            gui = self.client.gui
            gui.add_markdown("**RP robot lab** · Robotics 2, 19 Sep 2024")
            if len(exercises) > 1:
                options = {PANELS[n].title: n for n in exercises}
                self.chooser = gui.add_dropdown("exercise", tuple(options), initial_value=first.title)
                self.chooser.on_update(lambda _e: self._chosen(options))
            if seed:
                with self.suspended():
                    self.switch(start)
                self.restore(seed)
            else:
                self.switch(start)
            fit_panel(self.client)

    # -- exercise switching and building
    def _chosen(self, options: dict[str, int]) -> None:
        """The chooser moved: switch, unless its value is no option (a crafted message) - then undo."""
        number = options.get(self.chooser.value)
        if number is not None:
            self.switch(number)
        elif self.panel is not None:
            self.chooser.value = self.panel.title

    def switch(self, number: int) -> None:
        """Show exercise `number`: a fresh panel (and player) in a fresh folder, the right plane."""
        with self.lock:
            if self.closed or (self.panel is not None and self.panel.number == number):
                return
            if self.panel is not None:
                self.panel.remove()
            if self._folder is not None:
                self._folder.remove()
            cls = PANELS[number]
            gui = self.client.gui
            with self.suspended():
                self._folder = gui.add_folder(cls.title)
                with self._folder:
                    # The player first: play/pause is in view without scrolling the panel.
                    self.player = None
                    if cls.animated:
                        with gui.add_folder("Animation"):
                            self.player = Player(gui, self.lock, self._seek)
                    self.panel = cls(self)
                    self.panel.build()
                    reset = gui.add_button("Reset to defaults", icon=viser.Icon.REFRESH)
                    reset.on_click(lambda _e: self.reset())
            self.scene.set_plane(cls.plane)
            set_camera(self.client, cls.plane)
        self.request_recompute()

    def reset(self) -> None:
        """Every control of the current exercise back to its default, then one recomputation."""
        with self.lock:
            if self.panel is None:
                return
            with self.suspended():
                self.panel.reset()
                if self.player is not None:
                    self.player.t = 0.0
        self.request_recompute()

    def _seek(self, t: float) -> None:
        if self.panel is not None and not self.closed:
            self.panel.show(t)

    # -- recomputation, coalesced
    def _recompute_once(self) -> None:
        panel = self.panel
        if panel is None:
            return
        result, error = None, None
        try:
            result = panel.compute()  # solvers only; outside the lock so animation keeps ticking
        except EXPECTED_ERRORS as e:
            error = str(e)
        except Exception as e:  # a bug must not crash the tab: say so in the panel and log it
            log.exception("lab recomputation failed")
            error = f"This setting could not be computed ({type(e).__name__}: {e})."
        with self.lock:
            if self.closed or panel is not self.panel:
                return
            if error is not None:
                panel.show_error(error)
                return
            panel.clear_error()
            t = self.player.t if self.player is not None else 0.0
            panel.apply(result, t)
            if self.player is not None and panel.motion is not None:
                self.player.set_duration(panel.motion.duration)
                t = self.player.t
            panel.show(t)
        # Sent now rather than in Viser's next 1/60 s window: the user is waiting for this readout.
        self.client.flush()

    # -- animation
    def tick(self, dt: float) -> None:
        """Advance this tab's animation by dt seconds; skipped if the tab is busy (never blocks)."""
        if not self.lock.acquire(blocking=False):
            return
        try:
            if self.closed or self.player is None or self.panel is None or self.panel.motion is None:
                return
            if self.player.advance(dt):
                self.panel.show(self.player.t)
        finally:
            self.lock.release()

    # -- snapshots: what classroom mode mirrors and seeds (exercise, control values, player)
    def snapshot(self) -> dict | None:
        """The exercise shown, every control's value and the player's state; None before build."""
        with self.lock:
            if self.closed or self.panel is None:
                return None
            snap: dict = {"exercise": self.panel.number, "values": self.panel.values()}
            if self.player is not None:
                snap["player"] = self.player.state()
            return snap

    def restore(self, snap: dict) -> None:
        """Show snap's exercise with its control values and player state, then recompute once."""
        number = snap.get("exercise")
        with self.lock:
            if self.closed:
                return
            with self.suspended():
                if number in self.exercises and (self.panel is None or self.panel.number != number):
                    chooser = getattr(self, "chooser", None)
                    if chooser is not None:
                        chooser.value = PANELS[number].title  # its callback switches
                    self.switch(number)
                if self.panel is not None and self.panel.number == number:
                    self.panel.load(snap.get("values") or {})
                    if self.player is not None and isinstance(snap.get("player"), dict):
                        self.player.load(snap["player"])
        self.request_recompute()

    def show_at(self, t: float) -> None:
        """Pose this tab at animation time t of another clock (classroom followers); never blocks."""
        if not self.lock.acquire(blocking=False):
            return
        try:
            if self.closed or self.player is None or self.panel is None or self.panel.motion is None:
                return
            self.player.t = t
            self.panel.show(t)
        finally:
            self.lock.release()

    def close(self) -> None:
        """The client left: stop touching its handles (writes would only warn)."""
        with self.lock:
            self.closed = True
            self.panel = None
            self.player = None
