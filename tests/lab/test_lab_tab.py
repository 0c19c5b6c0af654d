"""The tab every lab type shares (app.lab.tab): a third lab type writes only its own part.

The lab type here is the smallest one: a slider x, its square computed, a motion of x seconds, and
a folder that plays a motion of its own. Everything else (the lock, the life, the player, the
recompute loop, the status line, the tick) is the tab's, driven on a real in-process Viser server.
"""

import threading
import types

import numpy as np
import pytest
import viser

from app.errors import ParameterError
from app.lab.controls import Player, Slider
from app.lab.panels import Motion
from app.lab.session import Session
from app.lab.tab import StatusLine, Tab


@pytest.fixture(scope="module")
def server():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


def client_of(server: viser.ViserServer):
    """What a tab takes for its client: the server's GUI and scene, a camera with no reports yet."""
    return types.SimpleNamespace(
        gui=server.gui, scene=server.scene, camera=types.SimpleNamespace(), flush=server.flush
    )


class Played:
    """A folder playing a motion of its own on the tab's robot (as a robot lab's exercise folders do)."""

    def __init__(self, tab: Tab, gui: viser.GuiApi):
        self.player = Player(gui, tab.lock, lambda _t: None, time_label="t, folder (s)")
        self.player.toggle()  # paused until asked
        self.playing_motion = True
        self.stopped = False
        self.ticks = 0

    @property
    def playbacks(self) -> list:
        return [self]

    @property
    def playing(self) -> bool:
        return self.playing_motion and self.player.playing

    def tick(self, dt: float) -> None:
        self.ticks += 1
        self.player.advance(dt)

    def stop(self) -> None:
        self.stopped = True


class Square(Tab):
    """A lab type of one slider x: shows x², refuses a negative x, plays a motion x seconds long."""

    def __init__(self, client):
        Tab.__init__(self, client)
        self.shown: list[float] = []
        self.poses: list[float] = []
        self.cameras = 0
        self.computing = threading.Event()  # set: compute() says it `entered`, then waits on `release`
        self.entered = threading.Event()
        self.release = threading.Event()
        self._motion: Motion | None = None

    def _build(self, seed: dict | None) -> bool:
        gui = self.client.gui
        self.status = StatusLine(gui)
        self.x = Slider(gui, "x", -2.0, 2.0, 0.1, (seed or {}).get("x", 1.0), self.request_recompute)
        self.add_player(gui)
        self.folder = Played(self, gui)
        self.folders = [self.folder]
        self.add_reset(gui)
        return True

    def recomputed(self):
        return self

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
        self._motion = Motion(np.linspace(0.0, max(result, 0.1), 11), np.zeros((11, 2)))
        self.player.set_duration(self._motion.duration)
        return "large" if result > 3.0 else None

    def motion(self):
        return self._motion

    def show(self, t: float, force: bool = False) -> None:  # noqa: ARG002
        self.poses.append(t)

    def frame_camera(self) -> None:
        self.cameras += 1

    def _defaults(self) -> None:
        self.x.reset()


def built(server, seed=None) -> Square:
    tab = Square(client_of(server))
    tab.build(seed)
    return tab


def test_a_built_tab_computes_once_from_its_seed_and_frames_the_robot(server):
    tab = built(server, {"x": 1.5})
    assert tab.shown == [pytest.approx(2.25)]
    assert tab.cameras == 1
    assert not tab.status.handle.visible


def test_a_refused_setting_is_said_in_the_status_line_and_the_last_result_stays(server):
    tab = built(server)
    tab.x.handle.value = -1.0
    assert tab.shown == [1.0]  # nothing applied for the refused value
    assert tab.status.handle.visible
    assert "x: must be &gt;= 0" in tab.status.handle.content
    tab.x.handle.value = 0.0  # a bug: said, not raised
    assert "could not be computed (RuntimeError: a bug at zero)" in tab.status.handle.content
    tab.x.handle.value = 2.0  # a result with a warning of its own
    assert tab.shown == [1.0, 4.0]
    assert tab.status.handle.visible and "large" in tab.status.handle.content
    tab.x.handle.value = 1.0
    assert not tab.status.handle.visible


def test_a_result_for_a_replaced_part_is_never_shown(server):
    tab = built(server)
    old = tab.recomputed()
    replacement = types.SimpleNamespace(status=StatusLine(server.gui), compute=lambda: 9.0)
    tab.computing.set()
    worker = threading.Thread(target=lambda: tab.x.handle.__setattr__("value", 1.2))
    worker.start()
    assert tab.entered.wait(5.0)
    tab.recomputed = lambda: replacement  # the part the loop serves changes while it computes
    tab.release.set()
    worker.join(5.0)
    assert not worker.is_alive()
    assert old is tab and tab.shown == [1.0]  # the result for the old part was dropped
    assert not replacement.status.handle.visible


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
    assert tab.poses[-1] == pytest.approx(0.1)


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


def test_reset_puts_the_controls_back_and_the_clock_at_zero(server):
    tab = built(server)
    tab.x.handle.value = 1.8
    tab.tick(0.2)
    tab.reset()
    assert tab.x.read() == 1.0 and tab.player.t == 0.0
    assert tab.shown[-1] == pytest.approx(1.0)


def test_a_closed_tab_stops_its_folders_and_touches_nothing_more(server):
    tab = built(server)
    poses = list(tab.poses)
    tab.close()
    assert tab.closed and tab.player is None and tab.folder.stopped
    tab.x.handle.value = 1.7
    tab.tick(0.1)
    tab.show_at(0.5)
    tab.build()
    assert tab.shown == [1.0] and tab.poses == poses and tab.cameras == 1


def test_a_tab_that_left_before_its_build_builds_nothing(server):
    tab = Square(client_of(server))
    tab.close()
    tab.build()
    assert tab.shown == [] and not hasattr(tab, "x")


def test_the_exam_lab_is_a_tab():
    assert issubclass(Session, Tab)
