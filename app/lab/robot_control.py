"""Closed-loop control on the lab's robot: a law, its gains and a reference, simulated and played.

The folder reads the law (a row of LAWS: how its Law is built from the gains), K_P and K_D per joint,
the reference (the set point q_d = the joint sliders' q, q_d(t) = q + A sin(ω t) about it, or a sum of
two sines per joint at frequencies of its own, persistently exciting), the robot's start
q(0) = q_d(0) − e(0) at rest, a model error (a factor on one mass of the controller's model) and T; the
closed loop is simulated by the engine (app.robots.control.loop.simulate) on the robot at the lab's
parameter values. e(t) and τ(t) are charted and the motion is played on the robot
(app.lab.robot_playback); under the adaptive law, so are its estimates â(t) of the robot's minimal
coefficients a against the true a, which only an exciting reference drives to a. Nothing here
computes physics: the plant, the laws, the regressor and the integrator are the engine's.

A stiff loop takes seconds of CPU, so the simulation runs as robot_regulation's does: admitted with a
time limit, the newest request winning (app.lab.latest_solve); a loop the engine refuses (too stiff,
diverged) is its message in the panel.
"""

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from html import escape

import numpy as np
import sympy as sp
import viser

from app import robots
from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import note
from app.lab.panels import Motion
from app.lab.robot_playback import Playback
from app.lab.shown_answer import ShownAnswer
from app.robots import units
from app.robots.control import adaptive as adaptive_law
from app.robots.control.laws import (
    Law,
    Reference,
    computed_torque,
    constant_reference,
    gain_matrix,
    pd_constant_gravity,
    pd_gravity,
)
from app.robots.control.loop import simulate
from app.robots.control.plant import Plant, plant
from app.robots.control.tracking import passivity, pd_feedforward
from app.robots.exercises import typed
from app.robots.field_error import FieldError

SERIES_COLORS = ("#1f6fd1", "#e07b00", "#2a9d55", "#a23fb0", "#c83737", "#4b4bc8")
BOUND_COLOR = "#888888"
GAIN_MIN, GAIN_MAX = 0.1, 1e4
LONGEST = 20.0  # s, the folder's longest closed loop
FRAMES_PER_SECOND = 30  # samples per simulated second, so the played motion is smooth at 1x
FEWEST, MOST = 201, 601  # samples of a closed loop (the charts' points)
SET_POINT, SINE = "set point: q_d = the joint sliders' q", "sine: q_d(t) = q + A sin(ω t)"
EXCITING = "exciting: q_d(t) = q + A/2 (sin ω₁ t + sin ω₂ t), ω's per joint"
REFERENCES = (SET_POINT, SINE, EXCITING)
# ω_i1 / ω, ω_i2 / ω per joint: no two equal and none a multiple of another, so that along the motion
# the regressor's columns stay independent (persistent excitation) rather than repeat one rhythm
EXCITING_RATIOS = ((1.0, 2.7), (1.7, 3.9), (1.3, 3.1), (2.1, 4.6), (1.5, 3.4), (2.4, 5.3))
ADAPTIVE = "adaptive (Slotine–Li)"
NO_MASS = "(no mass parameter)"
ESTIMATES_CHART = "â(t), the adaptive law's estimates of a (dashed: the true a)"

Build = Callable[[Plant, Reference, np.ndarray, np.ndarray, np.ndarray], Law]


@dataclass(frozen=True)
class LawRow:
    """A law of the folder: its formula, its gains' units by joint type and defaults, its Law."""

    formula: str
    units: Callable[[str], tuple[str, str]]  # joint type -> (the first gain's unit, the second's)
    Kp: float
    Kd: float
    build: Build  # (the controller's model, q_d(t), first gain, second gain, q(0)) -> Law
    gains: tuple[str, str] = ("Kp", "Kd")  # the gains' names (Slotine-Li's first is Λ)
    set_point: bool = False  # a regulator: q_d constant, no sine
    adapts: bool = False  # the law estimates a (its build is closed_loop's: it needs the regressor)


def pd_units(kind: str) -> tuple[str, str]:
    """A PD law's gains are torques per error: N m/rad, N m s/rad (N/m, N s/m for a prismatic joint)."""
    return ("N m/rad", "N m s/rad") if kind == "R" else ("N/m", "N s/m")


def sliding_units(kind: str) -> tuple[str, str]:
    """Slotine-Li's Λ is a rate (1/s) and its K_D a damping (N m s/rad, N s/m for a prismatic joint)."""
    return ("1/s", pd_units(kind)[1])


def linear_units(_kind: str) -> tuple[str, str]:
    """A linearizing law's gains are the error dynamics' coefficients: 1/s², 1/s whatever the joint."""
    return ("1/s²", "1/s")


# A law that lands in the engine is one row here.
LAWS: dict[str, LawRow] = {
    "PD + gravity compensation": LawRow(
        "τ = K<sub>P</sub> (q<sub>d</sub> − q) − K<sub>D</sub> q̇ + g(q)",
        pd_units,
        100.0,
        20.0,
        lambda model, ref, Kp, Kd, q0: pd_gravity(model, ref, Kp, Kd, q0),
    ),
    "PD + constant gravity compensation g(q_d)": LawRow(
        "τ = K<sub>P</sub> (q<sub>d</sub> − q) − K<sub>D</sub> q̇ + g(q<sub>d</sub>): to q<sub>d</sub> "
        "when K<sub>P</sub> exceeds the bound α of ∂g/∂q",
        pd_units,
        100.0,
        20.0,
        lambda model, ref, Kp, Kd, q0: pd_constant_gravity(model, ref.q(0.0), Kp, Kd, q0),
        set_point=True,
    ),
    "PD + feedforward": LawRow(
        "τ = M(q<sub>d</sub>) q̈<sub>d</sub> + c(q<sub>d</sub>, q̇<sub>d</sub>) + g(q<sub>d</sub>) + "
        "K<sub>P</sub> e + K<sub>D</sub> ė",
        pd_units,
        100.0,
        20.0,
        pd_feedforward,
    ),
    "passivity (Slotine–Li)": LawRow(
        "τ = M q̈<sub>r</sub> + C(q, q̇) q̇<sub>r</sub> + g + K<sub>D</sub> s, q̇<sub>r</sub> = q̇<sub>d</sub> + Λ e, "
        "s = ė + Λ e",
        sliding_units,
        5.0,
        20.0,
        passivity,
        gains=("Λ", "Kd"),
    ),
    "computed torque": LawRow(
        "τ = M(q) (q̈<sub>d</sub> + K<sub>D</sub> ė + K<sub>P</sub> e) + c(q, q̇) + g(q), e = q<sub>d</sub> − q",
        linear_units,
        25.0,
        10.0,
        lambda model, ref, Kp, Kd, _q0: computed_torque(model, ref, Kp, Kd),
    ),
    ADAPTIVE: LawRow(
        "τ = Y<sub>r</sub>(q, q̇, q̇<sub>r</sub>, q̈<sub>r</sub>) â + K<sub>D</sub> s, "
        "dâ/dt = Γ<sup>−1</sup> Y<sub>r</sub>ᵀ s, s = ė + Λ e; â(0) = a of the controller's model",
        sliding_units,
        5.0,
        20.0,
        passivity,  # not called: closed_loop builds the adaptive law from the regressor
        gains=("Λ", "Kd"),
        adapts=True,
    ),
}


def samples_for(T: float) -> int:
    """The closed loop's samples over [0, T]: FRAMES_PER_SECOND of them per second, within bounds."""
    return int(min(max(FEWEST, math.ceil(FRAMES_PER_SECOND * T) + 1), MOST))


def sine_reference(center: np.ndarray, amplitude: float, omega: float) -> Reference:
    """q_d(t) = center + A sin(ω t) on every joint, with its two derivatives."""
    center = np.asarray(center, dtype=float)
    ones = np.ones_like(center)
    return Reference(
        lambda t: center + amplitude * math.sin(omega * t) * ones,
        lambda t: amplitude * omega * math.cos(omega * t) * ones,
        lambda t: -amplitude * omega**2 * math.sin(omega * t) * ones,
    )


def exciting_reference(center: np.ndarray, amplitude: float, omega: float) -> Reference:
    """q_d,i(t) = center_i + A/2 (sin ω_i1 t + sin ω_i2 t), ω_ik = ω × EXCITING_RATIOS[i], with its derivatives."""
    center = np.asarray(center, dtype=float)
    w = omega * np.array([EXCITING_RATIOS[i % len(EXCITING_RATIOS)] for i in range(len(center))])
    half = amplitude / 2

    def terms(t: float, power: int, f) -> np.ndarray:
        return half * (w[:, 0] ** power * f(w[:, 0] * t) + w[:, 1] ** power * f(w[:, 1] * t))

    return Reference(
        lambda t: center + terms(t, 0, np.sin),
        lambda t: terms(t, 1, np.cos),
        lambda t: -terms(t, 2, np.sin),
    )


@dataclass(frozen=True)
class Request:
    """One press of "simulate": the robot, the law and its inputs as they were then."""

    d: robots.Description
    law: str
    Kp: np.ndarray
    Kd: np.ndarray
    center: np.ndarray  # the joint sliders' q: the set point, or the sine's middle
    reference_kind: str  # one of REFERENCES
    amplitude: float
    omega: float
    e0: float
    mass: str | None
    factor: float
    T: float
    bound: float  # |τi| drawn on the chart; 0: none
    gamma: float = 1.0  # the adaptive law's Γ⁻¹ = γ I

    def reference(self) -> Reference:
        if self.reference_kind == SINE:
            return sine_reference(self.center, self.amplitude, self.omega)
        if self.reference_kind == EXCITING:
            return exciting_reference(self.center, self.amplitude, self.omega)
        return constant_reference(self.center)

    def model_values(self) -> dict[str, float]:
        """The controller's own parameter values: the robot's, one mass scaled by the factor."""
        if self.mass is None:
            return {}
        return {self.mass: self.factor * self.d.values[self.mass]}


@dataclass(frozen=True)
class Closed:
    """The simulated closed loop: t (N,), q, e = q_d − q and τ (N, n); the adaptive law's â (N, r), a (r,)."""

    t: np.ndarray
    q: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    a_hat: np.ndarray | None = None
    a: np.ndarray | None = None


@dataclass(frozen=True)
class Loop:
    """What the engine simulates for a request: the robot, the controller's model, its law, q_d(t), q(0)."""

    robot: Plant
    model: Plant
    law: Law
    reference: Reference
    q0: np.ndarray
    a: np.ndarray | None = None  # the adaptive law: the robot's true coefficients


def closed_loop(r: Request) -> Loop:
    """The request's robot, model and law, built from the engine's pieces (in an admitted job)."""
    n = r.d.n
    Kp, Kd = gain_matrix(r.Kp, n, "Kp"), gain_matrix(r.Kd, n, "Kd")
    reference = r.reference()
    q0 = reference.q(0.0) - r.e0
    robot, model = plant(r.d), plant(r.d, r.model_values())
    row = LAWS[r.law]
    if not row.adapts:
        return Loop(robot, model, row.build(model, reference, Kp, Kd, q0), reference, q0)
    Y = adaptive_law.regressor(robots.dynamics(r.d), r.d, model.values)
    a, a0 = Y.coefficients(robot.values), Y.coefficients(model.values)
    Gamma = np.eye(len(a)) / r.gamma
    law = adaptive_law.adaptive(model, Y, reference, Kp, Kd, Gamma, a0, q0)
    return Loop(robot, model, law, reference, q0, a)


def simulated(r: Request) -> Closed:
    """The engine's closed loop for the request (in an admitted job), refused if it left the finite numbers."""
    loop = closed_loop(r)
    out = simulate(loop.robot, loop.law, loop.q0, None, r.T, samples_for(r.T))
    e = np.array([loop.reference.q(t) for t in out.t]) - out.q
    a_hat = out.z if loop.a is not None else None
    if not all_finite(out.t, out.q, e, out.tau, *(x for x in (a_hat,) if x is not None)):
        raise FieldError("gains", "the simulation left the finite numbers (gains too large?)")
    return Closed(out.t, out.q, e, out.tau, a_hat, loop.a)


def masses(d: robots.Description) -> list[str]:
    """The robot's mass parameters (a model error scales one of them)."""
    return [name for name in d.dynamic_names if d.units.get(name) == "kg"]


class Control(ShownAnswer):
    """The Control folder of one tab: law, gains, reference, model error, simulate, charts, player;
    its parts (a push on a link, a wall) are each made by `subfolders`' (control, lab, gui)."""

    def __init__(self, lab, gui: viser.GuiApi, subfolders: Sequence[Callable] = ()):
        ShownAnswer.__init__(self, lab, simulated)
        kinds = self.kinds
        n = len(kinds)
        joint = [units.joint_unit(k) for k in kinds]
        self.force = [units.force_unit(k) for k in kinds]
        either = self._either_unit()
        row = next(iter(LAWS.values()))
        with gui.add_folder("Control", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>The closed loop M(q) q̈ + c + g = τ of the robot at the "
                "lab's parameter values, from rest at q(0) = q<sub>d</sub>(0) − e(0), under the law below "
                "(its model may hold a wrong mass); simulated by the engine's integrator.</div>"
            )
            self.law = self.keep(gui.add_dropdown("law", tuple(LAWS), initial_value=next(iter(LAWS))))
            self.formula = gui.add_html(self._formula(row))
            self.Kp = [
                self.keep(gui.add_slider(self._gain_label("Kp", i, row), GAIN_MIN, GAIN_MAX, 0.1, row.Kp))
                for i in range(n)
            ]
            self.Kd = [
                self.keep(gui.add_slider(self._gain_label("Kd", i, row), GAIN_MIN, GAIN_MAX, 0.1, row.Kd))
                for i in range(n)
            ]
            self.law.on_update(lambda _e: self._law_chosen())
            self.reference = self.keep(gui.add_dropdown("reference", REFERENCES, initial_value=SET_POINT))
            self.amplitude = self.keep(gui.add_slider(f"A, sine amplitude ({either})", 0.0, 1.5, 0.01, 0.3))
            self.omega = self.keep(gui.add_slider("ω, sine frequency (rad/s)", 0.1, 20.0, 0.1, 2.0))
            # Γ⁻¹ = γ I: dâ_k/dt = γ (Y_rᵀ s)_k, and Y_rᵀ s is a power per unit of a_k
            self.gamma = self.keep(
                gui.add_slider("γ, adaptive law's rate: Γ⁻¹ = γ I ([a_k]²/J)", 0.01, 100.0, 0.01, 1.0)
            )
            self.e0 = self.keep(gui.add_slider(f"e(0), each joint ({either})", -1.0, 1.0, 0.01, 0.2))
            names = masses(lab.d) or [NO_MASS]
            self.mass = self.keep(gui.add_dropdown("model error on", tuple(names), initial_value=names[-1]))
            self.factor = self.keep(gui.add_slider("factor on that mass in the model", 0.2, 5.0, 0.01, 1.0))
            self.T = self.keep(gui.add_slider("T, closed loop (s)", 0.1, LONGEST, 0.1, 5.0))
            self.bound = self.keep(
                gui.add_number(
                    f"τ bound drawn, |τi| ({' or '.join(sorted(set(self.force)))}; 0: none)",
                    initial_value=0.0,
                    min=0.0,
                    max=1e6,
                    step=0.1,
                )
            )
            gui.add_button("simulate the closed loop").on_click(lambda _e: self.simulate())
            gui.add_button("reset the control folder").on_click(lambda _e: self.reset())
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, control (s)", self._readout)
            self.e_chart = self.playback.chart(
                "e(t) = q_d(t) − q(t), the tracking error",
                [(f"e{i + 1} ({joint[i]})", _color(i)) for i in range(n)],
            )
            self.tau_chart = self.playback.chart(
                "τ(t) of the law (dashed: ±the τ bound)",
                [(f"τ{i + 1} ({self.force[i]})", _color(i)) for i in range(n)]
                + [("+bound", BOUND_COLOR), ("−bound", BOUND_COLOR)],
                dashed=(n, n + 1),
            )
            self.a_chart, self.a_names = self._estimates_chart(gui)
            self.parts = [make(self, lab, gui) for make in subfolders]
        self.playbacks = [self.playback]

    def _estimates_chart(self, gui: viser.GuiApi):
        """The chart of â(t) against the true a (dashed) and the names of a's entries; none for a robot
        without the symbolic regressor (the adaptive law is refused there)."""
        m = self.lab.m
        if m is None:
            return None, None
        r = len(m.coefficients)
        units_a = self.lab.units_a
        label = lambda name, k: f"{name}{k + 1} ({units_a[k]})" if units_a[k] else f"{name}{k + 1}"  # noqa: E731
        chart = self.playback.chart(
            ESTIMATES_CHART,
            [(label("â", k), _color(k)) for k in range(r)] + [(label("a", k), _color(k)) for k in range(r)],
            dashed=tuple(range(r, 2 * r)),
        )
        entries = "<br>".join(
            f"a<sub>{k + 1}</sub> = {escape(sp.sstr(c))}" + (f" ({units_a[k]})" if units_a[k] else "")
            for k, c in enumerate(m.coefficients)
        )
        names = gui.add_html(
            f"<div style='font-size:0.85em'>The robot's minimal coefficients:<br>{entries}</div>"
        )
        names.visible = chart.handle.visible = False
        return chart, names

    def _show_estimates(self, shown: bool) -> None:
        for handle in (self.a_chart and self.a_chart.handle, self.a_names):
            if handle is not None and handle.visible != shown:
                handle.visible = shown

    def _either_unit(self) -> str:
        kinds = set(self.kinds)
        return "rad" if kinds == {"R"} else "m" if kinds == {"P"} else "rad or m"

    def _gain_label(self, gain: str, i: int, row: LawRow) -> str:
        which = 0 if gain == "Kp" else 1
        return f"{row.gains[which]},{i + 1} ({row.units(self.kinds[i])[which]})"

    @staticmethod
    def _formula(row: LawRow) -> str:
        return f"<div style='font-size:0.85em'>{row.formula}</div>"

    def _law_chosen(self) -> None:
        """The gains' names and units follow the law; where they change, so do the values (20 N m s/rad
        is not 20 1/s): the law's defaults. The labels go last, so a label in its new units says the
        values before it are the new law's."""
        row = LAWS.get(self.law.value)
        if row is None:  # no option of the list (a crafted message)
            return
        with self.lab.lock:
            self.formula.content = self._formula(row)
            labels = [
                (self._gain_label("Kp", i, row), self._gain_label("Kd", i, row)) for i in range(len(self.Kp))
            ]
            for (p, d), (p_label, d_label) in zip(zip(self.Kp, self.Kd, strict=True), labels, strict=True):
                if p.label != p_label:
                    p.value = row.Kp
                if d.label != d_label:
                    d.value = row.Kd
            for (p, d), (p_label, d_label) in zip(zip(self.Kp, self.Kd, strict=True), labels, strict=True):
                p.label, d.label = p_label, d_label

    # -- inputs
    @staticmethod
    def number(handle, field: str) -> float:
        """A control's value, refused (naming the field) if a client sent one out of its range."""
        try:
            value = float(handle.value)
        except (TypeError, ValueError):
            raise FieldError(field, "a number") from None
        if not (math.isfinite(value) and handle.min <= value <= handle.max):
            raise FieldError(field, f"a number in [{handle.min:g}, {handle.max:g}]")
        return value

    def request(self) -> Request:
        """The loop of the inputs as they are now (refused naming the field of a bad one)."""
        if self.law.value not in LAWS:
            raise FieldError("law", f"one of {', '.join(LAWS)}")
        if self.reference.value not in REFERENCES:
            raise FieldError("reference", "the set point, the sine or the exciting sines")
        if LAWS[self.law.value].set_point and self.reference.value != SET_POINT:
            raise FieldError("reference", f"{self.law.value} regulates to a set point: choose the set point")
        values = {name: s.read() for name, s in self.lab.params.items()}
        d = typed.robot_at(self.lab.d.source, values)  # validated again: a value may break a rule
        mass = self.mass.value if self.mass.value in masses(d) else None
        return Request(
            d=d,
            law=self.law.value,
            Kp=np.array([self.number(h, f"Kp[{i}]") for i, h in enumerate(self.Kp)]),
            Kd=np.array([self.number(h, f"Kd[{i}]") for i, h in enumerate(self.Kd)]),
            center=np.array([s.read() for s in self.lab.q]),
            reference_kind=self.reference.value,
            amplitude=self.number(self.amplitude, "A"),
            omega=self.number(self.omega, "ω"),
            e0=self.number(self.e0, "e(0)"),
            mass=mass,
            factor=self.number(self.factor, "factor"),
            T=self.number(self.T, "T"),
            bound=self.number(self.bound, "τ bound"),
            gamma=self.number(self.gamma, "γ"),
        )

    def simulate(self) -> None:
        """Ask for a simulation of the inputs as they are now; it supersedes any older request."""
        self.solves.request(self.request)

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        super()._refused(text)
        self._show_estimates(False)

    def _answered(self, request: Request, r: Closed) -> None:
        """Chart the answer and play it from t = 0."""
        self.result = r
        ones = np.ones(len(r.t))
        bound = request.bound if request.bound > 0 else np.nan
        self.e_chart.set_data(r.t, list(r.e.T), 0.0)
        self.tau_chart.set_data(r.t, [*r.tau.T, bound * ones, -bound * ones], 0.0)
        adaptive = r.a_hat is not None and r.a is not None and self.a_chart is not None
        if r.a_hat is not None and r.a is not None and self.a_chart is not None:
            self.a_chart.set_data(r.t, [*r.a_hat.T, *(a * ones for a in r.a)], 0.0)
        self.playback.load(Motion(r.t, r.q))
        self._show_estimates(adaptive)
        self.out.content = self._summary(request, r)

    def _summary(self, request: Request, r: Closed) -> str:
        joint = [units.joint_unit(k) for k in self.kinds]
        largest = np.abs(r.tau).max(axis=0)
        final = float(np.linalg.norm(r.e[-1]))
        over = request.bound > 0 and float(largest.max()) > request.bound
        model = (
            f"; the model's {request.mass} is {fmt(request.factor)} × the robot's"
            if request.mass is not None and request.factor != 1.0
            else "; the model is exact"
        )
        text = (
            f"|e(T)| = <span id='control-error'>{fmt(final, self._either_unit())}</span> at T = "
            f"{fmt(r.t[-1], 's')} (from {fmt(float(np.linalg.norm(r.e[0])), self._either_unit())}); "
            f"e(T) = {fmt_vector(r.e[-1], joint)}<br>"
            f"max |τi| = <span id='control-max-tau'>{fmt_vector(largest, self.force)}</span>{model}"
        )
        if r.a_hat is not None and r.a is not None:
            start, end = relative_error(r.a_hat[0], r.a), relative_error(r.a_hat[-1], r.a)
            text += (
                f"<br>max<sub>k</sub> |â<sub>k</sub> − a<sub>k</sub>| / |a<sub>k</sub>|: "
                f"{fmt(100 * start)} % at t = 0, <span id='control-estimates'>{fmt(100 * end)} %</span> at T"
            )
        if over:
            text += f"<br>⚠ the torques leave the bound {fmt(request.bound)}"
        return note(text, warn=over)

    def _readout(self, k: int) -> str:
        joint = [units.joint_unit(kind) for kind in self.kinds]
        r = self.result
        return f"e = {fmt_vector(r.e[k], joint)}, τ = {fmt_vector(r.tau[k], self.force)}"


def relative_error(a_hat: np.ndarray, a: np.ndarray) -> float:
    """The estimates' largest error relative to each true coefficient (a's entries have many units)."""
    return float(np.max(np.abs(a_hat - a) / np.maximum(np.abs(a), 1e-12)))


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
