"""The exam's exercise types on the lab's robot: a folder each, computed on request by app.robots.exercises.

Each folder reads its inputs (expressions in the checker's grammar, numbers) and the lab's current
parameter values, calls one solver and shows its answer with units and its sampled series as charts,
the motion played on the robot with the charts marked at the played time (app.lab.robot_playback);
a wrong or infeasible input is a plain message naming the field, and the folder's charts are hidden
rather than left showing an older answer. Nothing here computes physics.

A solve runs as the routes' do: admitted among the exercise solvers' jobs with their time limit
(app.robots.exercises.budget), never on the tab's callbacks; a folder's newer request stops its older one
and only the newest answer is shown (app.lab.latest_solve).
"""

import html
from collections.abc import Callable

import numpy as np
import viser

from app import robots
from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import EXPECTED, LatestSolve, note
from app.lab.panels import Motion
from app.lab.robot_playback import Playback
from app.lab.robot_redundancy import Redundancy
from app.lab.robot_regulation import SERIES_COLORS, Regulator
from app.lab.tab import Folder
from app.robots import units
from app.robots.exercises import typed
from app.robots.exercises.budget import SOLVE_SECONDS
from app.robots.exercises.equilibria import arbitrary_joints, equilibria
from app.robots.exercises.optimal_velocity import optimal_velocity
from app.robots.field_error import FieldError
from app.workers import TimeLimit, within_budget

KILL_MARGIN = 5.0  # s beyond the solvers' own limit before a typed-motion job's worker is killed
SAMPLES = 201  # points of each chart (the API routes' default)
BOUND_COLOR = "#c92a2a"
# T = T* is feasible: a relative slack absorbs the float noise of comparing T with T*.
FEASIBILITY_SLACK = 1e-9

Drawn = tuple[str, Callable[[], None] | None]  # a folder's html, and what to draw under the tab's lock


def _alarm(text: str) -> str:
    """A warning that must not be missed (a duration below T*)."""
    return (
        "<div role='alert' style='background:#c92a2a;color:#fff;padding:6px 8px;border-radius:4px;"
        f"font-weight:700;font-size:0.9em'>{text}</div>"
    )


def momentum_units(kinds: str) -> tuple[list[str], list[str]]:
    """Units of p_i = (M q̇)_i and of its time integral, by joint type."""
    return (
        ["kg m²/s" if k == "R" else "kg m/s" for k in kinds],
        ["kg m²" if k == "R" else "kg m" for k in kinds],
    )


class ExerciseTypes(Folder):
    """Momentum integral, KE-optimal velocity, minimum time, gravity equilibria and PD regulation."""

    title = "Exercise types on this robot"

    def __init__(self, lab, gui: viser.GuiApi):
        self.lab = lab
        self.kinds = lab.d.joint_types
        self.solves: list[LatestSolve] = []  # one per answer shown: a newer request stops its older one
        Folder.__init__(self, lab, gui)

    def build(self) -> None:
        """A folder per exercise type: its inputs, its button, its answer and its played motion."""
        gui = self.gui
        lab, n = self.lab, self.lab.d.n
        center = [s.default for s in lab.q]
        force = [units.force_unit(k) for k in self.kinds]
        p_units, h_units = momentum_units(self.kinds)
        with gui.add_folder(self.title, expand_by_default=False):
            with gui.add_folder("Momentum integral h (Ex. 2)", expand_by_default=False):
                self.q_t = [
                    gui.add_text(
                        f"q{i + 1}(t)", initial_value=f"{center[i]:g} + {0.5 if k == 'R' else 0.1}*sin(t)"
                    )
                    for i, k in enumerate(self.kinds)
                ]
                self.T_h = gui.add_number("T (s)", initial_value=2.0, min=0.01, max=1000.0, step=0.01)
                gui.add_button("compute h").on_click(
                    lambda _e: self._run(self.momentum_solves, self._momentum)
                )
                self.h_out = gui.add_html("")
                self.momentum_play = Playback(lab, gui, "t, momentum (s)", self._momentum_at)
                self.momentum_solves = self._answers(self.h_out, self.momentum_play)
                self.p_chart = self.momentum_play.chart(
                    "p(t) = M(q) q̇", [(f"p{i + 1} ({p_units[i]})", _color(i)) for i in range(n)]
                )
                self.H_chart = self.momentum_play.chart(
                    "∫₀ᵗ p dt, the running integral (h at t = T)",
                    [(f"H{i + 1} ({h_units[i]})", _color(i)) for i in range(n)],
                )
            with gui.add_folder("Optimal velocity q̇* (Ex. 3)", expand_by_default=False):
                self.na = gui.add_number("na (fixed momenta)", initial_value=1, min=1, max=n, step=1)
                self.c = [
                    gui.add_number(f"c{i + 1} (p{i + 1} fixed)", initial_value=1.0, step=0.01)
                    for i in range(n)
                ]
                gui.add_button("compute q̇* at the sliders' q").on_click(
                    lambda _e: self._run(self.optimal_solves, self._optimal)
                )
                self.v_out = gui.add_html("")
                self.optimal_solves = self._answers(self.v_out, None)
            with gui.add_folder("Minimum time T* (Ex. 5)", expand_by_default=False):
                self.q_s = [
                    gui.add_text(
                        f"q{i + 1}(s)",
                        initial_value=f"{center[i]:g} + {0.5 if k == 'R' else 0.1}*(3*s^2 - 2*s^3)",
                    )
                    for i, k in enumerate(self.kinds)
                ]
                self.tau_max = [
                    gui.add_number(f"τmax,{i + 1} ({force[i]})", initial_value=100.0, min=1e-3, step=0.1)
                    for i in range(n)
                ]
                self.T_m = gui.add_number(
                    "duration T (s), t = s T", initial_value=1.0, min=0.01, max=1e4, step=0.01
                )
                gui.add_button("compute T*").on_click(lambda _e: self._min_time_now())
                gui.add_button("use T = T*").on_click(lambda _e: self._use_t_star())
                self.t_out = gui.add_html("")
                self.min_time_play = Playback(lab, gui, "t, minimum time (s)", self._torque_at)
                self.min_time_solves = self._answers(self.t_out, self.min_time_play)
                self.tau_charts = [
                    self.min_time_play.chart(
                        f"τ{i + 1}(t) at T and ±τmax,{i + 1}",
                        [
                            (f"τ{i + 1} ({force[i]})", _color(i)),
                            (f"+τmax,{i + 1} ({force[i]})", BOUND_COLOR),
                            (f"−τmax,{i + 1} ({force[i]})", BOUND_COLOR),
                        ],
                        dashed=(1, 2),
                    )
                    for i in range(n)
                ]
                self.T_m.on_update(lambda _e: self._min_time_now())
            with gui.add_folder("Gravity equilibria g(q) = 0", expand_by_default=False):
                gui.add_button("find them (all joints free)").on_click(
                    lambda _e: self._run(self.equilibria_solves, self._equilibria)
                )
                self.g_out = gui.add_html("")
                self.equilibria_solves = self._answers(self.g_out, None)
            self.regulator = Regulator(lab, gui, self._robot)
            self.redundancy = Redundancy(lab, gui, self._values)
        self.playbacks = [self.momentum_play, self.min_time_play]
        self.parts = [self.regulator, self.redundancy]
        self._momentum_shown = self._torques_shown = None

    def _values(self) -> dict[str, float]:
        return {name: s.read() for name, s in self.lab.params.items()}

    def _robot(self) -> robots.Description:
        """The lab's robot at its current parameter values (validated again: they may break a rule)."""
        return typed.robot_at(self.lab.d.source, self._values())

    def _typed(self, job, *args):
        """A typed-motion job on the robot at the sliders' values, in the routes' worker processes and
        with their limits (from a solve's thread, which waits without holding the GIL)."""
        try:
            return typed.pool().call(
                within_budget,
                typed.at_values,
                (job, self.lab.d.source, self._values(), *args),
                SOLVE_SECONDS,
                None,
                time_limit=SOLVE_SECONDS + KILL_MARGIN,
            )
        except TimeLimit as stopped:  # stuck in one call past the limit: the worker was killed
            raise FieldError(stopped.partial or "inputs", f"{stopped}; use a simpler expression") from None

    def _answers(self, out, playback: Playback | None) -> LatestSolve:
        """The solves whose answers `out` says (and `playback` plays): the newest request's only."""

        def show(_job, answer: Drawn) -> None:
            text, draw = answer
            out.content = text
            if draw is not None:
                draw()
            elif playback is not None:
                playback.clear()  # no chart or motion left beside a message

        def refuse(text: str) -> None:
            out.content = text
            if playback is not None:
                playback.clear()

        def say(text: str) -> None:
            out.content = text

        solves = LatestSolve(self.lab, _solved, show, say, refuse)
        self.solves.append(solves)
        return solves

    @staticmethod
    def _run(solves: LatestSolve, job: Callable[[], Drawn]) -> None:
        """Solve in the solvers' admission and show the answer; it supersedes the folder's older request."""
        solves.request(lambda: job, "computing…")

    def stop(self) -> None:
        """Stop every folder's admitted solve (the tab is closing)."""
        for solves in self.solves:
            solves.stop()

    # -- momentum integral (Ex. 2's type)
    def _momentum(self) -> Drawn:
        d = self.lab.d  # the shape at other values: as derivable
        texts = [str(w.value) for w in self.q_t]
        r = self._typed(typed.momentum_job, texts, {}, float(self.T_h.value), SAMPLES, "q(t)").result
        if not all_finite(r.t, r.p, r.running, r.h):
            raise FieldError("q(t)", "the momentum is not finite along this motion")
        _, h_units = momentum_units(self.kinds)
        numeric = (
            "" if robots.derivable(d) else "; no closed form: it needs a derivable robot (M here is numeric)"
        )
        text = note(
            f"h = ∫ M(q) q̇ dt = {fmt_vector(r.h, h_units)} (adaptive quadrature over [0, {fmt(r.t[-1], 's')}]"
            f"{numeric}); the charts show p(t) and its running integral, which ends at h"
        )

        def draw() -> None:
            self._momentum_shown = r
            self.p_chart.set_data(r.t, list(r.p.T), 0.0)
            self.H_chart.set_data(r.t, list(r.running.T), 0.0)
            self.momentum_play.load(Motion(r.t, r.q))

        return text, draw

    def _momentum_at(self, k: int) -> str:
        r = self._momentum_shown
        p_units, h_units = momentum_units(self.kinds)
        return f"p = {fmt_vector(r.p[k], p_units)}, ∫₀ᵗ p dt = {fmt_vector(r.running[k], h_units)}"

    # -- optimal velocity (Ex. 3's type)
    def _optimal(self) -> Drawn:
        d = self._robot()
        q = np.array([s.read() for s in self.lab.q])
        na = int(np.clip(round(float(self.na.value)), 1, d.n))
        c = [float(w.value) for w in self.c[:na]]
        p_units, _ = momentum_units(self.kinds)
        r = optimal_velocity(d, q, na, c)
        return (
            note(
                f"q̇* = {fmt_vector(r.dq_star, [units.joint_unit(k, 1) for k in self.kinds])}<br>"
                f"p = M q̇* = {fmt_vector(r.momentum, p_units)}<br>"
                f"T = {fmt(r.kinetic_energy, 'J')} (the least with p1..p{na} fixed)"
            ),
            None,
        )

    # -- minimum time (Ex. 5's type)
    def _min_time_now(self) -> None:
        self._run(self.min_time_solves, self._min_time)

    def _use_t_star(self) -> None:
        """Set the duration to T*, found as every solve is (admitted, time-limited, in a worker process);
        the T input's update then recomputes the charts."""
        self._run(self.min_time_solves, self._t_star_used)

    def _t_star_used(self) -> Drawn:
        texts, tau_max = [str(w.value) for w in self.q_s], [float(w.value) for w in self.tau_max]
        try:
            T_star = self._typed(typed.min_time_job, texts, {}, tau_max, None, 3, "q(s)").result.T_star
        except EXPECTED:
            T_star = None
        if T_star is None or not np.isfinite(T_star) or not 0 < T_star <= 1e4:
            return self._min_time()  # says why there is no T* to use

        def draw() -> None:
            self.T_m.value = float(T_star)

        return note(f"T* = {fmt(T_star, 's')}: the duration is set to it"), draw

    def _min_time(self) -> Drawn:
        d = self.lab.d
        texts = [str(w.value) for w in self.q_s]
        tau_max = np.array([float(w.value) for w in self.tau_max])
        T = float(self.T_m.value)
        answer = self._typed(typed.min_time_job, texts, {}, list(tau_max), T, SAMPLES, "q(s)")
        r, series = answer.result, answer.series
        t, tau = series["t"], series["tau"]
        if not all_finite(t, tau):
            raise FieldError("q(s)", "the torques are not finite along this path")
        force = [units.force_unit(k) for k in self.kinds]
        over = [i + 1 for i in range(d.n) if np.abs(tau[:, i]).max() > tau_max[i]]
        exceeded = ", ".join(f"τ{i}" for i in over)
        if r.T_star is None:
            head = _alarm(
                "⚠ INFEASIBLE for every T: "
                + html.escape(r.reason or "no duration satisfies the bounds")
                + f". The charts show τ(t) at T = {fmt(T, 's')}"
                + (f"; {exceeded} leave the bounds." if over else ".")
            )
        else:
            joints = ", ".join(
                f"τ{e['joint']} = {fmt(e['tau'], force[e['joint'] - 1])} at t = {fmt(e['t'], 's')}"
                for e in r.saturating
            )
            summary = f"T* = {fmt(r.T_star, 's')}; saturating: {joints or '—'}"
            if r.reason:
                summary += f" ({html.escape(r.reason)})"
            if T < r.T_star * (1 - FEASIBILITY_SLACK):
                head = note(summary) + _alarm(
                    f"⚠ T = {fmt(T, 's')} &lt; T* = {fmt(r.T_star, 's')}: too fast, "
                    f"{exceeded or 'a torque'} exceeds its bound; every T ≥ T* is feasible."
                )
            else:
                head = note(f"{summary}<br>T = {fmt(T, 's')} ≥ T*: feasible, every |τi(t)| ≤ τmax,i")

        def draw() -> None:
            self._torques_shown = tau
            ones = np.ones(len(t))
            for i, chart in enumerate(self.tau_charts):
                chart.set_data(t, [tau[:, i], tau_max[i] * ones, -tau_max[i] * ones], 0.0)
            self.min_time_play.load(Motion(t, series["q"]))

        return head, draw

    def _torque_at(self, k: int) -> str:
        return f"τ = {fmt_vector(self._torques_shown[k], [units.force_unit(kind) for kind in self.kinds])}"

    # -- gravity equilibria
    def _equilibria(self) -> Drawn:
        d = self._robot()
        q = np.array([s.read() for s in self.lab.q])
        free = list(range(1, d.n + 1))
        found = equilibria(d, q, free)
        if not found:
            return note("no configuration found where g(q) = 0 (none, or gravity is zero everywhere)"), None
        rows = "<br>".join(fmt_vector(x, [units.joint_unit(k) for k in self.kinds]) for x in found[:12])
        arbitrary = arbitrary_joints(d, free)
        held = (
            f"<br>{', '.join(f'q{i}' for i in arbitrary)} arbitrary: g(q) does not depend on "
            f"{'it' if len(arbitrary) == 1 else 'them'} (shown at the sliders' value)"
            if arbitrary
            else ""
        )
        return note(f"g(q) = 0 at q = <br>{rows}{held}"), None


def _solved(job: Callable[[], Drawn]) -> Drawn:
    """A folder's job, run in an admitted solve (its inputs read there: typed motions take a while)."""
    return job()


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
