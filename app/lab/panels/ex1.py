"""Exercise 1's folder: the dynamic model M, c, g, tau and its linear parametrization Y a at one state."""

import math
from dataclasses import dataclass

import numpy as np

from app import model
from app.exercises import ex1
from app.exercises.rp import Robot
from app.lab.controls import all_finite, fmt_matrix, fmt_vector
from app.lab.panels import ExamFolder, RobotParameters, escape, printed_note

TAU_UNITS = ("N m", "N")
M_UNITS = (("kg m²", "kg m"), ("kg m", "kg"))
A_UNITS = ("kg m²", "kg", "kg m")
# Y_ij a_j has the unit of tau_i, so Y_ij carries unit(tau_i) / unit(a_j).
Y_UNITS = (("1/s²", "m²/s²", "m/s²"), ("1/(m s²)", "m/s²", "1/s²"))

STATE = {  # label: (low, high, step, default)
    "q1 (rad)": (-math.pi, math.pi, 0.01, 0.6),
    "q2 (m)": (-0.5, 1.0, 0.01, 0.3),
    "q̇1 (rad/s)": (-5.0, 5.0, 0.05, 0.5),
    "q̇2 (m/s)": (-2.0, 2.0, 0.05, 0.2),
    "q̈1 (rad/s²)": (-10.0, 10.0, 0.1, 1.0),
    "q̈2 (m/s²)": (-5.0, 5.0, 0.1, 0.5),
}


@dataclass
class Ex1Result:
    robot: Robot
    q: np.ndarray
    d: ex1.Dynamics
    ya: np.ndarray
    balanced: bool
    balanced_a: np.ndarray | None
    balanced_y: np.ndarray | None
    minimality: dict


class Ex1Folder(ExamFolder):
    number = 1
    title = "Ex. 1 · dynamic model"
    plane = "vertical"
    animated = False

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Robot parameters"):
            self.params = RobotParameters(self)
            self.balanced = gui.add_checkbox("balanced link 1 (dc1 = 0)", initial_value=False)
            self.balanced.on_update(lambda _e: self.tab.request_recompute(self))
        with gui.add_folder("State"):
            self.state = [self.slider(label, *spec) for label, spec in STATE.items()]
        with gui.add_folder("Model at this state"):
            self.readout = gui.add_html("")
        with gui.add_folder("Linear parametrization"):
            self.param_readout = gui.add_html("")
            gui.add_html(printed_note("Y12", "Y22"))
        with gui.add_folder("Derivation (from the Lagrangian)", expand_by_default=False):
            gui.add_html(
                "".join(
                    f"<p style='margin:6px 0 0;font-size:0.8em'><b>{escape(st.title)}</b></p>"
                    f"<div style='overflow-x:auto;font-size:0.85em'>{st.mathml}</div>"
                    for st in model.derivation().steps.values()
                )
            )

    def defaults(self) -> None:
        super().defaults()
        self.balanced.value = False

    def values(self) -> dict[str, float | bool | str]:
        return {**super().values(), self.balanced.label: bool(self.balanced.value)}

    def load(self, values: dict) -> None:
        super().load(values)
        if isinstance(values.get(self.balanced.label), bool):
            self.balanced.value = values[self.balanced.label]

    def compute(self) -> Ex1Result:
        values = self.params.values()
        balanced = bool(self.balanced.value)
        if balanced:
            values["dc1"] = 0.0
        robot = Robot(**values)
        q1, q2, dq1, dq2, ddq1, ddq2 = (s.read() for s in self.state)
        q, dq, ddq = np.array([q1, q2]), np.array([dq1, dq2]), np.array([ddq1, ddq2])
        d = ex1.dynamics(robot, q, dq, ddq)
        ya = ex1.regressor_torque(robot, q, dq, ddq)
        bal_a = ex1.balanced_coefficients(robot) if balanced else None
        bal_y = ex1.balanced_regressor(robot, q, dq, ddq) if balanced else None
        if not all_finite(d.M, d.c, d.g, d.tau, d.Y, d.coefficients, ya):
            raise ValueError("the model produced a non-finite number")
        return Ex1Result(robot, q, d, ya, balanced, bal_a, bal_y, ex1.minimality(robot))

    # Every exercise's draw(result, t); Ex. 1's readouts do not depend on t.
    def draw(self, r: Ex1Result, t: float) -> None:  # noqa: ARG002
        d = r.d
        self.scene.set_robot(r.robot)
        self.scene.set_pose(r.q)
        self.scene.set_trail(np.zeros((2, 2)))
        self.readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>M(q)</b>{fmt_matrix(d.M, M_UNITS)}"
            f"<b>c(q, q̇)</b> = {fmt_vector(d.c, TAU_UNITS)}<br>"
            f"<b>g(q)</b> = {fmt_vector(d.g, TAU_UNITS)}<br>"
            f"<b>τ</b> = M q̈ + c + g = <span id='tau'>{fmt_vector(d.tau, TAU_UNITS)}</span></div>"
        )
        m = r.minimality
        if r.balanced:
            bal = (
                f"<b>Balanced link (dc1 = 0):</b> r = 2, a = {fmt_vector(r.balanced_a, A_UNITS[:2])}; "
                f"a3 = m2 l1 = l1 a2 folds into the second column.<br>"
                f"<b>Y<sub>bal</sub></b>{fmt_matrix(r.balanced_y, [row[:2] for row in Y_UNITS])}"
                f"Y<sub>bal</sub> a = {fmt_vector(r.balanced_y @ r.balanced_a, TAU_UNITS)}<br>"
            )
        else:
            bal = "Tick <i>balanced link 1</i> to see r drop from 3 to 2.<br>"
        self.param_readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>a</b> = {fmt_vector(d.coefficients, A_UNITS)}<br>"
            f"<b>Y(q, q̇, q̈)</b>{fmt_matrix(d.Y, Y_UNITS)}"
            f"<b>Y a</b> = {fmt_vector(r.ya, TAU_UNITS)} (equals τ)<br>"
            f"rank of Y stacked over many states: {m['rank_of_stacked_regressor']} "
            f"(balanced: {m['balanced_rank']}, horizontal: {m['horizontal_rank']})<br>"
            f"{bal}<p style='margin:4px 0'>{escape(m['discussion'])}</p></div>"
        )
        self.motion = None

    def show(self, t: float, force: bool = False) -> None:
        """Exercise 1 has no motion: the robot stands at the chosen state."""
