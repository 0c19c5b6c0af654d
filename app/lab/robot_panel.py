"""The lab of any described robot in one browser tab: joint and parameter sliders, live M, c, g, tau, Y a.

The sliders set a state (q, q̇, q̈) and the robot's parameter values; the readouts show the compiled
model there (app.robots.numeric), or, for a robot too large to derive symbolically, the numeric
Newton-Euler algorithm's M, c, g, tau (app.robots.newton_euler, as POST /api/robots/dynamics) and no Y a. Play moves each joint around the sliders' q
(app.robots.motion.periodic_motion) and the readouts and the τ(t) chart follow the motion. Every number
comes from app.robots; this module only reads controls, calls and draws.

The tab itself (its lock, life, player, recompute loop and animation) is app.lab.tab's; the other
folders (exercise types, control) play motions of their own on the same robot.
"""

import math
from dataclasses import dataclass

import numpy as np
import viser

from app import robots
from app.lab.controls import Slider, all_finite, fmt, fmt_vector
from app.lab.panels import Chart, Motion, escape
from app.lab.robot_collision import Collision
from app.lab.robot_contact import ContactFolder
from app.lab.robot_control import Control
from app.lab.robot_elastic import ElasticFolder
from app.lab.robot_exercises import ExerciseTypes
from app.lab.robot_regulation import SERIES_COLORS
from app.lab.robot_scene import RobotDrawing
from app.lab.tab import StatusLine, Tab, warning
from app.robots import units
from app.robots.motion import periodic_motion
from app.robots.newton_euler import NewtonEulerRobot
from app.services.lab_address import description_at

SAMPLES = 241  # points along one period of the played motion
READOUT_EVERY = 6  # ticks between readout updates while playing (5 Hz at 30 Hz)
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


def parameter_range(value: float, unit: str) -> tuple[float, float, float]:
    """(low, high, step) of a parameter's slider around its value, by its unit."""
    v = float(value)
    if unit == "rad":
        lo, hi = min(-math.pi, v), max(math.pi, v)
    elif unit == "kg":
        lo, hi = max(v / 20, 1e-3), max(4 * v, 1.0)  # a mass stays positive
    elif unit == "m/s^2":
        lo, hi = 0.0, max(2 * v, 20.0)
    else:
        lo, hi = min(0.0, 2 * v), max(0.0, 2 * v)
        if hi - lo < 1e-9:
            lo, hi = (-1.0, 1.0) if unit == "m" else (0.0, 1.0)
    step = float(f"{(hi - lo) / 200:.1g}")
    return lo, hi, step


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


@dataclass
class State:
    """What one recomputation produced: values, the state's quantities, the played motion."""

    values: dict[str, float]
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    tau: np.ndarray
    Y: np.ndarray | None  # None: no symbolic model, so no regressor
    a: np.ndarray | None
    Ya: np.ndarray | None
    motion: Motion
    motion_dq: np.ndarray
    motion_ddq: np.ndarray
    motion_M: np.ndarray
    motion_c: np.ndarray
    motion_g: np.ndarray
    motion_tau: np.ndarray
    motion_Ya: np.ndarray | None
    tool_path: np.ndarray


class RobotLab(Tab):
    """The robot lab of one connected tab."""

    def __init__(self, client: viser.ClientHandle, path: str | None):
        Tab.__init__(self, client)
        self.path = path
        self.state: State | None = None
        self.drawing: RobotDrawing | None = None
        self.exercises: ExerciseTypes | None = None
        self.control: Control | None = None
        self._ticks = 0

    # -- building
    # A robot lab starts from its path, never from a snapshot.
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
            gui.add_html(_numeric_note())
        self.status = StatusLine(gui)
        self.sliders: list[Slider] = []

        def slider(label, lo, hi, step, default) -> Slider:
            s = Slider(gui, label, lo, hi, step, default, self.request_recompute)
            self.sliders.append(s)
            return s

        with gui.add_folder("Joints"):
            self.q = [
                slider(f"q{i + 1} ({units.joint_unit(k)})", *self.ranges.q[i])
                for i, k in enumerate(self.kinds)
            ]
        with gui.add_folder("Joint velocities", expand_by_default=False):
            self.dq = [
                slider(f"q̇{i + 1} ({units.joint_unit(k, 1)})", *self.ranges.dq[i])
                for i, k in enumerate(self.kinds)
            ]
        with gui.add_folder("Joint accelerations", expand_by_default=False):
            self.ddq = [
                slider(f"q̈{i + 1} ({units.joint_unit(k, 2)})", *self.ranges.ddq[i])
                for i, k in enumerate(self.kinds)
            ]
        with gui.add_folder("Model at this state"):
            self.readout = gui.add_html("")
        with gui.add_folder("Linear parametrization Y a = τ", expand_by_default=False):
            self.param_readout = gui.add_html("")
        with gui.add_folder("Motion"):
            self.amplitude_R = self.amplitude_P = None
            if "R" in self.kinds:
                self.amplitude_R = slider("amplitude, revolute (rad)", 0.0, math.pi / 2, 0.01, 0.5)
            if "P" in self.kinds:
                top = self.ranges.q[self.kinds.index("P")][1]
                self.amplitude_P = slider("amplitude, prismatic (m)", 0.0, top, top / 100, round(top / 4, 3))
            self.period = slider("period T (s)", 0.5, 20.0, 0.1, 4.0)
            self.add_player(gui).toggle()  # start paused: the robot stands at the sliders' state
            self.chart = Chart(
                gui,
                "τ(t) along the motion",
                [
                    (f"τ{i + 1} ({self.units_force[i]})", SERIES_COLORS[i % len(SERIES_COLORS)])
                    for i in range(n)
                ],
            )
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = {}
            for name, value in d.values.items():
                unit = d.units.get(name, "")
                label = f"{name} ({units.pretty(unit)})" if unit else name
                self.params[name] = slider(label, *parameter_range(value, unit), value)
        self.exercises = ExerciseTypes(self, gui)  # the solvers take either numeric model
        self.control = Control(self, gui, subfolders=(Collision, ContactFolder, ElasticFolder))
        self.folders = [self.exercises, self.control]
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
        if self.player is None:
            return
        for s in self.sliders:
            s.reset()
        self.frames_box.value = True
        self.trail_box.value = True
        if self.player.playing:
            self.player.toggle()
        self.player.scrubber.value = 0.0

    # -- what the tab computes and shows: the model at the sliders' state and along their motion
    def recomputed(self) -> "RobotLab":
        return self

    def compute(self) -> State:
        """Read the controls and evaluate the compiled model at the state and along the motion."""
        f = self.f
        values = {name: s.read() for name, s in self.params.items()}
        q = np.array([s.read() for s in self.q])
        dq = np.array([s.read() for s in self.dq])
        ddq = np.array([s.read() for s in self.ddq])
        amp_R = self.amplitude_R.read() if self.amplitude_R else 0.0
        amp_P = self.amplitude_P.read() if self.amplitude_P else 0.0
        amplitude = np.array([amp_R if k == "R" else amp_P for k in self.kinds])
        period = self.period.read()
        t = np.linspace(0.0, period, SAMPLES)
        qs, dqs, ddqs = periodic_motion(q, amplitude, period, t)
        symbolic = self.m is not None
        return State(
            values=values,
            q=q,
            dq=dq,
            ddq=ddq,
            M=f.M(q, values),
            c=f.c(q, dq, values),
            g=f.g(q, values),
            tau=f.tau(q, dq, ddq, values),
            Y=f.Y(q, dq, ddq, values) if symbolic else None,
            a=f.coefficients(values) if symbolic else None,
            Ya=f.regressor_torque(q, dq, ddq, values) if symbolic else None,
            motion=Motion(t, qs),
            motion_dq=dqs,
            motion_ddq=ddqs,
            motion_M=f.M(qs, values),
            motion_c=f.c(qs, dqs, values),
            motion_g=f.g(qs, values),
            motion_tau=f.tau(qs, dqs, ddqs, values),
            motion_Ya=f.regressor_torque(qs, dqs, ddqs, values) if symbolic else None,
            tool_path=f.tool(qs, values),
        )

    def apply(self, s: State) -> str | None:
        """Show a recomputation: geometry for new values, trail, chart, readouts, pose."""
        previous = self.state
        if previous is None or previous.values != s.values:
            self.drawing.set_values(s.values)
            self.drawing.show_frames(bool(self.frames_box.value))
        self.state = s
        self.drawing.set_trail(s.tool_path)
        self.player.set_duration(s.motion.duration)
        t = self.player.t
        self.chart.set_data(s.motion.t, list(s.motion_tau.T), t)
        self.show(t, force=True)
        if not all_finite(s.M, s.c, s.g, s.tau, *(x for x in (s.Y, s.a) if x is not None)):
            return "The model gave a non-finite number at this setting; readouts show —."
        return None

    def motion(self) -> Motion | None:
        return None if self.state is None else self.state.motion

    # -- showing a time of the motion
    def _at_sliders(self) -> bool:
        return self.player is None or (not self.player.playing and self.player.t <= 0.0)

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot and (at most 5 times a second while playing) update the readouts."""
        s = self.state
        if s is None:
            return
        if self._at_sliders():
            if not self.folder_playing():  # an exercise's played motion holds the robot
                self.drawing.set_pose(s.q)
            self._readouts(s.q, s.dq, s.ddq, s.M, s.c, s.g, s.tau, s.Ya, s.Y, s.a, None)
            self.chart.mark(0.0, force=force)
            return
        k = s.motion.index(t)
        self.drawing.set_pose(s.motion.q[k])
        self._ticks += 1
        if force or self._ticks % READOUT_EVERY == 0:
            self._readouts(
                s.motion.q[k],
                s.motion_dq[k],
                s.motion_ddq[k],
                s.motion_M[k],
                s.motion_c[k],
                s.motion_g[k],
                s.motion_tau[k],
                None if s.motion_Ya is None else s.motion_Ya[k],
                None,
                s.a,
                float(s.motion.t[k]),
            )
        self.chart.mark(t, force=force)

    def _readouts(self, q, dq, ddq, M, c, g, tau, Ya, Y, a, t: float | None) -> None:
        kinds, force = self.kinds, self.units_force
        where = (
            "at the sliders' state"
            if t is None
            else f"along the motion at t = {fmt(t, 's')} (pause and scrub, or Reset to return to the sliders)"
        )
        state = (
            f"q = {fmt_vector(q, [units.joint_unit(k) for k in kinds])}<br>"
            f"q̇ = {fmt_vector(dq, [units.joint_unit(k, 1) for k in kinds])}<br>"
            f"q̈ = {fmt_vector(ddq, [units.joint_unit(k, 2) for k in kinds])}"
        )
        self.readout.content = (
            f"<div style='font-size:0.85em'><p style='margin:0 0 4px'><i>{where}</i></p>"
            f"<p style='margin:0 0 4px'>{state}</p>"
            f"<b>M(q)</b>{_matrix(M, self.units_M, 'robot-M')}"
            f"<b>c(q, q̇)</b> = <span id='robot-c'>{fmt_vector(c, force)}</span><br>"
            f"<b>g(q)</b> = <span id='robot-g'>{fmt_vector(g, force)}</span><br>"
            f"<b>τ</b> = M q̈ + c + g = <span id='robot-tau'>{fmt_vector(tau, force)}</span></div>"
        )
        if a is None:
            self.param_readout.content = _numeric_note()
            return
        regressor = (
            f"<b>Y(q, q̇, q̈)</b>{_matrix(Y, self.units_Y, 'robot-Y')}"
            if Y is not None
            else "<i>Y along the motion: pause at t = 0 to see it at the sliders' state.</i><br>"
        )
        self.param_readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>a</b> ({len(a)} coefficients, minimal) = {fmt_vector(a, self.units_a)}<br>"
            f"{regressor}"
            f"<b>Y a</b> = <span id='robot-Ya'>{fmt_vector(Ya, force)}</span> (equals τ)</div>"
        )

    def close(self) -> None:
        with self.lock:
            Tab.close(self)
            self.drawing = None


def _matrix(rows, unit_rows, element_id: str) -> str:
    """A matrix as an HTML table, each entry with its unit."""
    cells = "".join(
        "<tr>"
        + "".join(f"<td style='padding:0 6px'>{fmt(v, u)}</td>" for v, u in zip(row, urow, strict=True))
        + "</tr>"
        for row, urow in zip(np.asarray(rows), unit_rows, strict=True)
    )
    return (
        f"<div style='overflow-x:auto'><table id='{element_id}' "
        f"style='font-family:monospace;font-size:0.85em'>{cells}</table></div>"
    )


def _numeric_note() -> str:
    """What a robot too large to derive gets, and what it does not."""
    return (
        "<div role='note' style='font-size:0.85em'>This robot is too large to derive symbolically "
        "on request (its derivation is estimated to take too long, or its DH angles are not multiples "
        "of π/2): "
        "M(q), c, g and τ are computed numerically by the Newton–Euler algorithm, as "
        "<code>POST /api/robots/dynamics</code> does, and so are the exercise types below. Y a, the "
        "symbolic linear parametrization, and h in closed form need a derivable robot.</div>"
    )
