"""Exercise 5's folder: inverse dynamics on a horizontal plane, the minimum time T* and tau2 at saturation."""

from dataclasses import dataclass

import numpy as np
import viser

from app.exercises import ex2, ex5
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.lab.controls import all_finite, fmt
from app.lab.panels import (
    Chart,
    ExamFolder,
    Motion,
    RobotParameters,
    TrajectorySliders,
    end_effector_path,
    printed_note,
)

SAMPLES = 151
DEFAULT_TAU_MAX = 5.0  # N m
# T = T* is feasible: a relative slack absorbs the float noise of comparing T with T*.
FEASIBILITY_SLACK = 1e-9


@dataclass
class Ex5Result:
    robot: Robot
    traj: Trajectory
    tau_max: float
    t: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    peak: float
    min_time: ex5.MinTime
    path: np.ndarray

    @property
    def feasible(self) -> bool:
        return self.traj.T >= self.min_time.T_star * (1 - FEASIBILITY_SLACK)


class Ex5Folder(ExamFolder):
    number = 5
    title = "Ex. 5 · minimum time"
    plane = "horizontal"

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Trajectory (1) and torque limit"):
            self.trajectory = TrajectorySliders(self)
            self.tau_max = self.slider("τmax,1 (N m)", 0.5, 50.0, 0.1, DEFAULT_TAU_MAX)
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = RobotParameters(
                self, ("l1", "l2", "dc1", "m1", "m2", "I1", "I2")
            )  # no g0: horizontal
        self.use_t_star = gui.add_button("use T = T*", icon=viser.Icon.CLOCK)
        self.use_t_star.on_click(lambda _e: self._use_t_star())
        self.feasibility = gui.add_html("")
        self.readout = gui.add_html("")
        self.tau1_chart = Chart(
            gui,
            "τ1(t) and the limit ±τmax,1",
            [("τ1 (N m)", "#1f5eea"), ("+τmax,1 (N m)", "#c92a2a"), ("−τmax,1 (N m)", "#c92a2a")],
            dashed=(1, 2),
        )
        self.tau2_chart = Chart(gui, "τ2(t)", [("τ2 (N)", "#e8590c")])
        gui.add_html(printed_note("tau2"))
        self.charts = [self.tau1_chart, self.tau2_chart]

    def _use_t_star(self) -> None:
        """Set T to T* for the current a, b, k and tau_max (clamped to the slider's range)."""
        traj = self.trajectory
        m = ex5.min_motion_time(
            self.params.robot(), traj.a.read(), traj.b.read(), traj.k.read(), self.tau_max.read()
        )
        traj.T.set(m.T_star)

    def compute(self) -> Ex5Result:
        traj = self.trajectory.trajectory()
        tau_max = self.tau_max.read()
        robot = self.params.robot()
        t, tau = ex5.inverse_dynamics(robot, traj, SAMPLES)
        q, _ = ex2.joint_trajectory(traj, t)
        peak = ex5.tau1_peak(robot, traj)
        min_time = ex5.min_motion_time(robot, traj.a, traj.b, traj.k, tau_max)
        path = end_effector_path(robot, q)
        if not all_finite(tau, q, peak, min_time.T_star, min_time.tau2_at_saturation, path):
            raise ValueError("the solvers produced a non-finite number")
        return Ex5Result(robot, traj, tau_max, t, tau, q, peak, min_time, path)

    def draw(self, r: Ex5Result, t: float) -> None:
        self.scene.set_robot(r.robot)
        self.scene.set_trail(r.path)
        self.motion = Motion(r.t, r.q)
        T, T_star = r.traj.T, r.min_time.T_star
        if r.feasible:
            self.feasibility.content = (
                "<div id='feasibility' style='background:#ebfbee;color:#1d6b32;border:1px solid #8ce99a;"
                "padding:6px 8px;border-radius:4px;font-size:0.9em'>"
                f"T* = {fmt(T_star, 's')} · T = {fmt(T, 's')} ≥ T*: feasible, "
                f"peak |τ1| = {fmt(r.peak, 'N m')} ≤ τmax,1 = {fmt(r.tau_max, 'N m')}</div>"
            )
        else:
            self.feasibility.content = (
                "<div id='feasibility' style='background:#c92a2a;color:#fff;padding:8px;border-radius:4px;"
                "font-weight:700;font-size:0.95em'>"
                f"⚠ INFEASIBLE: T = {fmt(T, 's')} &lt; T* = {fmt(T_star, 's')}. "
                f"The motion needs peak |τ1| = {fmt(r.peak, 'N m')} &gt; τmax,1 = {fmt(r.tau_max, 'N m')}; "
                "every T ≥ T* is feasible.</div>"
            )
        tau2_0, tau2_T = r.min_time.tau2_at_saturation
        self.readout.content = (
            "<div style='font-size:0.85em'>"
            f"When T = T*, |τ1| = τmax,1 at t = 0 and t = T* = {fmt(T_star, 's')}; there<br>"
            f"τ2(0) = {fmt(tau2_0, 'N')}, τ2(T*) = {fmt(tau2_T, 'N')}<br>"
            f"<div style='overflow-x:auto'>{ex5.derivation()['T_star'].mathml}</div></div>"
        )
        n = len(r.t)
        self.tau1_chart.set_data(r.t, [r.tau[:, 0], np.full(n, r.tau_max), np.full(n, -r.tau_max)], t)
        self.tau2_chart.set_data(r.t, [r.tau[:, 1]], t)
