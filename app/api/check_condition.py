"""A gain condition's quantity checked (/api/check with "condition"): the robot, its alpha, the verdict."""

import asyncio
import contextlib
import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from app import robots
from app.api.control_regulation import Diagonal, Ranges, Vector
from app.api.robots import (
    DescriptionNumber,
    ParameterName,
    RobotSpec,
    _loc,
    description_of,
    entries,
    per_robot,
    values_loc,
    values_of,
)
from app.check import UnknownQuantity, commands
from app.check import gain_condition as conditions
from app.errors import RequestError
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.services.models import Intractable, model_of

WHERE = ("body", "condition")
QUANTITY_NAMES = r"^(alpha|alpha_bound|K_min|Kp_min[1-6]?|gamma_min)$"  # gain_condition.quantities


def _sized(n: int, _names: list[str] | None) -> dict:
    """One entry per joint (JSON Schema). A preset's own parameter names are left unstated: with them
    the schema of /api/check grows past what a generator can canonicalize; a wrong name is refused
    naming condition.values."""
    joints = {"anyOf": [{"type": "array", **entries(n)}, {"type": "null"}]}
    return {"q_d": joints, "K": joints, "Kp": joints, "ranges": joints}


class ConditionIn(BaseModel):
    """A gain condition of regulation under gravity on a robot: its kind and what the kind needs."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {"kind": "pd-constant-gravity", "robot": "2R", "q_d": [0.3, 0.5]},
                {"kind": "elastic-joints-pd", "robot": "2R", "K": [500, 500]},
                {"kind": "pd-iterative-gravity", "robot": "2R", "gamma": 2, "Kp": [150, 150]},
            ],
            "anyOf": per_robot(_sized),
        },
    )
    kind: Literal["pd-constant-gravity", "elastic-joints-pd", "pd-iterative-gravity"] = Field(
        description="pd-constant-gravity: τ = Kp (q_d − q) − Kd q̇ + g(q_d), condition λ_min(Kp) > α; "
        "elastic-joints-pd: u = Kp (θ_d − θ) − Kd θ̇ + g(q_d), condition λ_min([[K, −K], [−K, K + Kp]]) > α; "
        "pd-iterative-gravity: τ = γ Kp (q_d − q) − Kd q̇ + u_(i−1), u_i = g(q_i) learned at each steady "
        "state, the course's conditions (a) λ_min(Kp) > α and (b) γ ≥ 2 (the contraction proof's "
        "γ λ_min(Kp) > 2α is named when typed) (α bounds ‖∂g/∂q (q)‖₂ at every q)"
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="the robot's parameter values overridden (name: number)"
    )
    q_d: Vector | None = Field(
        default=None,
        description="the set point [rad or m]: the conditions hold for every q_d; given, ‖∂g/∂q (q_d)‖₂ "
        "typed for α is named as a bound at one configuration",
    )
    K: Diagonal | None = Field(
        default=None,
        description="elastic-joints-pd (required): the joints' stiffness, diagonal [N m/rad or N/m]",
    )
    gamma: float | None = Field(
        default=None,
        gt=0,
        le=1e3,
        allow_inf_nan=False,
        description="pd-iterative-gravity: the learning scheme's γ, where known (its Kp condition's proof form "
        "2α/γ is then named, and γ < 2 noted)",
    )
    Kp: Diagonal | None = Field(
        default=None,
        description="pd-iterative-gravity: the gain Kp, diagonal [N m/rad or N/m], where known (γ's proof form "
        "2α/λ_min(Kp) is then named)",
    )
    gravity: bool = Field(
        default=True, description="elastic-joints-pd: false for a robot without gravity (α = 0, any Kp > 0)"
    )
    ranges: Ranges | None = Field(
        default=None,
        description="per joint [lo, hi] (rad or m) where α bounds ‖∂g/∂q‖₂, null for the whole turn; a sliding "
        "joint ∂g/∂q depends on needs its range",
    )


def _length(name: str, values, n: int) -> None:
    if values is not None and len(values) != n:
        raise RequestError((*WHERE, name), f"must have {n} entries, one per joint", "value_error")


def _located(error: RequestError) -> RequestError:
    """The robot's refusal, located inside the condition field."""
    return RequestError((*WHERE, *error.loc[1:]), error.msg, error.kind, error.value)


async def _robot(body: ConditionIn) -> robots.Description:
    """The robot at the condition's values, derived where it can be (alpha is then proven)."""
    try:
        d = await description_of(body.robot)
        at = await values_of(d, body.values)
        with contextlib.suppress(Intractable):
            await model_of(at, loc=values_loc(d, body.values))
    except RequestError as error:
        raise _located(error) from None
    await asyncio.to_thread(robots.dynamics, at)
    return at


def _facts(d: robots.Description, ranges, q_d, gravity: bool) -> conditions.Facts:
    try:
        return conditions.facts(d, ranges, q_d, gravity)
    except FieldError as error:
        raise RequestError((*WHERE, *_loc(error.field)), error.rule, "value_error") from error
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as error:
        raise RequestError(WHERE, f"no finite bound for these numbers: {error}", "no_solution") from error


async def check_condition(body: ConditionIn, quantity: str, answer: str) -> dict:
    """The verdict on `answer` typed for `quantity` of the condition (app.check.gain_condition)."""
    d = await _robot(body)
    n = d.n
    for name in ("q_d", "K", "Kp", "ranges"):
        _length(name, getattr(body, name), n)
    if body.kind != "pd-iterative-gravity":
        for name in ("gamma", "Kp"):
            if getattr(body, name) is not None:
                raise RequestError((*WHERE, name), f"{name} is for pd-iterative-gravity only", "value_error")
    if body.kind == "elastic-joints-pd" and body.K is None:
        raise RequestError(
            (*WHERE, "K"), "the joints' stiffness is required for elastic-joints-pd", "missing"
        )
    if body.kind != "elastic-joints-pd":
        if body.K is not None:
            raise RequestError(
                (*WHERE, "K"), "the joints' stiffness is for elastic-joints-pd only", "value_error"
            )
        if not body.gravity:
            raise RequestError(
                (*WHERE, "gravity"),
                f"{body.kind} compensates gravity: it needs gravity",
                "value_error",
            )
    names = conditions.quantities(body.kind, n)
    if quantity not in names:
        raise UnknownQuantity(f"{d.name} under {body.kind}", quantity, names)
    ranges = None if body.ranges is None else [None if r is None else (r[0], r[1]) for r in body.ranges]
    key = conditions.facts_key(robots.values_key(d), ranges, body.q_d, body.gravity)
    found = conditions.remembered(key)
    if found is None:
        found = await SOLVING.run(_facts, d, ranges, body.q_d, body.gravity, time_limit=SOLVE_SECONDS)
        conditions.remember(key, found)
    K = None if body.K is None else np.asarray(body.K, dtype=float)
    lam = None if body.Kp is None else float(min(body.Kp))  # a diagonal's smallest eigenvalue
    asked = conditions.asked(body.kind, quantity, found, K, body.gamma, lam)
    if not math.isfinite(asked.threshold(found.found)):
        raise RequestError(
            (*WHERE, "K"),
            f"no Kp meets the condition: every joint's stiffness must exceed α = {found.found:.4g} {found.unit}",
            "no_solution",
        )
    values = {s.name: float(v) for s, v in d.numeric_values().items()}
    inequality = not quantity.startswith("alpha")
    if inequality:
        values.setdefault("alpha", found.found)  # a parameter of that name keeps it
        if K is not None:
            values |= {f"K{i + 1}": float(k) for i, k in enumerate(K) if f"K{i + 1}" not in values}
        if body.gamma is not None:
            values.setdefault("gamma", body.gamma)
        if lam is not None:
            values |= {conditions.LAMBDA_NAME: lam} | ({} if "kp" in values else {"kp": lam})
    pattern = f"(?:{asked.gain})|{quantity}"
    read = await commands.read_async(answer, conditions.read_answer, pattern, values, inequality)
    verdict = conditions.judge(quantity, found, asked, read)
    return {"robot": d.name, "condition": body.kind, "quantity": quantity, **verdict}
