"""Regulation to a chosen q_d on the lab's robot: PD + gravity compensation, or PD with iterative gravity
learning; simulated, charted and played on the robot.

The folder reads q_d, the gains, the duration and the law. PD + gravity compensation calls the solver of
POST /api/robots/pd-gravity (app.robots.exercises.equilibria.pd_gravity_compensation) from rest at the
joint sliders' q. Iterative gravity learning (De Luca and Panzieri, 1993) calls the engine's
app.robots.control.regulation.iterative_learning from the same start with γ and the number of
iterations, each of the duration, and the bound α on ‖∂g/∂q‖ (app.robots.control.gravity_bound): its
steady states q_i and feedforwards u_i are charted per iteration (against q_d and g(q_d)) with the
contraction's verdict, and its last iteration is the motion. The motion is charted (q(t) against q_d,
and the distance left ‖q_d − q(t)‖) and played on the robot by its own player, one player at a time
with the lab's motion (app.lab.robot_panel). Nothing here computes physics.

A long or fast-oscillating simulation takes seconds of CPU, so it runs as the route's does, admitted
with a time limit, the newest request winning (app.lab.latest_solve).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser
import viser.uplot as uplot

from app import robots
from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import note
from app.lab.panels import Motion, series_specs
from app.lab.robot_playback import Playback
from app.lab.shown_answer import ShownAnswer
from app.robots import units
from app.robots.control import regulation
from app.robots.control.gravity_bound import gravity_bound
from app.robots.control.plant import plant
from app.robots.exercises.equilibria import MAX_DURATION, Regulation, pd_gravity_compensation
from app.robots.field_error import FieldError

SAMPLES = 201  # the pd-gravity route's default, so the lab and the route answer alike
SERIES_COLORS = ("#1f6fd1", "#e07b00", "#2a9d55", "#a23fb0", "#c83737", "#4b4bc8")
GAIN_MAX = 1e4
DEFAULT_DURATION, LONGEST_DURATION = 5.0, 20.0  # s, the folder's duration as it opens and at most
PD_GRAVITY, LEARNING = "PD + gravity compensation g(q)", "PD + iterative gravity learning"
LAWS = (PD_GRAVITY, LEARNING)
GAMMA_MAX, MOST_ITERATIONS = 100.0, 20  # the regulation route's bounds
LONGEST_LEARNING = 120.0  # s, iterations × duration at most (the route's bound)
ERRORS_CHART = "‖q_d − q_i‖ per iteration i, the learning's steady-state error"
FEEDFORWARD_CHART = "u_i per iteration i, the learned feedforward (dashed: g(q_d))"


def gain_units(kind: str) -> tuple[str, str]:
    """Units of KP and KD for a revolute (N m/rad, N m s/rad) or prismatic (N/m, N s/m) joint."""
    return ("N m/rad", "N m s/rad") if kind == "R" else ("N/m", "N s/m")


def goal_default(low: float, high: float, start: float, kind: str) -> float:
    """A q_d a visible way from the slider's default, inside its range."""
    goal = start + 0.6 if kind == "R" else start + 0.5 * (high - start)
    return round(min(max(goal, low), high), 3)


@dataclass(frozen=True)
class Request:
    """One press of "simulate": the robot and the inputs as they were then."""

    d: robots.Description
    q_d: np.ndarray
    KP: np.ndarray
    KD: np.ndarray
    q0: np.ndarray
    duration: float  # s, of the regulation, or of each learning iteration
    law: str = PD_GRAVITY
    gamma: float = 2.0
    iterations: int = 6
    ranges: list[tuple[float, float] | None] | None = None  # the sliding joints' ranges: where α is bounded


@dataclass(frozen=True)
class Learned:
    """The engine's learning: its iterations and contraction ratio, the bound α, λ_min(K_P), g(q_d), and
    its last iteration's motion from that iteration's start (t, q, the distance left ‖q_d − q(t)‖)."""

    learning: regulation.Learning
    gamma: float
    alpha: float
    proven: bool
    lam: float
    g_qd: np.ndarray
    t: np.ndarray
    q: np.ndarray
    error: np.ndarray
    holds: bool  # the contraction's condition as the engine states it: λ_min(K_P) > α and γ ≥ 2


def simulated(request: Request) -> Regulation | Learned:
    """The solver's answer (in an admitted job), refused if it left the finite numbers."""
    r = request
    if r.law == LEARNING:
        return learned(r)
    answer = pd_gravity_compensation(r.d, r.q_d, r.KP, r.KD, r.q0, None, r.duration, SAMPLES)
    if not all_finite(answer.t, answer.q, answer.dq, answer.tau, answer.error):
        raise FieldError("gains", "the simulation left the finite numbers (gains too large?)")
    return answer


def learned(r: Request) -> Learned:
    """The engine's iterative gravity learning from rest at q0, α bounded over the joints' ranges."""
    p = plant(r.d)
    bound = gravity_bound(r.d, r.ranges)
    Kp, Kd = np.diag(r.KP), np.diag(r.KD)
    out = regulation.iterative_learning(
        p, Kp, Kd, r.gamma, r.q_d, r.q0, r.iterations, r.duration, SAMPLES, bound.alpha
    )
    loop = out.loop
    us = [it.u for it in out.iterations]
    if not all_finite(loop.t, loop.q, loop.tau, *us):
        raise FieldError("gains", "the simulation left the finite numbers (gains too large?)")
    last = slice(len(loop.t) - len(loop.t) // r.iterations, None)  # every iteration has as many samples
    t, q = loop.t[last], loop.q[last]
    lam, holds = regulation.gain_condition(Kp, bound.alpha, r.gamma)
    error = np.linalg.norm(r.q_d - q, axis=1)
    return Learned(out, r.gamma, bound.alpha, bound.proven, lam, p.g(r.q_d), t - t[0], q, error, holds)


def iteration_chart(gui: viser.GuiApi, title: str, series: list[tuple[str, str]], dashed=()):
    """A chart over the learning's iterations i = 1, 2, ... (not over time: no player marks it)."""
    specs = series_specs("iteration i", series, dashed)
    return gui.add_uplot(
        data=(np.array([0.0, 1.0]), *(np.zeros(2) for _ in series)),
        series=tuple(specs),
        scales={"x": uplot.Scale(time=False, auto=True)},
        title=title,
        aspect=1.6,
        visible=False,
    )


class Regulator(ShownAnswer):
    """The folder of one tab: inputs, the simulate button, readouts, charts and the played regulation."""

    def __init__(self, lab, gui: viser.GuiApi, robot: Callable[[], robots.Description]):
        ShownAnswer.__init__(self, lab, simulated)
        self.robot = robot
        kinds = self.kinds
        n = len(kinds)
        self.joint = joint = [units.joint_unit(k) for k in kinds]
        self.force = [units.force_unit(k) for k in kinds]
        self.gain_unit = " or ".join(sorted({gain_units(k)[0] for k in kinds}))
        with gui.add_folder("PD + gravity compensation to q_d", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>τ = K<sub>P</sub> (q<sub>d</sub> − q) − K<sub>D</sub> q̇ + g(q), "
                "from rest at the joint sliders' q; the closed loop M q̈ + c + g = τ is simulated by the "
                "solver of <code>POST /api/robots/pd-gravity</code>. Iterative gravity learning runs "
                "τ = γK<sub>P</sub> (q<sub>d</sub> − q) − K<sub>D</sub> q̇ + u<sub>i−1</sub> (u<sub>0</sub> = 0) "
                "to its steady state q<sub>i</sub>, then u<sub>i</sub> = γK<sub>P</sub> (q<sub>d</sub> − "
                "q<sub>i</sub>) + u<sub>i−1</sub>, each iteration for the duration: with λ<sub>min</sub>(K<sub>P</sub>) "
                "&gt; α (the bound on ‖∂g/∂q‖) and γ ≥ 2, q<sub>i</sub> → q<sub>d</sub> and u<sub>i</sub> → "
                "g(q<sub>d</sub>) (De Luca and Panzieri, 1993).</div>"
            )
            self.law = gui.add_dropdown("regulation law", LAWS, initial_value=PD_GRAVITY)
            self.q_d = []
            for i, k in enumerate(kinds):
                lo, hi, step, start = lab.ranges.q[i]
                self.q_d.append(
                    gui.add_number(
                        f"q_d,{i + 1} ({joint[i]})",
                        initial_value=goal_default(lo, hi, start, k),
                        min=lo,
                        max=hi,
                        step=step,
                    )
                )
            self.KP = [
                gui.add_number(
                    f"KP,{i + 1} ({gain_units(k)[0]})", initial_value=100.0, min=1e-3, max=GAIN_MAX, step=0.1
                )
                for i, k in enumerate(kinds)
            ]
            self.KD = [
                gui.add_number(
                    f"KD,{i + 1} ({gain_units(k)[1]})", initial_value=20.0, min=1e-3, max=GAIN_MAX, step=0.1
                )
                for i, k in enumerate(kinds)
            ]
            self.duration = gui.add_number(
                "duration of the regulation (s)",
                initial_value=DEFAULT_DURATION,
                min=0.1,
                max=LONGEST_DURATION,
                step=0.1,
            )
            self.gamma = gui.add_number(
                "γ, learning: the gain γ K_P (no unit)", initial_value=2.0, min=0.01, max=GAMMA_MAX, step=0.01
            )
            self.iterations = gui.add_number(
                "iterations, learning (count)", initial_value=6, min=1, max=MOST_ITERATIONS, step=1
            )
            for h in (self.law, *self.q_d, *self.KP, *self.KD, self.duration, self.gamma, self.iterations):
                self.keep(h)
            gui.add_button("simulate").on_click(lambda _e: self.simulate())
            self.out = gui.add_html("")  # right below the button whose answer it says
            gui.add_button("reset the regulation folder").on_click(lambda _e: self.reset())
            self.errors_chart = iteration_chart(
                gui, ERRORS_CHART, [(f"‖q_d − q_i‖ ({either(joint)})", "#333333")]
            )
            self.u_chart = iteration_chart(
                gui,
                FEEDFORWARD_CHART,
                [(f"u{i + 1} ({self.force[i]})", _color(i)) for i in range(n)]
                + [(f"g{i + 1}(q_d) ({self.force[i]})", _color(i)) for i in range(n)],
                dashed=tuple(range(n, 2 * n)),
            )
            self.playback = Playback(lab, gui, "t, regulation (s)", self._readout)
            self.q_chart = self.playback.chart(
                "q(t) converging to q_d",
                [(f"q{i + 1} ({joint[i]})", _color(i)) for i in range(n)]
                + [(f"q_d,{i + 1} ({joint[i]})", _color(i)) for i in range(n)],
                dashed=tuple(range(n, 2 * n)),
            )
            self.e_chart = self.playback.chart(
                "‖q_d − q(t)‖, the distance left", [(f"‖q_d − q‖ ({either(joint)})", "#333333")]
            )

    # -- inputs
    def _numbers(self, handles, field: str, low: float, high: float) -> np.ndarray:
        """The values of number inputs, refused (naming the field) if a client sent one out of range."""
        try:
            values = np.array([float(h.value) for h in handles])
        except (TypeError, ValueError):
            raise FieldError(field, "numbers") from None
        if not (np.all(np.isfinite(values)) and np.all(values >= low) and np.all(values <= high)):
            raise FieldError(field, f"numbers in [{low:g}, {high:g}]")
        return values

    def simulate(self) -> None:
        """Ask for a simulation of the inputs as they are now; it supersedes any older request."""
        self.solves.request(self._request)

    def _request(self) -> Request:
        if self.law.value not in LAWS:
            raise FieldError("regulation law", " or ".join(LAWS))
        q_d = np.array(
            [
                self._numbers([h], f"q_d[{i}]", lo, hi)[0]
                for i, (h, (lo, hi, _, _)) in enumerate(zip(self.q_d, self.lab.ranges.q, strict=True))
            ]
        )
        KP = self._numbers(self.KP, "KP", 1e-3, GAIN_MAX)
        KD = self._numbers(self.KD, "KD", 1e-3, GAIN_MAX)
        duration = float(
            self._numbers([self.duration], "duration", 0.1, min(LONGEST_DURATION, MAX_DURATION))[0]
        )
        q0 = np.array([s.read() for s in self.lab.q])
        if self.law.value != LEARNING:  # γ and the iterations are the learning's alone
            return Request(self.robot(), q_d, KP, KD, q0, duration)
        gamma = float(self._numbers([self.gamma], "γ", 0.01, GAMMA_MAX)[0])
        iterations = float(self._numbers([self.iterations], "iterations", 1, MOST_ITERATIONS)[0])
        if iterations != int(iterations):
            raise FieldError("iterations", "a whole number")
        if iterations * duration > LONGEST_LEARNING:
            raise FieldError("iterations", f"iterations × duration at most {LONGEST_LEARNING:g} s")
        ranges = [None if k == "R" else tuple(self.lab.ranges.q[i][:2]) for i, k in enumerate(self.kinds)]
        return Request(self.robot(), q_d, KP, KD, q0, duration, LEARNING, gamma, int(iterations), ranges)

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        super()._refused(text)
        self._show_iterations(False)

    def _show_iterations(self, shown: bool) -> None:
        for handle in (self.errors_chart, self.u_chart):
            if handle.visible != shown:
                handle.visible = shown

    def _answered(self, request: Request, r: Regulation | Learned) -> None:
        """Chart the answer and play it from t = 0."""
        self.result = r
        ones = np.ones(len(r.t))
        self.q_chart.set_data(r.t, [*r.q.T, *(g * ones for g in request.q_d)], 0.0)
        self.e_chart.set_data(r.t, [r.error], 0.0)
        self.playback.load(Motion(r.t, r.q))
        if isinstance(r, Learned):
            its = r.learning.iterations
            i = np.arange(1.0, len(its) + 1)
            u = np.array([it.u for it in its])
            self.errors_chart.data = (i, np.array([it.error for it in its]))
            self.u_chart.data = (i, *u.T, *(g * np.ones(len(its)) for g in r.g_qd))
            self.out.content = self._learned(request, r)
        else:
            self.out.content = self._summary(r)
        self._show_iterations(isinstance(r, Learned))

    def _summary(self, r: Regulation) -> str:
        return note(
            f"q(T) = <span id='regulation-qT'>{fmt_vector(r.q[-1], self.joint)}</span> at T = {fmt(r.t[-1], 's')}<br>"
            f"‖q_d − q(T)‖ = <span id='regulation-error'>{fmt(r.final_error, either(self.joint))}</span> "
            f"(from {fmt(r.error[0], either(self.joint))} at t = 0)<br>"
            f"τ(T) = {fmt_vector(r.tau[-1], self.force)}, g(q_d) held by the compensation"
        )

    def _learned(self, request: Request, r: Learned) -> str:
        its = r.learning.iterations
        unit, joint = self.gain_unit, either(self.joint)
        verdict = "holds" if r.holds else "fails"
        ratio = (
            f"‖e<sub>i</sub>‖ ≤ <span id='learning-ratio'>{fmt(r.learning.ratio)}</span> ‖e<sub>i−1</sub>‖ "
            "(α / (γλ<sub>min</sub>(K<sub>P</sub>) − α), no unit)"
            if np.isfinite(r.learning.ratio)
            else "no contraction proven (γλ<sub>min</sub>(K<sub>P</sub>) ≤ α)"
        )
        unsettled = [k + 1 for k, it in enumerate(its) if not it.settled]
        settled = (
            "every iteration ended at rest"
            if not unsettled
            else "⚠ not at rest at the end of iteration "
            + ", ".join(map(str, unsettled))
            + " (a longer duration?)"
        )
        return note(
            f"λ<sub>min</sub>(K<sub>P</sub>) = <span id='learning-lambda'>{fmt(r.lam, unit)}</span> against "
            f"α = <span id='learning-alpha'>{fmt(r.alpha, unit)}</span> "
            f"({'proven' if r.proven else 'sampled'} maximum of ‖∂g/∂q‖), γ = {fmt(request.gamma)} (no unit): "
            f"the condition λ<sub>min</sub>(K<sub>P</sub>) &gt; α, γ ≥ 2 "
            f"<span id='learning-condition'>{verdict}</span>; {ratio}<br>"
            f"‖q_d − q<sub>{len(its)}</sub>‖ = <span id='learning-error'>{fmt(its[-1].error, joint)}</span> "
            f"(‖q_d − q<sub>1</sub>‖ = {fmt(its[0].error, joint)}); {settled}<br>"
            f"u<sub>{len(its)}</sub> = <span id='learning-u'>{fmt_vector(its[-1].u, self.force)}</span> against "
            f"g(q<sub>d</sub>) = {fmt_vector(r.g_qd, self.force)}; the motion is the last iteration's",
            warn=not r.holds or bool(unsettled),
        )

    def _readout(self, k: int) -> str:
        distance = fmt(self.result.error[k], either(self.joint))
        return f"q = {fmt_vector(self.result.q[k], self.joint)}, ‖q_d − q‖ = {distance}"


def either(units_by_joint: list[str]) -> str:
    """The units a distance over the joints mixes: one for all joints, or rad and m."""
    return " and ".join(sorted(set(units_by_joint)))


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
