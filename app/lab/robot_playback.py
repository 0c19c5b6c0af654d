"""A joint motion an exercise folder computed, played on the lab's robot with its own player.

Each folder that computes a motion (the momentum integral's q(t), the minimum-time path at T, the
simulated regulation) gets one: play, pause, scrub, speed and loop; the robot posed at the current
time, its charts marked there, and a one-line readout of the sampled numbers at that time. The lab
(app.lab.tab) lets one player at a time move the robot.
"""

from collections.abc import Callable

import viser

from app.lab.controls import Player, fmt
from app.lab.panels import Chart, Motion

READOUT_EVERY = 6  # ticks between readout updates while playing (5 Hz at 30 Hz)


class Playback:
    """One folder's played motion: a Player, the charts it marks, a readout of the samples at t."""

    def __init__(self, lab, gui: viser.GuiApi, time_label: str, readout: Callable[[int], str]):
        self.lab, self.gui, self.readout = lab, gui, readout
        self.charts: list[Chart] = []
        self.motion: Motion | None = None
        self.on_show: Callable[[int], None] | None = None  # what else follows the played sample (an arrow)
        self._ticks = 0
        self.player = Player(gui, lab.lock, self._seek, time_label=time_label)
        self.player.toggle()  # paused: nothing to play before the first answer
        self.now = gui.add_html("")
        self.set_visible(False)

    def chart(self, title: str, series: list[tuple[str, str]], dashed: tuple[int, ...] = ()) -> Chart:
        """A chart over the motion's time, below the player, marked at the played time."""
        chart = Chart(self.gui, title, series, dashed)
        chart.handle.visible = self.motion is not None
        self.charts.append(chart)
        return chart

    def set_visible(self, visible: bool) -> None:
        """The player, readout and charts together: shown with an answer, hidden without one."""
        p = self.player
        for handle in (self.now, p.button, p.scrubber, p.speed, p.loop, *(c.handle for c in self.charts)):
            if handle.visible != visible:
                handle.visible = visible

    # -- under the tab's lock
    def load(self, motion: Motion) -> None:
        """A new answer's motion, played from t = 0."""
        self.motion = motion
        self.set_visible(True)
        self.player.set_duration(motion.duration)
        self.player.t = 0.0
        self.player.scrubber.value = 0.0
        if not self.player.playing:
            self.player.toggle()
        self.show(0.0, force=True)

    def clear(self) -> None:
        """No answer (an error was shown instead): nothing to play, nothing charted."""
        self.motion = None
        if self.player.playing:
            self.player.toggle()
        self.set_visible(False)

    @property
    def playing(self) -> bool:
        return self.motion is not None and self.player.playing

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot at time t of the motion, mark t on the charts, and (5 Hz) the readout."""
        if self.motion is None or self.lab.drawing is None:
            return
        k = self.motion.index(t)
        self.lab.drawing.set_pose(self.motion.q[k])
        if self.on_show is not None:
            self.on_show(k)
        self._ticks += 1
        if force or self._ticks % READOUT_EVERY == 0:
            self.now.content = (
                f"<div role='status' style='font-size:0.85em'>t = {fmt(self.motion.t[k], 's')}: "
                f"{self.readout(k)}</div>"
            )
        for chart in self.charts:
            chart.mark(t, force=force)

    def _seek(self, t: float) -> None:
        if not self.lab.closed:
            self.show(t, force=True)

    def tick(self, dt: float) -> None:
        if self.motion is not None and self.player.advance(dt):
            self.show(self.player.t)
