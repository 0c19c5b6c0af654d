"""The exam's lab in one browser tab: one exercise shown at a time, a dropdown to choose it.

Each exercise is a folder (app.lab.panels) in a GUI folder of its own, the tab's player first when
it plays a motion, the reset button last; the tab itself (its lock, life, player, recompute loop,
animation and snapshots) is app.lab.tab's. A snapshot also names the exercise shown.
"""

import viser

from app.exercises.rp import DEFAULT_ROBOT
from app.lab.geometry import RobotScene, set_camera
from app.lab.panels import ExamFolder
from app.lab.panels.ex1 import Ex1Folder
from app.lab.panels.ex2 import Ex2Folder
from app.lab.panels.ex3 import Ex3Folder
from app.lab.panels.ex4 import Ex4Folder
from app.lab.panels.ex5 import Ex5Folder
from app.lab.tab import Tab

# The exam's exercises by number: each one's folder.
PANELS: dict[int, type[ExamFolder]] = {1: Ex1Folder, 2: Ex2Folder, 3: Ex3Folder, 4: Ex4Folder, 5: Ex5Folder}


class Session(Tab):
    """The lab of one connected client, showing one exercise at a time."""

    def __init__(self, client: viser.ClientHandle, exercises: tuple[int, ...]):
        Tab.__init__(self, client)
        self.exercises = exercises
        self._gui_folder = None

    @property
    def folder(self) -> ExamFolder | None:
        """The exercise shown; None before build and once closed."""
        return self.folders[0] if self.folders else None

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
        return True

    # -- exercise switching and building
    def _chosen(self, options: dict[str, int]) -> None:
        """The chooser moved: switch, unless its value is no option (a crafted message) - then undo."""
        number = options.get(self.chooser.value)
        if number is not None:
            self.switch(number)
        elif self.folder is not None:
            self.chooser.value = self.folder.title

    def switch(self, number: int) -> None:
        """Show exercise `number` with its camera, then compute it once."""
        with self.lock:
            if self.closed or (self.folder is not None and self.folder.number == number):
                return
            with self.suspended():
                self._show_exercise(number)
            self.frame_camera()
        self.request_recompute()

    def _show_exercise(self, number: int) -> None:
        """A fresh folder (and player) of exercise `number` in a fresh GUI folder, the scene in its plane."""
        if self.folder is not None:
            self.folder.remove()
        if self._gui_folder is not None:
            self._gui_folder.remove()
        cls = PANELS[number]
        gui = self.client.gui
        self._gui_folder = gui.add_folder(cls.title)
        with self._gui_folder:
            # The player first: play/pause is in view without scrolling the panel.
            self.player = None
            if cls.animated:
                with gui.add_folder("Animation"):
                    self.add_player(gui)
            self.folders = [cls(self, gui)]
            self.add_reset(gui)
        self.scene.set_plane(cls.plane)

    def frame_camera(self) -> None:
        """From the front for a vertical plane, from above for a horizontal one."""
        if self.folder is not None:
            set_camera(self.client, self.folder.plane)

    # -- snapshots: the exercise shown, then the tab's (control values, player)
    def snapshot(self) -> dict | None:
        """The exercise shown, every control's value and the player's state; None before build."""
        with self.lock:
            snap = Tab.snapshot(self)
            if snap is None or self.folder is None:
                return None
            return {"exercise": self.folder.number, **snap}

    def _load(self, snap: dict) -> None:
        """Show snap's exercise, then take over its control values and player state."""
        number = snap.get("exercise")
        if number in self.exercises and (self.folder is None or self.folder.number != number):
            chooser = getattr(self, "chooser", None)
            if chooser is not None:
                chooser.value = PANELS[number].title  # its callback switches
            self.switch(number)
        if self.folder is not None and self.folder.number == number:
            Tab._load(self, snap)

    def close(self) -> None:
        with self.lock:
            Tab.close(self)
            self.folders = []
