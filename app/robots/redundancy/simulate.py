"""A scheme along a task trajectory over [0, T]: the command applied at a fixed control rate.

The robot follows the command ideally (velocity-level schemes: q += dq dt; acceleration and torque
level: dq += ddq dt, then q += dq dt, with ddq = M^-1 (tau - n) from the engine's model for
torques), as a kinematic control loop running at `rate` Hz. Each task tracks its reference
r_d(t) with feedback: dr = dr_d + Kp (r_d - r) (and dr'' = ddr_d + Kd (dr_d - J dq) + Kp (r_d - r)).
"""

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from app.robots.description import Description
from app.robots.exercises.motion import derivatives, typed_function
from app.robots.redundancy.kinematics import Chain
from app.robots.redundancy.solve import ACCELERATION_SCHEMES, Dynamics, Goal, Scheme, solve
from app.robots.redundancy.tasks import Task, evaluate
from app.workers import checkpoint, report

CHECK_EVERY = 64  # steps between checks of the solve's time budget


@dataclass(frozen=True)
class Reference:
    """r_d(t) and its first two derivatives, compiled from expressions in t."""

    r: Callable
    dr: Callable
    ddr: Callable

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return (
            np.array(self.r(t), dtype=float),
            np.array(self.dr(t), dtype=float),
            np.array(self.ddr(t), dtype=float),
        )


Expressions = tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...], tuple[sp.Expr, ...]]


def reference_expressions(description: Description, texts: list[str], field: str) -> Expressions:
    """r_d(t), dr_d/dt and d2r_d/dt2 as expressions in t alone: typed text parsed, bounded, differentiated."""
    t = sp.Symbol("t", real=True)
    vocabulary = {"t": t, **description.symbols}
    values = description.numeric_values()
    exprs = [
        typed_function(text, vocabulary, "t", f"{field}[{i}]").xreplace(values)
        for i, text in enumerate(texts)
    ]
    first, second = derivatives(exprs, t)
    # abs() turning makes a Dirac impulse in the second derivative: zero everywhere but at one
    # instant, which a sampled control loop never hits, and which numpy and math cannot print.
    second = [e.replace(sp.DiracDelta, lambda *_: 0) for e in second]
    return tuple(exprs), tuple(first), tuple(second)


def compiled(expressions: Expressions) -> Reference:
    """The reference's three parts compiled to functions of t (bounded expressions: milliseconds)."""
    t = sp.Symbol("t", real=True)
    return Reference(*(sp.lambdify(t, list(es), "math") for es in expressions))


def reference(description: Description, texts: list[str], field: str) -> Reference:
    """Expressions in t (the /api/check grammar, the robot's parameter names) and their derivatives."""
    return compiled(reference_expressions(description, texts, field))


def constant(value) -> Expressions:
    """A reference that stays at `value` (a pointing task's fixed target)."""
    zero = (sp.Integer(0),) * len(value)
    return tuple(sp.Float(float(x)) for x in value), zero, zero


def circle(center, radius: float, period: float, axes: tuple[int, int]) -> Expressions:
    """A reference that starts at `center` and runs a circle of `radius` in the two `axes` (indices into
    center) once per `period`: r_u = c_u + rho (cos wt - 1), r_v = c_v + rho sin wt, the rest held."""
    t = sp.Symbol("t", real=True)
    w = 2 * sp.pi / sp.Float(period)
    rho = sp.Float(radius)
    exprs = [sp.Float(float(x)) for x in center]
    exprs[axes[0]] += rho * (sp.cos(w * t) - 1)
    exprs[axes[1]] += rho * sp.sin(w * t)
    first = [sp.diff(e, t) for e in exprs]
    return tuple(exprs), tuple(first), tuple(sp.diff(e, t) for e in first)


def reference_job(
    description: Description, requests: list[tuple[list[str], str]]
) -> list[tuple[Expressions, list[float]]]:
    """Each (texts, field)'s reference expressions and r_d(0), in a worker process (never the server's)."""
    answer = []
    for texts, field in requests:
        expressions = reference_expressions(description, texts, field)
        answer.append((expressions, [float(v) for v in compiled(expressions).at(0.0)[0]]))
    report(None)
    return answer


@dataclass(frozen=True)
class Tracked:
    """A task and its reference (None: held where it starts); a pointing task's reference is its target."""

    task: Task
    reference: Reference | None = None


def simulate(
    c: Chain,
    tracked: list[Tracked],
    scheme: Scheme,
    q0,
    T: float,
    rate: float = 1000.0,
    samples: int = 201,
    Kp: float = 10.0,
    Kd: float = 7.0,
    dq0=None,
    dynamics: Dynamics | None = None,
) -> dict:
    """q(t), dq(t), the task error, H(q(t)) and the scheme's figures at `samples` instants of [0, T]."""
    steps = max(int(round(T * rate)), 1)
    dt = T / steps
    record = set(np.round(np.linspace(0, steps, samples)).astype(int).tolist())
    acceleration = scheme.name in ACCELERATION_SCHEMES
    q = np.asarray(q0, dtype=float).copy()
    dq = np.zeros(c.n) if dq0 is None else np.asarray(dq0, dtype=float).copy()
    holds = held(c, tracked, q)
    out = recording()
    for k in range(steps + 1):
        if k % CHECK_EVERY == 0:
            checkpoint()
        t = k * dt
        goals = [goal(tr, hold, t, Kp, Kd) for tr, hold in zip(tracked, holds, strict=True)]
        result = solve(c, goals, scheme, q, dq, dynamics)
        if k in record:
            sample(out, c, goals, t, q, dq, result)
        if k == steps:
            break
        dq = dq + result["ddq"] * dt if acceleration else result["dq"]
        q = q + dq * dt
    return out


def held(c: Chain, tracked: list[Tracked], q0: np.ndarray) -> list:
    """The value each task without a reference keeps: its value at q0 (None for the others)."""
    return [
        None
        if tr.task.kind == "pointing" or tr.reference
        else evaluate(c, tr.task, q0, where=f"tasks[{i}]").value
        for i, tr in enumerate(tracked)
    ]


def recording() -> dict:
    """The empty series a simulation fills, one entry per sample."""
    return {"t": [], "q": [], "dq": [], "error": [], "H": [], "scale": [], "tau": [], "ddq": []}


def goal(tr: Tracked, hold, t: float, Kp: float, Kd: float) -> Goal:
    """What a tracked task asks at time t: its reference with feedback (a pointing task: its target now)."""
    if tr.task.kind == "pointing" and tr.reference is None:  # a fixed direction
        return Goal(replace(tr.task, gain=Kp), Kp=Kp, Kd=Kd)
    if tr.task.kind == "pointing":
        target, velocity, acceleration = tr.reference.at(t)
        task = replace(
            tr.task,
            target=tuple(target),
            target_velocity=tuple(velocity),
            target_acceleration=tuple(acceleration),
            gain=Kp,
        )
        return Goal(task, Kp=Kp, Kd=Kd)
    if tr.reference is None:
        zero = np.zeros(tr.task.size)
        return Goal(tr.task, zero, zero, hold, Kp, Kd)
    r, dr, ddr = tr.reference.at(t)
    return Goal(tr.task, dr, ddr, r, Kp, Kd)


def sample(out: dict, c: Chain, goals: list[Goal], t: float, q, dq, result: dict) -> None:
    """One sample's q, dq, task error and the scheme's figures, appended to `out`."""
    errors = []
    for i, g in enumerate(goals):
        state = evaluate(c, g.task, q, where=f"tasks[{i}]")
        errors.extend(state.value if g.task.kind == "pointing" else g.value - state.value)
    out["t"].append(t)
    out["q"].append(q.copy())
    out["dq"].append(result["dq"] if "dq" in result else dq.copy())
    out["error"].append(np.array(errors))
    for key in ("H", "scale", "tau", "ddq"):
        if key in result:
            out[key].append(result[key])
