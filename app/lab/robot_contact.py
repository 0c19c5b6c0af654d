"""Contact on the lab's robot: the tool against a compliant wall (impedance, admittance) or sliding on a
rigid frictionless surface (hybrid force/velocity control).

The sub-folder reads the law. Against the wall: where it is (a distance ahead of the tool along one
task axis), its stiffness K_e and damping D_e, the target impedance (M_d, D_d, K_d, one value for every
component), the rest point x_d past the tool, how the force is sensed, and for the admittance law the
gains of the inner position loop that tracks the target's reference x_r; the engine simulates the loop
on the robot at the lab's values from rest at the joint sliders' q with the wall's force mapped by Jᵀ
(app.robots.control.interaction), and solves the steady state's contact force in closed form. On the
surface (through the tool and the direction to the base): the normal force F_n, the speed v_t along it
toward the base and the velocity gain K_v; the engine (app.robots.control.constraints) states the task's natural and artificial
constraints, simulates the hybrid law with the surface's reaction as the constrained dynamics'
multiplier, and that multiplier is the normal force. Every law runs on the Control folder's model of
the robot (its model error included): with the exact model the admittance's inner loop has nothing
to correct, so only a model error shows what its gains do. The wall or the surface is drawn in the 3D scene;
the forces and the tangential velocity are charted against their set points. Nothing here computes
physics. The tool's position is the task: on a redundant arm (more joints than its components) the
engine damps the self-motion; a robot of fewer joints than them has no contact folder.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from html import escape
from typing import TypeVar

import numpy as np
import viser

from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import note
from app.lab.panels import Motion
from app.lab.robot_control import SERIES_COLORS, masses, samples_for
from app.lab.robot_playback import Playback
from app.lab.robot_scene import rotation_between, wxyz
from app.lab.shown_answer import ShownAnswer
from app.robots.control import constraints as H
from app.robots.control import interaction as I
from app.robots.control.loop import simulate
from app.robots.control.plant import Plant, plant
from app.robots.description import Description
from app.robots.exercises import typed
from app.robots.field_error import FieldError

WALL_COLOR = (150, 150, 170)
Result = TypeVar("Result")
SURFACE_COLOR = (120, 130, 120)
STEADY_COLOR = "#888888"
ADMITTANCE = "admittance: x_r tracked by an inner position loop"
HYBRID = "hybrid force/velocity on a rigid surface"
LAWS = {
    "impedance, F measured (fed back)": "measured",
    "impedance, F_d in place of F": "desired",
    "impedance, no force sensor": "none",
    ADMITTANCE: "admittance",
    HYBRID: "hybrid",
}
WALL_INPUTS = ("distance", "Ke", "De", "M_d", "D_d", "K_d", "depth")
USED = {"admittance": (*WALL_INPUTS, "KP", "KD"), "hybrid": ("F_n", "v_t", "K_v")}  # else the wall's
F_CHART = "f(t), the wall's normal force (dashed: steady state)"
X_R_CHART = "δ(t), depth into the wall of the tool and of x_r (dashed)"
SURFACE_FORCE_CHART = "f(t), the surface's normal force on the tool (dashed: F_n)"
V_T_CHART = "v_t(t), the tool's velocity along the surface (dashed: the set v_t)"


@dataclass(frozen=True)
class ContactRequest:
    """One press of "simulate the contact": the robot, start, law and its inputs as they were then."""

    d: Description
    q0: np.ndarray
    law: str  # a value of LAWS; the inputs another law reads are 0
    distance: float  # m, from the tool to the wall, toward the base
    Ke: float
    De: float
    M_d: float
    D_d: float
    K_d: float
    depth: float  # m, x_d past the tool, toward the base
    KP: float  # 1/s², the admittance's inner position loop
    KD: float  # 1/s
    F_n: float  # N, the hybrid law's normal force
    v_t: float  # m/s, its speed along the surface's first tangent
    K_v: float  # 1/s, its velocity gain
    T: float
    model: dict[str, float] = field(default_factory=dict)  # the controller's own values (a model error)


@dataclass(frozen=True)
class Contact:
    """The loop against the wall: t, q, the normal force f(t), the wall, and the steady state; under the
    admittance law the reference x_r(t) too."""

    t: np.ndarray
    q: np.ndarray
    f: np.ndarray
    wall: "I.Wall"
    steady: "I.SteadyState"
    axes: tuple[int, ...]
    depth: np.ndarray  # (N,) m: the tool's penetration into the wall
    x_r_depth: np.ndarray | None = None  # (N,) m: the admittance reference's


@dataclass(frozen=True)
class Slide:
    """The hybrid loop on the surface: t, q, the surface's normal force f(t) (the multiplier), the tool's
    tangential velocity v(t) (N, m-1), the task, its constraints and the largest drift off the surface."""

    t: np.ndarray
    q: np.ndarray
    f: np.ndarray
    v: np.ndarray
    surface: "H.Surface"
    task: "H.Hybrid"
    constraints: list["H.Constraint"]
    drift: float
    axes: tuple[int, ...]


def task_space(d: Description) -> "I.ToolSpace":
    """Every position component the tool moves along: a redundant arm's self-motion damped by the
    engine's null-space term, and a robot of fewer joints than those components refused by its rule."""
    task = I.position_task(d)
    return I.tool_space(d, task=task if len(task) <= d.n else None)


def outward(space: "I.ToolSpace", q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The tool's position at q0 and the direction from the base to it. Pressing toward the base folds
    the arm, where pressing outward would stretch it to the edge of its reach, J singular."""
    x0 = space.position(q0)
    return x0, x0 / max(float(np.linalg.norm(x0)), 1e-9)


def regular_at(model: Plant, space: "I.ToolSpace", q0: np.ndarray) -> None:
    """Refuse a start where the tool's Jacobian is singular (the engine's rule, the arm at rest at q0)."""
    zeros = np.zeros(space.m)
    I.linearizing_torque(model, space, q0, np.zeros(len(q0)), zeros, zeros)


def on_the_way(run: Callable[[], Result], field: str, advice: str) -> Result:
    """run(), the loop from a regular q0, its singular Jacobian said to be met on the way: the engine
    refuses one at every step as at q0, so its rule would send the student to a start that is fine."""
    try:
        return run()
    except FieldError as error:
        if error.rule not in (I.SINGULAR_J, I.SINGULAR_JJT):
            raise
        raise FieldError(
            field, f"the arm reached a singular Jacobian on its way (stretched out or folded): {advice}"
        ) from None


def contacted(r: ContactRequest) -> Contact:
    """The engine's impedance or admittance loop against the wall (in an admitted job)."""
    p, model, space = plant(r.d), plant(r.d, r.model), task_space(r.d)
    m = space.m
    x0, out_ = outward(space, r.q0)
    w = I.wall(x0 - r.distance * out_, out_, r.Ke, r.De, m)
    admits = LAWS[r.law] == "admittance"
    force = "measured" if admits else LAWS[r.law]
    target = I.impedance([r.M_d] * m, [r.D_d] * m, [r.K_d] * m, x0 - r.depth * out_, None, m, force)
    inner = (r.KP * np.eye(m), r.KD * np.eye(m)) if admits else None
    regular_at(model, space, r.q0)
    out, forces = on_the_way(
        lambda: I.simulate_contact(
            p, model, space, space, target, w, r.q0, None, r.T, samples_for(r.T), inner
        ),
        "contact",
        "a shallower x_d or a stiffer wall",
    )
    f = forces @ w.normal
    depth = np.array([w.penetration(space.position(q)) for q in out.q])
    x_r = np.array([w.penetration(x) for x in out.z[:, :m]]) if admits else None
    if not all_finite(out.q, f, *(a for a in (x_r,) if a is not None)):
        raise FieldError("contact", "the simulation left the finite numbers (a wall too stiff?)")
    return Contact(out.t, out.q, f, w, I.steady_state(target, w), space.axes, depth, x_r)


def across(direction: np.ndarray) -> np.ndarray:
    """A unit direction normal to `direction`: in the plane, it turned by +90 degrees; in space, the axis
    least aligned with it, less its component along it."""
    if direction.shape == (2,):
        return np.array([-direction[1], direction[0]])
    axis = np.eye(3)[int(np.argmin(np.abs(direction)))]
    normal = axis - (axis @ direction) * direction
    return normal / np.linalg.norm(normal)


def slid(r: ContactRequest) -> Slide:
    """The engine's hybrid force/velocity loop on the surface through the tool and the direction to the
    base (in an admitted job): sliding toward the base folds the arm, where sliding across that direction
    would stretch it out of its reach."""
    p, model, space = plant(r.d), plant(r.d, r.model), task_space(r.d)
    m, n = space.m, r.d.n
    x0, out_ = outward(space, r.q0)
    s = H.surface(x0, across(out_), m)
    # the set speed toward the base in the surface's tangent frame (the direction lies in the surface)
    task = H.hybrid(r.F_n, s.tangents.T @ (-r.v_t * out_), [r.K_v] * (m - 1), m)
    rest = np.zeros(n)
    H.start_on(space, s, r.q0, rest)
    regular_at(model, space, r.q0)
    law = H.hybrid_law(model, space, s, task)
    out = on_the_way(
        lambda: simulate(p, law, r.q0, rest, r.T, samples_for(r.T), H.constraint_torque(p, space, s, law)),
        "v_t",
        "slide slower (v_t) or for a shorter T",
    )
    f = np.array(
        [H.multiplier(p, space, s, q, dq, tau) for q, dq, tau in zip(out.q, out.dq, out.tau, strict=True)]
    )
    v = np.array([s.tangents.T @ (space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True)])
    drift = max(abs(s.distance(space.position(q))) for q in out.q)
    if not all_finite(out.q, f, v, drift):
        raise FieldError("hybrid", "the simulation left the finite numbers (the arm near a singular J?)")
    constraints = H.task_constraints(s, task.F_n, task.v_t, space.names)
    return Slide(out.t, out.q, f, v, s, task, constraints, float(drift), space.axes)


def contact_loop(r: ContactRequest) -> Contact | Slide:
    """The request's law on the engine: against the wall, or on the surface."""
    return slid(r) if LAWS[r.law] == "hybrid" else contacted(r)


class ContactFolder(ShownAnswer):
    """The contact sub-folder of one tab's Control folder (a note instead on a robot of too few joints)."""

    def __init__(self, control, lab, gui: viser.GuiApi):
        ShownAnswer.__init__(self, lab, contact_loop)
        self.control = control
        self.plate = None  # the wall or the surface drawn
        self.shown_at: np.ndarray | None = None  # the q the plate was last shown with
        self.playbacks: list[Playback] = []
        with gui.add_folder("Contact: the tool against a wall or on a surface", expand_by_default=False):
            try:
                space = task_space(lab.d)
            except FieldError as error:
                gui.add_html(note(f"No contact here: {error.rule}."))
                return
            gui.add_html(
                "<div style='font-size:0.85em'>A compliant wall (K<sub>e</sub>, D<sub>e</sub>) between the "
                "tool and the base; the impedance law M<sub>d</sub> ë + D<sub>d</sub> ė + K<sub>d</sub> e = F "
                "(e = x − x<sub>d</sub>, x<sub>d</sub> inside the wall) presses the tool on it from rest "
                "at the joint sliders' q; at rest f = K<sub>d</sub>K<sub>e</sub>/(K<sub>d</sub> + "
                "K<sub>e</sub>) δ<sub>0</sub> with F fed back, the engine's closed form. The admittance "
                "law turns the same target into a reference x<sub>r</sub> that an inner loop "
                "a = ẍ<sub>r</sub> + K<sub>D</sub> (ẋ<sub>r</sub> − ẋ) + K<sub>P</sub> (x<sub>r</sub> − x) "
                "tracks. The hybrid law slides the tool on a rigid frictionless surface through it and "
                "the direction to the base, pressing on it with F<sub>n</sub>, toward the base at "
                "v<sub>t</sub> (K<sub>v</sub> the velocity loop's gain). Each law runs on the Control "
                "folder's model of the robot: with the exact model (factor 1) the admittance's inner loop "
                "keeps the tool on x<sub>r</sub> whatever K<sub>P</sub> and K<sub>D</sub>, as its error "
                "starts at 0 and obeys ë + K<sub>D</sub> ė + K<sub>P</sub> e = 0; a model error (a factor on "
                "one mass) drives that error, and the inner gains set how far the tool strays.</div>"
            )
            keep = self.keep
            self.law = keep(gui.add_dropdown("contact law", tuple(LAWS), initial_value=next(iter(LAWS))))
            self.distance = keep(
                gui.add_slider("wall from the tool, toward the base (m)", 0.0, 0.5, 0.005, 0.03)
            )
            self.Ke = keep(gui.add_slider("K_e, wall stiffness (N/m)", 10.0, 1e4, 10.0, 2000.0))
            self.De = keep(gui.add_slider("D_e, wall damping (N s/m)", 0.0, 200.0, 1.0, 10.0))
            self.M_d = keep(gui.add_slider("M_d, target mass (kg)", 0.1, 20.0, 0.1, 2.0))
            self.D_d = keep(gui.add_slider("D_d, target damping (N s/m)", 1.0, 1000.0, 1.0, 80.0))
            self.K_d = keep(gui.add_slider("K_d, target stiffness (N/m)", 1.0, 5000.0, 1.0, 500.0))
            self.depth = keep(gui.add_slider("x_d past the tool (m)", 0.0, 0.5, 0.005, 0.08))
            self.KP = keep(
                gui.add_slider("K_P, admittance's inner position loop (1/s²)", 1.0, 1e4, 1.0, 400.0)
            )
            self.KD = keep(
                gui.add_slider("K_D, admittance's inner position loop (1/s)", 1.0, 500.0, 1.0, 40.0)
            )
            self.F_n = keep(gui.add_slider("F_n, hybrid: normal force pressed (N)", 0.0, 100.0, 0.5, 10.0))
            self.v_t = keep(
                gui.add_slider("v_t, hybrid: speed toward the base (m/s)", -0.5, 0.5, 0.005, 0.05)
            )
            self.K_v = keep(gui.add_slider("K_v, hybrid: velocity gain (1/s)", 0.1, 100.0, 0.1, 10.0))
            gui.add_button("simulate the contact").on_click(lambda _e: self.solves.request(self._request))
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, contact (s)", self._readout)
            chart = self.playback.chart
            self.f_chart = chart(
                F_CHART, [("f (N)", "#c83737"), ("f at rest (N)", STEADY_COLOR)], dashed=(1,)
            )
            self.x_r_chart = chart(
                X_R_CHART, [("δ of the tool (m)", "#1f6fd1"), ("δ of x_r (m)", "#e07b00")], dashed=(1,)
            )
            self.surface_chart = chart(
                SURFACE_FORCE_CHART, [("f (N)", "#c83737"), ("F_n (N)", STEADY_COLOR)], dashed=(1,)
            )
            tangents = space.m - 1
            self.v_chart = chart(
                V_T_CHART,
                [(f"v_t{i + 1} (m/s)", _color(i)) for i in range(tangents)]
                + [(f"set v_t{i + 1} (m/s)", _color(i)) for i in range(tangents)],
                dashed=tuple(range(tangents, 2 * tangents)),
            )
            self.playbacks.append(self.playback)
            self.playback.on_show = self._plate_at

    def _request(self) -> ContactRequest:
        number = self.control.number
        if self.law.value not in LAWS:
            raise FieldError("contact law", ", ".join(LAWS))
        values = {name: s.read() for name, s in self.lab.params.items()}
        # only the chosen law's inputs are read: another law's input out of its range refuses nothing
        used = USED.get(LAWS[self.law.value], WALL_INPUTS)
        fields = {
            "distance": (self.distance, "wall distance"),
            "Ke": (self.Ke, "K_e"),
            "De": (self.De, "D_e"),
            "M_d": (self.M_d, "M_d"),
            "D_d": (self.D_d, "D_d"),
            "K_d": (self.K_d, "K_d"),
            "depth": (self.depth, "x_d depth"),
            "KP": (self.KP, "K_P"),
            "KD": (self.KD, "K_D"),
            "F_n": (self.F_n, "F_n"),
            "v_t": (self.v_t, "v_t"),
            "K_v": (self.K_v, "K_v"),
        }
        d = typed.robot_at(self.lab.d.source, values)
        mass = self.control.mass.value
        model = {mass: number(self.control.factor, "factor") * d.values[mass]} if mass in masses(d) else {}
        return ContactRequest(
            d=d,
            model=model,
            q0=np.array([s.read() for s in self.lab.q]),
            law=self.law.value,
            T=number(self.control.T, "T"),
            **{key: number(handle, name) if key in used else 0.0 for key, (handle, name) in fields.items()},
        )

    def posed(self) -> None:
        """The plate goes once the robot stands elsewhere than this folder's motion put it (another
        folder's motion, the lab's own, a slider); played or scrubbed again, the motion shows it back."""
        drawing = self.lab.drawing
        if self.plate is None or not self.plate.visible or self.shown_at is None or drawing is None:
            return
        if drawing.pose is None or not np.array_equal(drawing.pose, self.shown_at):
            self.plate.visible = False
            self.shown_at = None

    def _plate_at(self, k: int) -> None:
        """The played sample k poses the robot against the wall or on the surface: the plate is shown."""
        if self.result is None or self.plate is None:
            return
        self.shown_at = np.array(self.result.q[k], dtype=float)
        if not self.plate.visible:
            self.plate.visible = True

    def clear(self) -> None:
        if self.playbacks:  # else a note stands in the folder: nothing to clear
            super().clear()

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        super()._refused(text)
        if self.plate is not None:
            self.plate.visible = False

    # LatestSolve calls back with (request, answer).
    def _answered(self, request: ContactRequest, r: Contact | Slide) -> None:  # noqa: ARG002
        self.result = r
        if isinstance(r, Slide):
            ones = np.ones(len(r.t))
            self.surface_chart.set_data(r.t, [r.f, r.task.F_n * ones], 0.0)
            self.v_chart.set_data(r.t, [*r.v.T, *(v * ones for v in r.task.v_t)], 0.0)
            self._draw_plate("/robot/surface", SURFACE_COLOR, r.surface.point, r.surface.normal, r.axes, True)
            shown = (self.surface_chart, self.v_chart)
        else:
            self.f_chart.set_data(r.t, [r.f, r.steady.normal_force * np.ones(len(r.t))], 0.0)
            if r.x_r_depth is not None:
                self.x_r_chart.set_data(r.t, [r.depth, r.x_r_depth], 0.0)
            self._draw_plate("/robot/wall", WALL_COLOR, r.wall.point, r.wall.normal, r.axes, False)
            shown = (self.f_chart,) if r.x_r_depth is None else (self.f_chart, self.x_r_chart)
        self.playback.load(Motion(r.t, r.q))
        for c in self.playback.charts:
            if c.handle.visible != (c in shown):
                c.handle.visible = c in shown
        self.out.content = self._slide(r) if isinstance(r, Slide) else self._contact(r)

    @staticmethod
    def _contact(r: Contact) -> str:
        s = r.steady
        rest = (
            f"at rest f = <span id='contact-steady'>{fmt(s.normal_force, 'N')}</span>, "
            f"penetration {fmt(s.penetration, 'm')} (k_n = {fmt(s.k_n, 'N/m')}, δ₀ = {fmt(s.delta_0, 'm')})"
            if s.in_contact
            else "at rest the tool does not reach the wall: f = 0 N"
        )
        reference = (
            ""
            if r.x_r_depth is None
            else f"; x_r is {fmt(float(r.x_r_depth[-1]), 'm')} into the wall at T, the tool "
            f"{fmt(float(r.depth[-1]), 'm')}; the tool strays at most "
            f"<span id='contact-stray'>{fmt(float(np.abs(r.depth - r.x_r_depth).max()), 'm')}</span> "
            "from x_r along the normal"
        )
        return note(
            f"{rest}; f(T) = <span id='contact-final'>{fmt(float(r.f[-1]), 'N')}</span> "
            f"at T = {fmt(float(r.t[-1]), 's')}{reference}"
        )

    @staticmethod
    def _slide(r: Slide) -> str:
        def listed(kind: str) -> str:
            return "".join(f"<li>{escape(c.text)}</li>" for c in r.constraints if c.kind == kind)

        speeds = ["m/s"] * len(r.task.v_t)
        return note(
            f"f(T) = <span id='hybrid-force'>{fmt(float(r.f[-1]), 'N')}</span> against F_n = "
            f"{fmt(r.task.F_n, 'N')}; v_t(T) = <span id='hybrid-speed'>{fmt_vector(r.v[-1], speeds)}</span> "
            f"against {fmt_vector(r.task.v_t, speeds)} at T = {fmt(float(r.t[-1]), 's')}; the tool stays "
            f"within <span id='hybrid-drift'>{fmt(r.drift, 'm')}</span> of the surface"
            f"<br>natural constraints (the surface's):<ul id='hybrid-natural'>{listed('natural')}</ul>"
            f"artificial constraints (the task's):<ul id='hybrid-artificial'>{listed('artificial')}</ul>"
        )

    def _draw_plate(self, name: str, color, point_, normal_, axes, under: bool) -> None:
        """A thin plate across the normal in frame 0: through the wall's point, or just under the surface
        (the tool slides on its face)."""
        point, normal = np.zeros(3), np.zeros(3)
        point[list(axes)], normal[list(axes)] = point_, normal_
        size, thickness = 0.6 * self.lab.reach, 0.01 * self.lab.reach
        if self.plate is not None:
            self.plate.remove()
        self.plate = self.lab.client.scene.add_box(
            name,
            color,
            (size, size, thickness),
            position=tuple(point - (thickness / 2 if under else 0.0) * normal),
            wxyz=tuple(wxyz(rotation_between(np.array([0.0, 0.0, 1.0]), normal))),
            opacity=0.5,
        )

    def _readout(self, k: int) -> str:
        r = self.result
        if isinstance(r, Slide):
            return f"f = {fmt(float(r.f[k]), 'N')}, v_t = {fmt_vector(r.v[k], ['m/s'] * len(r.v[k]))}"
        return f"f = {fmt(float(r.f[k]), 'N')}"


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
