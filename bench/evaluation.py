"""Figure 1: numeric evaluation of each exercise's live quantities against naive sympy subs/evalf."""

import numpy as np

from app.exercises import ex2, ex3, ex4, ex5, trajectory
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.model import RP
from bench.timing import figure, median_seconds

TARGET_MS = 0.2  # per slider update, Exercises 2, 3 and 5


def _values(robot: Robot, traj: Trajectory) -> dict:
    return {
        **dict(zip(RP.parameters, robot.values(), strict=True)),
        trajectory.a: traj.a,
        trajectory.b: traj.b,
        trajectory.k: traj.k,
        trajectory.T: traj.T,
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
        RP.q1: 0.1,
        RP.q2: 0.3,
        RP.dq1: 0.1,
        RP.dq2: 0.2,
        ex4.notation.Fx: -1.0,
        ex4.notation.Fy: 0.0,
        ex4.notation.Md: gains.Md,
        ex4.notation.Dd: gains.Dd,
        ex4.notation.Kd: gains.Kd,
        ex4.notation.KD: gains.KD,
        ex4.notation.KP: gains.KP,
        ex4.notation.Fd: task.Fd,
        ex4.notation.xE: task.xE,
        ex4.notation.yE: task.yE,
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
                ex3.derivation()["dq_star"].expr, {**values, RP.q1: 0.1, RP.q2: 0.4, ex3.constraint: 2.0}
            ),
            1,
        ),
        (
            "ex5 tau(t), 1000 samples",
            5,
            lambda: ex5.torque_along(robot, traj, t1000),
            lambda: [
                _naive(ex5.derivation()["tau_t"].expr, {**values, trajectory.t: ti})
                for ti in t1000[:baseline_samples]
            ],
            1000 / baseline_samples,
        ),
        (
            "ex5 T*",
            5,
            lambda: ex5.min_motion_time(robot, traj.a, traj.b, traj.k, 10.0),
            lambda: _naive([ex5.derivation()["T_star"].expr], {**values, ex5.torque_bound: 10.0}),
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
