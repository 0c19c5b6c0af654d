"""Figure 1: numeric evaluation of each exercise's live quantities against naive sympy subs/evalf."""

import numpy as np

from app import symbols as exam
from app.exercises import ex2, ex3, ex4, ex5
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from bench.timing import figure, median_seconds

TARGET_MS = 0.2  # per slider update, Exercises 2, 3 and 5


def _values(robot: Robot, traj: Trajectory) -> dict:
    return {
        **dict(zip(exam.ROBOT_SYMBOLS, robot.values(), strict=True)),
        exam.a: traj.a,
        exam.b: traj.b,
        exam.k: traj.k,
        exam.T: traj.T,
    }


def _naive(expr, values: dict) -> list[float]:
    return [float(e.subs(values).evalf()) for e in expr]


def run(quick: bool = False) -> list[dict]:
    robot, traj = Robot(), Trajectory()
    gains, task = ex4.Gains(), ex4.Task()
    values = _values(robot, traj)
    repeat = 7 if quick else 31
    rows = []
    t1000 = np.linspace(0.0, traj.T, 1000)
    baseline_samples = 20 if quick else 100

    ex4_values = {
        **values,
        exam.q1: 0.1,
        exam.q2: 0.3,
        exam.dq1: 0.1,
        exam.dq2: 0.2,
        exam.Fx: -1.0,
        exam.Fy: 0.0,
        exam.Md: gains.Md,
        exam.Dd: gains.Dd,
        exam.Kd: gains.Kd,
        exam.KD: gains.KD,
        exam.KP: gains.KP,
        exam.Fd: task.Fd,
        exam.xE: task.xE,
        exam.yE: task.yE,
    }
    cases = [
        (
            "ex2 h",
            2,
            lambda: ex2.momentum_integral(robot, traj),
            lambda: _naive(ex2.derivation()["h"].expr, values),
            1,
        ),
        (
            "ex3 dq*",
            3,
            lambda: ex3.optimal_velocity(robot, (0.1, 0.4), 2.0),
            lambda: _naive(
                ex3.derivation()["dq_star"].expr, {**values, exam.q1: 0.1, exam.q2: 0.4, exam.c: 2.0}
            ),
            1,
        ),
        (
            "ex5 tau(t), 1000 samples",
            5,
            lambda: ex5.torque_along(robot, traj, t1000),
            lambda: [
                _naive(ex5.derivation()["tau_t"].expr, {**values, exam.t: ti})
                for ti in t1000[:baseline_samples]
            ],
            1000 / baseline_samples,
        ),
        (
            "ex5 T*",
            5,
            lambda: ex5.min_motion_time(robot, traj.a, traj.b, traj.k, 10.0),
            lambda: _naive([ex5.derivation()["T_star"].expr], {**values, exam.tau_max1: 10.0}),
            1,
        ),
        (
            "ex4 control torque",
            4,
            lambda: ex4.control_torque(robot, gains, task, (0.1, 0.3), (0.1, 0.2), (-1.0, 0.0)),
            lambda: _naive(ex4.derivation()["tau_law"].expr, ex4_values),
            1,
        ),
    ]
    for name, exercise, fast, naive, scale in cases:
        fast_s = median_seconds(fast, repeat=repeat, number=20)
        naive_s = median_seconds(naive, repeat=3 if quick else 5) * scale
        has_target = exercise in (2, 3, 5)
        rows.append(
            figure(
                f"1. {name}",
                fast_s * 1e3,
                "ms",
                f"<= {TARGET_MS} ms" if has_target else "(no target)",
                fast_s * 1e3 <= TARGET_MS if has_target else None,
                baseline="sympy subs/evalf"
                + (f" (x{scale:g} from {baseline_samples} samples)" if scale != 1 else ""),
                baseline_value=naive_s * 1e3,
                ratio=naive_s / fast_s,
            )
        )
    return rows
