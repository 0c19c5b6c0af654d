"""The robot lab's model folder: joint and parameter sliders, live M, c, g, tau, Y a, and a played motion.

The sliders set a state (q, q̇, q̈) and the robot's parameter values; the readouts show the compiled
model there (app.robots.numeric), or, for a robot too large to derive symbolically, the numeric
Newton-Euler algorithm's M, c, g, tau (app.robots.newton_euler, as POST /api/robots/dynamics) and no Y a. Play moves each joint around the sliders' q
(app.robots.motion.periodic_motion) and the readouts and the τ(t) chart follow the motion. Every number
comes from app.robots; this module only reads controls, calls and draws. It is a Folder of the robot
lab's tab (app.lab.robot_panel), which holds the robot, its drawing and its other folders.
"""

import math
from dataclasses import dataclass

import numpy as np
import viser

from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.panels import Chart, Motion
from app.lab.robot_regulation import SERIES_COLORS
from app.lab.tab import Folder
from app.robots import units
from app.robots.motion import periodic_motion

SAMPLES = 241  # points along one period of the played motion
READOUT_EVERY = 6  # ticks between readout updates while playing (5 Hz at 30 Hz)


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
class Quantities:
    """M, c, g, tau and Y a (None without a symbolic model) at one state, or at each sample of a motion."""

    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    tau: np.ndarray
    Ya: np.ndarray | None

    @classmethod
    def of(cls, f, q, dq, ddq, values: dict[str, float], symbolic: bool) -> "Quantities":
        """The compiled model's, at q, q̇, q̈ (one state, or a motion's samples row by row)."""
        Ya = f.regressor_torque(q, dq, ddq, values) if symbolic else None
        return cls(f.M(q, values), f.c(q, dq, values), f.g(q, values), f.tau(q, dq, ddq, values), Ya)

    def sample(self, k: int) -> "Quantities":
        """Sample k's of a motion's."""
        return Quantities(
            self.M[k], self.c[k], self.g[k], self.tau[k], None if self.Ya is None else self.Ya[k]
        )


@dataclass
class State:
    """What one recomputation produced: values, the state and its quantities, the played motion and its."""

    values: dict[str, float]
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    here: Quantities
    Y: np.ndarray | None  # None: no symbolic model, so no regressor
    a: np.ndarray | None
    motion: Motion
    motion_dq: np.ndarray
    motion_ddq: np.ndarray
    along: Quantities  # at each sample of the motion
    tool_path: np.ndarray


class RobotModel(Folder):
    """The model of the lab's robot at the sliders' state and along their motion (the tab's player)."""

    title = "Model at this state"
    computes = True

    def __init__(self, lab, gui: viser.GuiApi):
        self.lab = lab
        self.state: State | None = None
        self.motion: Motion | None = None
        self._ticks = 0
        Folder.__init__(self, lab, gui)

    def build(self) -> None:
        """The state's and parameters' sliders, the readouts, the motion and the tab's player."""
        gui = self.gui
        lab = self.lab
        d, n = lab.d, lab.d.n
        slider = self.slider
        with gui.add_folder("Joints"):
            self.q = [
                slider(f"q{i + 1} ({units.joint_unit(k)})", *lab.ranges.q[i]) for i, k in enumerate(lab.kinds)
            ]
        with gui.add_folder("Joint velocities", expand_by_default=False):
            self.dq = [
                slider(f"q̇{i + 1} ({units.joint_unit(k, 1)})", *lab.ranges.dq[i])
                for i, k in enumerate(lab.kinds)
            ]
        with gui.add_folder("Joint accelerations", expand_by_default=False):
            self.ddq = [
                slider(f"q̈{i + 1} ({units.joint_unit(k, 2)})", *lab.ranges.ddq[i])
                for i, k in enumerate(lab.kinds)
            ]
        with gui.add_folder("Model at this state"):
            self.readout = gui.add_html("")
        with gui.add_folder("Linear parametrization Y a = τ", expand_by_default=False):
            self.param_readout = gui.add_html("")
        with gui.add_folder("Motion"):
            self.amplitude_R = self.amplitude_P = None
            if "R" in lab.kinds:
                self.amplitude_R = slider("amplitude, revolute (rad)", 0.0, math.pi / 2, 0.01, 0.5)
            if "P" in lab.kinds:
                top = lab.ranges.q[lab.kinds.index("P")][1]
                self.amplitude_P = slider("amplitude, prismatic (m)", 0.0, top, top / 100, round(top / 4, 3))
            self.period = slider("period T (s)", 0.5, 20.0, 0.1, 4.0)
            lab.add_player(gui).toggle()  # start paused: the robot stands at the sliders' state
            self.chart = Chart(
                gui,
                "τ(t) along the motion",
                [
                    (f"τ{i + 1} ({lab.units_force[i]})", SERIES_COLORS[i % len(SERIES_COLORS)])
                    for i in range(n)
                ],
            )
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = {}
            for name, value in d.values.items():
                unit = d.units.get(name, "")
                label = f"{name} ({units.pretty(unit)})" if unit else name
                self.params[name] = slider(label, *parameter_range(value, unit), value)

    def compute(self) -> State:
        """Read the controls and evaluate the compiled model at the state and along the motion."""
        f = self.lab.f
        values = {name: s.read() for name, s in self.params.items()}
        q = np.array([s.read() for s in self.q])
        dq = np.array([s.read() for s in self.dq])
        ddq = np.array([s.read() for s in self.ddq])
        amp_R = self.amplitude_R.read() if self.amplitude_R else 0.0
        amp_P = self.amplitude_P.read() if self.amplitude_P else 0.0
        amplitude = np.array([amp_R if k == "R" else amp_P for k in self.lab.kinds])
        period = self.period.read()
        t = np.linspace(0.0, period, SAMPLES)
        qs, dqs, ddqs = periodic_motion(q, amplitude, period, t)
        symbolic = self.lab.m is not None
        return State(
            values=values,
            q=q,
            dq=dq,
            ddq=ddq,
            here=Quantities.of(f, q, dq, ddq, values, symbolic),
            Y=f.Y(q, dq, ddq, values) if symbolic else None,
            a=f.coefficients(values) if symbolic else None,
            motion=Motion(t, qs),
            motion_dq=dqs,
            motion_ddq=ddqs,
            along=Quantities.of(f, qs, dqs, ddqs, values, symbolic),
            tool_path=f.tool(qs, values),
        )

    def apply(self, s: State) -> str | None:
        """Show a recomputation: geometry for new values, trail, chart, readouts, pose."""
        previous = self.state
        if previous is None or previous.values != s.values:
            self.lab.drawing.set_values(s.values)
            self.lab.drawing.show_frames(bool(self.lab.frames_box.value))
        self.state, self.motion = s, s.motion
        self.lab.drawing.set_trail(s.tool_path)
        self.lab.player.set_duration(s.motion.duration)
        t = self.lab.player.t
        self.chart.set_data(s.motion.t, list(s.along.tau.T), t)
        self.show(t, force=True)
        here = s.here
        if not all_finite(here.M, here.c, here.g, here.tau, *(x for x in (s.Y, s.a) if x is not None)):
            return "The model gave a non-finite number at this setting; readouts show —."
        return None

    def _at_sliders(self) -> bool:
        return self.lab.player is None or (not self.lab.player.playing and self.lab.player.t <= 0.0)

    def show(self, t: float, force: bool = False) -> None:
        """Pose the robot and (at most 5 times a second while playing) update the readouts."""
        s = self.state
        if s is None:
            return
        if self._at_sliders():
            if not self.lab.folder_playing():  # an exercise's played motion holds the robot
                self.lab.drawing.set_pose(s.q)
            self._readouts(s.q, s.dq, s.ddq, s.here, s.Y, s.a, None)
            self.chart.mark(0.0, force=force)
            return
        k = s.motion.index(t)
        self.lab.drawing.set_pose(s.motion.q[k])
        self._ticks += 1
        if force or self._ticks % READOUT_EVERY == 0:
            at = s.along.sample(k)
            self._readouts(
                s.motion.q[k], s.motion_dq[k], s.motion_ddq[k], at, None, s.a, float(s.motion.t[k])
            )
        self.chart.mark(t, force=force)

    def _readouts(self, q, dq, ddq, x: Quantities, Y, a, t: float | None) -> None:
        kinds, force, n = self.lab.kinds, self.lab.units_force, len(q)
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
        inertia = _matrix(x.M, self.lab.units_M, "robot-M", _names("", n), _names("", n), "i \\ j")
        self.readout.content = (
            f"<div style='font-size:0.85em'><p style='margin:0 0 4px'><i>{where}</i></p>"
            f"<p style='margin:0 0 4px'>{state}</p>"
            f"<b>M(q)</b>{inertia}"
            f"<b>c(q, q̇)</b> = <span id='robot-c'>{fmt_vector(x.c, force)}</span><br>"
            f"<b>g(q)</b> = <span id='robot-g'>{fmt_vector(x.g, force)}</span><br>"
            f"<b>τ</b> = M q̈ + c + g = <span id='robot-tau'>{fmt_vector(x.tau, force)}</span></div>"
        )
        if a is None:
            self.param_readout.content = numeric_note()
            return
        regressor = (
            f"<b>Y(q, q̇, q̈)</b>{_matrix(Y, self.lab.units_Y, 'robot-Y', _names('a', len(a)), _names('τ', n), '')}"
            if Y is not None
            else "<i>Y along the motion: pause at t = 0 to see it at the sliders' state.</i><br>"
        )
        self.param_readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>a</b> ({len(a)} coefficients, minimal) = {fmt_vector(a, self.lab.units_a)}<br>"
            f"{regressor}"
            f"<b>Y a</b> = <span id='robot-Ya'>{fmt_vector(x.Ya, force)}</span> (equals τ)</div>"
        )


def _names(prefix: str, count: int) -> list[str]:
    """Headers of a matrix's rows or columns: prefix1 ... prefixN."""
    return [f"{prefix}{k}" for k in range(1, count + 1)]


def _matrix(rows, unit_rows, element_id: str, columns: list[str], row_names: list[str], corner: str) -> str:
    """A matrix as an HTML table, each entry with its unit, its rows and columns named in headers (a
    screen reader says which entry it reads; axe requires them of a table beyond 3 x 3)."""
    head = f"<th style='font-weight:normal;white-space:nowrap'>{corner}</th>" + "".join(
        f"<th scope='col' style='font-weight:normal;padding:0 6px'>{name}</th>" for name in columns
    )
    cells = "".join(
        f"<tr><th scope='row' style='font-weight:normal;padding:0 6px'>{name}</th>"
        + "".join(f"<td style='padding:0 6px'>{fmt(v, u)}</td>" for v, u in zip(row, urow, strict=True))
        + "</tr>"
        for name, row, urow in zip(row_names, np.asarray(rows), unit_rows, strict=True)
    )
    return (
        f"<div style='overflow-x:auto'><table id='{element_id}' "
        f"style='font-family:monospace;font-size:0.85em'><tr>{head}</tr>{cells}</table></div>"
    )


def numeric_note() -> str:
    """What a robot too large to derive gets, and what it does not."""
    return (
        "<div role='note' style='font-size:0.85em'>This robot is too large to derive symbolically "
        "on request (its derivation is estimated to take too long, or its DH angles are not multiples "
        "of π/2): "
        "M(q), c, g and τ are computed numerically by the Newton–Euler algorithm, as "
        "<code>POST /api/robots/dynamics</code> does, and so are the exercise types below. Y a, the "
        "symbolic linear parametrization, and h in closed form need a derivable robot.</div>"
    )
