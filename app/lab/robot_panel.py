"""The lab of any described robot in one browser tab: its drawing, its folders and the view's controls.

The tab holds the robot (its description, compiled model, size, slider ranges and units) and draws
it; its folders are the model at the sliders' state and along their motion (app.lab.robot_model, the
tab's player), the exercise types (app.lab.robot_exercises) and closed-loop control
(app.lab.robot_control), which play motions of their own on the same robot and read the joint and
parameter sliders here. The tab itself (its lock, life, player, recompute loop and animation) is
app.lab.tab's.
"""

import math
from dataclasses import dataclass

import numpy as np
import viser

from app import robots
from app.lab.controls import Slider
from app.lab.panels import escape
from app.lab.robot_collision import Collision
from app.lab.robot_contact import ContactFolder
from app.lab.robot_control import Control
from app.lab.robot_elastic import ElasticFolder
from app.lab.robot_exercises import ExerciseTypes
from app.lab.robot_model import RobotModel, numeric_note
from app.lab.robot_scene import RobotDrawing
from app.lab.tab import Tab, warning
from app.robots import units
from app.robots.newton_euler import NewtonEulerRobot
from app.services.lab_address import description_at

# A revolute slider's bound (rad), not π: a whole number of its 0.01 rad steps, so the ends read ±3.14
# and are reached exactly (±π is off that grid); 1.6 mrad short of a half-turn shows every pose that matters.
REVOLUTE_BOUND = 3.14


def reach_of(f: robots.CompiledRobot, d: robots.Description) -> float:
    """The robot's size: the distances between successive frames and to the tool at q = 0, plus strokes."""
    zero = np.zeros(d.n)
    T = f.frames(zero, d.values)
    steps = [np.linalg.norm(T[i + 1][:3, 3] - T[i][:3, 3]) for i in range(d.n)]
    tool = np.linalg.norm(f.tool(zero, d.values) - T[d.n][:3, 3])
    stroke = 0.3 * d.joint_types.count("P")  # a prismatic joint's nominal travel, m (its slider's range)
    reach = float(sum(steps) + tool + stroke)
    return reach if math.isfinite(reach) and reach > 1e-3 else 0.5


@dataclass
class JointRanges:
    """Each joint's slider ranges (q, q̇, q̈) and defaults, by its type and the robot's reach."""

    q: list[tuple[float, float, float, float]]
    dq: list[tuple[float, float, float, float]]
    ddq: list[tuple[float, float, float, float]]

    @classmethod
    def of(cls, kinds: str, reach: float) -> "JointRanges":
        q, dq, ddq = [], [], []
        length = float(f"{reach:.2g}")
        step = float(f"{length / 200:.1g}")
        for i, kind in enumerate(kinds):
            if kind == "R":
                q.append((-REVOLUTE_BOUND, REVOLUTE_BOUND, 0.01, round(0.3 + 0.1 * i, 2)))
                dq.append((-5.0, 5.0, 0.05, 0.5))
                ddq.append((-10.0, 10.0, 0.1, 1.0))
            else:
                q.append((-length, length, step, round(0.4 * length, 3)))
                dq.append((-2 * length, 2 * length, step, round(0.2 * length, 3)))
                ddq.append((-5 * length, 5 * length, 10 * step, round(0.5 * length, 3)))
        return cls(q, dq, ddq)


class RobotLab(Tab):
    """The robot lab of one connected tab."""

    def __init__(self, client: viser.ClientHandle, path: str | None):
        Tab.__init__(self, client)
        self.path = path
        self.drawing: RobotDrawing | None = None

    # The joint and parameter sliders, which every folder reads (the model folder's).
    @property
    def q(self) -> list[Slider]:
        return self.model.q

    @property
    def params(self) -> dict[str, Slider]:
        return self.model.params

    # -- building
    # A robot lab starts from its path (a seed, were one given, is loaded by the tab).
    def _build(self, seed: dict | None) -> bool:  # noqa: ARG002
        """The scene and panel for the robot its path names; a plain message if there is none."""
        gui = self.client.gui
        try:
            d = description_at(self.path or "")
        except robots.DescriptionError as error:
            gui.add_html(warning(f"No robot here: {error.field}: {error.rule}"))
            return False
        f = robots.dynamics(d)  # derived already by the page's route, or Newton-Euler's numbers
        if isinstance(f, NewtonEulerRobot):  # too large or too costly to derive
            m = None
            self.plane_normal = f.plane_normal(d.values)
        else:
            m = robots.model(d)
            self.plane_normal = m.plane_normal
        self.d, self.m, self.f = d, m, f
        self.kinds = d.joint_types
        self.reach = reach_of(f, d)
        self.ranges = JointRanges.of(self.kinds, self.reach)
        self.units_M = units.inertia_units(d)
        self.units_force = [units.force_unit(k) for k in self.kinds]
        if m is not None:
            self.units_a = units.coefficient_units(d, m.coefficients)
            self.units_Y = units.regressor_units(d, m.coefficients)
        self.drawing = RobotDrawing(self.client.scene, d, f, self.reach, [r[:2] for r in self.ranges.q])
        self._build_panel(gui)
        return True

    def _build_panel(self, gui: viser.GuiApi) -> None:
        d, n = self.d, self.d.n
        gui.add_markdown(
            f"**{escape(d.name)}** · {self.kinds} · {n} joint{'s' if n > 1 else ''}"
            + (" · planar" if self.plane_normal is not None else " · spatial")
            + (" · numeric (Newton–Euler)" if self.m is None else "")
        )
        if self.m is None:
            gui.add_html(numeric_note())
        self.model = RobotModel(self, gui)
        exercises = ExerciseTypes(self, gui)  # the solvers take either numeric model
        control = Control(self, gui, subfolders=(Collision, ContactFolder, ElasticFolder))
        self.folders = [self.model, exercises, control]
        with gui.add_folder("View", expand_by_default=False):
            self.frames_box = gui.add_checkbox("joint frames", initial_value=True)
            self.frames_box.on_update(lambda _e: self._show_frames())
            self.trail_box = gui.add_checkbox("tool trail", initial_value=True)
            self.trail_box.on_update(lambda _e: self._show_trail())
            gui.add_button("Frame the robot", icon=viser.Icon.FOCUS_CENTERED).on_click(
                lambda _e: self.frame_camera()
            )
        self.add_reset(gui)

    # -- controls
    def _show_frames(self) -> None:
        with self.lock:
            if self.drawing is not None and not self.closed:
                self.drawing.show_frames(bool(self.frames_box.value))

    def _show_trail(self) -> None:
        with self.lock:
            if self.drawing is not None and not self.closed:
                self.drawing.show_trail(bool(self.trail_box.value))

    def frame_camera(self) -> None:
        """Put the whole reachable robot in view (sampled over the joints' slider ranges)."""
        with self.lock:
            if self.drawing is None or self.closed:
                return
            rng = np.random.default_rng(0)
            lo = np.array([r[0] for r in self.ranges.q])
            hi = np.array([r[1] for r in self.ranges.q])
            samples = np.vstack([np.zeros(self.d.n), rng.uniform(lo, hi, (96, self.d.n))])
            self.drawing.frame_camera(self.client, samples, self.plane_normal)

    def reset(self) -> None:
        """Every control back to its default, the motion paused at t = 0, the camera reframed."""
        Tab.reset(self)
        self.frame_camera()

    def _defaults(self) -> None:
        """The folders' controls and the view's back to their defaults, the motion paused at t = 0."""
        if self.player is None:
            return
        Tab._defaults(self)
        self.frames_box.value = True
        self.trail_box.value = True
        if self.player.playing:
            self.player.toggle()
        self.player.scrubber.value = 0.0

    def close(self) -> None:
        with self.lock:
            Tab.close(self)
            self.drawing = None
