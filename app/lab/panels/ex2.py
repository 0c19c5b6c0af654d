"""Exercise 2's folder: trajectory (1) animated, p(t) and its running integral, h live."""

from dataclasses import dataclass

import numpy as np

from app.exercises import ex2
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.lab.controls import all_finite, fmt_vector
from app.lab.panels import Chart, ExamFolder, Motion, RobotParameters, TrajectorySliders, end_effector_path

SAMPLES = 151
P_UNITS = ("kg m²/s", "kg m/s")
H_UNITS = ("kg m²", "kg m")  # the time integral of p


@dataclass
class Ex2Result:
    robot: Robot
    traj: Trajectory
    t: np.ndarray
    q: np.ndarray
    p: np.ndarray
    running: np.ndarray
    h: np.ndarray
    h_quadrature: np.ndarray
    path: np.ndarray


class Ex2Folder(ExamFolder):
    number = 2
    title = "Ex. 2 · momentum integral"
    plane = "vertical"

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Trajectory (1)"):
            self.trajectory = TrajectorySliders(self)
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = RobotParameters(self)
        self.readout = gui.add_html("")
        gui.add_html(
            "<div style='font-size:0.8em'>"
            f"<div style='overflow-x:auto'>{ex2.derivation()['h'].mathml}</div>"
            f"h does not depend on <b>{', '.join(ex2.independent_of())}</b> (derived): "
            "move them and watch h stay put while p(t) changes.</div>"
        )
        self.p_chart = Chart(gui, "p(t) = M(q) q̇", [("p1 (kg m²/s)", "#1f5eea"), ("p2 (kg m/s)", "#e8590c")])
        self.h_chart = Chart(gui, "∫₀ᵗ p dτ", [("H1 (kg m²)", "#1f5eea"), ("H2 (kg m)", "#e8590c")])
        self.charts = [self.p_chart, self.h_chart]

    def compute(self) -> Ex2Result:
        traj = self.trajectory.trajectory()
        robot = self.params.robot()
        t = np.linspace(0.0, traj.T, SAMPLES)
        q, _ = ex2.joint_trajectory(traj, t)
        p = ex2.momentum_along(robot, traj, t)
        running = ex2.running_integral(robot, traj, t)
        h = ex2.momentum_integral(robot, traj)
        hq = ex2.momentum_quadrature(robot, traj)
        path = end_effector_path(robot, q)
        if not all_finite(q, p, running, h, hq, path):
            raise ValueError("the solvers produced a non-finite number")
        return Ex2Result(robot, traj, t, q, p, running, h, hq, path)

    def draw(self, r: Ex2Result, t: float) -> None:
        self.scene.set_robot(r.robot)
        self.scene.set_trail(r.path)
        self.motion = Motion(r.t, r.q)
        self.readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>h</b> (closed form) = <span id='h'>{fmt_vector(r.h, H_UNITS)}</span><br>"
            f"<b>h</b> (Gauss–Legendre quadrature) = {fmt_vector(r.h_quadrature, H_UNITS)}<br>"
            f"p(T) = {fmt_vector(r.p[-1], P_UNITS)} (the robot is at rest again)</div>"
        )
        self.p_chart.set_data(r.t, [r.p[:, 0], r.p[:, 1]], t)
        self.h_chart.set_data(r.t, [r.running[:, 0], r.running[:, 1]], t)
