"""The exam's exercises as lab folders: controls, readouts with units, charts; the solvers compute.

Each exercise is a Folder (app.lab.tab) on the ExamFolder here: its constructor builds its controls
(inside the exam lab's folder of its title), ``compute()`` reads them and calls the solvers (pure,
may raise NoSolutionError or ParameterError, runs outside the tab's lock), ``apply(result)`` shows
the result (under the lock), ``show(t)`` poses the robot at animation time t (under the lock, every
tick while playing). Charts and sampled motions are shared with the robot lab.
"""

import bisect
import math
import time
from dataclasses import dataclass

import numpy as np
import viser
import viser.uplot as uplot

from app import printed
from app.exercises import rp
from app.exercises.rp import DEFAULT_ROBOT, UNITS, Robot
from app.exercises.trajectory import DEFAULT_TRAJECTORY, Trajectory
from app.lab.geometry import Plane
from app.lab.tab import Folder

# (low, high, step) of each robot parameter's slider; defaults come from the Robot dataclass.
ROBOT_RANGES = {
    "l1": (0.1, 1.0, 0.01),
    "l2": (0.0, 0.5, 0.01),
    "dc1": (0.0, 1.0, 0.01),
    "m1": (0.1, 20.0, 0.1),
    "m2": (0.1, 20.0, 0.1),
    "I1": (0.0, 1.0, 0.01),
    "I2": (0.0, 1.0, 0.01),
    "g0": (0.0, 20.0, 0.01),
}


@dataclass
class Motion:
    """Samples of an animation: times (N,) and joint positions (N, 2)."""

    t: np.ndarray
    q: np.ndarray

    def __post_init__(self) -> None:
        self._times = np.asarray(self.t, dtype=float).tolist()  # bisect on a list: ~1 us per tick

    def index(self, t: float) -> int:
        """The sample shown at time t (the last one not after t)."""
        return min(max(bisect.bisect_right(self._times, t) - 1, 0), len(self._times) - 1)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def end_effector_path(robot: Robot, q: np.ndarray) -> np.ndarray:
    """End-effector positions (N, 2) along joint positions q (N, 2), from the compiled kinematics."""
    return np.array([rp.end_effector(robot, qi) for qi in q])


def series_specs(x_label: str, series: list[tuple[str, str]], dashed=()) -> list:
    """uPlot's series: the x axis, then each (label, colour), dashed where its index is in `dashed`."""
    specs = [uplot.Series(label=x_label)]
    for i, (label, color) in enumerate(series):
        spec = uplot.Series(label=label, stroke=color, width=2)
        if i in dashed:
            spec["dash"] = [6, 4]
        specs.append(spec)
    return specs


# uPlot's own y range fails, and the chart is drawn empty, where a value is NaN (a bound not drawn) or the
# values spread less than about 1e-7 of their size (a force held at its set point); measured in Chromium.
TIGHTEST = 1e-6  # the relative spread below which a chart is given its y range
SHOWN_SPREAD = 1e-2  # the relative span of a range given to a chart that is nearly constant


def y_range(ys: list[np.ndarray]) -> tuple[float, float] | None:
    """The y range a chart of these series needs (None: uPlot's own): around their finite values."""
    values = np.concatenate([np.ravel(y) for y in ys]) if ys else np.zeros(0)
    finite = values[np.isfinite(values)]
    size = float(np.abs(finite).max()) if finite.size else 0.0
    spread = float(finite.max() - finite.min()) if finite.size else 0.0
    if finite.size == values.size and (size == 0.0 or spread >= TIGHTEST * size):
        return None
    if not finite.size:
        return (-1.0, 1.0)
    middle = float(finite.max() + finite.min()) / 2
    half = 0.55 * max(spread, SHOWN_SPREAD * size, 1e-12)
    return (middle - half, middle + half)


class Chart:
    """A uPlot chart over time with a shaded 'elapsed' region that marks the current time."""

    MARK_PERIOD = 0.5  # s between time-marker updates: each resends the whole chart (CPU and bandwidth)

    def __init__(
        self, gui: viser.GuiApi, title: str, series: list[tuple[str, str]], dashed: tuple[int, ...] = ()
    ):
        self.title = title
        self.x = np.array([0.0, 1.0])
        self.ys = [np.zeros(2) for _ in series]
        self._marked = -1.0
        self._shaded = -1  # how many samples the last sent shading covered
        specs = series_specs("t (s)", series, dashed)
        specs.append(
            uplot.Series(
                label="elapsed", scale="elapsed", stroke="rgba(0,0,0,0)", fill="rgba(40,90,200,0.08)", width=0
            )
        )
        self.handle = gui.add_uplot(
            data=(self.x, *self.ys, np.zeros(2)),
            series=tuple(specs),
            scales=self.scales(None),
            title=title,
            aspect=1.6,
        )

    @staticmethod
    def scales(y: tuple[float, float] | None) -> dict:
        """uPlot's scales: x and y automatic (y given where `y_range` needs it), the shading's 0 to 1."""
        scales = {
            "x": uplot.Scale(time=False, auto=True),
            "elapsed": uplot.Scale(auto=False, range=(0.0, 1.0)),
        }
        if y is not None:
            scales["y"] = uplot.Scale(auto=False, range=y)
        return scales

    def set_data(self, x: np.ndarray, ys: list[np.ndarray], t: float) -> None:
        self.x = np.asarray(x, dtype=float)
        self.ys = [np.asarray(y, dtype=float) for y in ys]
        scales = self.scales(y_range(self.ys))
        if scales != self.handle.scales:
            self.handle.scales = scales
        self.mark(t, force=True)

    def mark(self, t: float, force: bool = False) -> None:
        """Shade [0, t]; at most every MARK_PERIOD seconds, and only if the shading moved, unless forced."""
        now = time.monotonic()
        if not force and now - self._marked < self.MARK_PERIOD:
            return
        elapsed = self.x <= t + 1e-9
        shaded = int(np.count_nonzero(elapsed))
        if not force and shaded == self._shaded:
            return  # the same samples shaded (e.g. a motion held at its end): resend nothing
        self._marked, self._shaded = now, shaded
        self.handle.data = (self.x, *self.ys, elapsed.astype(float))


class RobotParameters:
    """A slider per robot parameter of a folder (label with its unit), read back as the robot."""

    def __init__(self, folder: Folder, names=tuple(ROBOT_RANGES)):
        self.sliders = {
            name: folder.slider(
                f"{name} ({UNITS[name].replace('^2', '²')})",
                *ROBOT_RANGES[name],
                getattr(DEFAULT_ROBOT, name),
            )
            for name in names
        }

    def values(self) -> dict[str, float]:
        """Each parameter with a slider, by name."""
        return {name: s.read() for name, s in self.sliders.items()}

    def robot(self) -> Robot:
        """The robot of the sliders (parameters without a slider keep their defaults)."""
        return DEFAULT_ROBOT.replace(**self.values())


class TrajectorySliders:
    """Sliders for a, b, k, T of trajectory (1) in a folder, read back as the trajectory."""

    def __init__(self, folder: Folder):
        d = DEFAULT_TRAJECTORY
        self.a = folder.slider("a (rad)", -math.pi, math.pi, 0.01, d.a)
        self.b = folder.slider("b (rad)", 0.05, 2.0, 0.01, d.b)
        self.k = folder.slider("k (m)", 0.05, 1.0, 0.01, d.k)
        self.T = folder.slider("T (s)", 0.2, 5.0, 0.01, d.T)

    def trajectory(self) -> Trajectory:
        """Trajectory (1) of the sliders."""
        return Trajectory(self.a.read(), self.b.read(), self.k.read(), self.T.read())


class ExamFolder(Folder):
    """An exercise of the exam in its lab (app.lab.session): the RP robot's scene, its plane, its charts.

    Built in the exam lab's folder of its title (below the tab's player when `animated`), it is
    recomputed whenever a control moves; `draw(result, t)` shows a result at the played time t.
    """

    number: int = 0
    plane: Plane = "vertical"
    animated: bool = True
    computes = True

    def __init__(self, tab, gui: viser.GuiApi):
        self.scene = tab.scene
        self.charts: list[Chart] = []
        self.motion: Motion | None = None
        Folder.__init__(self, tab, gui)

    def draw(self, result, t: float) -> None:
        """Show a computed result, the charts marked at the played time t."""
        raise NotImplementedError

    def apply(self, result) -> None:
        """Draw the result at the played time, the player over its motion, the robot posed."""
        player = self.tab.player
        t = player.t if player is not None else 0.0
        self.draw(result, t)
        if player is not None and self.motion is not None:
            player.set_duration(self.motion.duration)
            t = player.t
        self.show(t)

    def show(self, t: float, force: bool = False) -> None:  # noqa: ARG002 - the charts pace themselves
        """Pose the robot at time t of the motion and mark t on the charts."""
        if self.motion is None:
            return
        self.scene.set_pose(self.motion.q[self.motion.index(t)])
        for chart in self.charts:
            chart.mark(t)


def printed_note(*keys: str) -> str:
    """HTML notes, beside a formula, where the printed solution differs (app.printed says why)."""
    why = {d.quantity: d.explanation for d in printed.differences()} | {
        r.key: r.text for r in printed.REMARKS
    }
    return "".join(
        "<div style='background:#fff4e6;color:#5c3c00;border-left:3px solid #f08c00;padding:4px 6px;"
        f"margin:4px 0;font-size:0.8em'><b>Printed solution:</b> {_escape(why[k])}</div>"
        for k in keys
    )


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def escape(text: str) -> str:
    """HTML-escape a message before it goes into an html readout."""
    return _escape(text)
