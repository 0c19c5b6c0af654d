"""PD + gravity compensation to a chosen q_d on the lab's robot: simulated, charted and played on the robot.

The folder reads q_d, the gains and the duration, and calls the solver of POST /api/robots/pd-gravity
(app.robots.exercises.equilibria.pd_gravity_compensation) from rest at the joint sliders' q. Its answer
is charted (q(t) against q_d, and the distance left ‖q_d − q(t)‖) and played on the robot by its own
player, one player at a time with the lab's motion (app.lab.robot_panel). Nothing here computes physics.

A long or fast-oscillating simulation takes seconds of CPU, so it runs as the route's does, admitted
with a time limit, the newest request winning (app.lab.latest_solve).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import viser

from app import robots
from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.latest_solve import LatestSolve, note
from app.lab.panels import Motion
from app.lab.robot_playback import Playback
from app.robots import units
from app.robots.exercises.equilibria import MAX_DURATION, Regulation, pd_gravity_compensation
from app.robots.field_error import FieldError

SAMPLES = 201  # the pd-gravity route's default, so the lab and the route answer alike
SERIES_COLORS = ("#1f6fd1", "#e07b00", "#2a9d55", "#a23fb0", "#c83737", "#4b4bc8")
GAIN_MAX = 1e4
DEFAULT_DURATION, LONGEST_DURATION = 5.0, 20.0  # s, the folder's duration as it opens and at most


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
    duration: float


def simulated(request: Request) -> Regulation:
    """The solver's answer (in an admitted job), refused if it left the finite numbers."""
    r = request
    answer = pd_gravity_compensation(r.d, r.q_d, r.KP, r.KD, r.q0, None, r.duration, SAMPLES)
    if not all_finite(answer.t, answer.q, answer.dq, answer.tau, answer.error):
        raise FieldError("gains", "the simulation left the finite numbers (gains too large?)")
    return answer


class Regulator:
    """The folder of one tab: inputs, the simulate button, readouts, charts and the played regulation."""

    def __init__(self, lab, gui: viser.GuiApi, robot: Callable[[], robots.Description]):
        self.lab, self.robot = lab, robot
        self.kinds = kinds = lab.kinds
        n = len(kinds)
        self.result: Regulation | None = None
        self.solves = LatestSolve(lab, simulated, self._answered, self._progress, self._refused)
        joint = [units.joint_unit(k) for k in kinds]
        with gui.add_folder("PD + gravity compensation to q_d", expand_by_default=False):
            gui.add_html(
                "<div style='font-size:0.85em'>τ = K<sub>P</sub> (q<sub>d</sub> − q) − K<sub>D</sub> q̇ + g(q), "
                "from rest at the joint sliders' q; the closed loop M q̈ + c + g = τ is simulated by the "
                "solver of <code>POST /api/robots/pd-gravity</code>.</div>"
            )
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
            gui.add_button("simulate").on_click(lambda _e: self.simulate())
            self.out = gui.add_html("")
            self.playback = Playback(lab, gui, "t, regulation (s)", self._readout)
            self.q_chart = self.playback.chart(
                "q(t) converging to q_d",
                [(f"q{i + 1} ({joint[i]})", _color(i)) for i in range(n)]
                + [(f"q_d,{i + 1} ({joint[i]})", _color(i)) for i in range(n)],
                dashed=tuple(range(n, 2 * n)),
            )
            units_of_error = " and ".join(sorted(set(joint)))
            self.e_chart = self.playback.chart(
                "‖q_d − q(t)‖, the distance left", [(f"‖q_d − q‖ ({units_of_error})", "#333333")]
            )

    # -- inputs
    def _numbers(self, handles, field: str, low: float, high: float) -> np.ndarray:
        """The values of number inputs, refused (naming the field) if a client sent one out of range."""
        values = np.array([float(h.value) for h in handles])
        if not (np.all(np.isfinite(values)) and np.all(values >= low) and np.all(values <= high)):
            raise FieldError(field, f"numbers in [{low:g}, {high:g}]")
        return values

    def simulate(self) -> None:
        """Ask for a simulation of the inputs as they are now; it supersedes any older request."""
        self.solves.request(self._request)

    def stop(self) -> int:
        """Supersede every request so far (stopping the admitted simulation)."""
        return self.solves.stop()

    def _request(self) -> Request:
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
        return Request(self.robot(), q_d, KP, KD, q0, duration)

    # -- under the tab's lock, for the newest request only
    def _refused(self, text: str) -> None:
        self.result = None
        self.playback.clear()
        self.out.content = text

    def _progress(self, text: str) -> None:
        self.out.content = text

    def _answered(self, request: Request, r: Regulation) -> None:
        """Chart the answer and play it from t = 0."""
        self.result = r
        self.out.content = self._summary(r)
        ones = np.ones(len(r.t))
        self.q_chart.set_data(r.t, [*r.q.T, *(g * ones for g in request.q_d)], 0.0)
        self.e_chart.set_data(r.t, [r.error], 0.0)
        self.playback.load(Motion(r.t, r.q))

    def _summary(self, r: Regulation) -> str:
        joint = [units.joint_unit(k) for k in self.kinds]
        force = [units.force_unit(k) for k in self.kinds]
        return note(
            f"q(T) = <span id='regulation-qT'>{fmt_vector(r.q[-1], joint)}</span> at T = {fmt(r.t[-1], 's')}<br>"
            f"‖q_d − q(T)‖ = <span id='regulation-error'>{fmt(r.final_error)}</span> "
            f"(from {fmt(r.error[0])} at t = 0)<br>"
            f"τ(T) = {fmt_vector(r.tau[-1], force)}, g(q_d) held by the compensation"
        )

    def _readout(self, k: int) -> str:
        joint = [units.joint_unit(kind) for kind in self.kinds]
        return f"q = {fmt_vector(self.result.q[k], joint)}, ‖q_d − q‖ = {fmt(self.result.error[k])}"


def _color(i: int) -> str:
    return SERIES_COLORS[i % len(SERIES_COLORS)]
