"""Redundancy resolution on any robot: one instant, and a scheme along a task trajectory (thin routes)."""

import asyncio
import contextlib
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.errors import finite
from app.api.robot_exercises import KILL_MARGIN
from app.api.robots import (
    DescriptionNumber,
    ParameterName,
    RobotSpec,
    _loc,
    description_of,
    entries,
    overrides,
    per_robot,
    values_loc,
    values_of,
)
from app.api.schemas import Count, JointNumber
from app.errors import RequestError
from app.robots.control import dynamic_redundancy
from app.robots.exercises import typed as typed_jobs
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.robots.redundancy import simulate as simulation
from app.robots.redundancy import symbolic
from app.robots.redundancy.inverses import SingularError
from app.robots.redundancy.kinematics import Chain, chain
from app.robots.redundancy.solve import (
    PRIORITY_SCHEMES,
    SCHEMES,
    SNS_SCHEMES,
    Dynamics,
    Goal,
    Scheme,
    solve,
)
from app.robots.redundancy.tasks import KINDS, Task, unmovable
from app.services.models import Intractable, model_of
from app.workers import TimeLimit, within_budget

router = APIRouter(tags=["robots: redundancy"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Gain = Annotated[float, Strict(), Field(ge=0, le=1e4, allow_inf_nan=False)]
Vector = Annotated[list[Number], Field(max_length=6)]
Expression = Annotated[str, Field(min_length=1, max_length=200)]
Component = Literal["x", "y", "z", "phi"]
OBJECTIVES = ("manipulability", "joint-range", "obstacle")
TORQUE_WEIGHTS = ("identity", "inverse-inertia", "inverse-inertia-squared")


class RedundancyTaskIn(BaseModel):
    """One task, in priority order; which fields it reads depends on `task`."""

    model_config = ConfigDict(extra="forbid", strict=True)
    task: Literal[KINDS] = Field(  # type: ignore[valid-type]
        description="position (tool point), orientation (phi, or w components), point (on a link), "
        "joint, pointing (the last link at a target: planar, or an axis of the last frame in space)"
    )
    components: list[Component] | None = Field(
        default=None,
        max_length=3,
        description="position/point: of x, y, z (frame 0); orientation: phi or of x, y, z",
    )
    link: JointNumber | None = Field(default=None, description="point: the frame (1..n) it is fixed to")
    offset: list[Number] = Field(
        default=[0.0, 0.0, 0.0], min_length=3, max_length=3, description="point: in frame link [m]"
    )
    joint: JointNumber | None = Field(default=None, description="joint: its number (1-based)")
    target: list[Number] | None = Field(
        default=None,
        min_length=2,
        max_length=3,
        description="pointing: the target, 2 entries in the plane or 3 in space (frame 0) [m]",
    )
    direction: Number | Annotated[list[Number], Field(min_length=3, max_length=3)] | None = Field(
        default=None,
        description="pointing: a fixed direction instead, an angle in the plane [rad] or a vector [3] in space",
    )
    axis: Literal["x", "y", "z"] = Field(
        default="z",
        description="spatial pointing: the last frame's axis aimed from the tool point; the task is "
        "e = (b1 . u, b2 . u), the unit direction u to the target along the frame's two other axes",
    )
    gain: Gain = Field(
        default=0.0, description="pointing: k in J_r dq = feedforward - k e (the error decays as e^-kt) [1/s]"
    )
    wrap: bool = Field(default=False, description="pointing: the error alpha_d - alpha wrapped to (-pi, pi]")
    velocity: Vector | None = Field(
        default=None,
        description="the task velocity, one per component (pointing: the target's velocity [m/s])",
    )
    acceleration: Vector | None = Field(
        default=None,
        description="the task acceleration (acceleration-level schemes; pointing: the "
        "target's acceleration [m/s^2], the error driven by d2e/dt2 = -Kd de/dt - Kp e)",
    )
    value: Vector | None = Field(
        default=None, description="a desired task value r_d: adds Kp (r_d - r) (and Kd)"
    )
    Kp: Gain = Field(default=0.0, description="feedback gain on value [1/s or 1/s^2]")
    Kd: Gain = Field(default=0.0, description="acceleration level: gain on the velocity error [1/s]")


class RedundancyLimitsIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    q_min: Vector | None = Field(default=None, description="joint-range: lower ends [rad or m]")
    q_max: Vector | None = None
    dq_min: Vector | None = Field(default=None, description="sns: velocity bounds [rad/s or m/s]")
    dq_max: Vector | None = None
    ddq_min: Vector | None = Field(default=None, description="sns-acceleration: bounds [rad/s^2 or m/s^2]")
    ddq_max: Vector | None = None


class RedundancySchemeFields(BaseModel):
    """The scheme and its parameters (each scheme reads its own)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    scheme: Literal[SCHEMES] = Field(description=", ".join(SCHEMES))  # type: ignore[valid-type]
    weights: (
        Annotated[
            list[Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)]], Field(max_length=6)
        ]
        | Literal["inertia"]
        | None
    ) = Field(default=None, description='weighted: the diagonal of W, or "inertia" for W = M(q)')
    damping: Gain | None = Field(default=None, description="damped: mu")
    damping_max: Gain | None = Field(
        default=None, description="damped: mu_max of a manipulability-dependent mu"
    )
    threshold: Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)] | None = Field(
        default=None, description="damped: the manipulability w0 below which mu = mu_max (1 - w/w0)"
    )
    dq0: Vector | None = Field(default=None, description="null-space, sns: the velocity projected")
    objective: Literal[OBJECTIVES] | None = Field(default=None, description="H(q): " + ", ".join(OBJECTIVES))  # type: ignore[valid-type]
    gain: Gain = Field(
        default=1.0, description="dq0 = +gain grad H (manipulability, obstacle), -gain grad H (joint-range)"
    )
    limits: RedundancyLimitsIn | None = None
    obstacle: list[Number] | None = Field(
        default=None, min_length=3, max_length=3, description="obstacle: a point in frame 0 [m]"
    )
    basic: list[JointNumber] | None = Field(
        default=None,
        max_length=6,
        description="reduced-gradient: the joints that solve the task (default: best conditioned)",
    )
    ddq0: Vector | None = Field(default=None, description="acceleration: the preferred acceleration")
    Kv: Vector | None = Field(default=None, description="acceleration: ddq0 = -Kv dq (diagonal)")
    weight: Literal[TORQUE_WEIGHTS] = Field(  # type: ignore[valid-type]
        default="identity",
        description="min-torque: minimize |tau|^2 (identity), |tau|^2_{M^-1}, |tau|^2_{M^-2}",
    )


EXAMPLE = {
    "robot": "3R",
    "values": {},
    "q": [0.3, 0.5, -0.4],
    "dq": [0, 0, 0],
    "tasks": [{"task": "position", "components": ["x", "y"], "velocity": [0.2, -0.1]}],
    "scheme": "pseudoinverse",
}


def _optional(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


def sized(n: int, names: list[str] | None) -> dict:
    """The fields with one entry per joint, for a robot of n joints (JSON Schema)."""
    joints = {"type": "array", **entries(n)}
    limits = {
        "type": "object",
        "properties": {
            k: _optional(joints) for k in ("q_min", "q_max", "dq_min", "dq_max", "ddq_min", "ddq_max")
        },
    }
    return {
        "q": entries(n),
        "dq": _optional(joints),
        "dq0": _optional(joints),
        "ddq0": _optional(joints),
        "Kv": _optional(joints),
        "weights": {"anyOf": [joints, {"const": "inertia"}, {"type": "null"}]},
        "limits": _optional(limits),
        "basic": _optional({"type": "array", "maxItems": n, "items": {"type": "integer", "maximum": n}}),
    } | overrides(names)


class RedundancyIn(RedundancySchemeFields):
    model_config = ConfigDict(
        json_schema_extra={"examples": [EXAMPLE], "anyOf": per_robot(sized, names=True)}
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    q: Vector = Field(description="joint positions [rad or m]")
    dq: Vector | None = Field(
        default=None, description="joint velocities (acceleration level) [rad/s or m/s]"
    )
    tasks: list[RedundancyTaskIn] = Field(min_length=1, max_length=6, description="in priority order")
    steps: bool = Field(default=False, description="also the symbolic J(q) and J-dot (derivable robots)")


class RedundancyStepOut(BaseModel):
    key: str
    title: str
    latex: str
    text: str


class RedundancyOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    dq: list[float] | None = Field(default=None, description="the joint velocity command [rad/s or m/s]")
    ddq: list[float] | None = Field(default=None, description="acceleration level [rad/s^2 or m/s^2]")
    tau: list[float] | None = Field(default=None, description="min-torque: the torque [N m or N]")
    J: list[list[float]] = Field(description="the stacked task Jacobian at q")
    task_error: list[float] = Field(description="J dq - velocity (or J ddq - (ddr - Jdot dq)), per component")
    scale: float | None = Field(default=None, description="sns: the task scaling factor (1: feasible)")
    saturated: list[int] | None = Field(default=None, description="sns: 1-based joints at a bound")
    rank: int
    steps: list[RedundancyStepOut] | None = None


def _fail(loc: tuple, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError(("body", *loc), rule, kind)


def _task(c: Chain, t: RedundancyTaskIn, i: int) -> Task:
    where = ("tasks", i)
    n = c.n
    components = tuple(t.components or ())
    if t.task in ("position", "point", "orientation"):
        if not components:
            raise _fail((*where, "components"), "is required: a non-empty list of components")
        if len(set(components)) != len(components):
            raise _fail((*where, "components"), "must be distinct")
        if "phi" in components and (t.task != "orientation" or len(components) > 1):
            raise _fail((*where, "components"), "phi is an orientation component on its own (planar robots)")
    if t.task == "point" and (t.link is None or t.link > n):
        raise _fail((*where, "link"), f"is required: a frame number 1..{n}")
    if t.task == "joint" and (t.joint is None or t.joint > n):
        raise _fail((*where, "joint"), f"is required: a joint number 1..{n}")
    dims = 2
    if t.task == "pointing":
        if (t.target is None) == (t.direction is None):
            raise _fail((*where, "target"), "pointing needs a target or a direction (one of them)")
        dims = 3 if isinstance(t.direction, list) or (t.target is not None and len(t.target) == 3) else 2
        if isinstance(t.direction, list) and not any(t.direction):
            raise _fail((*where, "direction"), "must be a non-zero vector")
        for name in ("velocity", "acceleration"):
            given = getattr(t, name)
            if given is not None and len(given) != dims:
                raise _fail(
                    (*where, name),
                    f"pointing: the target's {name}, {dims} entries like the target",
                    "length_error",
                )
    pointing = t.task == "pointing"
    task = Task(
        kind=t.task,
        components=components,
        link=t.link,
        offset=tuple(t.offset),
        joint=t.joint,
        target=None if t.target is None else tuple(t.target),
        direction=tuple(t.direction) if isinstance(t.direction, list) else t.direction,
        target_velocity=tuple(t.velocity or (0.0,) * dims) if pointing else (0.0, 0.0),
        target_acceleration=tuple(t.acceleration or ()) if pointing else (),
        axis=t.axis,
        gain=t.gain,
        wrap=t.wrap,
    )
    if not pointing:
        for name in ("velocity", "acceleration", "value"):
            given = getattr(t, name)
            if given is not None and len(given) != task.size:
                raise _fail(
                    (*where, name), f"must have {task.size} entries, one per component", "length_error"
                )
    try:
        if (component := unmovable(c, task, f"tasks[{i}]")) is not None:
            field = "joint" if t.task == "joint" else "components"
            raise _fail((*where, field), f"{component}: no joint of this robot moves it")
    except FieldError as error:
        raise _fail(_loc(error.field), error.rule) from error
    return task


def _length(name: str, values, n: int, loc: tuple | None = None) -> np.ndarray | None:
    if values is None:
        return None
    if len(values) != n:
        raise _fail(loc or (name,), f"must have {n} entries, one per joint", "length_error")
    return np.asarray(values, dtype=float)


def _bounds(body: RedundancySchemeFields, low: str, high: str, n: int, why: str) -> tuple[tuple, tuple]:
    limits = body.limits or RedundancyLimitsIn()
    lo, hi = getattr(limits, low), getattr(limits, high)
    if lo is None or hi is None:
        raise _fail(("limits",), f"{why} needs limits.{low} and limits.{high}")
    lo, hi = _length(low, lo, n, ("limits", low)), _length(high, hi, n, ("limits", high))
    if np.any(lo >= hi):
        i = int(np.argmax(lo >= hi))
        raise _fail(("limits", low, i), f"must be below limits.{high}[{i}]")
    return tuple(lo), tuple(hi)


def scheme_of(body: RedundancySchemeFields, n: int, tasks: int, m: int) -> Scheme:
    """The validated scheme: each parameter it needs present and of the robot's size."""
    name = body.scheme
    if name not in PRIORITY_SCHEMES and m > n:
        raise _fail(("tasks",), f"{m} task components stacked, beyond the robot's {n} joints")
    if tasks > n:
        raise _fail(("tasks",), f"{tasks} tasks, beyond the robot's {n} joints")
    fields: dict = {"name": name, "gain": body.gain, "weight": body.weight}
    if name == "weighted":
        if body.weights is None:
            raise _fail(("weights",), 'weighted needs weights: [n] positive, or "inertia"')
        if body.weights == "inertia":
            fields["inertia"] = True
        else:
            fields["weights"] = tuple(_length("weights", body.weights, n))
    if name == "damped":
        if body.damping is None and (body.damping_max is None or body.threshold is None):
            raise _fail(("damping",), "damped needs damping (mu), or damping_max and threshold")
        fields |= {"damping": body.damping, "damping_max": body.damping_max, "threshold": body.threshold}
    if body.objective is not None:
        fields["objective"] = body.objective
        if body.objective == "joint-range":
            fields["q_min"], fields["q_max"] = _bounds(body, "q_min", "q_max", n, "joint-range")
        if body.objective == "obstacle":
            if body.obstacle is None:
                raise _fail(("obstacle",), "the obstacle objective needs obstacle: a point [3] in frame 0")
            fields["obstacle"] = tuple(body.obstacle)
    if body.dq0 is not None:
        fields["dq0"] = tuple(_length("dq0", body.dq0, n))
    if name == "null-space" and body.dq0 is None and body.objective is None:
        raise _fail(("dq0",), "null-space needs dq0 or an objective")
    if name == "reduced-gradient":
        if body.objective is None:
            raise _fail(("objective",), "reduced-gradient needs an objective")
        if body.basic is not None:
            if len(set(body.basic)) != m or max(body.basic) > n:
                raise _fail(("basic",), f"must be {m} distinct joint numbers 1..{n} (one per task component)")
            fields["basic"] = tuple(body.basic)
    if name in SNS_SCHEMES:
        fields["low"], fields["high"] = _bounds(body, "dq_min", "dq_max", n, name)
    if name == "sns-acceleration":
        fields["low"], fields["high"] = _bounds(body, "ddq_min", "ddq_max", n, "sns-acceleration")
    if name == "acceleration":
        fields["ddq0"] = None if body.ddq0 is None else tuple(_length("ddq0", body.ddq0, n))
        fields["Kv"] = None if body.Kv is None else tuple(_length("Kv", body.Kv, n))
    return Scheme(**fields)


def _values(d: robots.Description, overrides) -> dict[str, float]:
    try:
        return {s.name: v for s, v in d.numeric_values(overrides).items()}
    except robots.DescriptionError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "description_error") from error


async def _dynamics(d: robots.Description, values: dict[str, float], overrides: dict | None) -> Dynamics:
    """M(q) and c + g from the engine (derived in a bounded worker, or Newton-Euler's); `values` with
    the overrides checked as the description's own (M(q) positive definite: 422 naming the name)."""
    at = await values_of(d, overrides)
    with contextlib.suppress(Intractable):
        await model_of(at, loc=values_loc(d, overrides))
    engine = await asyncio.to_thread(robots.dynamics, d)
    if d.friction:  # tau at rest acceleration is c + g + tau_f: every velocity term of the model
        return Dynamics(
            M=lambda q: np.asarray(engine.M(q, values)),
            n=lambda q, dq: np.asarray(engine.tau(q, dq, np.zeros_like(np.asarray(dq, dtype=float)), values)),
        )
    return Dynamics(
        M=lambda q: np.asarray(engine.M(q, values)),
        n=lambda q, dq: np.asarray(engine.c(q, dq, values) + engine.g(q, values)),
    )


def _needs_dynamics(s: Scheme) -> bool:
    return s.inertia or s.name == "min-torque"


def _solve(fn, *args):
    """Run a solve, turning the engine's refusals into 422s that name the field."""
    try:
        return fn(*args)
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "task_error") from error
    except SingularError as error:
        raise RequestError(("body", "scheme"), f"singular request: {error.what}", "singular") from error
    except np.linalg.LinAlgError as error:
        raise RequestError(("body", "scheme"), f"singular request: {error}", "singular") from error
    except (ArithmeticError, ValueError) as error:  # extreme but valid numbers (a weight of 1e-300)
        raise RequestError(
            ("body",), f"no finite solution for these numbers: {error}", "no_solution"
        ) from error


async def _references(d: robots.Description, requests: dict) -> dict:
    """The typed task trajectories, parsed and differentiated in a worker process (a killed job, never a
    stalled server): {task index: (expressions, r_d(0))}, refusals as 422s naming the field."""
    if not requests:
        return {}
    try:
        answers = await typed_jobs.pool().run(
            within_budget,
            simulation.reference_job,
            (d, list(requests.values())),
            SOLVE_SECONDS,
            None,
            time_limit=SOLVE_SECONDS + KILL_MARGIN,
        )
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "task_error") from error
    except TimeLimit as stopped:
        where = ("body", *_loc(stopped.partial)) if stopped.partial else ("body",)
        raise RequestError(where, f"{stopped}; use a simpler expression", "time_limit") from None
    return dict(zip(requests, answers, strict=True))


def _simulated(c: Chain, tracked: list, scheme: Scheme, q0, T, rate, samples, Kp, Kd, dq0, dynamics) -> dict:
    """simulate() with each typed reference compiled here, in the solve's thread, off the event loop; the
    torque schemes drive the robot's dynamics through the one integrator (in continuous time)."""
    references = [
        simulation.Tracked(task, None if e is None else simulation.compiled(e)) for task, e in tracked
    ]
    if scheme.name == "min-torque":
        return dynamic_redundancy.simulate(c, references, scheme, dynamics, q0, dq0, T, samples, Kp, Kd)
    return simulation.simulate(c, references, scheme, q0, T, rate, samples, Kp, Kd, dq0, dynamics)


def _json(value):
    if isinstance(value, np.ndarray):
        return finite("result", value)
    if isinstance(value, list):
        return [_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items()}
    if isinstance(value, float | np.floating):
        return finite("result", float(value))
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _prepare(body, d: robots.Description):
    values = _values(d, body.values)
    try:
        c = chain(d, body.values)
    except robots.DescriptionError as error:  # pragma: no cover - the values were checked above
        raise RequestError(("body", *_loc(error.field)), error.rule, "description_error") from error
    tasks = [_task(c, t, i) for i, t in enumerate(body.tasks)]
    scheme = scheme_of(body, d.n, len(tasks), sum(t.size for t in tasks))
    return values, c, tasks, scheme


@router.post(
    "/api/robots/redundancy", response_model=RedundancyOut, summary="Redundancy resolution at one instant"
)
async def redundancy(body: RedundancyIn) -> dict:
    """The scheme's dq (or ddq, tau) for the tasks at (q, dq), with J, J#, projectors, H and the SNS set."""
    d, _scheme, out = await solution(body)
    answer = _json(out)
    answer["method"] = "numeric"
    if body.steps:
        answer["steps"] = await _steps(d, _prepare(body, d)[2])
    return answer


async def solution(body: RedundancyIn) -> tuple[robots.Description, Scheme, dict]:
    """The robot, the validated scheme and the engine's solution of one instant (numpy arrays)."""
    d = await description_of(body.robot)
    q = _length("q", body.q, d.n)
    dq = _length("dq", body.dq, d.n)
    if body.values:  # checked as the description's own (a negative inertia is not a robot's), every scheme
        await values_of(d, body.values)
    values, c, tasks, scheme = _prepare(body, d)
    goals = [
        Goal(
            task,
            None if t.velocity is None or task.kind == "pointing" else np.array(t.velocity),
            None if t.acceleration is None or task.kind == "pointing" else np.array(t.acceleration),
            None if t.value is None else np.array(t.value),
            t.Kp,
            t.Kd,
        )
        for task, t in zip(tasks, body.tasks, strict=True)
    ]
    dynamics = await _dynamics(d, values, body.values) if _needs_dynamics(scheme) else None
    out = await SOLVING.run(_solve, solve, c, goals, scheme, q, dq, dynamics, time_limit=SOLVE_SECONDS)
    return d, scheme, out


async def _steps(d: robots.Description, tasks: list[Task]) -> list[dict] | None:
    try:
        model = await model_of(d)
    except Intractable:
        return None  # numbers only: the robot is beyond a symbolic derivation
    found = await SOLVING.run(symbolic.steps, model, tasks, time_limit=SOLVE_SECONDS)
    return [{"key": s.key, "title": s.title, "latex": s.latex, "text": s.text} for s in found]


class RedundancySimTaskIn(RedundancyTaskIn):
    trajectory: list[Expression] | None = Field(
        default=None,
        max_length=3,
        description="r_d(t), one expression in t per component (pointing: the target's path, 2 in the "
        "plane or 3 in space); "
        "none: the task is held where it starts",
    )


class RedundancySimulateIn(RedundancySchemeFields):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "robot": "3R",
                    "q": [0.3, 0.5, -0.4],
                    "tasks": [
                        {
                            "task": "position",
                            "components": ["x", "y"],
                            "trajectory": ["0.8 + 0.1*cos(t)", "0.3 + 0.1*sin(t)"],
                        }
                    ],
                    "scheme": "null-space",
                    "objective": "manipulability",
                    "T": 2.0,
                    "rate": 200.0,
                }
            ],
            "anyOf": per_robot(sized, names=True),
        }
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    q: Vector = Field(description="q(0) [rad or m]")
    dq: Vector | None = Field(default=None, description="dq(0) (acceleration level) [rad/s or m/s]")
    tasks: list[RedundancySimTaskIn] = Field(min_length=1, max_length=6)
    T: float = Field(gt=0, le=60, allow_inf_nan=False, description="duration [s]")
    rate: float = Field(
        default=1000.0,
        ge=10,
        le=10000,
        allow_inf_nan=False,
        description="control rate [Hz] (min-torque drives the robot's dynamics in continuous time: unused)",
    )
    samples: Count = Field(default=201, ge=2, le=2001)
    Kp: Gain = Field(default=10.0, description="task feedback gain [1/s, or 1/s^2 at acceleration level]")
    Kd: Gain = Field(default=7.0, description="acceleration level: gain on the task velocity error [1/s]")


MAX_STEPS = 200_000  # T * rate: a bounded amount of work whatever is asked


class RedundancySimulateOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    t: list[float]
    q: list[list[float]]
    dq: list[list[float]] = Field(description="the joint velocity at each sample [rad/s or m/s]")
    dq_norm: list[float] = Field(
        description="|dq(t)|, its growth over time: min-torque's null-space motion is unstable for "
        "|tau|^2 and bounded for |tau|^2_{M^-2} [rad/s or m/s]"
    )
    dq_growth: float | None = Field(default=None, description="|dq(T)| / |dq(0)| (none from rest)")
    tau: list[list[float]] | None = Field(default=None, description="min-torque: the torque [N m or N]")
    task_error: list[list[float]] = Field(description="r_d(t) - r(q(t)) per stacked component (pointing: e)")
    H: list[float] | None = Field(default=None, description="the objective H(q(t)), if any")
    scale: list[float] | None = Field(default=None, description="sns: the task scaling factor at each sample")
    dq_bounds: dict | None = Field(default=None, description="the velocity bounds, for a chart")
    max_bound_excess: float | None = Field(default=None, description="largest dq beyond its bounds (0: none)")


@router.post(
    "/api/robots/redundancy/simulate",
    response_model=RedundancySimulateOut,
    summary="A redundancy scheme along a task trajectory",
)
async def redundancy_simulate(body: RedundancySimulateIn) -> dict:
    """q(t), the task error and H(q(t)) under the scheme at a fixed control rate over [0, T]."""
    d = await description_of(body.robot)
    q0 = _length("q", body.q, d.n)
    dq0 = _length("dq", body.dq, d.n)
    if body.T * body.rate > MAX_STEPS:
        raise _fail(("T",), f"T * rate must be at most {MAX_STEPS} control steps")
    for i, t in enumerate(body.tasks):
        if t.task == "pointing" and t.trajectory is not None and len(t.trajectory) not in (2, 3):
            raise _fail(
                ("tasks", i, "trajectory"),
                "must have 2 expressions (in the plane) or 3 (in space)",
                "length_error",
            )
    typed = await _references(
        d, {i: (t.trajectory, f"tasks[{i}].trajectory") for i, t in enumerate(body.tasks) if t.trajectory}
    )
    starts = []  # a pointing task's target where its trajectory starts
    for i, t in enumerate(body.tasks):
        if t.task == "pointing" and t.trajectory is not None:
            starts.append(t.model_copy(update={"target": typed[i][1], "direction": None}))
        else:
            starts.append(t)
    body = body.model_copy(update={"tasks": starts})
    if body.values:  # as at one instant: checked as the description's own, every scheme
        await values_of(d, body.values)
    values, c, tasks, scheme = _prepare(body, d)
    tracked = []  # (task, its reference's expressions or None): compiled in the solve's thread
    for i, (task, t) in enumerate(zip(tasks, body.tasks, strict=True)):
        if task.kind == "orientation" and task.components != ("phi",):
            raise _fail(
                ("tasks", i, "components"), "angular-velocity components have no value to track in time"
            )
        expressions = None
        if t.trajectory is not None:
            size = len(task.target) if task.kind == "pointing" else task.size
            if len(t.trajectory) != size:
                raise _fail(("tasks", i, "trajectory"), f"must have {size} expressions", "length_error")
            expressions = typed[i][0]
        elif task.kind == "pointing" and task.target is not None:
            expressions = simulation.constant(task.target)
        tracked.append((task, expressions))
    dynamics = await _dynamics(d, values, body.values) if _needs_dynamics(scheme) else None
    out = await SOLVING.run(
        _solve,
        _simulated,
        c,
        tracked,
        scheme,
        q0,
        body.T,
        body.rate,
        body.samples,
        body.Kp,
        body.Kd,
        dq0,
        dynamics,
        time_limit=SOLVE_SECONDS,
    )
    speed = np.linalg.norm(np.asarray(out["dq"], dtype=float), axis=1)
    answer = {
        "t": finite("t", out["t"]),
        "q": finite("q", out["q"]),
        "dq": finite("dq", out["dq"]),
        "dq_norm": finite("dq_norm", speed),
        "dq_growth": float(speed[-1] / speed[0]) if speed[0] > 1e-12 else None,
        "task_error": finite("task_error", out["error"]),
    }
    for key in ("H", "scale", "tau", "ddq"):
        if out[key]:
            answer[key] = finite(key, out[key])
    if scheme.name in SNS_SCHEMES:
        low, high = np.array(scheme.low), np.array(scheme.high)
        dq = np.array(out["dq"])
        answer["dq_bounds"] = {"dq_min": list(scheme.low), "dq_max": list(scheme.high)}
        answer["max_bound_excess"] = float(max(0.0, np.max(dq - high), np.max(low - dq)))
    return answer
