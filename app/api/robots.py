"""Any robot as a DH table (docs/api.md, "Robots"): presets, the symbolic model, dynamics at a state."""

import asyncio
import json
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Request, Response
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Strict, Tag, TypeAdapter, model_validator

from app import robots
from app.api.errors import finite
from app.errors import RequestError
from app.robots.newton_euler import NewtonEuler
from app.services import descriptions
from app.services.models import Intractable, client_of, intractable, model_of
from app.steps import latex, text
from app.workers import shared_pool

router = APIRouter(tags=["robots"])

_SMALLEST = robots.description.MIN_MAGNITUDE
# A number in a description: 0, or between MIN_MAGNITUDE and 1e6 in size (exact arithmetic stays small).
DESCRIPTION_NUMBER = {"anyOf": [{"const": 0}, {"minimum": _SMALLEST}, {"maximum": -_SMALLEST}]}
DescriptionNumber = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6, json_schema_extra=DESCRIPTION_NUMBER)
]
Expression = Annotated[
    str, Strict(), Field(min_length=1, max_length=robots.description.MAX_EXPRESSION_LENGTH)
]
Entry = Annotated[
    DescriptionNumber | Expression,
    Field(description="a number, or an expression in the /api/check grammar over the parameter names and pi"),
]
# The schema states mass >= 1e-9; the description's own check enforces it, so a refusal names the cell
# as every other rule is (links[1].mass: must be > 0), not as a branch of pydantic's union.
Mass = Annotated[
    Annotated[
        float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6, json_schema_extra={"minimum": _SMALLEST})
    ]
    | Expression,
    Field(description="a number or an expression; > 0 at the given values [kg]"),
]
Vector3 = Annotated[list[Entry], Field(min_length=3, max_length=3)]
Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
PresetName = Literal[tuple(robots.PRESETS)]  # type: ignore[valid-type]
# A parameter name: letters, digits and _, not a joint variable (q1, dq1, ddq1) nor a name the grammar reserves.
PARAMETER_NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_]*$"
PARAMETER_NAME = {
    "pattern": PARAMETER_NAME_PATTERN,
    "not": {"anyOf": [{"pattern": r"^(dd|d)?q[0-9]+$"}, {"enum": sorted(robots.description.RESERVED_NAMES)}]},
}
ParameterName = Annotated[
    str, Field(max_length=robots.description.MAX_NAME_LENGTH, json_schema_extra=PARAMETER_NAME)
]


MAX_MODEL_JOINTS = robots.description.MAX_JOINTS  # a symbolic model is offered for any joint count it costs


def joint_count(name: str) -> int:
    """The number of joints of a preset."""
    return len(robots.preset(name)["joints"])


def description_with_joints(n: int) -> dict:
    """JSON Schema of a description with n DH rows and n links."""
    rows = {"minItems": n, "maxItems": n}
    return {"type": "object", "properties": {"joints": rows, "links": rows}}


def per_robot(fields, max_joints: int = robots.description.MAX_JOINTS, names: bool = False) -> list[dict]:
    """Rules that tie other fields to the robot, as JSON Schema alternatives: one per joint count n.

    `fields(n, names)` gives the other fields' schema (a dict, or a list of alternatives) for a robot of
    n joints. With `names`, each preset has its own alternative and `names` lists its parameter names
    (None for a description: its names are its own); else the presets of n joints share one.
    """
    robots_and_shapes = []
    for n in range(1, max_joints + 1):
        presets = [name for name in robots.PRESETS if joint_count(name) == n]
        if names:
            robots_and_shapes += [({"const": name}, fields(n, preset_names(name))) for name in presets]
            robots_and_shapes.append((description_with_joints(n), fields(n, None)))
        elif presets:
            robots_and_shapes.append(
                ({"anyOf": [{"enum": presets}, description_with_joints(n)]}, fields(n, None))
            )
        else:
            robots_and_shapes.append((description_with_joints(n), fields(n, None)))
    branches = []
    for robot, shapes in robots_and_shapes:
        for shape in shapes if isinstance(shapes, list) else [shapes]:
            branches.append({"properties": {"robot": robot, **shape}})
    return branches


def preset_names(name: str) -> list[str]:
    """The parameter names of a preset."""
    return sorted(robots.preset(name)["parameters"])


def entries(n: int) -> dict:
    """An array of exactly n entries (one per joint)."""
    return {"minItems": n, "maxItems": n}


class JointIn(BaseModel):
    """One standard DH row: A = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    type: Literal["R", "P"] = Field(description="R: q adds to theta; P: q adds to d")
    alpha: Entry = 0.0
    a: Entry = 0.0
    d: Entry = 0.0
    theta: Entry = 0.0


class InertiaIn(BaseModel):
    """Inertia tensor about the centre of mass, in the link's frame (missing components are 0) [kg m^2]."""

    model_config = ConfigDict(extra="forbid", strict=True)
    xx: Entry = 0.0
    yy: Entry = 0.0
    zz: Entry = 0.0
    xy: Entry = 0.0
    xz: Entry = 0.0
    yz: Entry = 0.0


class LinkIn(BaseModel):
    """The link moved by one joint; com and inertia in that joint's frame (the frame at the end of its row)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    mass: Mass
    com: Vector3 = Field(default=[0.0, 0.0, 0.0], description="centre of mass in the link's frame [m]")
    inertia: InertiaIn = Field(default_factory=InertiaIn)


class FrictionIn(BaseModel):
    """One joint's friction, tau_f = viscous dq + coulomb sign(dq); each >= 0 at the given values
    [N m s/rad and N m at a revolute joint, N s/m and N at a prismatic one]."""

    model_config = ConfigDict(extra="forbid", strict=True)
    viscous: Entry = 0.0
    coulomb: Entry = 0.0


class PayloadIn(BaseModel):
    """A point mass carried by a link, folded into it (mass added, centre of mass and inertia moved)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    link: int = Field(ge=1, le=robots.description.MAX_JOINTS, description="the link that carries it, 1..n")
    mass: Entry = Field(description="a number or an expression; >= 0 at the given values [kg]")
    at: Vector3 = Field(default=[0.0, 0.0, 0.0], description="its place in the link's frame [m]")


class BaseIn(BaseModel):
    """Frame 0 in the world frame: p_world = R p_0 + translation, so positions, Jacobians and gravity are the world's."""

    model_config = ConfigDict(extra="forbid", strict=True)
    rotation: (
        Vector3
        | Annotated[
            list[Annotated[list[Number], Field(min_length=3, max_length=3)]],
            Field(min_length=3, max_length=3),
        ]
    ) = Field(
        default=[0.0, 0.0, 0.0],
        description="roll, pitch, yaw [rad] (R = Rot_z(yaw) Rot_y(pitch) Rot_x(roll)), or R's 3 rows of numbers",
    )
    translation: Vector3 = Field(
        default=[0.0, 0.0, 0.0], description="frame 0's origin in the world frame [m]"
    )


class DescriptionIn(BaseModel):
    """A robot description: DH joints, links with mass, centre of mass and inertia, gravity, tool, parameters."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [robots.preset("2R")],
            "anyOf": [  # one link per joint
                {"properties": description_with_joints(n)["properties"]}
                for n in range(1, robots.description.MAX_JOINTS + 1)
            ],
        },
    )
    name: str = Field(default="robot", max_length=200)
    description: str | None = Field(default=None, max_length=300)
    joints: list[JointIn] = Field(min_length=1, max_length=robots.description.MAX_JOINTS)
    links: list[LinkIn] = Field(min_length=1, max_length=robots.description.MAX_JOINTS)
    gravity: Vector3 = Field(
        default=[0.0, 0.0, 0.0],
        description="gravity acceleration in frame 0 (the world frame with a base) [m/s^2]",
    )
    tool: Vector3 = Field(default=[0.0, 0.0, 0.0], description="end-effector point in the last frame [m]")
    parameters: dict[ParameterName, DescriptionNumber] = Field(
        default_factory=dict, max_length=64, description="a value for every name used (SI units)"
    )
    friction: list[FrictionIn] | None = Field(
        default=None,
        max_length=robots.description.MAX_JOINTS,
        description="per joint, viscous and Coulomb friction: a term of the model (one entry per joint)",
    )
    payloads: list[PayloadIn] | None = Field(
        default=None, max_length=12, description="point masses on links (loads, motors), folded into them"
    )
    base: BaseIn | None = Field(default=None, description="a fixed transform from the world frame to frame 0")
    coordinates: Literal["relative", "absolute"] = Field(
        default="relative",
        description="q_i as joint i's DH variable (relative), or, for a planar revolute arm, as link i's "
        "angle to the base (absolute: q1 + ... + qi in DH terms), in which M, c, g, Y are derived and checked",
    )


def _spec_kind(value: object) -> str:
    return "preset" if isinstance(value, str) else "description"


RobotSpec = Annotated[
    Annotated[PresetName, Tag("preset")] | Annotated[DescriptionIn, Tag("description")],
    Discriminator(_spec_kind),
    Field(description="a preset name (GET /api/robots/presets) or a description", examples=["3R"]),
]


class RobotIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, json_schema_extra={"examples": [{"robot": "3R"}]})
    robot: RobotSpec


class FormulaOut(BaseModel):
    latex: str = Field(description="LaTeX")
    text: str = Field(description="plain expression in the /api/check grammar")


class StepOut(BaseModel):
    key: str
    title: str
    latex: str
    mathml: str
    text: str


class SpecialCaseOut(BaseModel):
    name: str = Field(description="the parameter set to value (two, comma-separated, for a pair)")
    value: float
    r: int = Field(description="the number of identifiable coefficients then")
    meaning: str
    names: list[str] = Field(default_factory=list, description="the parameters set to value")


class ModelOut(BaseModel):
    name: str
    n: int = Field(description="number of joints")
    joint_types: str = Field(description="e.g. RRR, RP")
    planar: bool = Field(description="all motion in one plane (vectors shown in that plane)")
    M: FormulaOut
    c: FormulaOut
    g: FormulaOut
    C: list[FormulaOut] = Field(description="the Christoffel matrices C_1..C_n, c_i = dq^T C_i dq")
    Y: FormulaOut
    coefficients: list[FormulaOut] = Field(description="the r dynamic coefficients a, with Y a = tau")
    r: int = Field(
        description="number of coefficients; minimal: the rank of tau's dependence on the parameters"
    )
    special_cases: list[SpecialCaseOut]
    dynamic_parameters: list[str] = Field(
        description="names of the masses', centres' of mass and inertias' values"
    )
    units: dict[str, str] = Field(description="unit of each parameter name, inferred from where it appears")
    parameters: dict[str, float]
    positive_definite: str = Field(
        description="M(q) > 0 at every q at these values: how it was decided (proven exactly, or only sampled)"
    )
    steps: list[StepOut]


def overrides(names: list[str] | None) -> dict:
    """`values` of a preset: only its own parameter names (a description's names are its `parameters`)."""
    if names is None:
        return {}
    return {"values": {"anyOf": [{"type": "object", "propertyNames": {"enum": names}}, {"type": "null"}]}}


class DynamicsIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "robot": "3R",
                    "q": [0.1, 0.2, 0.3],
                    "dq": [0.5, 0, -0.5],
                    "ddq": [1, 0, 0],
                    "values": {"m3": 2.5},
                }
            ],
            "anyOf": per_robot(
                lambda n, names: {"q": entries(n), "dq": entries(n), "ddq": entries(n)} | overrides(names),
                names=True,
            ),
        },
    )
    robot: RobotSpec
    q: list[Number] = Field(description="joint positions [rad or m]", max_length=6)
    dq: list[Number] = Field(description="joint velocities [rad/s or m/s]", max_length=6)
    ddq: list[Number] = Field(description="joint accelerations [rad/s^2 or m/s^2]", max_length=6)
    values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="overrides of the description's parameter values"
    )

    @model_validator(mode="after")
    def same_lengths(self) -> "DynamicsIn":
        if not (len(self.q) == len(self.dq) == len(self.ddq)):
            raise ValueError("q, dq and ddq must have the same length (the number of joints)")
        return self


class DynamicsOut(BaseModel):
    M: list[list[float]]
    c: list[float]
    g: list[float]
    tau: list[float]
    Y: list[list[float]] | None = Field(
        default=None, description="the regressor at the state (None if no symbolic model)"
    )
    coefficients: list[float] | None = Field(default=None, description="a at the values, with Y a = tau")
    tool_position: list[float] = Field(description="the tool point in frame 0 [m]")
    method: Literal["symbolic", "newton-euler"] = Field(
        description="symbolic: the compiled derivation; newton-euler: numeric, for robots too large to derive"
    )


class PresetsOut(BaseModel):
    presets: dict[str, str] = Field(description="name -> one-line description")
    robots: dict[str, dict] = Field(description="name -> the full description")


def _loc(field: str) -> tuple:
    """'links[1].mass' -> ('links', 1, 'mass')."""
    out: list = []
    for part in field.replace("]", "").split("."):
        name, *indices = part.split("[")
        out.append(name)
        out += [int(i) for i in indices]
    return tuple(out)


async def description_of(spec) -> robots.Description:
    """The validated description of a preset name or a DescriptionIn (read in a worker process, and
    remembered); 422 naming the field otherwise, 503 + Retry-After if the readers are all busy."""
    data = spec if isinstance(spec, str) else spec.model_dump(exclude_none=True)
    try:
        return await descriptions.description(data)
    except robots.DescriptionError as error:
        loc = ("body", "robot") if error.field == "robot" else ("body", "robot", *_loc(error.field))
        raise RequestError(loc, error.rule, "description_error", error.value) from error


async def values_of(d: robots.Description, overrides: dict | None) -> robots.Description:
    """The robot at a request's `values` overrides, checked as the description's own values are
    (in a worker); 422 naming `values.<name>` and the rule otherwise."""
    try:
        return await descriptions.with_values(d, overrides)
    except robots.DescriptionError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "description_error") from error


def values_loc(d: robots.Description, overrides: dict | None) -> tuple:
    """Where an M(q) not positive definite is blamed: an overridden name, else the description's links."""
    if not overrides:
        return ("body", "robot", "links")
    return ("body", "values", robots.culprit(d, "links", overrides))


def formula(expr) -> FormulaOut:
    return FormulaOut(latex=latex(expr), text=text(expr))


@router.get("/api/robots/presets", response_model=PresetsOut, summary="The course's robots")
def presets() -> PresetsOut:
    """Every preset's name, one-line description and full description (usable as `robot`)."""
    return PresetsOut(presets=robots.catalogue(), robots={k: robots.preset(k) for k in robots.PRESETS})


class ModelIn(RobotIn):
    model_config = ConfigDict(
        json_schema_extra={
            "examples": [{"robot": "3R"}],
            "anyOf": per_robot(lambda _n, _names: {}, MAX_MODEL_JOINTS),
        }
    )


@router.post("/api/robots/model", response_model=ModelOut, summary="The symbolic dynamic model of any robot")
async def robot_model(body: ModelIn, request: Request) -> ModelOut:
    """M, c, g, the Christoffel matrices, a minimal Y a = tau and every derivation step."""
    d = await description_of(body.robot)
    try:
        m = await model_of(d, client_of(request))
    except Intractable as error:
        raise intractable(error) from error
    key = (d.key, json.dumps(d.source, sort_keys=True))
    rendered = _rendered.get(key)
    if rendered is None:
        shared = _shapes.get(d.key)
        if shared is None:
            # every step made, then printed as LaTeX, MathML and text: once per shape, off the loop in
            # a worker process: a six-joint robot's steps take tens of seconds of sympy, which in a server
            # thread would hold the GIL the event loop needs
            pool = shared_pool("render", size=1, queue=8, memory_limit=2 << 30)
            shared = await pool.run(_shape_fields, m, time_limit=RENDER_SECONDS)
            _shapes.put(d.key, shared)
        rendered = _answer(d, shared, robots.verdict(d))
        _rendered.put(key, rendered)
    return Response(rendered, media_type="application/json")


_rendered = descriptions.Remembered(64)  # the JSON bytes of each model answered
# Each shape's printed fields of the answer: only a description's name and values (and M's verdict at
# them) are its own, the rest comes from the derived model, the same for every robot of that shape; so
# a known shape at new values (a class's 2R, each student's own lengths) prints no step again.
_shapes = descriptions.Remembered(64)
RENDER_SECONDS = 120.0  # CPU seconds to make and print every step (a 6R's: 30 s; the 3R's: 1 s)
_FIELDS = {name: TypeAdapter(field.annotation) for name, field in ModelOut.model_fields.items()}


def _field(name: str, value: object) -> bytes:
    """One field of ModelOut as its JSON, validated as ModelOut validates it (an int parameter is 2.0)."""
    adapter = _FIELDS[name]
    return adapter.dump_json(adapter.validate_python(value))


def _shape_fields(m) -> dict[str, bytes]:
    """The JSON of each field of the model's answer that the derived model alone decides."""
    values = {
        "n": m.n,
        "joint_types": m.joint_types,
        "planar": m.planar,
        "M": formula(m.M),
        "c": formula(m.c),
        "g": formula(m.g),
        "C": [formula(C) for C in m.christoffel()],
        "Y": formula(m.Y),
        "coefficients": [formula(a) for a in m.coefficients],
        "r": m.r,
        "special_cases": [
            SpecialCaseOut(**{**vars(case), "names": list(case.names or (case.name,))})
            for case in m.parametrization.special_cases
        ],
        "steps": [StepOut(**st.as_dict()) for st in m.steps.values()],
    }
    return {name: _field(name, value) for name, value in values.items()}


def _answer(d: robots.Description, shared: dict[str, bytes], verdict: robots.Verdict | None) -> bytes:
    """The model route's answer as JSON bytes: ModelOut's fields in its order, as its model_dump_json."""
    own = {
        "name": d.name,
        "dynamic_parameters": list(d.dynamic_names),
        "units": d.units,
        "parameters": d.values,
        "positive_definite": verdict.shown if verdict is not None else "not decided in this process",
    }
    fields = shared | {name: _field(name, value) for name, value in own.items()}
    return (
        b"{" + b",".join(b'"' + name.encode() + b'":' + fields[name] for name in ModelOut.model_fields) + b"}"
    )


@router.post(
    "/api/robots/dynamics", response_model=DynamicsOut, summary="M, c, g, tau and Y a of any robot at a state"
)
async def robot_dynamics(body: DynamicsIn, request: Request) -> DynamicsOut:
    """tau = M(q) ddq + c(q, dq) + g(q) = Y a at one state, with the description's values or overrides.

    Robots too large for a symbolic model (a derivation of minutes, or estimated costly and not derived
    yet) get M, c, g and tau from the numeric Newton-Euler algorithm, and no Y a.
    """
    d = await description_of(body.robot)
    if len(body.q) != d.n:
        raise RequestError(("body", "q"), f"must have {d.n} entries, one per joint", "length_error", body.q)
    at = await values_of(d, body.values)
    values = dict(at.values)
    q, dq, ddq = (np.array(v, dtype=float) for v in (body.q, body.dq, body.ddq))
    try:
        await model_of(at, client_of(request), numeric=True, loc=values_loc(d, body.values))
    except Intractable:
        ne = NewtonEuler(d, body.values)
        return DynamicsOut(
            M=finite("M", ne.M(q)),
            c=finite("c", ne.c(q, dq)),
            g=finite("g", ne.g(q)),
            tau=finite("tau", ne.tau(q, dq, ddq)),
            tool_position=finite("tool_position", ne.tool_position(q)),
            method="newton-euler",
        )
    f = await asyncio.to_thread(robots.compiled, d)
    return DynamicsOut(
        M=finite("M", f.M(q, values)),
        c=finite("c", f.c(q, dq, values)),
        g=finite("g", f.g(q, values)),
        tau=finite("tau", f.tau(q, dq, ddq, values)),
        Y=finite("Y", f.Y(q, dq, ddq, values)),
        coefficients=finite("coefficients", f.coefficients(values)),
        tool_position=finite("tool_position", f.tool(q, values)),
        method="symbolic",
    )
