"""The exam's exercise types on any robot: thin routes over app.robots.exercises."""

import asyncio
import contextlib
from typing import Annotated, Literal

from fastapi import APIRouter, Request
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.errors import finite
from app.api.robots import (
    PARAMETER_NAME_PATTERN,
    RobotSpec,
    _loc,
    description_of,
    entries,
    per_robot,
)
from app.api.schemas import Count, JointNumber
from app.errors import RequestError
from app.robots.exercises import equilibria, momentum, optimal_velocity, profiles, typed
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.exercises.typed import Unsolvable
from app.robots.field_error import FieldError
from app.services.models import Intractable, client_of, model_of
from app.steps import latex, text
from app.workers import TimeLimit, shared_pool, within_budget

router = APIRouter(tags=["robots: exercise types"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
NUMBER = {"type": "number", "minimum": -1e6, "maximum": 1e6}  # Number in JSON Schema
Positive = Annotated[float, Strict(), Field(gt=0, le=1e4, allow_inf_nan=False)]
Expression = Annotated[str, Field(min_length=1, max_length=200)]
# A constant's name: letters, digits and _, not a name the grammar reserves (q1 is free: the variable is t or s).
CONSTANT_NAME = {
    "pattern": PARAMETER_NAME_PATTERN,
    "not": {"enum": sorted(robots.description.RESERVED_NAMES)},
}
Constants = Annotated[
    dict[Annotated[str, Field(max_length=16, json_schema_extra=CONSTANT_NAME)], Number],
    Field(
        default_factory=dict,
        max_length=16,
        description="values of extra names used in the expressions (not the robot's names nor the variable)",
    ),
]
KILL_MARGIN = 5.0  # s beyond the solvers' own limit before a typed-motion job's worker is killed
MIN_T = 1e-3  # s: the shortest motion or simulation; below it 1/T^2 and the time grid leave float range


def joint_numbers(n: int) -> dict:
    """Distinct joint numbers 1..n, at most n of them."""
    numbers = {"type": "integer", "minimum": 1, "maximum": n}
    return {"type": "array", "minItems": 1, "maxItems": n, "uniqueItems": True, "items": numbers}


def apart(names: list[str] | None, variable: str) -> dict:
    """`constants`: names other than the variable and (for a preset) the robot's own parameter names."""
    taken = [variable, *(names or [])]
    names_schema = {
        **CONSTANT_NAME,
        "maxLength": 16,
        "not": {"enum": [*CONSTANT_NAME["not"]["enum"], *taken]},
    }
    return {
        "constants": {
            "type": "object",
            "maxProperties": 16,
            "additionalProperties": NUMBER,
            "propertyNames": names_schema,
        }
    }


async def _typed(job, *args):
    """A typed-motion job in a worker process: the solvers' checkpoints end it cleanly at SOLVE_SECONDS
    of CPU (a 422 naming the input at fault); a job stuck past that in one sympy or numpy call is killed
    (a 422 naming the field it was reading, or the body)."""
    try:
        return await typed.pool().run(
            within_budget, job, args, SOLVE_SECONDS, None, time_limit=SOLVE_SECONDS + KILL_MARGIN
        )
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "motion_error") from error
    except robots.DescriptionError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "description_error") from error
    except Unsolvable as error:
        raise RequestError(("body",), str(error), "no_solution") from error
    except TimeLimit as stopped:
        where = ("body", *_loc(stopped.partial)) if stopped.partial else ("body",)
        raise RequestError(where, f"{stopped}; use a simpler expression", "time_limit") from None


async def _ready(spec, request: Request) -> robots.Description:
    """The description with its numeric model ready: derived (bounded) and compiled, or, for a robot
    too large to derive, Newton-Euler's (the solvers take either, app.robots.dynamics)."""
    d = await description_of(spec)
    with contextlib.suppress(
        Intractable
    ):  # numbers by Newton-Euler: every exercise type, h without its closed form
        await model_of(d, client_of(request), numeric=True)
    await asyncio.to_thread(robots.dynamics, d)
    return d


def _solve(fn, *args):
    try:
        return fn(*args)
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "motion_error") from error
    except ValueError as error:  # ParameterError/NoSolutionError from the general Ex. 3 solver
        raise RequestError(("body",), str(error), "no_solution") from error


class MomentumIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "robot": "rp-2024-09-19",
                    "q": ["a + b*(1 - cos(pi*t/T))", "k"],
                    "constants": {"a": 0.3, "b": 0.6, "k": 0.4, "T": 2.0},
                    "T": 2.0,
                }
            ],
            "anyOf": per_robot(lambda n, names: {"q": entries(n)} | apart(names, "t"), names=True),
        },
    )
    robot: RobotSpec
    q: list[Expression] = Field(max_length=6, description="q_i(t), one expression per joint, in t [rad or m]")
    constants: Constants
    T: float = Field(ge=MIN_T, le=1000, allow_inf_nan=False, description=f"duration, >= {MIN_T:g} [s]")
    samples: Count = Field(default=201, ge=3, le=2001, description="samples of p(t) and its running integral")
    closed_form: bool = Field(default=False, description="also try sympy's closed form (time-limited)")


class MomentumOut(BaseModel):
    h: list[float] = Field(
        description="integral of p(t) over [0, T], by adaptive quadrature [kg m^2/s * s ...]"
    )
    t: list[float]
    p: list[list[float]] = Field(description="p(t) = M(q) dq at each sample")
    running: list[list[float]] = Field(description="the running integral of p up to each sample")
    closed_form: list[dict] | None = Field(
        default=None, description="h in closed form (latex, text), if found"
    )
    closed_form_note: str | None = Field(
        default=None, description="why closed_form is null when it was asked for"
    )


@router.post("/api/robots/momentum-integral", response_model=MomentumOut, summary="Ex. 2's type: h = ∫ p dt")
async def momentum_integral(body: MomentumIn, request: Request) -> MomentumOut:
    """p(t) = M(q(t)) dq(t) along a typed motion, its running integral and h by quadrature."""
    d = await _ready(body.robot, request)
    answer = await _typed(typed.momentum_job, d, body.q, body.constants, body.T, body.samples)
    result = answer.result
    closed = note = None
    if body.closed_form and not robots.derivable(d):
        note = "closed form needs a derivable robot: this one's M(q) is numeric (Newton-Euler); h is by quadrature"
    elif body.closed_form:
        h = await closed_form_in_worker(d, answer, body.T)
        closed = None if h is None else [{"latex": latex(e), "text": text(e)} for e in h]
        if h is None:
            note = "sympy found no closed form within its time limit; h is by quadrature"
    return MomentumOut(
        h=finite("h", result.h),
        t=finite("t", result.t),
        p=finite("p", result.p),
        running=finite("running", result.running),
        closed_form=closed,
        closed_form_note=note,
    )


async def closed_form_in_worker(d, path: typed.MomentumAnswer, T):
    """sympy's integral, stopped after a few seconds: symbolic integration has no time bound of its own."""
    pool = shared_pool("integrate", size=1, queue=4)
    try:
        return await pool.run(
            momentum.momentum_integral_closed_form, d, path.expressions, path.symbol, T, time_limit=5.0
        )
    except TimeLimit:
        return None


class VelocityIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"robot": "3R", "q": [0.1, 0.2, 0.3], "na": 1, "c": [0.5]}],
            "anyOf": per_robot(
                lambda n, _: [{"q": entries(n), "na": {"const": na}, "c": entries(na)} for na in range(1, n)],
            ),
        },
    )
    robot: RobotSpec
    q: list[Number] = Field(max_length=6, description="configuration [rad or m]")
    na: Count = Field(ge=1, le=5, description="how many leading momenta are fixed (1..n-1)")
    c: list[Number] = Field(max_length=5, description="their values")


class VelocityOut(BaseModel):
    dq_star: list[float] = Field(description="the optimal velocity (M_aa^-1 c, 0)")
    momentum: list[float] = Field(description="M(q) dq*: its first na entries equal c")
    kinetic_energy: float = Field(description="T = dq*^T M dq* / 2 [J]")
    pseudoinverse: list[float] = Field(description="eq. (4), M^-1 Ma^T (Ma M^-1 Ma^T)^-1 c: the same vector")


@router.post("/api/robots/optimal-velocity", response_model=VelocityOut, summary="Ex. 3's type on any robot")
async def robot_optimal_velocity(body: VelocityIn, request: Request) -> VelocityOut:
    """The kinetic-energy-optimal dq with the first na momenta fixed to c, at q."""
    d = await _ready(body.robot, request)
    if len(body.q) != d.n:
        raise RequestError(("body", "q"), f"must have {d.n} entries, one per joint", "length_error")
    v = _solve(optimal_velocity.optimal_velocity, d, body.q, body.na, body.c)
    return VelocityOut(
        dq_star=finite("dq_star", v.dq_star),
        momentum=finite("momentum", v.momentum),
        kinetic_energy=finite("kinetic_energy", v.kinetic_energy),
        pseudoinverse=finite("pseudoinverse", v.pseudoinverse),
    )


class ProfileIn(BaseModel):
    """q(s) = start + (end - start) σ(s) with a standard timing law σ (rest to rest)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    shape: Literal[profiles.SHAPES] = Field(  # type: ignore[valid-type]
        description="cubic 3s²-2s³, quintic 10s³-15s⁴+6s⁵, bang-bang, bang-coast-bang"
    )
    start: list[Number] = Field(max_length=6, description="q at s = 0 [rad or m]")
    end: list[Number] = Field(max_length=6, description="q at s = 1 [rad or m]")
    ramp: float = Field(
        default=0.25,
        gt=0,
        le=0.5,
        allow_inf_nan=False,
        description="bang-coast-bang: accelerating fraction at each end",
    )


class MinTimeIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "robot": "2R",
                    "q": ["pi/2*s^2*(3 - 2*s)", "-pi/2*s^2*(3 - 2*s)"],
                    "tau_max": [60, 25],
                    "T": 1.5,
                }
            ],
            "anyOf": per_robot(
                lambda n, names: (
                    {
                        "q": entries(n),
                        "profile": {"properties": {"start": entries(n), "end": entries(n)}},
                        "tau_max": entries(n),
                    }
                    | apart(names, "s")
                ),
                names=True,
            ),
            # One of the two, given (a null q is no path: the server asks for q or profile then).
            "oneOf": [
                {"required": ["q"], "properties": {"q": {"type": "array"}}},
                {"required": ["profile"], "properties": {"profile": {"type": "object"}}},
            ],
        },
    )
    robot: RobotSpec
    q: list[Expression] | None = Field(
        default=None,
        max_length=6,
        description="the path q_i(s), s = t/T in [0, 1] [rad or m]; or give `profile` instead",
    )
    profile: ProfileIn | None = Field(
        default=None, description="one of the course's standard paths, instead of q"
    )
    constants: Constants
    tau_max: list[Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)]] = Field(
        max_length=6, description="bounds |tau_i| <= tau_max_i [N m or N]"
    )
    T: float | None = Field(
        default=None,
        ge=MIN_T,
        le=1e4,
        allow_inf_nan=False,
        description=f"a duration to check, >= {MIN_T:g} [s]",
    )
    samples: Count = Field(default=201, ge=3, le=2001)


class MinTimeOut(BaseModel):
    T_star: float | None = Field(description="the minimum motion time [s] (None: no duration works)")
    saturating: list[dict] = Field(
        description="joint (1-based), s, t [s] and tau where |tau_i| = tau_max_i at T*"
    )
    reason: str | None = Field(default=None, description="why no duration works, if so")
    warning: str | None = Field(default=None, description="set when the given T is below T*")
    t: list[float] | None = None
    tau: list[list[float]] | None = Field(default=None, description="tau(t) for the given T (or T*)")


@router.post(
    "/api/robots/min-time", response_model=MinTimeOut, summary="Ex. 5's type: tau(t) and T* on any robot"
)
async def robot_min_time(body: MinTimeIn, request: Request) -> MinTimeOut:
    """The minimum T with |tau_i(t)| <= tau_max_i along q(t/T), gravity included, and tau(t)."""
    d = await _ready(body.robot, request)
    if (body.q is None) == (body.profile is None):
        raise RequestError(("body", "q"), "give the path as q or as profile (one of the two)", "path_error")
    if body.profile is None:
        answer = await _typed(
            typed.min_time_job, d, body.q, body.constants, body.tau_max, body.T, body.samples
        )
    else:
        p = body.profile
        for field in ("start", "end"):
            if len(getattr(p, field)) != d.n:
                raise RequestError(
                    ("body", "profile", field), f"must have {d.n} entries, one per joint", "length_error"
                )
        args = (p.shape, p.start, p.end, p.ramp, body.tau_max, body.T, body.samples)
        answer = await _typed(typed.profile_min_time_job, d, *args)
    result, tau = answer.result, answer.series
    warning = None
    if body.T is not None and result.T_star is not None and body.T < result.T_star:
        warning = f"T = {body.T:g} s is below T* = {result.T_star:.4g} s: the torque bounds are exceeded"
    return MinTimeOut(
        T_star=result.T_star,
        saturating=result.saturating,
        reason=result.reason,
        warning=warning,
        t=None if tau is None else finite("t", tau["t"]),
        tau=None if tau is None else finite("tau", tau["tau"]),
    )


class EquilibriaIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"robot": "2R", "q": [0, 0], "free": [1, 2]}],
            "anyOf": per_robot(
                lambda n, _: {
                    "q": entries(n),
                    "free": joint_numbers(n),
                },
            ),
        },
    )
    robot: RobotSpec
    q: list[Number] = Field(max_length=6, description="configuration; the joints not in free stay here")
    free: list[JointNumber] = Field(
        min_length=1, max_length=6, description="distinct joints (1-based), at most n"
    )


class EquilibriaOut(BaseModel):
    g: list[float] = Field(description="g(q) at the given configuration")
    equilibria: list[list[float]] = Field(description="configurations with g_i = 0 for the free joints")
    arbitrary: list[int] = Field(
        default_factory=list,
        description="free joints (1-based) g(q) does not depend on: any value of theirs is an equilibrium "
        "too (the listed configurations hold them at the given q)",
    )
    note: str | None = Field(
        default=None, description='the arbitrary joints in words ("q1 arbitrary: ..."), if there are any'
    )


@router.post("/api/robots/equilibria", response_model=EquilibriaOut, summary="Where g(q) vanishes, any robot")
async def robot_equilibria(body: EquilibriaIn, request: Request) -> EquilibriaOut:
    d = await _ready(body.robot, request)
    if len(body.q) != d.n:
        raise RequestError(("body", "q"), f"must have {d.n} entries, one per joint", "length_error")
    found = await SOLVING.run(_solve, equilibria.equilibria, d, body.q, body.free, time_limit=SOLVE_SECONDS)
    arbitrary = await SOLVING.run(_solve, equilibria.arbitrary_joints, d, body.free, time_limit=SOLVE_SECONDS)
    return EquilibriaOut(
        g=finite("g", equilibria.gravity(d, body.q)),
        equilibria=[finite("q", e) for e in found],
        arbitrary=arbitrary,
        note=arbitrary_note(arbitrary, body.q, d.joint_types),
    )


def arbitrary_note(arbitrary: list[int], q: list[float], joint_types: str) -> str | None:
    """'q1 arbitrary' said once, instead of sampled values of a joint gravity does not see."""
    if not arbitrary:
        return None
    names = ", ".join(f"q{i}" for i in arbitrary)
    unit = {"R": "rad", "P": "m"}
    held = ", ".join(f"q{i} = {q[i - 1]:g} {unit[joint_types[i - 1]]}" for i in arbitrary)
    pronoun = "it" if len(arbitrary) == 1 else "them"
    return f"{names} arbitrary: g(q) does not depend on {pronoun}; the equilibria listed hold {held} as given"


class RegulationIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"robot": "2R", "q_d": [0.5, 0.5], "KP": [50, 50], "KD": [10, 10], "q0": [0, 0]}],
            "anyOf": per_robot(
                lambda n, _: (
                    {name: entries(n) for name in ("q_d", "KP", "KD", "q0")}
                    | {"dq0": {"anyOf": [{"type": "array", **entries(n)}, {"type": "null"}]}}
                ),
            ),
        },
    )
    robot: RobotSpec
    q_d: list[Number] = Field(max_length=6, description="the desired configuration")
    KP: list[Positive] = Field(max_length=6)
    KD: list[Positive] = Field(max_length=6)
    q0: list[Number] = Field(max_length=6)
    dq0: list[Number] | None = Field(default=None, max_length=6)
    duration: float = Field(
        default=5.0, ge=MIN_T, le=20, allow_inf_nan=False, description=f">= {MIN_T:g} [s]"
    )
    samples: Count = Field(default=201, ge=3, le=2001)


class RegulationOut(BaseModel):
    t: list[float]
    q: list[list[float]]
    dq: list[list[float]]
    tau: list[list[float]]
    final_error: float = Field(description="|q(T) - q_d|")


@router.post(
    "/api/robots/pd-gravity", response_model=RegulationOut, summary="PD + gravity compensation, simulated"
)
async def robot_pd_gravity(body: RegulationIn, request: Request) -> RegulationOut:
    d = await _ready(body.robot, request)
    for name in ("q_d", "KP", "KD", "q0", "dq0"):
        if getattr(body, name) is not None and len(getattr(body, name)) != d.n:
            raise RequestError(("body", name), f"must have {d.n} entries, one per joint", "length_error")
    r = await SOLVING.run(
        _solve,
        equilibria.pd_gravity_compensation,
        d,
        body.q_d,
        body.KP,
        body.KD,
        body.q0,
        body.dq0,
        body.duration,
        body.samples,
        time_limit=SOLVE_SECONDS,
    )
    return RegulationOut(
        t=finite("t", r.t),
        q=finite("q", r.q),
        dq=finite("dq", r.dq),
        tau=finite("tau", r.tau),
        final_error=finite("final_error", r.final_error),
    )
