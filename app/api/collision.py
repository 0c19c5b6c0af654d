"""Collision detection and isolation on any robot: a push or an actuator fault simulated with the
momentum and energy residuals (a thin route)."""

import contextlib
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field, Strict

from app.api.errors import finite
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
from app.robots.control.collision import LAWS, Controller, collision, default_controller
from app.robots.control.residual import Fault, Push
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.services.models import Intractable, model_of

router = APIRouter(tags=["robots: control"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Force = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e4, le=1e4)]
Gain = Annotated[float, Strict(), Field(gt=0, le=1e4, allow_inf_nan=False)]
ObserverGain = Annotated[float, Strict(), Field(gt=0, le=1000, allow_inf_nan=False)]
Threshold = Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)]
Time = Annotated[float, Strict(), Field(ge=0, le=60, allow_inf_nan=False)]
Vector = Annotated[list[Number], Field(max_length=6)]
Link = JointNumber


class ControllerIn(BaseModel):
    """The law, on the residual's model (model_values)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    law: Literal[LAWS] = Field(  # type: ignore[valid-type]
        default="pd-gravity",
        description="pd-gravity: hold q_d (default q0); computed-torque: track q_d + amplitude sin(frequency t)",
    )
    Kp: list[Gain] | None = Field(default=None, max_length=6, description="diagonal [1/s^2 or N m/rad]")
    Kd: list[Gain] | None = Field(default=None, max_length=6, description="diagonal [1/s or N m s/rad]")
    q_d: Vector | None = Field(default=None, description="the set point or the reference's centre [rad or m]")
    amplitude: Vector | None = Field(
        default=None, description="computed-torque: the sine's amplitude [rad or m]"
    )
    frequency: float = Field(default=1.0, gt=0, le=100, allow_inf_nan=False, description="[rad/s]")


class PushIn(BaseModel):
    """A force on a link: on the point at `offset` in frame `link`, over [t0, t0 + duration)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    link: Link = Field(description="the frame (1..n) the point is fixed to")
    offset: list[Number] = Field(
        default=[0.0, 0.0, 0.0], min_length=3, max_length=3, description="in frame link [m]"
    )
    force: list[Force] = Field(min_length=3, max_length=3, description="in frame 0 [N]")
    t0: Time = Field(description="when it starts [s]")
    duration: float = Field(gt=0, le=60, allow_inf_nan=False, description="how long it lasts [s]")


class FaultIn(BaseModel):
    """An actuator fault: `value` lost from joint `joint`'s commanded torque from t0 on."""

    model_config = ConfigDict(extra="forbid", strict=True)
    joint: Link = Field(description="the joint (1..n)")
    value: Force = Field(description="the torque or force lost [N m or N]")
    t0: Time = Field(default=0.0, description="when it starts [s]")


EXAMPLE = {
    "robot": "3R",
    "q0": [0.4, 0.6, -0.5],
    "T": 1.0,
    "K_O": [30, 30, 30],
    "threshold": [0.5, 0.5, 0.5],
    "force": {"link": 2, "offset": [-0.1, 0, 0], "force": [0, 8, 0], "t0": 0.2, "duration": 0.3},
}


def sized(n: int, names: list[str] | None) -> dict:
    """The fields with one entry per joint, for a robot of n joints (JSON Schema)."""
    joints = {"anyOf": [{"type": "array", **entries(n)}, {"type": "null"}]}
    gains = {"type": "object", "properties": dict.fromkeys(("Kp", "Kd", "q_d", "amplitude"), joints)}
    world = {"type": "object", "properties": {"link": {"maximum": n}}}
    fault = {"type": "object", "properties": {"joint": {"maximum": n}}}
    return {
        "q0": entries(n),
        "dq0": joints,
        "K_O": joints,
        "threshold": joints,
        "controller": gains,
        "force": {"anyOf": [world, {"type": "null"}]},
        "fault": {"anyOf": [fault, {"type": "null"}]},
    } | overrides(names)


class CollisionIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={"examples": [EXAMPLE], "anyOf": per_robot(sized, names=True)},
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="the robot's true values (overrides)"
    )
    model_values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None,
        max_length=64,
        description="the values the controller and the residuals believe, over `values` (a model error)",
    )
    q0: Vector = Field(description="q(0) [rad or m]")
    dq0: Vector | None = Field(default=None, description="dq(0) (default at rest) [rad/s or m/s]")
    T: float = Field(ge=1e-3, le=20, allow_inf_nan=False, description="duration (at least 1 ms) [s]")
    samples: Count = Field(default=501, ge=2, le=4001)
    controller: ControllerIn = Field(default_factory=ControllerIn)
    K_O: list[ObserverGain] | None = Field(
        default=None,
        max_length=6,
        description="the momentum residual's diagonal gain (default 20 each) [1/s]",
    )
    k_E: ObserverGain = Field(default=20.0, description="the energy residual's gain [1/s]")
    threshold: list[Threshold] | None = Field(
        default=None, max_length=6, description="per residual component (default 1 each) [N m or N]"
    )
    energy_threshold: Threshold = Field(default=1.0, description="on |sigma| [W]")
    force: PushIn | None = Field(default=None, description="a push on a link")
    fault: FaultIn | None = Field(default=None, description="an actuator fault")


class DetectionOut(BaseModel):
    time: float | None = Field(
        description="the first crossing of any |r_j| over its threshold [s] (none: null)"
    )
    first: list[float | None] = Field(description="per joint, its residual's first crossing [s]")
    energy: float | None = Field(description="the energy residual's first crossing [s]")


class IsolationOut(BaseModel):
    detected: list[int] = Field(description="the joints (1-based) whose residual crossed its threshold")
    link_at_least: int | None = Field(
        description="the collision is on this link or one further out (a force on link k moves no r_j, j > k)"
    )
    visible: list[int] | None = Field(
        default=None,
        description="a push: the joints its J^T F reaches where it starts (the others cannot see it)",
    )
    verdict: str


class CollisionOut(BaseModel):
    t: list[float] = Field(description="[s]")
    q: list[list[float]] = Field(description="[rad or m]")
    dq: list[list[float]] = Field(description="[rad/s or m/s]")
    tau: list[list[float]] = Field(description="the commanded torque [N m or N]")
    tau_ext: list[list[float]] = Field(
        description="the world's torque: J^T F of the push, or -u_f [N m or N]"
    )
    r: list[list[float]] = Field(description="the momentum residual [N m or N]")
    sigma: list[float] = Field(description="the energy residual [W]")
    threshold: list[float] = Field(description="per residual component [N m or N]")
    detection: DetectionOut
    isolation: IsolationOut


def _fail(loc: tuple, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError(("body", *loc), rule, kind)


def _length(loc: tuple, values, n: int) -> np.ndarray | None:
    if values is None:
        return None
    if len(values) != n:
        raise _fail(loc, f"must have {n} entries, one per joint", "length_error")
    return np.asarray(values, dtype=float)


def _controller(body: CollisionIn, n: int) -> Controller:
    c = body.controller
    amplitude = _length(("controller", "amplitude"), c.amplitude, n)
    if amplitude is not None and c.law != "computed-torque":
        raise _fail(("controller", "amplitude"), "only computed-torque tracks a moving reference")
    return default_controller(
        c.law,
        n,
        Kp=_length(("controller", "Kp"), c.Kp, n),
        Kd=_length(("controller", "Kd"), c.Kd, n),
        q_d=_length(("controller", "q_d"), c.q_d, n),
        amplitude=amplitude,
        frequency=c.frequency,
    )


def _world(body: CollisionIn, n: int) -> tuple[Push | None, Fault | None]:
    if body.force is not None and body.fault is not None:
        raise _fail(("fault",), "one of force and fault at a time")
    push = fault = None
    if body.force is not None:
        f = body.force
        if f.link > n:
            raise _fail(("force", "link"), f"must be a frame 1..{n}")
        if f.t0 >= body.T:
            raise _fail(("force", "t0"), f"must be before T = {body.T:g} s")
        push = Push(f.link, np.array(f.offset), np.array(f.force), f.t0, f.duration)
    if body.fault is not None:
        u = body.fault
        if u.joint > n:
            raise _fail(("fault", "joint"), f"must be a joint 1..{n}")
        if u.t0 >= body.T:
            raise _fail(("fault", "t0"), f"must be before T = {body.T:g} s")
        fault = Fault(u.joint, u.value, u.t0)
    return push, fault


def _verdict(detected: list[int], at_least: int | None, n: int, fault: bool) -> str:
    if at_least is None:
        return "no residual crossed its threshold: nothing detected"
    joints = ", ".join(str(j) for j in detected)
    if fault:  # an actuator's lost torque enters its own joint's momentum only
        return f"detected on joints {joints}: a fault of the actuator(s) of joint(s) {joints}"
    beyond = f"link {at_least}" if at_least == n else f"link {at_least} or beyond (links {at_least}..{n})"
    return f"detected on joints {joints}: the contact is on {beyond}"


def _solve(fn, *args):
    """Run a solve, turning the engine's refusals into 422s that name the field."""
    try:
        return fn(*args)
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "task_error") from error
    except np.linalg.LinAlgError as error:
        raise RequestError(("body", "q0"), f"singular request: {error}", "singular") from error
    except (ArithmeticError, ValueError) as error:
        raise RequestError(
            ("body",), f"no finite solution for these numbers: {error}", "no_solution"
        ) from error


def _gains_field(error: RequestError, K_O: np.ndarray, body: CollisionIn) -> RequestError:
    """The integrator blames "gains": the observer's when it is the fastest, else the controller's."""
    if error.loc != ("body", "gains"):
        return error
    where = (
        ("body", "K_O") if K_O.max() >= max(body.controller.Kp or [0.0]) ** 0.5 else ("body", "controller")
    )
    return RequestError(where, error.msg, error.kind)


@router.post(
    "/api/robots/collision/simulate",
    response_model=CollisionOut,
    summary="A push or an actuator fault detected and isolated by the momentum residual",
)
async def collision_simulate(body: CollisionIn) -> dict:
    """r(t) = K_O (p - p(0) - integral (tau + C^T dq - g + r)) and the energy residual along the closed
    loop, their first threshold crossings and the link the contact must be on or beyond."""
    d = await description_of(body.robot)
    n = d.n
    q0 = _length(("q0",), body.q0, n)
    dq0 = _length(("dq0",), body.dq0, n)
    K_O = _length(("K_O",), body.K_O, n)
    K_O = np.full(n, 20.0) if K_O is None else K_O
    thresholds = _length(("threshold",), body.threshold, n)
    thresholds = np.ones(n) if thresholds is None else thresholds
    controller = _controller(body, n)
    push, fault = _world(body, n)
    model_overrides = {**(body.values or {}), **(body.model_values or {})} if body.model_values else None
    for overrides_, field in ((body.values, "values"), (model_overrides, "model_values")):
        try:
            at = await values_of(d, overrides_)
        except RequestError as error:
            raise RequestError(("body", field, *error.loc[2:]), error.msg, error.kind) from error
        with contextlib.suppress(Intractable):
            loc = values_loc(d, overrides_)
            await model_of(at, loc=(loc[0], field, *loc[2:]) if overrides_ else loc)
    try:
        out = await SOLVING.run(
            _solve,
            collision,
            d,
            body.values,
            body.model_values,
            q0,
            dq0,
            body.T,
            body.samples,
            controller,
            K_O,
            body.k_E,
            thresholds,
            body.energy_threshold,
            push,
            fault,
            time_limit=SOLVE_SECONDS,
        )
    except RequestError as error:
        raise _gains_field(error, K_O, body) from error
    found = out.detection
    detected = list(found.detected)
    return {
        "t": finite("t", out.t),
        "q": finite("q", out.q),
        "dq": finite("dq", out.dq),
        "tau": finite("tau", out.tau),
        "tau_ext": finite("tau_ext", out.tau_ext),
        "r": finite("r", out.r),
        "sigma": finite("sigma", out.sigma),
        "threshold": thresholds.tolist(),
        "detection": {"time": found.time, "first": list(found.first), "energy": found.energy},
        "isolation": {
            "detected": detected,
            "link_at_least": found.link_at_least,
            "visible": None if out.visible is None else list(out.visible),
            "verdict": _verdict(detected, found.link_at_least, n, fault is not None),
        },
    }
