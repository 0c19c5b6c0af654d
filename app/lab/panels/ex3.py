"""Exercise 3's folder: the kinetic-energy-optimal velocity dq* with p1 = c, and the robot moving under it."""

import math
from dataclasses import dataclass

import numpy as np

from app.exercises import ex3, rp
from app.exercises.rp import Robot
from app.lab.controls import all_finite, fmt, fmt_vector
from app.lab.panels import Chart, ExamFolder, Motion, RobotParameters, end_effector_path

DURATION = 4.0  # s of motion shown
SAMPLES = 121
DQ_UNITS = ("rad/s", "m/s")
P_UNITS = ("kg m²/s", "kg m/s")
STILL = "q̇2* = 0: the slider stays still and only joint 1 turns."


@dataclass
class Ex3Result:
    robot: Robot
    q: np.ndarray
    dq_star: np.ndarray
    p_star: np.ndarray
    energy: float
    t: np.ndarray
    motion: np.ndarray
    path: np.ndarray


class Ex3Folder(ExamFolder):
    number = 3
    title = "Ex. 3 · optimal velocity"
    plane = "vertical"

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Configuration and constraint"):
            self.q1 = self.slider("q1 (rad)", -math.pi, math.pi, 0.01, -1.2)
            self.q2 = self.slider("q2 (m)", -0.5, 1.0, 0.01, 0.3)
            self.c = self.slider("c (kg m²/s)", 0.05, 3.0, 0.05, 1.0)
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = RobotParameters(self)
        self.readout = gui.add_html("")
        gui.add_html(
            "<div style='font-size:0.8em;overflow-x:auto'>"
            f"{ex3.derivation()['dq_star'].mathml}{ex3.derivation()['p_star'].mathml}</div>"
        )
        self.chart = Chart(gui, "q(t) under q̇*", [("q1 (rad)", "#1f5eea"), ("q2 (m)", "#e8590c")])
        self.charts = [self.chart]

    def compute(self) -> Ex3Result:
        robot = self.params.robot()
        q = np.array([self.q1.read(), self.q2.read()])
        c = self.c.read()
        dq = ex3.optimal_velocity(robot, q, c)
        p = ex3.momentum(robot, q, dq)
        energy = ex3.kinetic_energy(rp.inertia(robot, q), dq)
        t = np.linspace(0.0, DURATION, SAMPLES)
        motion = ex3.motion_under_optimal_velocity(robot, q, c, t)
        path = end_effector_path(robot, motion)
        if not all_finite(dq, p, energy, motion, path):
            raise ValueError("the solvers produced a non-finite number")
        return Ex3Result(robot, q, dq, p, energy, t, motion, path)

    def draw(self, r: Ex3Result, t: float) -> None:
        self.scene.set_robot(r.robot)
        self.scene.set_trail(r.path)
        self.motion = Motion(r.t, r.motion)
        self.readout.content = (
            "<div style='font-size:0.85em'>"
            f"<b>q̇*</b> = <span id='dq_star'>{fmt_vector(r.dq_star, DQ_UNITS)}</span><br>"
            f"<b>p</b> = M(q) q̇* = {fmt_vector(r.p_star, P_UNITS)} (p1 = c)<br>"
            f"kinetic energy ½ q̇*ᵀ M q̇* = {fmt(r.energy, 'J')}<br>"
            f"{STILL if abs(r.dq_star[1]) < 1e-12 else ''}</div>"
        )
        self.chart.set_data(r.t, [r.motion[:, 0], r.motion[:, 1]], t)
