"""A collision-detection answer checked (/api/check with "collision"): the setting, the verdict."""

from dataclasses import replace
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.robots import (
    DescriptionNumber,
    ParameterName,
    RobotSpec,
    _loc,
    description_of,
    values_of,
)
from app.api.schemas import JointNumber
from app.check import MAX_LENGTH, UnknownQuantity, commands
from app.check import collision as answers
from app.check.numeric_answer import judge_number
from app.errors import RequestError
from app.grammar.parser import AnswerSyntaxError
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import chain

WHERE = ("body", "collision")
QUANTITY_NAMES = r"^(r_inf[1-6]|r[1-6]|time_constant[1-6]?|detecting|detection_time[1-6]?)$"
NEVER_WORDS = ("never", "inf", "infinity", "∞")

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Force = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e4, le=1e4)]
Rate = Annotated[float, Strict(), Field(gt=0, le=1e4, allow_inf_nan=False)]
Time = Annotated[float, Strict(), Field(ge=0, le=60, allow_inf_nan=False)]


class ForceOnLinkIn(BaseModel):
    """A constant force on the point at `offset` in frame `link`."""

    model_config = ConfigDict(extra="forbid", strict=True)
    link: JointNumber = Field(description="the frame (1..n) the point is fixed to")
    offset: list[Number] = Field(
        default=[0.0, 0.0, 0.0], min_length=3, max_length=3, description="in frame link [m]"
    )
    force: list[Force] = Field(min_length=3, max_length=3, description="in frame 0 [N]")


class FaultOnJointIn(BaseModel):
    """An actuator fault: `value` lost from joint `joint`'s commanded torque."""

    model_config = ConfigDict(extra="forbid", strict=True)
    joint: JointNumber = Field(description="the joint (1..n)")
    value: Force = Field(description="the torque or force lost [N m or N]")


class CollisionCheckIn(BaseModel):
    """The momentum residual (diagonal gain K_O, exact model) under a constant external torque from t0:
    a force on a link at configuration q, a joint torque, or an actuator fault."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "robot": "2R",
                    "q": [0.3, 0.5],
                    "K_O": [10, 10],
                    "push": {"link": 2, "offset": [-0.5, 0, 0], "force": [0, 5, 0]},
                    "t0": 1.0,
                    "t": 1.2,
                    "threshold": 1.0,
                },
                {"robot": "2R", "K_O": [20, 20], "fault": {"joint": 1, "value": 3}, "t0": 0.5},
            ]
        },
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="the robot's parameter values overridden (name: number)"
    )
    K_O: list[Rate] = Field(
        min_length=1, max_length=6, description="the residual's diagonal gain [1/s], one per joint"
    )
    q: list[Number] | None = Field(
        default=None,
        max_length=6,
        description="with push (required): the configuration where it acts [rad or m]",
    )
    push: ForceOnLinkIn | None = Field(default=None, description="a force on a link (J_k^T F at q)")
    torque: list[Force] | None = Field(
        default=None, max_length=6, description="a joint torque tau_ext [N m or N]"
    )
    fault: FaultOnJointIn | None = Field(
        default=None, description="an actuator fault (tau_ext = -value e_joint)"
    )
    t0: Time = Field(default=0.0, description="when the external torque starts [s]")
    t: Time | None = Field(default=None, description="the instant r(t) is asked at (quantities r1..) [s]")
    threshold: Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)] | None = Field(
        default=None, description="the detection threshold on each |r_j| [N m or N] (detection_time..)"
    )


def _fail(name: str, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError((*WHERE, name), rule, kind)


def _setting(d: robots.Description, body: CollisionCheckIn) -> answers.Setting:
    """The engine's setting of the body (kinematics only: the residual's steady response needs no M)."""
    common = (np.asarray(body.K_O, dtype=float), body.t0, body.t, body.threshold)
    if body.push is not None:
        p = body.push
        setting = answers.push_setting(chain(d), body.q, p.link, p.offset, p.force, *common)
    elif body.fault is not None:
        setting = answers.fault_setting(d.n, body.fault.joint, body.fault.value, *common)
    else:
        setting = answers.torque_setting(body.torque, *common)
    return replace(setting, kinds=d.joint_types)


async def _robot(body: CollisionCheckIn) -> robots.Description:
    try:
        d = await description_of(body.robot)
        return await values_of(d, body.values)
    except RequestError as error:
        raise RequestError((*WHERE, *error.loc[1:]), error.msg, error.kind, error.value) from None


def _validate(body: CollisionCheckIn, n: int) -> None:
    given = [name for name in ("push", "torque", "fault") if getattr(body, name) is not None]
    if len(given) != 1:
        raise _fail(
            "push", "give one of push (a force on a link), torque (a joint torque) or fault", "missing"
        )
    for name in ("K_O", "q", "torque"):
        value = getattr(body, name)
        if value is not None and len(value) != n:
            raise _fail(name, f"must have {n} entries, one per joint")
    if body.push is not None:
        if body.q is None:
            raise _fail("q", "a force on a link needs the configuration where it acts", "missing")
        if body.push.link > n:
            raise RequestError(
                (*WHERE, "push", "link"), f"must be a link of the robot: 1..{n}", "value_error"
            )
    if body.fault is not None and body.fault.joint > n:
        raise RequestError((*WHERE, "fault", "joint"), f"must be a joint of the robot: 1..{n}", "value_error")
    if body.t is not None and body.t < body.t0:
        raise _fail("t", "r(t) is asked after the torque starts: t >= t0")


async def check_collision(body: CollisionCheckIn, quantity: str, answer: str) -> dict:
    """The verdict on `answer` typed for `quantity` of the collision setting (app.check.collision)."""
    d = await _robot(body)
    _validate(body, d.n)
    try:
        s = await SOLVING.run(_setting, d, body, time_limit=SOLVE_SECONDS)
    except FieldError as error:
        raise RequestError((*WHERE, *_loc(error.field)), error.rule, "value_error") from None
    names = answers.quantities(s)
    if quantity not in names:
        raise UnknownQuantity(f"{d.name} with a collision residual", quantity, names)
    if len(answer) > MAX_LENGTH:
        raise AnswerSyntaxError(MAX_LENGTH + 1, "length", f"at most {MAX_LENGTH} characters")
    out = {"robot": d.name, "collision": "momentum-residual", "quantity": quantity}
    typed = answer.strip().lower()
    if quantity == "detecting":
        joints = answers.read_joints(answer, d.n)
        if joints is None:
            raise AnswerSyntaxError(1, "joints", f"type the joints as '1, 3' (each 1..{d.n}) or 'none'")
        verdict = answers.judge_joints(s, joints)
        shown = ", ".join(str(j) for j in sorted(joints)) or "none"
        return {
            **out,
            "decided_by": "numeric",
            "answer_read_as": shown,
            **verdict,
            "feedback_ascii": verdict["feedback"],
        }
    table = answers.numbers(s)
    if answers.never(s, quantity):
        right = typed in NEVER_WORDS
        text = (
            "Right: |tau_ext| does not exceed the threshold there, so the residual only approaches it."
            if right
            else "Not right: |tau_ext| does not exceed the threshold there: the residual never crosses it (answer 'never')."
        )
        verdict = {
            "correct": right,
            "feedback": text,
            "mistakes": [] if right else ["never_crosses"],
            "checks": {},
        }
        return {**out, "decided_by": "numeric", "answer_read_as": typed, **verdict, "feedback_ascii": text}
    meaning, unit, expected, mistakes = table[quantity]
    if typed in NEVER_WORDS:
        text = f"Not right: the residual crosses the threshold, at {expected:.6g} s."
        verdict = {"correct": False, "feedback": text, "mistakes": ["wrong"], "checks": {}}
        return {**out, "decided_by": "numeric", "answer_read_as": typed, **verdict, "feedback_ascii": text}
    read = await commands.read_async(answer)
    family = quantity.rstrip("0123456789")
    scale = max(
        (abs(v[2]) for k, v in table.items() if k.rstrip("0123456789") == family), default=abs(expected)
    )
    verdict = judge_number(read["value"], expected, scale, quantity, unit, mistakes)
    verdict["checks"]["meaning"] = meaning
    return {
        **out,
        "decided_by": "numeric",
        "answer_read_as": read["answer_read_as"],
        **verdict,
        "feedback_ascii": verdict["feedback"],
    }
