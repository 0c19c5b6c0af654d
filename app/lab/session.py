"""The exam's lab in one browser tab: one exercise shown at a time, a dropdown to choose it.

Each exercise is a panel (app.lab.panels) in a folder of its own; the tab itself (its lock, life,
player, recompute loop and animation) is app.lab.tab's.
"""

import viser

from app.exercises.rp import DEFAULT_ROBOT
from app.lab.geometry import RobotScene, set_camera
from app.lab.panels import Panel
from app.lab.panels.ex1 import Ex1Panel
from app.lab.panels.ex2 import Ex2Panel
from app.lab.panels.ex3 import Ex3Panel
from app.lab.panels.ex4 import Ex4Panel
from app.lab.panels.ex5 import Ex5Panel
from app.lab.tab import Tab

PANELS: dict[int, type[Panel]] = {1: Ex1Panel, 2: Ex2Panel, 3: Ex3Panel, 4: Ex4Panel, 5: Ex5Panel}


class Session(Tab):
    """The lab of one connected client, showing one exercise at a time."""

    def __init__(self, client: viser.ClientHandle, exercises: tuple[int, ...]):
        Tab.__init__(self, client)
        self.exercises = exercises
        self.panel: Panel | None = None
        self._folder = None

    def _build(self, seed: dict | None) -> bool:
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
        self._show_exercise(start)
        if seed:
            self.restore(seed)
        return True

    # -- exercise switching and building
    def _chosen(self, options: dict[str, int]) -> None:
        """The chooser moved: switch, unless its value is no option (a crafted message) - then undo."""
        number = options.get(self.chooser.value)
        if number is not None:
            self.switch(number)
        elif self.panel is not None:
            self.chooser.value = self.panel.title

    def switch(self, number: int) -> None:
        """Show exercise `number` with its camera, then compute it once."""
        with self.lock:
            if self.closed or (self.panel is not None and self.panel.number == number):
                return
            with self.suspended():
                self._show_exercise(number)
            self.frame_camera()
        self.request_recompute()

    def _show_exercise(self, number: int) -> None:
        """A fresh panel (and player) of exercise `number` in a fresh folder, the scene in its plane."""
        if self.panel is not None:
            self.panel.remove()
        if self._folder is not None:
            self._folder.remove()
        cls = PANELS[number]
        gui = self.client.gui
        self._folder = gui.add_folder(cls.title)
        with self._folder:
            # The player first: play/pause is in view without scrolling the panel.
            self.player = None
            if cls.animated:
                with gui.add_folder("Animation"):
                    self.add_player(gui)
            self.panel = cls(self)
            self.panel.build()
            self.add_reset(gui)
        self.scene.set_plane(cls.plane)

    def frame_camera(self) -> None:
        """From the front for a vertical plane, from above for a horizontal one."""
        if self.panel is not None:
            set_camera(self.client, self.panel.plane)

    def _defaults(self) -> None:
        if self.panel is not None:
            self.panel.reset()

    # -- what the tab computes and shows: the exercise's panel
    def recomputed(self) -> Panel | None:
        return self.panel

    def apply(self, result) -> None:
        panel = self.panel
        assert panel is not None  # the tab checked that the result is this panel's
        t = self.player.t if self.player is not None else 0.0
        panel.apply(result, t)
        if self.player is not None and panel.motion is not None:
            self.player.set_duration(panel.motion.duration)
            t = self.player.t
        panel.show(t)

    def motion(self):
        return None if self.panel is None else self.panel.motion

    def show(self, t: float, force: bool = False) -> None:  # noqa: ARG002 - a panel's charts pace themselves
        if self.panel is not None:
            self.panel.show(t)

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

    def close(self) -> None:
        with self.lock:
            Tab.close(self)
            self.panel = None
