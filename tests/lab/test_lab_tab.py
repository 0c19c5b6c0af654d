"""The tab every lab type shares (app.lab.tab): a third lab type writes only its folders.

The lab type here is the smallest one: a folder with a slider x that shows x² and plays a motion x²
seconds long, a second folder computing x³ of a slider of its own, and a folder that plays a motion
with a player of its own. Everything else (the lock, the life, the player, the recompute loop, the
status lines, the tick, the reset and the snapshots) is the tab's, driven on a real in-process Viser
server. The robot lab's model is such a folder too: the tab's reset is its, not the Control folder's.
"""

import re
import threading

import numpy as np
import pytest
import viser

from app.errors import ParameterError
from app.lab.controls import Player, fmt
from app.lab.panels import Motion
from app.lab.robot_panel import RobotLab
from app.lab.session import Session
from app.lab.tab import Folder, Tab
from app.robots.newton_euler import NewtonEuler
from tests.lab.in_process import client_of


class Square(Folder):
    """A slider x: shows x², refuses a negative x, plays a motion x² seconds long on the tab's player."""

    computes = True

    def __init__(self, tab: Tab, gui: viser.GuiApi):
        self.shown: list[float] = []
        self.poses: list[float] = []
        self.computing = threading.Event()  # set: compute() says it `entered`, then waits on `release`
        self.entered = threading.Event()
        self.release = threading.Event()
        Folder.__init__(self, tab, gui)

    def build(self) -> None:
        self.x = self.slider("x", -2.0, 2.0, 0.1, 1.0)

    def compute(self) -> float:
        x = self.x.read()
        if self.computing.is_set():
            self.entered.set()
            self.release.wait(5.0)
        if x < 0:
            raise ParameterError("x", ">= 0", x)
        if x == 0:
            raise RuntimeError("a bug at zero")
        return x * x

    def apply(self, result: float) -> str | None:
        self.shown.append(result)
        self.motion = Motion(np.linspace(0.0, max(result, 0.1), 11), np.zeros((11, 2)))
        assert self.tab.player is not None
        self.tab.player.set_duration(self.motion.duration)
        return "large" if result > 3.0 else None

    def show(self, t: float, force: bool = False) -> None:  # noqa: ARG002
        self.poses.append(t)


class Cube(Folder):
    """A slider y of its own: shows y³ (a second folder that computes)."""

    computes = True

    def __init__(self, tab: Tab, gui: viser.GuiApi):
        self.shown: list[float] = []
        Folder.__init__(self, tab, gui)

    def build(self) -> None:
        self.y = self.slider("y", -2.0, 2.0, 0.1, 2.0)

    def compute(self) -> float:
        return self.y.read() ** 3

    def apply(self, result: float) -> None:
        self.shown.append(result)


class Played(Folder):
    """A folder playing a motion of its own on the tab's robot (as a robot lab's exercise folders do)."""

    def __init__(self, tab: Tab, gui: viser.GuiApi):
        self.stopped = False
        self.ticks = 0
        Folder.__init__(self, tab, gui)

    def build(self) -> None:
        self.player = Player(self.gui, self.tab.lock, lambda _t: None, time_label="t, folder (s)")
        self.player.toggle()  # paused until asked
        self.playing_motion = True
        self.playbacks = [self]

    @property
    def playing(self) -> bool:
        return self.playing_motion and self.player.playing

    def tick(self, dt: float) -> None:
        self.ticks += 1
        self.player.advance(dt)

    def stop(self) -> None:
        self.stopped = True


class Powers(Tab):
    """A lab type of three folders: only where they go is its own, and its camera."""

    def __init__(self, client):
        Tab.__init__(self, client)
        self.cameras = 0

    def _build(self, seed: dict | None) -> bool:  # noqa: ARG002 - the tab loads the seed
        gui = self.client.gui
        self.add_player(gui)
        self.square, self.cube, self.folder = Square(self, gui), Cube(self, gui), Played(self, gui)
        self.folders = [self.square, self.cube, self.folder]
        self.add_reset(gui)
        return True

    def frame_camera(self) -> None:
        self.cameras += 1


def built(server, seed=None) -> Powers:
    tab = Powers(client_of(server))
    tab.build(seed)
    return tab


def test_a_built_tab_computes_once_from_its_seed_and_frames_the_robot(server):
    tab = built(server, {"values": {"x": 1.5}})
    assert tab.square.shown == [pytest.approx(2.25)]
    assert tab.cube.shown == [pytest.approx(8.0)]
    assert tab.cameras == 1
    assert not tab.square.status.handle.visible


def test_only_the_folder_whose_control_moved_is_recomputed(server):
    tab = built(server)
    tab.cube.y.handle.value = 1.0
    assert tab.cube.shown == [8.0, 1.0] and tab.square.shown == [1.0]
    tab.square.x.handle.value = 2.0
    assert tab.square.shown == [1.0, 4.0] and tab.cube.shown == [8.0, 1.0]


def test_a_refused_setting_is_said_in_its_folder_s_status_line_and_the_last_result_stays(server):
    tab = built(server)
    square = tab.square
    square.x.handle.value = -1.0
    assert square.shown == [1.0]  # nothing applied for the refused value
    assert square.status.handle.visible and not tab.cube.status.handle.visible
    assert "x: must be &gt;= 0" in square.status.handle.content
    square.x.handle.value = 0.0  # a bug: said, not raised
    assert "could not be computed (RuntimeError: a bug at zero)" in square.status.handle.content
    square.x.handle.value = 2.0  # a result with a warning of its own
    assert square.shown == [1.0, 4.0]
    assert square.status.handle.visible and "large" in square.status.handle.content
    square.x.handle.value = 1.0
    assert not square.status.handle.visible


def test_a_result_for_a_replaced_folder_is_never_shown(server):
    tab = built(server)
    square = tab.square
    square.computing.set()
    worker = threading.Thread(target=lambda: square.x.handle.__setattr__("value", 1.2))
    worker.start()
    assert square.entered.wait(5.0)
    with tab.lock:
        tab.folders = [tab.cube, tab.folder]  # the folder leaves the tab while it computes
    square.release.set()
    worker.join(5.0)
    assert not worker.is_alive()
    assert square.shown == [1.0]  # the result for the replaced folder was dropped
    assert not square.status.handle.visible


def test_a_busy_tab_is_skipped_by_the_tick_and_its_clock_stands(server):
    tab = built(server)
    assert tab.player.playing
    held = threading.Event()
    done = threading.Event()

    def hold() -> None:
        with tab.lock:
            held.set()
            done.wait(5.0)

    holder = threading.Thread(target=hold)
    holder.start()
    held.wait(5.0)
    tab.tick(0.1)  # returns at once: the lock is another thread's
    assert tab.player.t == 0.0 and tab.folder.ticks == 0
    done.set()
    holder.join(5.0)
    tab.tick(0.1)
    assert tab.player.t == pytest.approx(0.1) and tab.folder.ticks == 1
    assert tab.square.poses[-1] == pytest.approx(0.1)


def test_the_player_started_last_pauses_the_others(server):
    tab = built(server)
    tab.tick(0.01)
    assert tab.player.playing and not tab.folder.player.playing
    tab.folder.player.toggle()  # the folder's motion started
    tab.tick(0.01)
    assert tab.folder.player.playing and not tab.player.playing
    assert tab.folder_playing()
    tab.player.toggle()  # and now the tab's again
    tab.tick(0.01)
    assert tab.player.playing and not tab.folder.player.playing


def test_reset_puts_every_folder_s_controls_back_and_the_clock_at_zero(server):
    tab = built(server)
    tab.square.x.handle.value = 1.8
    tab.cube.y.handle.value = 0.5
    tab.tick(0.2)
    tab.reset()
    assert tab.square.x.read() == 1.0 and tab.cube.y.read() == 2.0 and tab.player.t == 0.0
    assert tab.square.shown[-1] == pytest.approx(1.0) and tab.cube.shown[-1] == pytest.approx(8.0)


def test_a_snapshot_restored_in_another_tab_sets_every_folder_and_the_player(server):
    tab = built(server)
    tab.square.x.handle.value = 1.5
    tab.cube.y.handle.value = -0.5
    tab.player.t = 0.4
    snap = tab.snapshot()
    assert snap == {"values": {"x": 1.5, "y": -0.5}, "player": tab.player.state()}
    other = built(server)
    other.restore(snap)
    assert other.square.x.read() == 1.5 and other.cube.y.read() == -0.5
    assert other.player.t == pytest.approx(0.4)
    assert other.square.shown == [1.0, 2.25] and other.cube.shown == [8.0, -0.125]


def test_a_closed_tab_stops_its_folders_and_touches_nothing_more(server):
    tab = built(server)
    poses = list(tab.square.poses)
    tab.close()
    assert tab.closed and tab.player is None and tab.folder.stopped
    tab.square.x.handle.value = 1.7
    tab.tick(0.1)
    tab.show_at(0.5)
    tab.build()
    assert tab.square.shown == [1.0] and tab.square.poses == poses and tab.cameras == 1
    assert tab.snapshot() is None


def test_a_tab_that_left_before_its_build_builds_nothing(server):
    tab = Powers(client_of(server))
    tab.close()
    tab.build()
    assert tab.folders == [] and not hasattr(tab, "square")


def test_the_exam_lab_and_the_robot_lab_are_tabs():
    assert issubclass(Session, Tab) and issubclass(RobotLab, Tab)


def test_the_robot_lab_s_reset_puts_its_model_s_sliders_back_and_leaves_the_control_folder_s(server):
    lab = RobotLab(client_of(server), "/lab/robot/2R/")
    lab.build()
    model, _, control = lab.folders
    assert lab.motion() is model.motion is not None  # the model's motion is the tab's player's
    default = lab.q[0].default
    lab.q[0].handle.value = default + 0.5
    assert model.state.q[0] == pytest.approx(default + 0.5)  # the model folder recomputed
    control.T.value = 2.0  # the Control folder's duration: its own reset button restores it
    lab.reset()
    assert lab.q[0].read() == default and model.state.q[0] == pytest.approx(default)
    assert control.T.value == 2.0
    lab.close()


def test_the_robot_lab_s_readouts_along_its_motion_are_newton_euler_s_at_the_played_sample(server):
    lab = RobotLab(client_of(server), "/lab/robot/2R/")
    lab.build()
    s = lab.model.state
    t = 0.37 * s.motion.duration
    with lab.lock:
        lab.player.t = t  # paused past t = 0: the readouts follow the motion, not the sliders
        lab.show(t, force=True)
    k = s.motion.index(t)
    assert f"along the motion at t = {fmt(s.motion.t[k], 's')}" in lab.model.readout.content
    shown = re.search(r"id='robot-tau'>\(([^)]*)\)", lab.model.readout.content).group(1)
    numbers = [float(part.split()[0]) for part in shown.split(", ")]
    ne = NewtonEuler(lab.d, {name: slider.read() for name, slider in lab.params.items()})
    expected = ne.tau(s.motion.q[k], s.motion_dq[k], s.motion_ddq[k])
    np.testing.assert_allclose(numbers, expected, rtol=1e-3, atol=1e-6)
    lab.close()
