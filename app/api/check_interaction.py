"""An interaction-control answer checked (/api/check with "interaction"): the task, the verdict."""

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.robots import DescriptionNumber, ParameterName, RobotSpec, _loc, description_of, values_of
from app.check import MAX_LENGTH, UnknownQuantity, commands
from app.check import interaction as answers
from app.check.numeric_answer import judge_number
from app.errors import RequestError
from app.grammar.parser import AnswerSyntaxError
from app.robots.control import constraints as hybrid_control
from app.robots.control import interaction as control
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError

WHERE = ("body", "interaction")
QUANTITY_NAMES = r"^(f|penetration|rest_[xyz]|natural|artificial|f_n|v_t[12])$"

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Positive = Annotated[float, Strict(), Field(gt=0, le=1e7, allow_inf_nan=False)]
Position = Annotated[list[Number], Field(min_length=1, max_length=3)]
Diagonal = Annotated[list[Positive], Field(min_length=1, max_length=3)]
Matrix = Annotated[
    Diagonal
    | Annotated[list[Annotated[list[Number], Field(min_length=1, max_length=3)]], Field(max_length=3)],
    Field(
        description="a diagonal (one entry per tool component) or a full symmetric positive definite matrix"
    ),
]
Component = Literal["x", "y", "z"]


class WallIn(BaseModel):
    """A compliant plane pushing the tool out along `normal` with K_e times the penetration."""

    model_config = ConfigDict(extra="forbid", strict=True)
    point: Position = Field(description="a point of the plane, one entry per tool component [m]")
    normal: Position = Field(description="its normal, out of the wall toward the robot")
    stiffness: Positive = Field(description="K_e [N/m]")


class SurfaceIn(BaseModel):
    """A rigid frictionless surface the tool slides on."""

    model_config = ConfigDict(extra="forbid", strict=True)
    point: Position | None = Field(default=None, description="a point of it [m] (default the origin)")
    normal: Position = Field(description="its normal, out of the surface toward the robot")


class InteractionCheckIn(BaseModel):
    """Interaction control on a robot's tool: impedance (or admittance) against a compliant wall, the
    seed's 1-D contact law, or a hybrid force/velocity task on a rigid frictionless surface."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "kind": "contact",
                    "robot": "rp-2024-09-19",
                    "K_d": 500,
                    "F_d": 5,
                    "x_E": [0.6, -0.3],
                    "wall": {"point": [0.6, -0.3], "normal": [-1, 0], "stiffness": 2000},
                },
                {
                    "kind": "impedance",
                    "robot": "2R",
                    "K_d": [500, 500],
                    "x_d": [0.65, 0.3],
                    "wall": {"point": [0.6, 0], "normal": [-1, 0], "stiffness": 2000},
                },
                {"kind": "hybrid", "robot": "2R", "surface": {"normal": [0, 1]}, "F_n": 15, "v_t": [0.1]},
            ]
        },
    )
    kind: Literal["impedance", "admittance", "contact", "hybrid"] = Field(
        description="impedance: K_d (x - x_d) = F + F_d at rest (force 'measured'), or = F_d ('desired'); "
        "admittance: at rest as measured impedance; contact: the seed's M_d x'' + D_d x' + K_d (x - x_E) = F_d "
        "along the wall's normal (F_d > 0 the force to apply); hybrid: the tool on a rigid frictionless surface "
        "pressing with F_n and sliding at v_t"
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    task: Annotated[list[Component], Field(min_length=1, max_length=3)] | None = Field(
        default=None, description="the tool's components of the task (default: all the robot moves)"
    )
    K_d: Matrix | Positive | None = Field(
        default=None, description="the target's stiffness [N/m] (contact: a number, along the normal)"
    )
    x_d: Position | None = Field(default=None, description="impedance: the target's rest point [m]")
    F_d: Position | Positive | None = Field(
        default=None,
        description="impedance: the target's force [N] (default 0); contact: the force to apply (a number > 0)",
    )
    force: Literal["measured", "desired"] = Field(
        default="measured", description="impedance: the measured force fed back, or F_d in its place"
    )
    x_E: Position | None = Field(default=None, description="contact: the rest point along the wall [m]")
    wall: WallIn | None = Field(
        default=None, description="impedance, admittance, contact: the compliant wall"
    )
    surface: SurfaceIn | None = Field(default=None, description="hybrid: the rigid surface")
    F_n: Positive | None = Field(default=None, description="hybrid: the pressing force [N]")
    v_t: Annotated[list[Number], Field(max_length=2)] | None = Field(
        default=None, description="hybrid: the velocity along each tangent [m/s] (default 0)"
    )


def _fail(name: str, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError((*WHERE, name), rule, kind)


def _needs(body: InteractionCheckIn, *names: str) -> None:
    for name in names:
        if getattr(body, name) is None:
            raise _fail(name, f"the {body.kind} kind needs {name}", "missing")
    kept = {"kind", "robot", "values", "task", *names, *OPTIONAL[body.kind]}
    for name in InteractionCheckIn.model_fields:
        if name not in kept and getattr(body, name) is not None and name != "force":
            raise _fail(name, f"{name} is not a field of the {body.kind} kind")


NEEDED = {
    "impedance": ("K_d", "x_d", "wall"),
    "admittance": ("K_d", "x_d", "wall"),
    "contact": ("K_d", "F_d", "x_E", "wall"),
    "hybrid": ("surface", "F_n"),
}
OPTIONAL = {"impedance": ("F_d",), "admittance": ("F_d",), "contact": (), "hybrid": ("v_t",)}


def _matrix(value, m: int, name: str) -> np.ndarray:
    if not isinstance(value, list):
        raise FieldError(name, f"a diagonal of {m} entries or a {m} x {m} matrix")
    return control.gain_matrix(value, m, name)


def _subject(d: robots.Description, body: InteractionCheckIn):
    """The engine's contact or hybrid task of the body (kinematics and the rest equations only)."""
    space = control.tool_space(d, None, body.task)
    m, names = space.m, space.names
    if body.kind == "hybrid":
        assert body.surface is not None and body.F_n is not None
        point = [0.0] * m if body.surface.point is None else body.surface.point
        s = hybrid_control.surface(point, body.surface.normal, m)
        v_t = np.zeros(m - 1) if body.v_t is None else np.asarray(body.v_t, dtype=float)
        if v_t.shape != (m - 1,):
            raise FieldError("v_t", f"must have {m - 1} entries, one per tangent direction of the surface")
        return answers.Task(s, body.F_n, v_t, names)
    assert body.wall is not None
    w = control.wall(body.wall.point, body.wall.normal, body.wall.stiffness, 0.0, m, "wall")
    if body.kind == "contact":
        if isinstance(body.K_d, list) or body.K_d is None:
            raise FieldError("K_d", "the contact law's stiffness along the normal: a number [N/m]")
        if isinstance(body.F_d, list) or body.F_d is None:
            raise FieldError("F_d", "the force to apply: a number > 0 [N]")
        x_E = control.vector(body.x_E, m, "x_E")
        target = control.contact_target(
            w.normal, 1.0, 1.0, float(body.K_d), float(body.F_d), 1.0, 1.0, x_E, m
        )
    else:
        F_d = body.F_d
        if F_d is not None and not isinstance(F_d, list):
            raise FieldError("F_d", f"the target's force: a vector of {m} entries [N]")
        force = "measured" if body.kind == "admittance" else body.force
        eye = np.eye(m)
        target = control.impedance(eye, eye, _matrix(body.K_d, m, "K_d"), body.x_d, F_d, m, force)
    return answers.Contact(target, w, names)


async def check_interaction(body: InteractionCheckIn, quantity: str, answer: str) -> dict:
    """The verdict on `answer` typed for `quantity` of the interaction task (app.check.interaction)."""
    try:
        d = await values_of(await description_of(body.robot), body.values)
    except RequestError as error:
        raise RequestError((*WHERE, *error.loc[1:]), error.msg, error.kind, error.value) from None
    _needs(body, *NEEDED[body.kind])
    if body.kind != "impedance" and body.force != "measured":
        raise _fail("force", "force is a field of the impedance kind")
    try:
        subject = await SOLVING.run(_subject, d, body, time_limit=SOLVE_SECONDS)
    except FieldError as error:
        field = "robot" if error.field == "robot" else error.field
        raise RequestError((*WHERE, *_loc(field)), error.rule, "value_error") from None
    if len(answer) > MAX_LENGTH:
        raise AnswerSyntaxError(MAX_LENGTH + 1, "length", f"at most {MAX_LENGTH} characters")
    hybrid = isinstance(subject, answers.Task)
    table = answers.hybrid_numbers(subject) if hybrid else answers.contact_numbers(subject)
    names = [*table] + (["natural", "artificial"] if hybrid else [])
    if quantity not in names:
        raise UnknownQuantity(f"{d.name} under {body.kind}", quantity, names)
    out = {"robot": d.name, "interaction": body.kind, "quantity": quantity, "decided_by": "numeric"}
    if quantity in ("natural", "artificial"):
        items = answers.read_constraints(answer)
        if items is None:
            raise AnswerSyntaxError(
                1,
                "constraints",
                "type the constraints as 'v_n = 0, f_t = 0' (v_ or f_ and a direction: x, y, z, n, t)",
            )
        verdict = answers.judge_constraints(subject, quantity, items)
        read_as = ", ".join(
            f"{i.quantity[0]}_{i.direction}" + ("" if i.value is None else f" = {i.value:g}") for i in items
        )
        return {**out, "answer_read_as": read_as, **verdict, "feedback_ascii": verdict["feedback"]}
    meaning, unit, expected, mistakes = table[quantity]
    read = await commands.read_async(answer)
    family = quantity.rstrip("0123456789xyz").rstrip("_")
    scale = max((abs(v[2]) for k, v in table.items() if k.startswith(family)), default=abs(expected))
    verdict = judge_number(read["value"], expected, scale, quantity, unit, mistakes)
    verdict["checks"]["meaning"] = meaning
    return {**out, "answer_read_as": read["answer_read_as"], **verdict, "feedback_ascii": verdict["feedback"]}
