"""Interaction control on any robot, simulated: impedance, admittance, hybrid force/velocity (a thin route)."""

import asyncio
import contextlib
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots
from app.api.errors import finite
from app.api.robots import (
    DescriptionNumber,
    FormulaOut,
    ParameterName,
    RobotSpec,
    _loc,
    description_of,
    entries,
    formula,
    overrides,
    per_robot,
    values_loc,
    values_of,
)
from app.api.schemas import Count
from app.errors import RequestError
from app.robots.control import constraints as hybrid_control
from app.robots.control import interaction as control
from app.robots.control.laws import gain_matrix
from app.robots.control.loop import simulate
from app.robots.control.plant import plant
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.services.models import Intractable, model_of

router = APIRouter(tags=["robots: control"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Gain = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e7, le=1e7)]
Vector = Annotated[list[Number], Field(min_length=1, max_length=6)]
Position = Annotated[list[Number], Field(min_length=1, max_length=3)]
Diagonal = Annotated[list[Gain], Field(min_length=1, max_length=3)]
Matrix = Annotated[
    Diagonal | Annotated[list[Diagonal], Field(min_length=1, max_length=3)],
    Field(
        description="a diagonal (one entry per tool component) or a full symmetric positive definite matrix"
    ),
]
JointDiagonal = Annotated[list[Gain], Field(min_length=1, max_length=6)]
JointMatrix = Annotated[
    JointDiagonal | Annotated[list[JointDiagonal], Field(min_length=1, max_length=6)], Field()
]
K_N_TEXT = (
    "the self-motion's damping K_N [N m s/rad or N s/m]: a diagonal (one entry per joint) or a full "
    f"symmetric positive semidefinite matrix; default {control.NULL_DAMPING:g} I; no effect on a square "
    "task (no self-motion)"
)
Component = Literal["x", "y", "z"]
# The fields of the controller: the solver's refusals of them are located inside `controller`.
CONTROLLER_FIELDS = {"M_d", "D_d", "K_d", "x_d", "F_d", "KP", "KD", "force", "F_n", "v_t", "K_v", "K_N"}


class CompliantWallIn(BaseModel):
    """A compliant plane: it pushes the tool out along `normal` with Ke delta + De delta-dot, never pulls."""

    model_config = ConfigDict(extra="forbid", strict=True)
    point: Position = Field(description="a point of the plane, one entry per tool component [m]")
    normal: Position = Field(description="its normal, out of the wall toward the robot (normalized here)")
    stiffness: float = Field(gt=0, le=1e7, allow_inf_nan=False, description="Ke [N/m]")
    damping: float = Field(default=0.0, ge=0, le=1e5, allow_inf_nan=False, description="De [N s/m]")


class RigidSurfaceIn(BaseModel):
    """A rigid frictionless surface (a line in the plane, a plane in space) the tool slides on."""

    model_config = ConfigDict(extra="forbid", strict=True)
    point: Position | None = Field(
        default=None, description="a point of it [m]; default: the tool's position at q0"
    )
    normal: Position = Field(description="its normal, out of the surface toward the robot")


class TargetFields(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    M_d: Matrix = Field(description="the target's inertia [kg] (unused by force 'none')")
    D_d: Matrix = Field(description="the target's damping [N s/m]")
    K_d: Matrix = Field(description="the target's stiffness [N/m]")
    x_d: Position = Field(description="the target's rest position of the tool [m]")
    F_d: Position | None = Field(
        default=None, description="a constant force the target adds, pushing the tool [N] (default 0)"
    )
    K_N: JointMatrix | None = Field(default=None, description=K_N_TEXT)


class ImpedanceIn(TargetFields):
    law: Literal["impedance"]
    force: Literal[control.SENSING] = Field(  # type: ignore[valid-type]
        default="measured",
        description="measured: M_d e'' + D_d e' + K_d e = F + F_d (the force fed back); desired: F_d in "
        "place of the measured F (the seed's Ex. 4); none: no sensor, tau = J^T (F_d + K_d (x_d - x) - "
        "D_d x') + g",
    )


class AdmittanceIn(TargetFields):
    law: Literal["admittance"]
    KP: Matrix = Field(description="the inner position loop's stiffness [1/s^2]")
    KD: Matrix = Field(description="the inner position loop's damping [1/s]")


class HybridIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    law: Literal["hybrid"]
    F_n: float = Field(
        gt=0,
        le=1e6,
        allow_inf_nan=False,
        description="the force the tool presses on the surface with [N] (> 0: a surface pushes, never pulls)",
    )
    v_t: Annotated[list[Number], Field(max_length=2)] | None = Field(
        default=None, description="the velocity along each tangent of the surface [m/s] (default 0)"
    )
    K_v: Matrix = Field(description="the velocity loop's gain, one per tangent [1/s]")
    K_N: JointMatrix | None = Field(default=None, description=K_N_TEXT)


Controller = Annotated[ImpedanceIn | AdmittanceIn | HybridIn, Field(discriminator="law")]

EXAMPLE = {
    "robot": "rp-2024-09-19",
    "q0": [0.1, 0.5],
    "T": 2.0,
    "samples": 101,
    "controller": {
        "law": "impedance",
        "force": "measured",
        "M_d": [2, 2],
        "D_d": [60, 60],
        "K_d": [500, 500],
        "x_d": [0.65, -0.3],
    },
    "environment": {"point": [0.6, 0], "normal": [-1, 0], "stiffness": 2000, "damping": 20},
}
HYBRID_EXAMPLE = {
    "robot": "2R",
    "q0": [0.2, 1.5],
    "T": 2.0,
    "controller": {"law": "hybrid", "F_n": 15, "v_t": [0.1], "K_v": [5]},
    "surface": {"normal": [0, 1]},
}
REDUNDANT_EXAMPLE = {
    "robot": "3R",
    "task": ["x", "y"],
    "q0": [0.3, 1.2, -0.9],
    "T": 1.0,
    "samples": 101,
    "controller": {
        "law": "impedance",
        "M_d": [2, 2],
        "D_d": [60, 60],
        "K_d": [500, 500],
        "x_d": [0.81, 0.7],
        "K_N": [5, 5, 5],
    },
    "environment": {"point": [0.78, 0], "normal": [-1, 0], "stiffness": 2000, "damping": 20},
}


def sized(n: int, names: list[str] | None) -> dict:
    """The fields with one entry per joint, and a preset's parameter names, for a robot of n joints."""
    joints = {"type": "array", **entries(n)}
    named = overrides(names)
    return {
        "q0": joints,
        "dq0": {"anyOf": [joints, {"type": "null"}]},
        **named,
        **({"model_values": named["values"]} if named else {}),
    }


class InteractionIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [EXAMPLE, HYBRID_EXAMPLE, REDUNDANT_EXAMPLE],
            "anyOf": per_robot(sized, names=True),
        },
    )
    robot: RobotSpec
    task: Annotated[list[Component], Field(min_length=1, max_length=3)] | None = Field(
        default=None,
        description="the tool's position components the law controls, in the order of x_d, the gains and the "
        "wall's point; default: all it moves (x, y of a planar robot, x, y, z), which must be as many as its "
        "joints. Fewer components than joints leave a self-motion, damped by the controller's K_N",
    )
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    model_values: dict[ParameterName, DescriptionNumber] | None = Field(
        default=None, max_length=64, description="the controller's own parameter values (a model error)"
    )
    q0: Vector = Field(description="q(0) [rad or m]")
    dq0: Vector | None = Field(default=None, description="dq(0) [rad/s or m/s] (default 0)")
    # at least 1 ms: a subnormal T makes the sample instants collapse (not sorted to the integrator)
    T: float = Field(ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: Count = Field(default=201, ge=2, le=2001)
    controller: Controller
    environment: CompliantWallIn | None = Field(
        default=None, description="impedance, admittance: the compliant wall"
    )
    surface: RigidSurfaceIn | None = Field(default=None, description="hybrid: the rigid surface")


class InteractionSteadyStateOut(BaseModel):
    x: list[float] | None = Field(default=None, description="the tool at rest [m]")
    force: list[float] | None = Field(default=None, description="the wall's force on the tool at rest [N]")
    normal_force: float = Field(description="its magnitude f [N] (hybrid: the force set point)")
    penetration: float | None = Field(default=None, description="the tool's depth in the wall at rest [m]")
    in_contact: bool | None = None
    k_n: float | None = Field(default=None, description="the target's stiffness along the normal [N/m]")
    delta_0: float | None = Field(default=None, description="the free rest point's depth in the wall [m]")
    formula: FormulaOut | None = Field(default=None, description="f in closed form")
    v_t: list[float] | None = Field(default=None, description="hybrid: the tangent velocity reached [m/s]")


class TaskConstraintOut(BaseModel):
    kind: Literal["natural", "artificial"]
    quantity: Literal["velocity", "force"]
    direction: list[float]
    value: float = Field(description="[m/s] or [N]")
    text: str


class HybridOut(BaseModel):
    constraints: list[TaskConstraintOut]
    S_f: list[list[float]] = Field(description="forces F = S_f f: the normal n")
    S_v: list[list[float]] = Field(description="velocities v = S_v v_t: the tangents T (columns)")
    tangents: list[list[float]] = Field(description="the tangent directions t_i (rows)")
    v_t: list[list[float]] = Field(description="T^T x' at each sample [m/s]")
    distance: list[float] = Field(description="the tool's distance from the surface at each sample [m]")
    max_drift: float = Field(description="the largest |distance| [m]")


class InteractionOut(BaseModel):
    t: list[float] = Field(description="[s]")
    q: list[list[float]] = Field(description="[rad or m]")
    dq: list[list[float]] = Field(description="[rad/s or m/s]")
    tau: list[list[float]] = Field(description="the law's torque [N m or N]")
    tau_ext: list[list[float]] = Field(description="the world's torque J^T F [N m or N]")
    components: list[str] = Field(description="the tool's components, in the order of x, F and the gains")
    x: list[list[float]] = Field(description="the tool's position [m]")
    contact_force: list[list[float]] = Field(description="the wall's or surface's force on the tool [N]")
    normal_force: list[float] = Field(description="its magnitude along the normal [N]")
    x_r: list[list[float]] | None = Field(default=None, description="admittance: the reference [m]")
    steady_state: InteractionSteadyStateOut = Field(description="the solver's prediction (exact model)")
    acceleration: list[FormulaOut] | None = Field(
        default=None,
        description="impedance, force measured or desired: the tool's acceleration a the law imposes, per "
        "component, in the tool's position (x, y, z), velocity (dx, ...) and measured force (Fx, ...); the "
        "torque is tau = M J^-1 (a - J-dot dq) + c + g - J^T F (a task of fewer components than joints: "
        "tau = J^T Lambda (a - J-dot dq) + c + g - J^T F + (I - J^T J^{#M T}) (-K_N dq - c), "
        "Lambda = (J M^-1 J^T)^-1)",
    )
    hybrid: HybridOut | None = None
    self_motion_energy: list[float] | None = Field(
        default=None,
        description="a task of fewer components than joints: the self-motion's kinetic energy "
        "1/2 dq_N^T M dq_N at each sample [J], dq_N = (I - J^{#M} J) dq",
    )


def _fail(loc: tuple, rule: str, kind: str = "value_error") -> RequestError:
    return RequestError(("body", *loc), rule, kind)


def _field_loc(field: str) -> tuple:
    loc = _loc(field)
    if loc == ("gains",):  # the integrator's refusal of a loop too stiff: the controller's gains as a whole
        return ("controller",)
    return ("controller", *loc) if loc[0] in CONTROLLER_FIELDS else loc


def _length(name: str, values, n: int) -> np.ndarray | None:
    if values is None:
        return None
    if len(values) != n:
        raise _fail((name,), f"must have {n} entries, one per joint", "length_error")
    return np.asarray(values, dtype=float)


def _solve(fn, *args):
    """Run a simulation, turning the engine's refusals into 422s that name the field."""
    try:
        return fn(*args)
    except FieldError as error:
        raise RequestError(("body", *_field_loc(error.field)), error.rule, "control_error") from error
    except np.linalg.LinAlgError as error:
        raise RequestError(("body", "q0"), f"singular configuration: {error}", "singular") from error
    except (ArithmeticError, ValueError) as error:  # extreme but valid numbers
        raise RequestError(
            ("body",), f"no finite solution for these numbers: {error}", "no_solution"
        ) from error


def _matrix(value, m: int, name: str) -> np.ndarray:
    try:
        rows = np.asarray(value, dtype=float)
    except ValueError:  # ragged rows
        raise FieldError(name, f"must be a diagonal of {m} entries or a {m} x {m} matrix") from None
    return gain_matrix(rows, m, name)


def _null(value, n: int) -> np.ndarray:
    try:
        rows = None if value is None else np.asarray(value, dtype=float)
    except ValueError:  # ragged rows
        raise FieldError("K_N", f"must be a diagonal of {n} entries or a {n} x {n} matrix") from None
    return control.null_damping(rows, n)


def _run(d: robots.Description, body: InteractionIn, q0: np.ndarray, dq0: np.ndarray) -> dict:
    """The closed loop and what the answer shows, in the admitted job's thread."""
    space = control.tool_space(d, body.values, body.task)
    model_space = control.tool_space(d, body.model_values, body.task) if body.model_values else space
    robot = plant(d, body.values)
    model = plant(d, body.model_values) if body.model_values else robot
    c = body.controller
    K_N = _null(c.K_N, d.n)
    answer = (
        _hybrid(body, c, space, model_space, robot, model, q0, dq0, K_N)
        if isinstance(c, HybridIn)
        else _contact(body, c, space, model_space, robot, model, q0, dq0, K_N)
    )
    if not space.square:
        answer["self_motion_energy"] = np.array(
            [
                control.self_motion_energy(robot, space, q, dq)
                for q, dq in zip(answer["q"], answer["dq"], strict=True)
            ]
        )
    return answer


def _contact(body, c, space, model_space, robot, model, q0, dq0, K_N) -> dict:
    m = space.m
    if body.environment is None:
        raise FieldError("environment", f"the {c.law} law needs the compliant wall it touches")
    e = body.environment
    wall = control.wall(e.point, e.normal, e.stiffness, e.damping, m)
    target = control.impedance(
        _matrix(c.M_d, m, "M_d"),
        _matrix(c.D_d, m, "D_d"),
        _matrix(c.K_d, m, "K_d"),
        control.vector(c.x_d, m, "x_d"),
        None if c.F_d is None else control.vector(c.F_d, m, "F_d"),
        m,
        c.force if isinstance(c, ImpedanceIn) else "measured",
    )
    inner = (_matrix(c.KP, m, "KP"), _matrix(c.KD, m, "KD")) if isinstance(c, AdmittanceIn) else None
    out, forces = control.simulate_contact(
        robot, model, space, model_space, target, wall, q0, dq0, body.T, body.samples, inner, K_N
    )
    ss = control.steady_state(target, wall)
    answer = _trajectory(out, space, forces, forces @ wall.normal)
    answer["steady_state"] = {
        "x": ss.x,
        "force": ss.force,
        "normal_force": ss.normal_force,
        "penetration": ss.penetration,
        "in_contact": ss.in_contact,
        "k_n": ss.k_n,
        "delta_0": ss.delta_0,
        "formula": formula(ss.formula).model_dump(),
    }
    if isinstance(c, AdmittanceIn):
        answer["x_r"] = out.z[:, :m]
    elif target.force != "none":
        command = control.acceleration_command(target, space.names)
        answer["acceleration"] = [formula(e).model_dump() for e in command]
    return answer


def _trajectory(out, space: control.ToolSpace, forces: np.ndarray, normal: np.ndarray) -> dict:
    return {
        "t": out.t,
        "q": out.q,
        "dq": out.dq,
        "tau": out.tau,
        "tau_ext": out.tau_ext,
        "components": list(space.names),
        "x": np.array([space.position(q) for q in out.q]),
        "contact_force": forces,
        "normal_force": normal,
    }


def _hybrid(body, c: HybridIn, space, model_space, robot, model, q0, dq0, K_N) -> dict:
    if body.surface is None:
        raise FieldError("surface", "the hybrid law needs the rigid surface the tool slides on")
    m = space.m
    point = space.position(q0) if body.surface.point is None else body.surface.point
    s = hybrid_control.surface(point, body.surface.normal, m)
    task = hybrid_control.hybrid(c.F_n, c.v_t, _matrix(c.K_v, m - 1, "K_v"), m)
    hybrid_control.start_on(space, s, q0, dq0)
    law = hybrid_control.hybrid_law(model, model_space, s, task, K_N, q0)
    out = simulate(
        robot, law, q0, dq0, body.T, body.samples, hybrid_control.constraint_torque(robot, space, s, law)
    )
    f = np.array(
        [
            hybrid_control.multiplier(robot, space, s, q, dq, tau)
            for q, dq, tau in zip(out.q, out.dq, out.tau, strict=True)
        ]
    )
    answer = _trajectory(out, space, f[:, None] * s.normal, f)
    distance = np.array([s.distance(x) for x in answer["x"]])
    selection = hybrid_control.selection(s)
    answer["steady_state"] = {"normal_force": task.F_n, "v_t": task.v_t}
    answer["hybrid"] = {
        "constraints": [
            {
                "kind": k.kind,
                "quantity": k.quantity,
                "direction": k.direction,
                "value": k.value,
                "text": k.text,
            }
            for k in hybrid_control.task_constraints(s, task.F_n, task.v_t, space.names)
        ],
        "S_f": selection["S_f"],
        "S_v": selection["S_v"],
        "tangents": s.tangents.T,
        "v_t": np.array(
            [s.tangents.T @ (space.jacobian(q)[1] @ dq) for q, dq in zip(out.q, out.dq, strict=True)]
        ),
        "distance": distance,
        "max_drift": float(np.abs(distance).max()),
    }
    return answer


def _json(name: str, value):
    if isinstance(value, np.ndarray):
        return finite(name, value)
    if isinstance(value, dict):
        return {k: _json(k, v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json(name, v) for v in value]
    if isinstance(value, float | np.floating):
        return finite(name, float(value))
    if isinstance(value, np.bool_):
        return bool(value)
    return value


async def _checked(d: robots.Description, overrides: dict | None, field: str) -> None:
    """The overrides checked as the description's own values (M(q) positive definite), 422 at `field`."""
    try:
        at = await values_of(d, overrides)
        with contextlib.suppress(Intractable):
            await model_of(at, loc=values_loc(d, overrides))
    except RequestError as error:
        if field != "values" and error.loc[:2] == ("body", "values"):
            error.loc = ("body", field, *error.loc[2:])
        raise


@router.post(
    "/api/robots/interaction/simulate",
    response_model=InteractionOut,
    summary="Impedance, admittance or hybrid force/velocity control, simulated",
)
async def interaction_simulate(body: InteractionIn) -> dict:
    """The tool against a compliant wall (impedance, admittance) or sliding on a rigid surface (hybrid):
    q, x, the contact force and tau over [0, T], the steady state's prediction and the task's constraints."""
    d = await description_of(body.robot)
    q0 = _length("q0", body.q0, d.n)
    dq0 = _length("dq0", body.dq0, d.n)
    assert q0 is not None
    dq0 = np.zeros(d.n) if dq0 is None else dq0
    await _checked(d, body.values, "values")
    if body.model_values:
        await _checked(d, body.model_values, "model_values")
    # compiled (once per robot) off the loop and outside the admitted job's CPU-time limit, as redundancy's
    await asyncio.to_thread(robots.dynamics, d)
    out = await SOLVING.run(_solve, _run, d, body, q0, dq0, time_limit=SOLVE_SECONDS)
    return _json("result", out)
