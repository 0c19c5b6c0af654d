"""Elastic joints on the lab's robot: PD on the motor side with constant gravity compensation.

The sub-folder reads the joints' stiffness K, the motors' inertia B (after the reduction) and the
gains K_P, K_D (one value on every joint, diagonal matrices), whether the robot moves under gravity,
and takes q_d from the joint sliders, the start q(0) = θ(0) = q_d − e(0) at rest and T from the Control
folder. The engine (app.robots.control.elastic) gives the motors' set point θ_d = q_d + K⁻¹ g(q_d),
Tomei's condition λ_min([[K, −K], [−K, K + K_P]]) > α with α the bound on ‖∂g/∂q‖
(app.robots.control.gravity_bound), the rest states, the simulated link and motor motion and the
Lyapunov function V along it; the links' q(t) move the robot. Nothing here computes physics.
"""

from dataclasses import dataclass

import numpy as np
import viser

from app import robots
from app.lab.controls import fmt, fmt_vector
from app.lab.latest_solve import note
from app.lab.panels import Motion
from app.lab.robot_control import SERIES_COLORS, samples_for
from app.lab.robot_playback import Playback
from app.lab.shown_answer import ShownAnswer
from app.robots import units
from app.robots.control import elastic
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.plant import plant
from app.robots.exercises import typed
from app.robots.field_error import FieldError

POSITIONS_CHART = "q(t), the links, and θ(t), the motors (dashed)"
TORQUES_CHART = "u(t), the motors' torques"
ENERGY_CHART = "V(t), the loop's Lyapunov function: never increasing (V̇ = −θ̇ᵀ K_D θ̇)"


def either(units_by_joint: list[str]) -> str:
    """One unit for all joints, or the alternatives."""
    return " or ".join(sorted(set(units_by_joint)))


def stiffness_units(kind: str) -> str:
    """A stiffness or a position gain: N m/rad on a revolute joint, N/m on a prismatic one."""
    return "N m/rad" if kind == "R" else "N/m"


def damping_units(kind: str) -> str:
    return "N m s/rad" if kind == "R" else "N s/m"


def inertia_units(kind: str) -> str:
    """A motor's inertia seen at the joint: kg m² turning a revolute joint, kg driving a prismatic one."""
    return "kg m²" if kind == "R" else "kg"


@dataclass(frozen=True)
class ElasticRequest:
    """One press of "simulate the elastic joints": the robot and the inputs as they were then."""

    d: robots.Description
    q_d: np.ndarray
    e0: float
    K: float
    B: float
    Kp: float
    Kd: float
    gravity: bool
    T: float
    ranges: list[tuple[float, float] | None]  # the sliding joints' slider ranges: where α is bounded


@dataclass(frozen=True)
class Elastic:
    """The engine's answer: the loop's constants, the bound α (0 without gravity), rest states, motion."""

    setup: elastic.Setup
    alpha: float
    proven: bool
    rest: list[elastic.Rest]
    motion: elastic.Motion


def elastic_loop(r: ElasticRequest) -> Elastic:
    """θ_d, the condition's α, the rest states and the link and motor motion (in an admitted job)."""
    n = r.d.n
    p = plant(r.d) if r.gravity else elastic.weightless(plant(r.d))
    alpha, proven = 0.0, True
    if r.gravity:
        bound = gravity_bound(r.d, r.ranges)
        alpha, proven = bound.alpha, bound.proven
    eye = np.eye(n)
    s = elastic.setup(p, r.K * eye, r.B * eye, r.Kp * eye, r.Kd * eye, r.q_d)
    rest = elastic.equilibria(p, s)
    q0, zero = r.q_d - r.e0, np.zeros(n)
    motion = elastic.simulate(p, s, q0, q0, zero, zero, r.T, samples_for(r.T))
    return Elastic(s, alpha, proven, rest, motion)


class ElasticFolder(ShownAnswer):
    """The elastic-joints sub-folder of one tab's Control folder."""

    def __init__(self, control, lab, gui: viser.GuiApi):
        ShownAnswer.__init__(self, lab, elastic_loop)
        self.control = control
        kinds = self.kinds
        n = len(kinds)
        self.joint = [units.joint_unit(k) for k in kinds]
        self.force = [units.force_unit(k) for k in kinds]
        self.stiffness_unit = either([stiffness_units(k) for k in kinds])
        keep = self.keep
        with gui.add_folder("Elastic joints: PD on the motors", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>Links q and motors θ coupled by springs K: "
                "M(q) q̈ + c + g(q) + K (q − θ) = 0, B θ̈ + K (θ − q) = u, under "
                "u = K<sub>P</sub> (θ<sub>d</sub> − θ) − K<sub>D</sub> θ̇ + g(q<sub>d</sub>), "
                "θ<sub>d</sub> = q<sub>d</sub> + K⁻¹ g(q<sub>d</sub>); q<sub>d</sub> = the joint sliders' q, "
                "from rest at q(0) = θ(0) = q<sub>d</sub> − e(0) (the Control folder's e(0) and T). "
                "If λ<sub>min</sub>([[K, −K], [−K, K + K<sub>P</sub>]]) &gt; α, the bound on ‖∂g/∂q‖, "
                "(q<sub>d</sub>, θ<sub>d</sub>) is the one rest state, globally asymptotically stable "
                "(Tomei, 1991).</div>"
            )
            self.K = keep(
                gui.add_slider(
                    f"K, joint stiffness, each joint ({self.stiffness_unit})", 1.0, 1e4, 1.0, 500.0
                )
            )
            self.B = keep(
                gui.add_slider(
                    f"B, motor inertia, each joint ({either([inertia_units(k) for k in kinds])})",
                    0.001,
                    10.0,
                    0.001,
                    0.1,
                )
            )
            self.Kp = keep(
                gui.add_slider(f"K_P, motor-side, each joint ({self.stiffness_unit})", 0.1, 1e4, 0.1, 200.0)
            )
            self.Kd = keep(
                gui.add_slider(
                    f"K_D, motor-side, each joint ({either([damping_units(k) for k in kinds])})",
                    0.1,
                    1e3,
                    0.1,
                    10.0,
                )
            )
            self.gravity = keep(gui.add_checkbox("under gravity (off: g = 0, α = 0)", initial_value=True))
            gui.add_button("simulate the elastic joints").on_click(
                lambda _e: self.solves.request(self._request)
            )
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, elastic (s)", self._readout)
            self.positions_chart = self.playback.chart(
                POSITIONS_CHART,
                [(f"q{i + 1} ({self.joint[i]})", _color(i)) for i in range(n)]
                + [(f"θ{i + 1} ({self.joint[i]})", _color(i)) for i in range(n)],
                dashed=tuple(range(n, 2 * n)),
            )
            self.torques_chart = self.playback.chart(
                TORQUES_CHART, [(f"u{i + 1} ({self.force[i]})", _color(i)) for i in range(n)]
            )
            self.energy_chart = self.playback.chart(ENERGY_CHART, [("V (J)", _color(0))])
        self.playbacks = [self.playback]

    # -- inputs
    def _request(self) -> ElasticRequest:
        number = self.control.number
        if not isinstance(self.gravity.value, bool):
            raise FieldError("gravity", "on or off")
        values = {name: s.read() for name, s in self.lab.params.items()}
        ranges = [None if k == "R" else tuple(self.lab.ranges.q[i][:2]) for i, k in enumerate(self.kinds)]
        return ElasticRequest(
            typed.robot_at(self.lab.d.source, values),
            np.array([s.read() for s in self.lab.q]),
            number(self.control.e0, "e(0)"),
            number(self.K, "K"),
            number(self.B, "B"),
            number(self.Kp, "K_P"),
            number(self.Kd, "K_D"),
            self.gravity.value,
            number(self.control.T, "T"),
            ranges,
        )

    # -- under the tab's lock, for the newest request only
    def _answered(self, request: ElasticRequest, r: Elastic) -> None:
        self.result = r
        m = r.motion
        self.positions_chart.set_data(m.t, [*m.q.T, *m.theta.T], 0.0)
        self.torques_chart.set_data(m.t, list(m.u.T), 0.0)
        self.energy_chart.set_data(m.t, [m.V], 0.0)
        self.playback.load(Motion(m.t, m.q))
        self.out.content = self._summary(request, r)

    def _summary(self, request: ElasticRequest, r: Elastic) -> str:
        s, m = r.setup, r.motion
        lam = s.condition()
        holds = lam > r.alpha
        unit = self.stiffness_unit
        if request.gravity:
            alpha = (
                f"α = <span id='elastic-alpha'>{fmt(r.alpha, unit)}</span> "
                f"({'proven' if r.proven else 'sampled'} maximum of ‖∂g/∂q‖ over the joint ranges)"
            )
        else:
            alpha = "α = 0 (no gravity)"
        verdict = (
            "holds: (q<sub>d</sub>, θ<sub>d</sub>) is the unique rest state, globally asymptotically stable"
            if holds
            else "fails: the loop may have other rest states, or (q<sub>d</sub>, θ<sub>d</sub>) may be unstable"
        )
        stable = sum(e.stable for e in r.rest)
        rests = "; ".join(
            f"q = {fmt_vector(e.q, self.joint)}, θ = {fmt_vector(e.theta, self.joint)} "
            f"({'stable' if e.stable else 'unstable'})"
            for e in r.rest
        )
        text = (
            f"θ<sub>d</sub> = q<sub>d</sub> + K⁻¹ g(q<sub>d</sub>) = "
            f"<span id='elastic-theta-d'>{fmt_vector(s.theta_d, self.joint)}</span>, "
            f"q<sub>d</sub> = {fmt_vector(s.q_d, self.joint)}<br>"
            f"λ<sub>min</sub>([[K, −K], [−K, K + K<sub>P</sub>]]) = "
            f"<span id='elastic-lambda'>{fmt(lam, unit)}</span> against {alpha}: the condition "
            f"<span id='elastic-condition'>{verdict}</span><br>"
            f"rest states found: {len(r.rest)} ({stable} stable): {rests}<br>"
            f"|q(T) − q<sub>d</sub>| = <span id='elastic-error'>"
            f"{fmt(float(np.linalg.norm(m.q[-1] - s.q_d)), either(self.joint))}</span> at T = "
            f"{fmt(float(m.t[-1]), 's')}"
        )
        return note(text, warn=not holds)

    def _readout(self, k: int) -> str:
        m = self.result.motion
        return f"q = {fmt_vector(m.q[k], self.joint)}, θ = {fmt_vector(m.theta[k], self.joint)}"


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
