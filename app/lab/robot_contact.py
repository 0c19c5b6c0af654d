"""Contact on the lab's robot: the tool pressed against a compliant wall under impedance control.

The sub-folder reads where the wall is (a distance ahead of the tool along one task axis), its
stiffness K_e and damping D_e, the target impedance (M_d, D_d, K_d, one value for every component),
the rest point x_d past the tool and how the force is sensed; the engine simulates the loop on the
robot at the lab's values from rest at the joint sliders' q with the wall's force mapped by Jᵀ
(app.robots.control.interaction), and solves the steady state's contact force in closed form. The
wall is drawn in the 3D scene; the normal force f(t) is charted against the steady state. Nothing
here computes physics. The tool's position is the task, so the robot must be square (as many
position components as joints).
"""

from dataclasses import dataclass

import numpy as np
import viser

from app.lab.controls import all_finite, fmt
from app.lab.latest_solve import LatestSolve, note
from app.lab.panels import Motion
from app.lab.robot_control import samples_for
from app.lab.robot_playback import Playback
from app.lab.robot_scene import rotation_between, wxyz
from app.robots.control import interaction as I
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.description import Description
from app.robots.exercises import typed
from app.robots.field_error import FieldError

WALL_COLOR = (150, 150, 170)
STEADY_COLOR = "#888888"
SENSINGS = {
    "impedance, F measured (fed back)": "measured",
    "impedance, F_d in place of F": "desired",
    "impedance, no force sensor": "none",
}


@dataclass(frozen=True)
class ContactRequest:
    """One press of "simulate the contact": the robot, start, wall and target as they were then."""

    d: Description
    q0: np.ndarray
    distance: float  # m, from the tool to the wall, toward the base
    Ke: float
    De: float
    M_d: float
    D_d: float
    K_d: float
    depth: float  # m, x_d past the tool, toward the base
    force: str
    T: float


@dataclass(frozen=True)
class Contact:
    """The loop against the wall: t, q, the normal force f(t), the wall, and the steady state."""

    t: np.ndarray
    q: np.ndarray
    f: np.ndarray
    wall: "I.Wall"
    steady: "I.SteadyState"
    axes: tuple[int, ...]


def contacted(r: ContactRequest) -> Contact:
    """The engine's impedance loop against the wall (in an admitted job)."""
    p, space = plant(r.d), I.tool_space(r.d)
    m = space.m
    x0 = space.position(r.q0)
    # toward the base: pressing there folds the arm, where pressing outward would stretch it to the
    # edge of its reach, J singular
    inward = -x0 / max(float(np.linalg.norm(x0)), 1e-9)
    w = I.wall(x0 + r.distance * inward, -inward, r.Ke, r.De, m)
    target = I.impedance([r.M_d] * m, [r.D_d] * m, [r.K_d] * m, x0 + r.depth * inward, None, m, r.force)
    sensor, external = I.contact(space, w)
    law = I.impedance_law(p, space, target, sensor, w, r.q0)
    out = simulate(
        p, law, r.q0, None, r.T, samples_for(r.T), external=external, omega=I.world_omega(p, space, w, r.q0)
    )
    f = np.array([w.push(*_tool(space, q, dq)) for q, dq in zip(out.q, out.dq, strict=True)])
    if not all_finite(out.q, f):
        raise FieldError("contact", "the simulation left the finite numbers (a wall too stiff?)")
    return Contact(out.t, out.q, f, w, I.steady_state(target, w), space.axes)


def _tool(space, q, dq) -> tuple[np.ndarray, np.ndarray]:
    x, J = space.jacobian(q)
    return x, J @ dq


class ContactFolder:
    """The contact sub-folder of one tab's Control folder (a note instead on a robot that is not square)."""

    def __init__(self, control, lab, gui: viser.GuiApi):
        self.control, self.lab = control, lab
        self.result: Contact | None = None
        self.wall = None
        self.posed: np.ndarray | None = None  # the q the wall was last shown with
        self.playbacks: list[Playback] = []
        self.solves = LatestSolve(lab, contacted, self._answered, self._progress, self._refused)
        with gui.add_folder("Contact: the tool against a wall", expand_by_default=False):
            try:
                I.tool_space(lab.d)  # a square robot, else why not
            except FieldError as error:
                gui.add_html(note(f"No contact here: {error.rule}."))
                return
            gui.add_html(
                "<div style='font-size:0.85em'>A compliant wall (K<sub>e</sub>, D<sub>e</sub>) between the "
                "tool and the base (its {axes} components); the impedance law M<sub>d</sub> ë + D<sub>d</sub> ė + K<sub>d</sub> e = F "
                "(e = x − x<sub>d</sub>, x<sub>d</sub> inside the wall) presses the tool on it from rest "
                "at the joint sliders' q; at rest f = K<sub>d</sub>K<sub>e</sub>/(K<sub>d</sub> + "
                "K<sub>e</sub>) δ<sub>0</sub> with F fed back, the engine's closed form.</div>"
            )
            keep = control.keep
            self.sensing = keep(
                gui.add_dropdown("force sensing", tuple(SENSINGS), initial_value=next(iter(SENSINGS)))
            )
            self.distance = keep(
                gui.add_slider("wall from the tool, toward the base (m)", 0.0, 0.5, 0.005, 0.03)
            )
            self.Ke = keep(gui.add_slider("K_e, wall stiffness (N/m)", 10.0, 1e4, 10.0, 2000.0))
            self.De = keep(gui.add_slider("D_e, wall damping (N s/m)", 0.0, 200.0, 1.0, 10.0))
            self.M_d = keep(gui.add_slider("M_d, target mass (kg)", 0.1, 20.0, 0.1, 2.0))
            self.D_d = keep(gui.add_slider("D_d, target damping (N s/m)", 1.0, 1000.0, 1.0, 80.0))
            self.K_d = keep(gui.add_slider("K_d, target stiffness (N/m)", 1.0, 5000.0, 1.0, 500.0))
            self.depth = keep(gui.add_slider("x_d past the tool (m)", 0.0, 0.5, 0.005, 0.08))
            gui.add_button("simulate the contact").on_click(lambda _e: self.solves.request(self._request))
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, contact (s)", self._readout)
            self.f_chart = self.playback.chart(
                "f(t), the wall's normal force (dashed: steady state)",
                [("f (N)", "#c83737"), ("f at rest (N)", STEADY_COLOR)],
                dashed=(1,),
            )
            self.playbacks.append(self.playback)
            self.playback.on_show = self._wall_at

    def _request(self) -> ContactRequest:
        number = self.control.number
        if self.sensing.value not in SENSINGS:
            raise FieldError("force sensing", ", ".join(SENSINGS))
        values = {name: s.read() for name, s in self.lab.params.items()}
        return ContactRequest(
            typed.robot_at(self.lab.d.source, values),
            np.array([s.read() for s in self.lab.q]),
            number(self.distance, "wall distance"),
            number(self.Ke, "K_e"),
            number(self.De, "D_e"),
            number(self.M_d, "M_d"),
            number(self.D_d, "D_d"),
            number(self.K_d, "K_d"),
            number(self.depth, "x_d depth"),
            SENSINGS[self.sensing.value],
            number(self.control.T, "T"),
        )

    def stop(self) -> None:
        self.solves.stop()

    def after_tick(self) -> None:
        """The wall goes once the robot stands elsewhere than this folder's motion put it (another
        folder's motion, the lab's own, a slider); played or scrubbed again, the motion shows it back."""
        drawing = self.lab.drawing
        if self.wall is None or not self.wall.visible or self.posed is None or drawing is None:
            return
        if drawing.pose is None or not np.array_equal(drawing.pose, self.posed):
            self.wall.visible = False
            self.posed = None

    def _wall_at(self, k: int) -> None:
        """The played sample k poses the robot against the wall: the wall is shown."""
        if self.result is None or self.wall is None:
            return
        self.posed = np.array(self.result.q[k], dtype=float)
        if not self.wall.visible:
            self.wall.visible = True

    def clear(self) -> None:
        if self.playbacks:
            self._refused("")

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        self.result = None
        self.playback.clear()
        if self.wall is not None:
            self.wall.visible = False
        self.out.content = text

    def _progress(self, text: str) -> None:
        self.out.content = text

    # LatestSolve calls back with (request, answer).
    def _answered(self, request: ContactRequest, r: Contact) -> None:  # noqa: ARG002
        self.result = r
        s = r.steady
        self.f_chart.set_data(r.t, [r.f, s.normal_force * np.ones(len(r.t))], 0.0)
        self._draw_wall(r)
        self.playback.load(Motion(r.t, r.q))
        rest = (
            f"at rest f = <span id='contact-steady'>{fmt(s.normal_force, 'N')}</span>, "
            f"penetration {fmt(s.penetration, 'm')} (k_n = {fmt(s.k_n, 'N/m')}, δ₀ = {fmt(s.delta_0, 'm')})"
            if s.in_contact
            else "at rest the tool does not reach the wall: f = 0 N"
        )
        self.out.content = note(
            f"{rest}; f(T) = <span id='contact-final'>{fmt(float(r.f[-1]), 'N')}</span> "
            f"at T = {fmt(float(r.t[-1]), 's')}"
        )

    def _draw_wall(self, r: Contact) -> None:
        """A thin plate through the wall's point, across its normal, in frame 0."""
        point, normal = np.zeros(3), np.zeros(3)
        point[list(r.axes)], normal[list(r.axes)] = r.wall.point, r.wall.normal
        size = 0.6 * self.lab.reach
        self.wall = self.lab.client.scene.add_box(
            "/robot/wall",
            WALL_COLOR,
            (size, size, 0.01 * self.lab.reach),
            position=tuple(point),
            wxyz=tuple(wxyz(rotation_between(np.array([0.0, 0.0, 1.0]), normal))),
            opacity=0.5,
        )

    def _readout(self, k: int) -> str:
        return f"f = {fmt(float(self.result.f[k]), 'N')}"
