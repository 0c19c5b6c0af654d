"""Figure 13: redundancy resolution. One velocity-level solve of a 4R (the 2024-06-12 exam's pointing task with
joint ranges in the null space), SNS for a 7-joint chain (a random 3 x 7 Jacobian: descriptions stop at 6
joints; the greedy and the optimal variants), and a 10 s simulation of a 4R tracking a circle at 1 kHz."""

import math
import time

import numpy as np

from app import robots
from app.robots.redundancy import sns
from app.robots.redundancy.kinematics import chain
from app.robots.redundancy.simulate import Tracked, reference, simulate
from app.robots.redundancy.solve import Goal, Scheme, solve
from app.robots.redundancy.tasks import Task
from bench.timing import figure, median_seconds

SOLVE_TARGET_MS = 1.0
SNS_TARGET_MS = 5.0
SIMULATION_TARGET_S = 2.0
UNIT_4R = {f"l{i}": 1.0 for i in range(1, 5)}


def solve_seconds(repeat: int) -> float:
    c = chain(robots.robot("4R"), UNIT_4R)  # compiled once: the chain's DH table at its values
    task = Task("pointing", target=(0.0, 2.5), target_velocity=(-1.0, -1.0), gain=0.2)
    limits = {
        "q_min": (-math.pi / 2, 0.0, -math.pi / 4, -math.pi / 4),
        "q_max": (math.pi / 2, math.pi / 2, math.pi / 4, math.pi / 4),
    }
    scheme = Scheme("null-space", objective="joint-range", gain=20.0, **limits)
    q = np.array([0.0, math.pi / 2, 0.0, -math.pi / 4])
    return median_seconds(lambda: solve(c, [Goal(task)], scheme, q), repeat=repeat, number=50)


def sns_seconds(repeat: int) -> tuple[float, int]:
    """SNS on a 3 x 7 Jacobian with bounds that saturate some joints: the median time and the joints saturated."""
    rng = np.random.default_rng(7)
    J = rng.uniform(-1, 1, (3, 7))
    dr = np.array([2.0, -1.5, 1.0])
    low, high = -0.5 * np.ones(7), 0.5 * np.ones(7)
    saturated = len(sns.sns(J, dr, low, high).saturated)
    return median_seconds(lambda: sns.sns(J, dr, low, high), repeat=repeat, number=20), saturated


def optimal_sns_seconds(repeat: int) -> tuple[float, float]:
    """The optimal SNS on the same task (every set of 3 free joints tried): the median time and its scale."""
    rng = np.random.default_rng(7)
    J = rng.uniform(-1, 1, (3, 7))
    dr = np.array([2.0, -1.5, 1.0])
    low, high = -0.5 * np.ones(7), 0.5 * np.ones(7)
    scale = sns.sns_optimal(J, dr, low, high).scale
    return median_seconds(lambda: sns.sns_optimal(J, dr, low, high), repeat=repeat, number=20), scale


def simulation_seconds() -> tuple[float, float]:
    d = robots.robot("4R")
    c = chain(d)
    circle = reference(d, ["0.7 + 0.1*cos(t)", "0.4 + 0.1*sin(t)"], "trajectory")
    tracked = [Tracked(Task("position", components=("x", "y")), circle)]
    start, cpu = time.perf_counter(), time.process_time()
    simulate(c, tracked, Scheme("pseudoinverse"), [0.2, 0.5, 0.6, 0.4], T=10.0, rate=1000.0, samples=201)
    return time.perf_counter() - start, time.process_time() - cpu


def run(quick: bool = False) -> list[dict]:
    repeat = 5 if quick else 21
    solve_ms = solve_seconds(repeat) * 1e3
    sns_s, saturated = sns_seconds(repeat)
    optimal_s, scale = optimal_sns_seconds(repeat)
    simulation, cpu = simulation_seconds()  # CPU time beside wall time: the machine may be shared
    return [
        figure(
            "13. redundancy: one 4R null-space solve",
            solve_ms,
            "ms",
            f"<= {SOLVE_TARGET_MS:g} ms",
            solve_ms <= SOLVE_TARGET_MS,
        ),
        figure(
            "13. redundancy: SNS, 7 joints",
            sns_s * 1e3,
            "ms",
            f"<= {SNS_TARGET_MS:g} ms",
            sns_s * 1e3 <= SNS_TARGET_MS,
            saturated=saturated,
        ),
        figure(
            "13. redundancy: optimal SNS, 7 joints",
            optimal_s * 1e3,
            "ms",
            f"<= {SNS_TARGET_MS:g} ms",
            optimal_s * 1e3 <= SNS_TARGET_MS,
            scale=round(scale, 4),
        ),
        figure(
            "13. redundancy: 10 s of a 4R at 1 kHz",
            simulation,
            "s",
            f"<= {SIMULATION_TARGET_S:g} s",
            simulation <= SIMULATION_TARGET_S,
            cpu_s=cpu,
        ),
    ]


if __name__ == "__main__":
    from bench.__main__ import table

    print(table(run(quick=True)))
