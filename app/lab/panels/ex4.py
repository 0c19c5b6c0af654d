"""Exercise 4's folder: force/impedance regulation against a compliant wall, simulated and animated."""

import math
from dataclasses import dataclass

import numpy as np

from app.errors import NoSolutionError
from app.exercises import ex4
from app.exercises.rp import DEFAULT_ROBOT, Robot
from app.lab.controls import all_finite, fmt
from app.lab.geometry import COLORS
from app.lab.panels import Chart, ExamFolder, Motion, RobotParameters, escape, printed_note

DURATION = 3.0  # s of closed loop simulated
DT = 2e-3  # s between samples
PLOT_EVERY = 10  # plot one sample in ten (bandwidth)
FORCE_SCALE = 0.01  # m of arrow per N of contact force
WALL_DEPTH = 0.12  # m, drawn thickness of the wall (display only)
DEFAULT_GAINS, DEFAULT_TASK, DEFAULT_WALL = ex4.Gains(), ex4.Task(), ex4.Wall()
# Start a little away from the wall, left of and below the contact point.
DEFAULT_Q0 = ex4.inverse_kinematics(DEFAULT_ROBOT, DEFAULT_TASK.xE - 0.15, DEFAULT_TASK.yE - 0.1)


@dataclass
class Ex4Result:
    robot: Robot
    task: ex4.Task
    eq: ex4.Equilibrium
    sim: ex4.Simulation
    reach_warning: str | None


class Ex4Folder(ExamFolder):
    number = 4
    title = "Ex. 4 · force/impedance control"
    plane = "vertical"

    def build(self) -> None:
        gui = self.gui
        g, task, wall = DEFAULT_GAINS, DEFAULT_TASK, DEFAULT_WALL
        # The contact force first, under the player: below ten gain and wall sliders it was below the
        # fold at 1280 x 720, the one number this exercise is about out of sight.
        self.now = gui.add_html("")
        self.readout = gui.add_html("")
        with gui.add_folder("Impedance and position gains"):
            self.Md = self.slider("Md (kg)", 0.5, 10.0, 0.1, g.Md)
            self.Dd = self.slider("Dd (N s/m)", 5.0, 200.0, 1.0, g.Dd)
            self.Kd = self.slider("Kd (N/m)", 50.0, 2000.0, 10.0, g.Kd)
            self.KD = self.slider("KD (1/s)", 1.0, 60.0, 0.5, g.KD)
            self.KP = self.slider("KP (1/s²)", 10.0, 400.0, 5.0, g.KP)
        with gui.add_folder("Task and wall"):
            self.Fd = self.slider("Fd (N)", 0.5, 30.0, 0.5, task.Fd)
            self.xE = self.slider("xE (m)", 0.2, 1.0, 0.01, task.xE)
            self.yE = self.slider("yE (m)", -0.8, 0.8, 0.01, task.yE)
            self.Ke = self.slider("wall stiffness Ke (N/m)", 200.0, 10000.0, 50.0, wall.stiffness)
            self.De = self.slider("wall damping De (N s/m)", 0.0, 100.0, 1.0, wall.damping)
        with gui.add_folder("Start and controller model", expand_by_default=False):
            self.q10 = self.slider("q1(0) (rad)", -math.pi, math.pi, 0.01, round(DEFAULT_Q0[0], 2))
            self.q20 = self.slider("q2(0) (m)", -0.5, 1.0, 0.01, round(DEFAULT_Q0[1], 2))
            # As a ratio, so that changing the robot's m2 keeps the controller's model exact.
            self.m2_belief = self.slider("controller's m2 (× true m2)", 0.5, 2.0, 0.05, 1.0)
        with gui.add_folder("Robot parameters", expand_by_default=False):
            self.params = RobotParameters(self)
        gui.add_html(printed_note("wall_force"))
        self.xy_chart = Chart(
            gui,
            "end-effector position",
            [("x (m)", "#1f5eea"), ("y (m)", "#e8590c"), ("x̄ (m)", "#1f5eea"), ("ȳ (m)", "#e8590c")],
            dashed=(2, 3),
        )
        self.f_chart = Chart(gui, "contact force", [("F (N)", "#c92a2a"), ("Fd (N)", "#2b8a3e")], dashed=(1,))
        self.charts = [self.xy_chart, self.f_chart]
        scene = self.scene.scene
        self.wall = scene.add_box("/plane/ex4/wall", COLORS["wall"], (WALL_DEPTH, 1.6, 0.3), opacity=0.45)
        self.compression = scene.add_box(
            "/plane/ex4/compression", COLORS["compression"], (1.0, 0.06, 0.3), opacity=0.7, visible=False
        )
        self.contact = scene.add_icosphere("/plane/ex4/contact", 0.018, COLORS["contact"])
        self.equilibrium = scene.add_icosphere("/plane/ex4/equilibrium", 0.018, COLORS["equilibrium"])
        self.force = scene.add_arrows(
            "/plane/ex4/force",
            np.array([[[0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]]),
            COLORS["force"],
            shaft_radius=0.008,
            head_radius=0.02,
            head_length=0.04,
            visible=False,
        )
        self._nodes = [self.wall, self.compression, self.contact, self.equilibrium, self.force]

    def compute(self) -> Ex4Result:
        gains = ex4.Gains(self.Md.read(), self.Dd.read(), self.Kd.read(), self.KD.read(), self.KP.read())
        task = ex4.Task(self.Fd.read(), self.xE.read(), self.yE.read())
        wall = ex4.Wall(self.Ke.read(), self.De.read())
        robot = self.params.robot()
        eq = ex4.equilibrium(gains, task, wall)
        try:
            ex4.inverse_kinematics(robot, eq.x, eq.y)
            reach_warning = None
        except NoSolutionError as e:
            reach_warning = f"The equilibrium cannot be reached: {e}"
        belief = robot.replace(m2=robot.m2 * self.m2_belief.read())
        q0 = (self.q10.read(), self.q20.read())
        sim = ex4.simulate(robot, gains, task, wall, q0, (0.0, 0.0), DURATION, DT, belief=belief)
        if not all_finite(sim.q, sim.x, sim.y, sim.contact_force, eq.x, eq.y, eq.wall_force):
            raise NoSolutionError("The closed loop produced a non-finite number.")
        return Ex4Result(robot, task, eq, sim, reach_warning)

    def draw(self, r: Ex4Result, t: float) -> None:
        self.result = r
        sim, eq, task = r.sim, r.eq, r.task
        d = ex4.derivation()  # the formulas shown beside the numbers come from the solver
        self.scene.set_robot(r.robot)
        self.scene.set_trail(np.column_stack([sim.x, sim.y])[::PLOT_EVERY])
        self.motion = Motion(sim.t, sim.q)
        self.wall.position = (task.xE + WALL_DEPTH / 2, task.yE, 0.0)
        self.contact.position = (task.xE, task.yE, 0.0)
        self.equilibrium.position = (eq.x, eq.y, 0.0)
        warn = (
            f"<div style='color:#a61e4d;font-weight:600'>⚠ {escape(r.reach_warning)}</div>"
            if r.reach_warning
            else ""
        )
        self.readout.content = (
            "<div style='font-size:0.85em'>"
            f"{warn}<b>equilibrium</b> x̄ = {d['x_eq'].text} = {fmt(eq.x, 'm')}, "
            f"ȳ = {d['y_eq'].text} = {fmt(eq.y, 'm')}<br>"
            f"impedance force Kd (x̄ − xE) = {d['impedance_force'].text} = {fmt(eq.impedance_force, 'N')}<br>"
            f"wall force Ke (x̄ − xE) = {d['wall_force'].text} = "
            f"<span id='wall_force'>{fmt(eq.wall_force, 'N')}</span><br>"
            f"simulated contact force at t = {fmt(sim.t[-1], 's')}: {fmt(sim.contact_force[-1], 'N')}</div>"
        )
        s = slice(None, None, PLOT_EVERY)
        n = len(sim.t[s])
        self.xy_chart.set_data(sim.t[s], [sim.x[s], sim.y[s], np.full(n, eq.x), np.full(n, eq.y)], t)
        self.f_chart.set_data(sim.t[s], [sim.contact_force[s], np.full(n, task.Fd)], t)

    def show(self, t: float, force: bool = False) -> None:
        super().show(t, force)
        if self.motion is None:
            return
        r = self.result
        i = self.motion.index(t)
        x, y, force = float(r.sim.x[i]), float(r.sim.y[i]), float(r.sim.contact_force[i])
        penetration = x - r.task.xE
        if penetration > 1e-5:
            self.compression.dimensions = (penetration, 0.06, 0.3)
            self.compression.position = (r.task.xE + penetration / 2, y, 0.0)
            self.compression.visible = True
        elif self.compression.visible:
            self.compression.visible = False
        if force > 1e-3:
            self.force.position = (x, y, 0.0)
            self.force.points = np.array(
                [[[0.0, 0.0, 0.0], [-force * FORCE_SCALE, 0.0, 0.0]]], dtype=np.float32
            )
            self.force.visible = True
        elif self.force.visible:
            self.force.visible = False
        self.now.content = (
            f"<div style='font-size:0.85em'>t = {fmt(r.sim.t[i], 's')}: contact force "
            f"<b>{fmt(force, 'N')}</b>, penetration {fmt(max(penetration, 0.0) * 1000, 'mm')}</div>"
        )

    def remove(self) -> None:
        for node in self._nodes:
            node.remove()
