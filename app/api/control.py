"""Closed-loop control on any robot: a law, its gains, a reference, a model error and a disturbance,
simulated (thin route: the engine's app.robots.control.experiment does the work)."""

import contextlib
import json
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.fastjson import FastJSONResponse, checked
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
from app.api.schemas import Count
from app.errors import RequestError
from app.robots.control import experiment
from app.robots.control.laws import gain_matrix
from app.robots.exercises import typed as typed_jobs
from app.robots.exercises.budget import SOLVE_SECONDS
from app.robots.field_error import FieldError
from app.robots.redundancy import simulate as expressions
from app.robots.redundancy.kinematics import chain
from app.services import descriptions
from app.services.models import Intractable, model_of
from app.workers import TimeLimit, shared_pool, within_budget

router = APIRouter(tags=["robots: control"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
GainEntry = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Expression = Annotated[str, Strict(), Field(min_length=1, max_length=200)]
Gain = (
    Annotated[list[GainEntry], Field(min_length=1, max_length=36)]
    | Annotated[
        list[Annotated[list[GainEntry], Field(min_length=1, max_length=36)]],
        Field(min_length=1, max_length=36),
    ]
)
Vector = Annotated[list[Number], Field(min_length=1, max_length=6)]
Component = Literal["x", "y", "z"]
MAX_SAMPLES = 5001


class ControllerIn(BaseModel):
    """The law and its gains (each a diagonal, or a full symmetric positive definite matrix)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    law: Literal[experiment.LAWS] = Field(description=", ".join(experiment.LAWS))  # type: ignore[valid-type]
    Kp: Gain | None = Field(default=None, description="position gain [n] or [n][n] (Cartesian: [m]) [1/s^2]")
    Kd: Gain | None = Field(
        default=None, description="velocity gain [1/s]; passivity, adaptive: on s [N m s/rad]"
    )
    Lambda: Gain | None = Field(default=None, description="passivity, adaptive: s = de + Lambda e [1/s]")
    Gamma: Gain | None = Field(
        default=None, description="adaptive: the estimates' gain [r] or [r][r] (default identity)"
    )
    components: list[Component] | None = Field(
        default=None,
        max_length=3,
        description="computed-torque-cartesian: the tool position's components (one per joint; "
        "default: the plane's two axes for a planar 2-joint robot, x, y, z for 3 joints)",
    )


class ReferenceIn(BaseModel):
    """The reference: joint expressions q(t) or a set point q_d; Cartesian law: x(t) or x_d."""

    model_config = ConfigDict(extra="forbid", strict=True)
    q: Annotated[list[Expression], Field(min_length=1, max_length=6)] | None = Field(
        default=None, description="q_d(t), one expression in t per joint (/api/check grammar) [rad or m]"
    )
    q_d: Vector | None = Field(default=None, description="a constant q_d [rad or m]")
    x: Annotated[list[Expression], Field(min_length=1, max_length=3)] | None = Field(
        default=None, description="computed-torque-cartesian: x_d(t) per component [m]"
    )
    x_d: Annotated[list[Number], Field(min_length=1, max_length=3)] | None = Field(
        default=None, description="computed-torque-cartesian: a constant x_d [m]"
    )


EXAMPLE = {
    "robot": "2R",
    "values": {},
    "q0": [0.1, -0.2],
    "dq0": [0, 0],
    "T": 3.0,
    "controller": {"law": "computed-torque", "Kp": [25, 25], "Kd": [10, 10]},
    "reference": {"q": ["0.5*sin(t)", "0.3*t"]},
    "model_values": {},
    "samples": 301,
}


def _optional(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


def sized(n: int, names: list[str] | None) -> dict:
    """The fields with one entry per joint, for a robot of n joints (JSON Schema)."""
    joints = {"type": "array", **entries(n)}
    model = overrides(names).get("values")
    return {
        "q0": entries(n),
        "dq0": _optional(joints),
        "disturbance": _optional(joints),
        "reference": {"properties": {"q": _optional(joints), "q_d": _optional(joints)}},
        **overrides(names),
        **({"model_values": model} if model is not None else {}),
    }


class ControlSimulateIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={"examples": [EXAMPLE], "anyOf": per_robot(sized, names=True)},
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="the robot's own parameter values (overrides)"
    )
    model_values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None,
        max_length=64,
        description="the controller's model at other values (a model error); default: exact",
    )
    q0: Vector = Field(description="q(0) [rad or m]")
    dq0: Vector | None = Field(default=None, description="dq(0) (default 0) [rad/s or m/s]")
    T: float = Field(ge=1e-3, le=60, allow_inf_nan=False, description="duration (at least 1 ms) [s]")
    samples: Count = Field(default=301, ge=2, le=MAX_SAMPLES, description="output samples over [0, T]")
    controller: ControllerIn
    reference: ReferenceIn
    disturbance: Annotated[list[Number | Expression], Field(min_length=1, max_length=6)] | None = Field(
        default=None,
        description="a torque added at the joints: per joint a constant or an expression in t [N m or N]",
    )


class ErrorDynamicsOut(BaseModel):
    text: str = Field(description="in the /api/check grammar (e = q_d - q, dde its second derivative)")
    latex: str
    holds: bool = Field(description="whether the form holds here (false with a model error)")
    note: str


class ControlSimulateOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    t: list[float] = Field(description="sample instants [s]")
    q: list[list[float]] = Field(description="[rad or m]")
    dq: list[list[float]] = Field(description="[rad/s or m/s]")
    tau: list[list[float]] = Field(description="the law's torque [N m or N]")
    e: list[list[float]] = Field(description="q_d - q (Cartesian law: x_d - x) [rad or m]")
    de: list[list[float]] = Field(description="its rate [rad/s or m/s]")
    q_d: list[list[float]] | None = Field(default=None, description="the reference [rad or m]")
    x: list[list[float]] | None = Field(default=None, description="Cartesian law: the tool's components [m]")
    V: list[float] | None = Field(default=None, description="the law's Lyapunov function [J]")
    s: list[list[float]] | None = Field(default=None, description="passivity, adaptive: de + Lambda e")
    a_hat: list[list[float]] | None = Field(default=None, description="adaptive: the estimates of a")
    a: list[float] | None = Field(default=None, description="adaptive: the robot's true coefficients a")
    tau_d: list[list[float]] | None = Field(default=None, description="the disturbance [N m or N]")
    error_dynamics: ErrorDynamicsOut
    model_error: list[str] = Field(description="the parameter names the controller's model has wrong")


def _fail(loc: tuple, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError(("body", *loc), rule, kind)


def _count(values: list, n: int, loc: tuple) -> list:
    if len(values) != n:
        raise _fail(loc, f"must have {n} entries", "length_error")
    return values


def _length(values: list, n: int, loc: tuple) -> np.ndarray:
    return np.asarray(_count(values, n, loc), dtype=float)


def _gain(value, n: int, name: str) -> np.ndarray | None:
    if value is None:
        return None
    try:
        return gain_matrix(value if isinstance(value[0], float) else [list(r) for r in value], n, name)
    except FieldError as error:
        raise _fail(_loc(error.field), error.rule) from error
    except ValueError:  # ragged rows
        raise _fail(_loc(name), f"must be a diagonal of {n} entries or a {n} x {n} matrix") from None


def _components(c, given: list[str] | None, n: int) -> tuple[str, ...]:
    if given is not None:
        if len(set(given)) != len(given):
            raise _fail(("controller", "components"), "must be distinct")
        return tuple(given)
    if n == 2 and c.plane is not None:
        return tuple("xyz"[k] for k in c.plane)
    if n == 3:
        return ("x", "y", "z")
    raise _fail(
        ("controller", "law"),
        f"Cartesian computed torque needs a square task: the tool position has at most 3 components, "
        f"this robot {n} joints",
    )


_parses = descriptions.Remembered(256)  # a class posts the same few references over and over


async def _parsed(d: robots.Description, requests: dict) -> dict:
    """The typed expressions parsed and differentiated in a worker process (remembered: a repeat
    costs no worker job); 422 naming the field."""
    if not requests:
        return {}
    key = json.dumps([d.key, sorted(requests.items())])
    known = _parses.get(key)
    if known is None:
        known = await _parse(d, requests)
        _parses.put(key, known)
    return known


async def _parse(d: robots.Description, requests: dict) -> dict:
    try:
        answers = await typed_jobs.pool().run(
            within_budget,
            expressions.reference_job,
            (d, list(requests.values())),
            SOLVE_SECONDS,
            None,
            time_limit=SOLVE_SECONDS + KILL_MARGIN,
        )
    except FieldError as error:
        raise _fail(_loc(error.field), error.rule, "expression_error") from error
    except TimeLimit as stopped:
        where = _loc(stopped.partial) if stopped.partial else ()
        raise _fail(where, f"{stopped}; use a simpler expression", "time_limit") from None
    return {key: e for key, (e, _) in zip(requests, answers, strict=True)}


def control_pool():
    """The worker processes of closed-loop simulations: a crowd of them never holds the server's GIL."""
    return shared_pool("control", size=2, queue=16)


async def _model_values(d: robots.Description, values: dict | None, model_values: dict | None) -> None:
    """The controller's values checked as the robot's own are; a refusal names model_values.<name>."""
    if not model_values:
        return
    try:
        at = await descriptions.with_values(d, {**(values or {}), **model_values})
    except robots.DescriptionError as error:
        name = error.field.split(".", 1)[1] if error.field.startswith("values.") else error.field
        raise _fail(("model_values", *_loc(name)), error.rule, "description_error") from error
    with contextlib.suppress(Intractable):
        await model_of(at, loc=("body", "model_values", robots.culprit(d, "links", model_values)))


@router.post(
    "/api/robots/control/simulate",
    response_model=ControlSimulateOut,
    responses={
        503: {"description": "every simulation worker is busy and the queue is full; see Retry-After"}
    },
    summary="A control law closing the loop on any robot",
)
async def control_simulate(body: ControlSimulateIn) -> FastJSONResponse:
    """t, q, dq, tau, e = q_d - q and de under the law, with its Lyapunov function, the adaptive estimates
    and the closed-loop error dynamics, over [0, T] (a model error and a disturbance if given)."""
    d = await description_of(body.robot)
    n = d.n
    law = body.controller.law
    q0 = _length(body.q0, n, ("q0",))
    dq0 = None if body.dq0 is None else _length(body.dq0, n, ("dq0",))
    ref = body.reference
    requests: dict = {}
    q_d = x_d = None
    cartesian = law in experiment.CARTESIAN
    if cartesian:
        if (ref.x is None) == (ref.x_d is None):
            raise _fail(("reference",), "the Cartesian law needs x (expressions in t) or x_d (one of them)")
    elif (ref.q is None) == (ref.q_d is None):
        raise _fail(("reference",), "needs q (expressions in t) or q_d (one of them)")
    elif law in experiment.REGULATION and ref.q is not None:
        raise _fail(("reference", "q"), f"{law} regulates to a set point: give q_d")
    elif ref.q is not None:
        _count(ref.q, n, ("reference", "q"))
        requests["q"] = (list(ref.q), "reference.q")
    else:
        q_d = tuple(_length(ref.q_d, n, ("reference", "q_d")).tolist())
    if body.disturbance is not None:
        _count(body.disturbance, n, ("disturbance",))
        if any(isinstance(v, str) for v in body.disturbance):
            # the constants are set after parsing: only typed text goes through the grammar
            requests["disturbance"] = (
                [v if isinstance(v, str) else "0" for v in body.disturbance],
                "disturbance",
            )
    at = await values_of(d, body.values)
    with contextlib.suppress(Intractable):
        await model_of(at, loc=values_loc(d, body.values))
    await _model_values(d, body.values, body.model_values)
    c = components = None
    if cartesian:
        c = chain(d, body.values)
        components = _components(c, body.controller.components, n)
        m = len(components)
        if m != n:
            raise _fail(
                ("controller", "components"), f"must have {n} components, one per joint (a square task)"
            )
        if ref.x is not None:
            _count(ref.x, m, ("reference", "x"))
            requests["x"] = (list(ref.x), "reference.x")
        else:
            x_d = tuple(_length(ref.x_d, m, ("reference", "x_d")).tolist())
    K = body.controller
    size = m if cartesian else n
    gains = experiment.Gains(
        Kp=_gain(K.Kp, size, "controller.Kp"),
        Kd=_gain(K.Kd, size, "controller.Kd"),
        Lambda=_gain(K.Lambda, n, "controller.Lambda"),
        Gamma=None if K.Gamma is None else _gain(K.Gamma, len(K.Gamma), "controller.Gamma"),
    )
    typed = await _parsed(d, requests)
    x = experiment.Experiment(
        law=law, gains=gains, q0=q0, dq0=dq0, T=body.T, samples=body.samples, components=components or ()
    )
    given = body.disturbance
    request = experiment.Request(
        x,
        q=typed.get("q"),
        q_d=q_d,
        x=typed.get("x"),
        x_d=x_d,
        disturbance=None if given is None else tuple(None if isinstance(v, str) else v for v in given),
        typed_disturbance=typed.get("disturbance"),
    )
    try:
        out = await control_pool().run(
            within_budget,
            experiment.job,
            (d, body.values, body.model_values, request),
            SOLVE_SECONDS,
            None,
            time_limit=SOLVE_SECONDS + KILL_MARGIN,
        )
    except FieldError as error:
        field = "controller" if error.field == "gains" else error.field
        raise _fail(_loc(field), error.rule, "control_error") from error
    except TimeLimit as stopped:
        raise _fail(
            ("T",), f"{stopped}: too long a simulation; shorten T or lower the gains", "time_limit"
        ) from None
    return FastJSONResponse({k: checked(k, v) if isinstance(v, np.ndarray) else v for k, v in out.items()})
