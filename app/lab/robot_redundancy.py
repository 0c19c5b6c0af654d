"""Redundancy on the lab's robot: the tool tracks a circle under a chosen scheme, and the self-motion.

The folder reads the scheme and its parameters, builds the task (the tool point's position in the
robot's plane, or x, y, z in space) and a circle about where the tool is at the joint sliders' q, and
calls the solver of POST /api/robots/redundancy/simulate (app.robots.redundancy.simulate). Its answer
is charted (q̇(t) against the bounds, ‖q̇(t)‖, the task error, H(q(t))) and played on the robot; the
dynamic schemes (the torques minimizing ‖τ‖², ‖τ‖²_{M⁻¹}, ‖τ‖²_{M⁻²}) drive the robot's dynamics
(app.robots.control.dynamic_redundancy), where ‖q̇(t)‖ shows the minimum-torque one's growth. The
self-motion (app.robots.redundancy.self_motion) is played the same way, λ as its time: the arm
moves while the tool stays. Nothing here computes physics.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import LatestSolve, note
from app.lab.panels import Motion
from app.lab.robot_playback import Playback
from app.lab.tab import Folder
from app.robots import units
from app.robots.control import dynamic_redundancy
from app.robots.control.plant import plant
from app.robots.description import Description
from app.robots.field_error import FieldError
from app.robots.redundancy import simulate as simulation
from app.robots.redundancy.inverses import manipulability
from app.robots.redundancy.kinematics import Chain, chain
from app.robots.redundancy.self_motion import self_motion
from app.robots.redundancy.solve import Dynamics, Scheme
from app.robots.redundancy.tasks import Task, evaluate

SAMPLES = 201
RATE = 200.0  # Hz, the simulated control loop's (the route's default is 1 kHz; 200 Hz charts alike)
KP, KD = 10.0, 7.0  # the route's default task feedback gains (1/s^2, 1/s at acceleration level)
SELF_MOTION = 1.5  # λ from -1.5 to 1.5 (rad or m along the joints' unit null-space direction)
SERIES_COLORS = ("#1f6fd1", "#e07b00", "#2a9d55", "#a23fb0", "#c83737", "#4b4bc8")
BOUND_COLOR = "#888888"
SCHEMES = {
    "pseudoinverse: q̇ = J# ṙ": "pseudoinverse",
    "damped least squares (μ)": "damped",
    "null space: raise manipulability (k)": "manipulability",
    "null space: keep mid joint range (k)": "joint-range",
    "SNS: saturate in the null space (bound)": "sns",
    "SNS optimal: the largest task scale (bound)": "sns-optimal",
    "dynamic: min ‖τ‖², the torque norm": "identity",
    "dynamic: min ‖τ‖²_{M⁻¹}": "inverse-inertia",
    "dynamic: min ‖τ‖²_{M⁻²}, the acceleration": "inverse-inertia-squared",
}
TORQUE_WEIGHTS = ("identity", "inverse-inertia", "inverse-inertia-squared")


@dataclass(frozen=True)
class Request:
    """One press of "simulate": the robot's chain, the task and scheme, and the inputs as they were then."""

    c: Chain
    task: Task
    scheme: Scheme
    d: Description  # with values: the robot's dynamics, for the torque schemes
    values: dict[str, float]
    q0: np.ndarray
    center: np.ndarray
    radius: float
    period: float
    duration: float
    bound: float | None


def tool_task(c: Chain) -> Task:
    """The tool point's position in the robot's plane (planar robots) or in space."""
    if c.normal is None:
        return Task("position", ("x", "y", "z"))
    return Task("position", tuple(sorted(("x", "y", "z")[i] for i in c.plane)))


def simulated(r: Request) -> dict:
    """The simulation route's solver on a circle about the tool's start (in an admitted job)."""
    reference = simulation.compiled(simulation.circle(r.center, r.radius, r.period, (0, 1)))
    tracked = [simulation.Tracked(r.task, reference)]
    if r.scheme.name == "min-torque":
        robot = plant(r.d, r.values)
        dynamics = Dynamics(M=robot.M, n=robot.bias)
        out = dynamic_redundancy.simulate(
            r.c, tracked, r.scheme, dynamics, r.q0, None, r.duration, SAMPLES, KP, KD
        )
    else:
        out = simulation.simulate(r.c, tracked, r.scheme, r.q0, r.duration, RATE, SAMPLES)
    answer = {k: np.asarray(v, dtype=float) for k, v in out.items() if len(v)}
    if "H" not in answer:  # only the manipulability scheme needs it; the chart shows it for every scheme
        answer["H"] = np.array([manipulability(evaluate(r.c, r.task, q).J) for q in answer["q"]])
    if not all_finite(*answer.values()):
        raise FieldError("scheme", "the simulation left the finite numbers (near a singularity?)")
    return answer


class Redundancy(Folder):
    """The folder of one tab: scheme, circle, simulate and self-motion buttons, readouts, charts, players."""

    def __init__(self, lab, gui: viser.GuiApi, values: Callable[[], dict[str, float]]):
        self.lab = self.tab = lab
        self.parameters = values  # the lab's parameter values now, by name
        self.kinds = kinds = lab.kinds
        self.result: dict | None = None
        self.path: np.ndarray | None = None
        self.solves = LatestSolve(lab, simulated, self._answered, self._progress_sim, self._refused_sim)
        self.moves = LatestSolve(lab, _self_motion, self._moved, self._progress_self, self._refused_self)
        joint = [units.joint_unit(k) for k in kinds]
        rate = [units.joint_unit(k, 1) for k in kinds]
        n = len(kinds)
        with gui.add_folder("Redundancy: the tool on a circle", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>The task is the tool point's position; the reference a "
                "circle through where the tool is at the joint sliders' q. Each scheme's q̇ is applied "
                "at 200 Hz with feedback on the task error; a dynamic scheme's torque drives the robot's "
                "M(q) q̈ + n = τ from rest (the solver of "
                "<code>POST /api/robots/redundancy/simulate</code>).</div>"
            )
            self.scheme = gui.add_dropdown("scheme", tuple(SCHEMES), initial_value=next(iter(SCHEMES)))
            self.radius = gui.add_number(
                "circle radius (m)", initial_value=0.1, min=0.001, max=10.0, step=0.001
            )
            self.period = gui.add_number("circle period (s)", initial_value=4.0, min=0.5, max=60.0, step=0.1)
            self.duration = gui.add_number("duration T (s)", initial_value=4.0, min=0.1, max=20.0, step=0.1)
            self.damping = gui.add_number("μ, damping (m)", initial_value=0.05, min=1e-4, max=10.0, step=1e-3)
            self.gain = gui.add_number(
                "k, null-space gain (1/s)", initial_value=1.0, min=0.0, max=100.0, step=0.1
            )
            self.bound = gui.add_number(
                "SNS bound |q̇i| (rad/s or m/s)", initial_value=1.0, min=0.01, max=100.0, step=0.01
            )
            gui.add_button("simulate the circle").on_click(lambda _e: self.solves.request(self._request))
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, redundancy (s)", self._readout)
            self.dq_chart = self.playback.chart(
                "q̇(t) of the scheme (dashed: the SNS bounds)",
                [(f"q̇{i + 1} ({rate[i]})", _color(i)) for i in range(n)]
                + [("+bound", BOUND_COLOR), ("−bound", BOUND_COLOR)],
                dashed=(n, n + 1),
            )
            self.speed_chart = self.playback.chart(
                "‖q̇(t)‖, the joint speed (min ‖τ‖²'s null-space motion grows)",
                [(f"‖q̇‖ ({self._speed_unit()})", "#a23fb0")],
            )
            self.e_chart = self.playback.chart("‖r_d − r(q)‖, the task error", [("‖e‖ (mm)", "#333333")])
            self.H_chart = self.playback.chart(
                "H(q(t)) = √det(J Jᵀ), the manipulability",
                [("H (m²)" if set(kinds) == {"R"} else "H", "#2a9d55")],
            )
            gui.add_button("self-motion at the sliders' q").on_click(
                lambda _e: self.moves.request(self._move)
            )
            self.self_out = gui.add_html("")
            self.self_play = Playback(lab, gui, f"self-motion, λ + {SELF_MOTION:g}", self._self_readout)
            self.q_chart = self.self_play.chart(
                "q(λ) along the self-motion", [(f"q{i + 1} ({joint[i]})", _color(i)) for i in range(n)]
            )
            self.drift_chart = self.self_play.chart(
                "‖r(q(λ)) − r(q(0))‖, the tool held", [("drift (m)", "#333333")]
            )
        self.playbacks = [self.playback, self.self_play]

    # -- inputs, read in the tab's callback
    def _chain(self) -> Chain:
        return chain(self.lab.d, self.parameters())

    def _number(self, handle, field: str) -> float:
        value = float(handle.value)
        if not (np.isfinite(value) and handle.min <= value <= handle.max):
            raise FieldError(field, f"a number in [{handle.min:g}, {handle.max:g}]")
        return value

    def _request(self) -> Request:
        c = self._chain()
        task = tool_task(c)
        q0 = np.array([s.read() for s in self.lab.q])
        name = SCHEMES.get(self.scheme.value, "pseudoinverse")
        n = len(self.kinds)
        bound = self._number(self.bound, "bound")
        if name == "damped":
            scheme = Scheme("damped", damping=self._number(self.damping, "damping"))
        elif name in ("manipulability", "joint-range"):
            low = tuple(r[0] for r in self.lab.ranges.q)
            high = tuple(r[1] for r in self.lab.ranges.q)
            scheme = Scheme(
                "null-space", objective=name, gain=self._number(self.gain, "gain"), q_min=low, q_max=high
            )
        elif name in ("sns", "sns-optimal"):
            scheme = Scheme(name, low=(-bound,) * n, high=(bound,) * n)
        elif name in TORQUE_WEIGHTS:
            scheme = Scheme("min-torque", weight=name)
        else:
            scheme = Scheme("pseudoinverse")
        return Request(
            c,
            task,
            scheme,
            self.lab.d,
            self.parameters(),
            q0,
            evaluate(c, task, q0).value,
            self._number(self.radius, "radius"),
            self._number(self.period, "period"),
            self._number(self.duration, "duration"),
            bound if name in ("sns", "sns-optimal") else None,
        )

    def _move(self) -> tuple[Chain, Task, np.ndarray]:
        c = self._chain()
        return c, tool_task(c), np.array([s.read() for s in self.lab.q])

    # -- under the tab's lock, for the newest request only
    def _progress_sim(self, text: str) -> None:
        self.out.content = text

    def _refused_sim(self, text: str) -> None:
        self.result = None
        self.playback.clear()
        self.out.content = text

    def _answered(self, request: Request, r: dict) -> None:
        self.result = r
        t, dq = r["t"], r["dq"]
        ones = np.ones(len(t))
        bound = request.bound if request.bound is not None else np.nan
        self.dq_chart.set_data(t, [*dq.T, bound * ones, -bound * ones], 0.0)
        speed = np.linalg.norm(dq, axis=1)
        self.speed_chart.set_data(t, [speed], 0.0)
        error = np.linalg.norm(r["error"], axis=1)
        self.e_chart.set_data(t, [1e3 * error], 0.0)  # in mm: the charts' ticks show few digits
        if "H" in r and len(r["H"]) == len(t):
            self.H_chart.set_data(t, [r["H"]], 0.0)
        self.playback.load(Motion(t, r["q"]))
        largest = float(np.abs(dq).max())
        scale = f", smallest task scale {fmt(float(r['scale'].min()))}" if "scale" in r else ""
        self.out.content = note(
            f"‖e(T)‖ = <span id='redundancy-error'>{fmt(float(error[-1]), 'm')}</span> "
            f"(from {fmt(float(error[0]), 'm')}); largest |q̇i| = {fmt(largest)}{scale}; "
            f"‖q̇(T)‖ = <span id='redundancy-speed'>{fmt(float(speed[-1]), self._speed_unit())}</span>"
        )

    def _progress_self(self, text: str) -> None:
        self.self_out.content = text

    def _refused_self(self, text: str) -> None:
        self.path = None
        self.self_play.clear()
        self.self_out.content = text

    # LatestSolve calls back with (request, answer).
    def _moved(self, request, answer: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:  # noqa: ARG002
        lam, q, drift = answer
        self.path = q
        self.q_chart.set_data(lam + SELF_MOTION, list(q.T), 0.0)
        self.drift_chart.set_data(lam + SELF_MOTION, [1e3 * drift], 0.0)
        self.self_play.load(Motion(lam + SELF_MOTION, q))
        self.self_out.content = note(
            f"the tool moves at most <span id='self-motion-drift'>{fmt(float(drift.max()), 'm')}</span> "
            f"while the joints move {fmt(2 * SELF_MOTION, self._joint_norm_unit())} along the null space of J "
            f"(λ from −{SELF_MOTION:g} to {SELF_MOTION:g}; λ = 0 is the sliders' q)"
        )

    def _readout(self, k: int) -> str:
        rate = [units.joint_unit(kind, 1) for kind in self.kinds]
        return f"q̇ = {fmt_vector(self.result['dq'][k], rate)}"

    def _self_readout(self, k: int) -> str:
        joint = [units.joint_unit(kind) for kind in self.kinds]
        lam = 2 * SELF_MOTION * k / (len(self.path) - 1) - SELF_MOTION
        return f"λ = {fmt(lam, self._joint_norm_unit())}, q = {fmt_vector(self.path[k], joint)}"

    def _joint_norm_unit(self) -> str:
        """The unit of a length in joint space: rad, m, or both mixed."""
        kinds = set(self.kinds)
        return "rad" if kinds == {"R"} else "m" if kinds == {"P"} else "rad or m"

    def _speed_unit(self) -> str:
        unit = self._joint_norm_unit()
        return {"rad": "rad/s", "m": "m/s"}.get(unit, "rad/s or m/s")

    def stop(self) -> None:
        """Supersede every request so far (stopping the admitted simulation and self-motion)."""
        self.solves.stop()
        self.moves.stop()


def _self_motion(request: tuple[Chain, Task, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """λ, q(λ) both ways from q0, and the tool's drift from where it started (in an admitted job)."""
    c, task, q0 = request
    back = self_motion(c, task, q0, -SELF_MOTION, 150)[::-1]
    ahead = self_motion(c, task, q0, SELF_MOTION, 150)
    q = np.vstack([back, ahead[1:]])
    lam = np.linspace(-SELF_MOTION, SELF_MOTION, len(q))
    start = evaluate(c, task, q0).value
    drift = np.array([np.linalg.norm(evaluate(c, task, qk).value - start) for qk in q])
    return lam, q, drift


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
