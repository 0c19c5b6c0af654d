"""One instant of redundancy resolution: tasks and a scheme at (q, dq) -> the command and every step.

The adapters (the JSON API, the lab) call `solve`; it evaluates the tasks on the robot's chain and
calls the pure scheme functions of this package, returning the quantities a written solution shows.
"""

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from app.robots.field_error import FieldError
from app.robots.redundancy import dynamic, inverses, objectives, priority, reduced_gradient, sns
from app.robots.redundancy.kinematics import Chain
from app.robots.redundancy.tasks import Task, TaskState, evaluate, stack

VELOCITY_SCHEMES = (
    "pseudoinverse",
    "weighted",
    "damped",
    "null-space",
    "augmentation",
    "task-priority",
    "reverse-priority",
    "sns",
    "sns-optimal",
    "reduced-gradient",
)
ACCELERATION_SCHEMES = ("acceleration", "sns-acceleration", "min-torque")
SCHEMES = VELOCITY_SCHEMES + ACCELERATION_SCHEMES
PRIORITY_SCHEMES = ("augmentation", "task-priority", "reverse-priority")
SNS_SCHEMES = ("sns", "sns-optimal")  # the course's greedy algorithm, and the largest scale factor
MAXIMIZED = ("manipulability", "obstacle")  # dq0 = +gain grad H; joint-range: -gain grad H (minimized)


@dataclass(frozen=True)
class Scheme:
    """A scheme and its parameters (only those it uses are read)."""

    name: str
    weights: tuple[float, ...] | None = None  # weighted: the diagonal of W
    inertia: bool = False  # weighted: W = M(q)
    damping: float | None = None  # damped: mu
    damping_max: float | None = None  # damped, manipulability-dependent: mu_max ...
    threshold: float | None = None  # ... below the manipulability w0
    dq0: tuple[float, ...] | None = None  # null-space, sns: the velocity projected (sns-optimal: nearest)
    objective: str | None = None  # manipulability | joint-range | obstacle
    gain: float = 1.0
    q_min: tuple[float, ...] | None = None  # joint-range
    q_max: tuple[float, ...] | None = None
    obstacle: tuple[float, ...] | None = None  # obstacle: a point in frame 0 [m]
    low: tuple[float, ...] | None = None  # sns: dq bounds; sns-acceleration: ddq bounds
    high: tuple[float, ...] | None = None
    basic: tuple[int, ...] | None = None  # reduced-gradient: the 1-based joints solving the task
    ddq0: tuple[float, ...] | None = None  # acceleration: the preferred acceleration
    Kv: tuple[float, ...] | None = None  # acceleration: ddq0 = -Kv dq
    weight: str = "identity"  # min-torque: identity | inverse-inertia | inverse-inertia-squared


@dataclass(frozen=True)
class Dynamics:
    """M(q) and n(q, dq) = c + g of the robot at its values (for inertia weights and torques)."""

    M: Callable[[np.ndarray], np.ndarray]
    n: Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Goal:
    """A task and what it must do now: its velocity, or its acceleration (acceleration-level schemes)."""

    task: Task
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    value: np.ndarray | None = None  # a desired value r_d: feedback Kp (r_d - r) (and Kd on the velocity)
    Kp: float = 0.0
    Kd: float = 0.0


def _states(c: Chain, goals: list[Goal], q, dq=None, T=None) -> list[TaskState]:
    T = c.frames(q) if T is None else T
    return [evaluate(c, g.task, q, dq, T, where=f"tasks[{i}]") for i, g in enumerate(goals)]


def _velocity(goal: Goal, state: TaskState, i: int) -> np.ndarray:
    if state.velocity is not None:
        return state.velocity
    if goal.velocity is None:
        raise FieldError(f"tasks[{i}].velocity", "is required by this scheme, one entry per component")
    velocity = np.asarray(goal.velocity, dtype=float)
    if goal.value is not None:
        velocity = velocity + goal.Kp * _error(goal, state, i)
    return velocity


def _error(goal: Goal, state: TaskState, i: int) -> np.ndarray:
    if state.value is None:
        raise FieldError(f"tasks[{i}].components", "angular-velocity components have no value to track")
    return np.asarray(goal.value, dtype=float) - state.value


def objective(c: Chain, goals: list[Goal], scheme: Scheme) -> Callable[[np.ndarray], float]:
    """H(q) of the scheme's objective."""
    name = scheme.objective
    if name == "joint-range":
        q_min, q_max = np.asarray(scheme.q_min, dtype=float), np.asarray(scheme.q_max, dtype=float)
        return lambda q: objectives.joint_range(q, q_min, q_max)
    if name == "manipulability":
        return lambda q: inverses.manipulability(stack(_states(c, goals, q))[0])
    if name == "obstacle":
        obstacle = np.asarray(scheme.obstacle, dtype=float)

        def distance(q: np.ndarray) -> float:
            T = c.frames(q)
            tool = T[-1, :3, :3] @ c.tool + T[-1, :3, 3]
            return objectives.obstacle_distance(np.vstack([T[:, :3, 3], tool]), obstacle)

        return distance
    raise FieldError("scheme.objective", f"unknown objective {name!r}")


def gradient(c: Chain, goals: list[Goal], scheme: Scheme, q: np.ndarray) -> tuple[float, np.ndarray]:
    """H(q) and grad H(q): closed form for the joint range, central differences otherwise."""
    H = objective(c, goals, scheme)
    if scheme.objective == "joint-range":
        q_min, q_max = np.asarray(scheme.q_min, dtype=float), np.asarray(scheme.q_max, dtype=float)
        return H(q), objectives.joint_range_gradient(q, q_min, q_max)
    return H(q), objectives.numeric_gradient(H, q)


def preferred_velocity(c: Chain, goals, scheme: Scheme, q: np.ndarray, out: dict) -> np.ndarray | None:
    """dq0: given, or +-gain grad H of the objective (H and grad H written to out)."""
    if scheme.dq0 is not None:
        return np.asarray(scheme.dq0, dtype=float)
    if scheme.objective is None:
        return None
    H, grad = gradient(c, goals, scheme, q)
    out["H"], out["grad_H"] = H, grad
    sign = 1.0 if scheme.objective in MAXIMIZED else -1.0
    return sign * scheme.gain * grad


def solve(c: Chain, goals: list[Goal], scheme: Scheme, q, dq=None, dynamics: Dynamics | None = None) -> dict:
    """The scheme's command at (q, dq) and its intermediate quantities (numpy arrays and numbers)."""
    q = np.asarray(q, dtype=float)
    dq = np.zeros(c.n) if dq is None else np.asarray(dq, dtype=float)
    T = c.frames(q)
    acceleration = scheme.name in ACCELERATION_SCHEMES
    states = _states(c, goals, q, dq if acceleration else None, T)
    J, dJdq = stack(states)
    J_pinv, rank, singular = inverses.decomposition(J)
    out: dict = {"J": J, "rank": rank, "singular_values": singular}
    out["manipulability"] = float(np.prod(singular)) if len(J) <= c.n else 0.0
    pointing = [s.details for s in states if s.details]
    if pointing:
        out["pointing"] = pointing
    if acceleration:
        return _acceleration_level(c, goals, states, scheme, q, dq, J, J_pinv, dJdq, dynamics, out)
    drs = [_velocity(g, s, i) for i, (g, s) in enumerate(zip(goals, states, strict=True))]
    dr = np.concatenate(drs)
    name = scheme.name
    if name == "pseudoinverse":
        dq_out = J_pinv @ dr
        out |= {"J_pinv": J_pinv}
    elif name == "weighted":
        W = dynamics.M(q) if scheme.inertia else np.diag(np.asarray(scheme.weights, dtype=float))
        J_pinv = inverses.weighted_pseudoinverse_matrix(J, W)
        dq_out = J_pinv @ dr
        out |= {"J_pinv": J_pinv, "W": W}
    elif name == "damped":
        mu = scheme.damping
        if mu is None:
            mu = inverses.manipulability_damping(J, scheme.damping_max, scheme.threshold)
        J_inv = inverses.damped_matrix(J, mu)
        dq_out = J_inv @ dr
        out |= {"J_pinv": J_inv, "damping": mu}
    elif name == "null-space":
        dq0 = preferred_velocity(c, goals, scheme, q, out)
        if dq0 is None:
            raise FieldError("scheme.dq0", "null-space needs dq0 or an objective")
        P = inverses.projector(J, J_pinv)
        dq_out = J_pinv @ dr + P @ dq0
        out |= {"J_pinv": J_pinv, "projector": P, "dq0": dq0, "dq_task": J_pinv @ dr, "dq_null": P @ dq0}
    elif name == "augmentation":
        result = priority.task_augmentation([s.J for s in states], drs)
        dq_out = result.dq
        out |= {
            "J_pinv": J_pinv,
            "ranks": result.ranks,
            "algorithmic_singularity": result.algorithmic_singularity,
        }
    elif name == "task-priority":
        result = priority.task_priority([s.J for s in states], drs)
        dq_out = result.dq
        out |= {
            "projectors": result.projectors,
            "algorithmic_singularities": result.algorithmic_singularities,
        }
    elif name == "reverse-priority":
        dq_out = priority.reverse_priority([s.J for s in states], drs)
    elif name in SNS_SCHEMES:
        dq0 = preferred_velocity(c, goals, scheme, q, out)
        result = (sns.sns if name == "sns" else sns.sns_optimal)(J, dr, scheme.low, scheme.high, dq0)
        dq_out = result.dq
        out |= {"scale": result.scale, "saturated": result.saturated, "iterations": result.iterations}
        if dq0 is not None:
            out["dq0"] = dq0
    elif name == "reduced-gradient":
        if scheme.objective is None:
            raise FieldError("scheme.objective", "reduced-gradient needs an objective")
        H, grad = gradient(c, goals, scheme, q)
        sign = 1.0 if scheme.objective in MAXIMIZED else -1.0
        basic = None if scheme.basic is None else [j - 1 for j in scheme.basic]
        result = reduced_gradient.reduced_gradient(J, dr, grad, sign * scheme.gain, basic)
        dq_out = result.dq
        out |= {"H": H, "grad_H": grad, "basic": result.basic, "reduced_gradient": result.reduced_gradient}
    else:
        raise FieldError("scheme.name", f"unknown scheme {name!r}")
    out["dq"] = dq_out
    out["velocity"] = dr
    out["task_error"] = J @ dq_out - dr
    if scheme.objective is not None and "H" not in out:
        out["H"], out["grad_H"] = gradient(c, goals, scheme, q)
    return out


def _acceleration_level(c, goals, states, scheme, q, dq, J, J_pinv, dJdq, dynamics, out) -> dict:
    if dJdq is None:
        raise FieldError(
            "tasks",
            "acceleration-level schemes take tasks whose J-dot dq the engine gives (this one has none)",
        )
    accelerations = []
    for i, g in enumerate(goals):
        if g.task.kind == "pointing":  # e -> 0: d2e/dt2 = -Kd de/dt - Kp e, de/dt = J dq - feedforward
            state = states[i]
            de = state.J @ dq - state.details["feedforward"]
            accelerations.append(-g.Kd * de - g.Kp * state.value)
            continue
        if g.acceleration is None:
            raise FieldError(
                f"tasks[{i}].acceleration", "is required at acceleration level, one per component"
            )
        ddr = np.asarray(g.acceleration, dtype=float)
        if g.value is not None:
            velocity = np.zeros(g.task.size) if g.velocity is None else np.asarray(g.velocity, dtype=float)
            ddr = ddr + g.Kd * (velocity - states[i].J @ dq) + g.Kp * _error(g, states[i], i)
        accelerations.append(ddr)
    ddr = np.concatenate(accelerations)
    a = ddr - dJdq
    out |= {"dJdq": dJdq, "acceleration": ddr, "task_acceleration": a}
    name = scheme.name
    if name == "acceleration":
        if scheme.ddq0 is not None:
            ddq0 = np.asarray(scheme.ddq0, dtype=float)
        elif scheme.Kv is not None:
            ddq0 = -np.asarray(scheme.Kv, dtype=float) * dq
        else:
            ddq0 = np.zeros(c.n)
        P = inverses.projector(J, J_pinv)
        ddq = J_pinv @ a + P @ ddq0
        out |= {"J_pinv": J_pinv, "projector": P, "ddq0": ddq0}
    elif name == "sns-acceleration":
        result = sns.sns(J, a, scheme.low, scheme.high)
        ddq = result.dq
        out |= {"scale": result.scale, "saturated": result.saturated, "iterations": result.iterations}
    else:
        M, n_term = dynamics.M(q), dynamics.n(q, dq)
        solution = dynamic.minimum_torque(J, a, M, n_term, scheme.weight)
        ddq = solution.ddq
        out |= {"tau": solution.tau, "M": M, "n": n_term}
    out["ddq"] = ddq
    out["task_error"] = J @ ddq - a
    return out


def with_target(task: Task, target, velocity, gain: float) -> Task:
    """A pointing task with the target where it is now (a simulation's step)."""
    return replace(task, target=tuple(target), target_velocity=tuple(velocity), gain=gain)
