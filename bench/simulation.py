"""Figure 3: Exercise 4's re-simulation (4 s at 1 ms) against a plain-Python RK4 of the same loop."""

import math

import numpy as np

from app.exercises import ex4, rp
from app.exercises.rp import Robot
from bench.timing import figure, median_seconds

WRONG_MODEL_TARGET_MS = 20.0  # 4 s at 1 ms with a wrong controller model, fast enough for the lab
TARGET_MS = 10.0
TARGET_RATIO = 5.0


def plain_rk4(
    robot: Robot, gains: ex4.Gains, task: ex4.Task, wall: ex4.Wall, q0, dq0, duration: float, dt: float
):
    """The benchmark's own baseline: RK4 over the model's numeric functions, one call per term."""

    def f(x):
        q, dq = x[:2], x[2:]
        p = rp.end_effector(robot, q)
        v = rp.jacobian(robot, q) @ dq
        pen = p[0] - task.xE
        Fx = -max(0.0, wall.stiffness * pen + wall.damping * v[0]) if pen > 0 else 0.0
        tau, _ = ex4.control_torque(robot, gains, task, q, dq, (Fx, 0.0))
        return np.concatenate([dq, rp.joint_acceleration(robot, q, dq, tau, (Fx, 0.0))])

    x = np.array([*q0, *dq0], dtype=float)
    for _ in range(int(round(duration / dt))):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def run(quick: bool = False) -> list[dict]:
    robot, gains, task, wall = Robot(), ex4.Gains(), ex4.Task(), ex4.Wall()
    q0, dq0 = (0.0, 0.2), (0.0, 0.0)
    fast = median_seconds(
        lambda: ex4.simulate(robot, gains, task, wall, q0, dq0, 4.0, 1e-3), repeat=5 if quick else 15
    )
    belief = robot.replace(m2=robot.m2 * 1.2)
    wrong = median_seconds(
        lambda: ex4.simulate(robot, gains, task, wall, q0, dq0, 4.0, 1e-3, belief=belief),
        repeat=5 if quick else 15,
    )
    lab = median_seconds(  # the lab's own run: 3 s at 2 ms
        lambda: ex4.simulate(robot, gains, task, wall, q0, dq0, 3.0, 2e-3, belief=belief),
        repeat=5 if quick else 15,
    )
    base = median_seconds(
        lambda: plain_rk4(robot, gains, task, wall, q0, dq0, 4.0, 1e-3), repeat=1 if quick else 3
    )
    ratio = base / fast
    met = fast * 1e3 <= TARGET_MS and ratio >= TARGET_RATIO
    assert math.isfinite(ratio)
    return [
        figure(
            "3. ex4 simulate, exact model (closed form)",
            fast * 1e3,
            "ms",
            f"<= {TARGET_MS:g} ms and >= {TARGET_RATIO:g}x baseline",
            met,
            baseline="plain-Python RK4",
            baseline_value=base * 1e3,
            ratio=ratio,
        ),
        figure(
            "3. ex4 simulate, wrong model (the one integrator, LSODA)",
            wrong * 1e3,
            "ms",
            f"<= {WRONG_MODEL_TARGET_MS:g} ms",
            wrong * 1e3 <= WRONG_MODEL_TARGET_MS,
            baseline="plain-Python RK4",
            baseline_value=base * 1e3,
            ratio=base / wrong,
        ),
        figure(
            "3. ex4 simulate, wrong model, the lab's 3 s at 2 ms",
            lab * 1e3,
            "ms",
            f"<= {WRONG_MODEL_TARGET_MS:g} ms",
            lab * 1e3 <= WRONG_MODEL_TARGET_MS,
        ),
    ]
