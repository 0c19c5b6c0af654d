"""POST /api/check and GET /api/check/quantities: a thin adapter over app.check."""

import math
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from pydantic import BaseModel, Field, model_validator

from app import check as checker
from app.api.check_collision import QUANTITY_NAMES as COLLISION_NAMES
from app.api.check_collision import CollisionCheckIn, check_collision
from app.api.check_condition import QUANTITY_NAMES as CONDITION_NAMES
from app.api.check_condition import ConditionIn, check_condition
from app.api.check_interaction import QUANTITY_NAMES as INTERACTION_NAMES
from app.api.check_interaction import InteractionCheckIn, check_interaction
from app.api.check_tracking import QUANTITY_NAMES as TRACKING_NAMES
from app.api.check_tracking import TrackingCheckIn, check_tracking
from app.api.redundancy import RedundancyIn, solution
from app.api.robots import MAX_MODEL_JOINTS, RobotSpec, description_of, per_robot
from app.check import collision as collision_answers
from app.check import commands
from app.check import control_law as laws
from app.check import interaction as interaction_answers
from app.check import tracking as tracking_answers
from app.errors import RequestError
from app.robots.redundancy.mistakes import checkable
from app.services.models import Intractable, client_of, intractable, model_of

router = APIRouter(tags=["check"])
MAX_LAW_JOINTS = laws.MAX_JOINTS


class CheckRequest(BaseModel):
    """One answer to judge: about an exercise of the exam, any robot's M, c, g, tau, a redundancy
    solution's numbers, a control law, or a gain condition."""

    exercise: int | None = Field(default=None, ge=1, le=5, description="exercise number of the exam, 1..5")
    robot: RobotSpec | None = Field(
        default=None,
        description="instead of exercise: a robot (preset name or description); quantities M11..Mnn, c1.., g1.., tau1.., and Jx1..Jzn (the tool position's Jacobian)",
    )
    redundancy: RedundancyIn | None = Field(
        default=None,
        description="instead of exercise or robot: one instant of redundancy resolution (the body of POST "
        "/api/robots/redundancy); quantities dq1..dqn (ddq1.., tau1.. at acceleration level), scale (SNS), "
        "H (an objective); the answer is a number (or a constant expression: sqrt(2)/2)",
    )
    law: str | None = Field(
        default=None,
        max_length=40,
        description="instead of exercise, robot or redundancy: a control law of the course (GET "
        "/api/check/laws); quantity 'tau', the answer its torque in matrix and vector names "
        "(M*(ddq_d + Kd*de + Kp*e) + c + g)",
    )
    condition: ConditionIn | None = Field(
        default=None,
        description="instead of the others: a gain condition of regulation under gravity on a robot; "
        "quantities alpha (the smallest bound on ‖∂g/∂q (q)‖₂, its maximum over q), alpha_bound (any bound), "
        "Kp_min (the threshold λ_min(Kp) must exceed; elastic joints: the smallest kp of Kp = kp I), K_min "
        "(elastic joints: what λ_min(K) must exceed for some Kp to meet the condition), Kp_min1.. (elastic "
        "joints, a diagonal Kp: joint i's smallest entry). The answer is a number or an expression in the "
        "robot's parameter names (and alpha, K1.. for a threshold), or an inequality: 'lambda_min(Kp) > alpha', "
        "'Kp > 41.6', 'Kp1 > alpha*(2*K1 - alpha)/(K1 - alpha)'",
    )
    collision: CollisionCheckIn | None = Field(
        default=None,
        description="instead of the others: the momentum residual (diagonal gain K_O, exact model) under a "
        "constant external torque from t0 (a force on a link at q, a joint torque or an actuator fault); "
        "quantities r_inf1.. (the steady value, tau_ext = J_k^T F), time_constant1.. (1/K_O; time_constant "
        "for equal gains), r1.. (r at t), detecting (the joints whose residual moves, or crosses the "
        "threshold: '1, 3' or 'none'), detection_time1.., detection_time (the first crossing of the "
        "threshold [s], or 'never'). The answer is a number or a constant expression",
    )
    interaction: InteractionCheckIn | None = Field(
        default=None,
        description="instead of the others: interaction control of the tool; impedance/admittance/contact "
        "against a compliant wall: quantities f (the wall's normal force at rest [N]), penetration, rest_x.. "
        "(the rest point [m]); hybrid on a rigid frictionless surface: natural and artificial (the "
        "constraints, typed 'v_n = 0, f_t = 0' with directions x, y, z, n, t, t1, t2), f_n, v_t1..",
    )
    tracking: TrackingCheckIn | None = Field(
        default=None,
        description="instead of the others: a tracking law's closed loop with an exact model (computed torque "
        "in joint or task space, passivity); quantity error_dynamics, an equation in e, de, dde (e_x, de_x, "
        "dde_x; s, ds) and the matrix names: 'dde + Kd*de + Kp*e = 0'; with diagonal Kp, Kd: omega_n1.., "
        "zeta1.. (a number)",
    )
    n: int | None = Field(
        default=None,
        ge=1,
        le=MAX_LAW_JOINTS,
        description="with law: the number of joints of the random instances (default: 2, 3 and 4)",
    )
    quantity: str = Field(
        max_length=40,
        description="a name listed by GET /api/check/quantities (with law: tau, the torque; with condition: "
        "alpha, alpha_bound, Kp_min, K_min, Kp_min1..)",
    )
    answer: str = Field(
        description=f"the expression in the checker's ASCII syntax (at most {checker.MAX_LENGTH} characters)",
        json_schema_extra={"maxLength": checker.MAX_LENGTH},
    )

    model_config = {"json_schema_extra": lambda schema, _cls: _state_the_rules(schema)}

    @model_validator(mode="after")
    def one_subject(self) -> "CheckRequest":
        subjects = (*(getattr(self, name) for name in SUBJECTS),)
        if sum(x is not None for x in subjects) != 1:
            raise ValueError(
                "give one of exercise (1..5), " + ", ".join(SUBJECTS[1:-1]) + " or " + SUBJECTS[-1]
            )
        if self.n is not None and self.law is None:
            raise ValueError("n is the size of a control law's instances: give it with law only")
        return self


SUBJECTS = ("exercise", "robot", "redundancy", "law", "condition", "collision", "interaction", "tracking")
NEW_SUBJECTS = (
    "collision",
    "interaction",
    "tracking",
)  # each judged by its own module, with its own quantity names


def _state_the_rules(schema: dict) -> None:
    """The examples, and the cross-field rules in JSON Schema: exercise or robot, each exercise's names."""
    schema["examples"] = [
        {"exercise": 1, "quantity": "M11", "answer": "I1 + I2 + m1*dc1^2 + m2*(l1^2 + q2^2)"},
        {"robot": "2R", "quantity": "M22", "answer": "I2 + m2*dc2^2"},
        {
            "redundancy": {
                "robot": "3R",
                "q": [0.3, 0.5, -0.4],
                "tasks": [{"task": "position", "components": ["x", "y"], "velocity": [0.2, -0.1]}],
                "scheme": "pseudoinverse",
            },
            "quantity": "dq1",
            "answer": "0.1234",
        },
        {"law": "computed-torque", "n": 3, "quantity": "tau", "answer": "M*(ddq_d + Kd*de + Kp*e) + c + g"},
        {
            "condition": {"kind": "pd-constant-gravity", "robot": "2R"},
            "quantity": "Kp_min",
            "answer": "lambda_min(Kp) > alpha",
        },
        {
            "collision": {
                "robot": "2R",
                "q": [0.3, 0.5],
                "K_O": [10, 10],
                "push": {"link": 2, "offset": [-0.5, 0, 0], "force": [0, 5, 0]},
            },
            "quantity": "r_inf1",
            "answer": "2.1",
        },
        {
            "interaction": {
                "kind": "contact",
                "robot": "rp-2024-09-19",
                "K_d": 500,
                "F_d": 5,
                "x_E": [0.6, -0.3],
                "wall": {"point": [0.6, -0.3], "normal": [-1, 0], "stiffness": 2000},
            },
            "quantity": "f",
            "answer": "2000*5/500",
        },
        {
            "tracking": {"kind": "computed-torque", "Kp": [25, 25], "Kd": [10, 10]},
            "quantity": "error_dynamics",
            "answer": "dde + Kd*de + Kp*e = 0",
        },
    ]
    others = {name: {"type": "null"} for name in NEW_SUBJECTS}
    no_law = {"law": {"type": "null"}, "n": {"type": "null"}, "condition": {"type": "null"}, **others}
    alone = {**no_law, "redundancy": {"type": "null"}}  # an exercise or a robot is the only subject
    exam = [
        {
            "required": ["exercise"],
            "properties": {
                "exercise": {"const": n},
                "quantity": {"enum": checker.names_of(n)},
                "robot": {"type": "null"},
                **alone,
            },
        }
        for n in range(1, 6)
    ]
    robot = [
        {**branch, "required": ["robot"]}
        for branch in per_robot(
            lambda n, _: {
                "exercise": {"type": "null"},
                "quantity": {"enum": robot_quantity_names(n)},
                **alone,
            },
            MAX_MODEL_JOINTS,
        )
    ]
    command = {
        "required": ["redundancy"],
        "properties": {
            "redundancy": {"type": "object"},  # given, not null: a null one is no subject
            "exercise": {"type": "null"},
            "robot": {"type": "null"},
            "quantity": {"pattern": COMMAND_NAMES},
            **no_law,
        },
    }
    law = {
        "required": ["law"],
        "properties": {
            "exercise": {"type": "null"},
            "robot": {"type": "null"},
            "redundancy": {"type": "null"},
            "law": {"enum": list(laws.LAWS)},
            "quantity": {"enum": ["tau"]},
            "condition": {"type": "null"},
            **others,
        },
    }
    condition = {
        "required": ["condition"],
        "properties": {
            "condition": {"type": "object"},
            "exercise": {"type": "null"},
            "robot": {"type": "null"},
            "redundancy": {"type": "null"},
            "law": {"type": "null"},
            "n": {"type": "null"},
            "quantity": {"pattern": CONDITION_NAMES},
            **others,
        },
    }
    new = [
        {
            "required": [name],
            "properties": {
                name: {"type": "object"},
                **{other: {"type": "null"} for other in SUBJECTS if other != name},
                "n": {"type": "null"},
                "quantity": {"pattern": pattern},
            },
        }
        for name, pattern in NEW_PATTERNS.items()
    ]
    schema["anyOf"] = [*exam, *robot, command, law, condition, *new]


NEW_PATTERNS = {"collision": COLLISION_NAMES, "interaction": INTERACTION_NAMES, "tracking": TRACKING_NAMES}
CATALOGUES = {
    "collision": collision_answers.CATALOGUE,
    "interaction": interaction_answers.CATALOGUE,
    "tracking": tracking_answers.CATALOGUE,
}


COMMAND_NAMES = r"^((dq|ddq|tau)[1-6]|scale|H)$"  # app.robots.redundancy.mistakes.checkable


def robot_quantity_names(n: int) -> list[str]:
    """The checkable quantities of a robot with n joints, as app.check.robot_quantities names them."""
    entries = [f"M{i}{j}" for i in range(1, n + 1) for j in range(1, n + 1)]
    entries += [f"{key}{i}" for key in ("c", "g", "tau") for i in range(1, n + 1)]
    return entries + [f"J{axis}{j}" for axis in "xyz" for j in range(1, n + 1)]


class CheckResponse(BaseModel):
    """The verdict: whether the answer is right, why, and which test decided."""

    exercise: int | None = Field(default=None, description="the exercise, for a check about the exam")
    robot: str | None = Field(default=None, description="the robot's name, for a check about a robot")
    law: str | None = Field(default=None, description="the control law, for a check of a typed law")
    condition: str | None = Field(default=None, description="the gain condition's kind, for a check of one")
    collision: str | None = Field(default=None, description="the residual, for a collision-detection check")
    tracking: str | None = Field(
        default=None, description="the tracking law, for a check of its error dynamics"
    )
    interaction: str | None = Field(
        default=None, description="the interaction task's kind, for a check of one"
    )
    n: int | None = Field(default=None, description="with law: the instances' number of joints, if fixed")
    quantity: str
    correct: bool
    feedback: str = Field(
        description="a sentence for the student, symbols as the page shows them (q̇1, T*, π)"
    )
    feedback_ascii: str | None = Field(
        default=None, description="the same sentence in ASCII (dq1, T_star, pi), for scripts"
    )
    decided_by: str = Field(
        description="which test decided: 'symbolic' (the difference simplified to 0, or to a nonzero number), "
        "'numeric' (random points of the domain), 'timeout' or 'error' (not judged: counted as not equivalent)"
    )
    answer_read_as: str = Field(description="the answer as the parser read it, in the same syntax")
    mistakes: list[str] = Field(
        description="kinds of mistake: sign, factor, missing_term, extra_term, term_coefficient, units, "
        "printed_solution, other_quantity, rounding, zero, not_zero, undefined, domain (equal only on part "
        "of the domain), not_confirmed (no difference found, none proved either: not counted as correct), wrong; "
        "for a control law also missing_feedforward, matrix_side (x*M for M*x), damping_on_dq (Kd*dq for "
        "Kd*de), gains_outside_M, other_law, feedforward_at_q, c_for_C_dq_r, missing_inverse (J^-1), "
        "matrix_order (J^-1*M for M*J^-1), shape (a product or sum "
        "of no meaning, or not a vector of n); for a gain condition also not_a_bound (alpha below ‖∂g/∂q‖₂ "
        "somewhere), not_smallest (a bound or a sufficient gain, larger than the condition's), not_sufficient, "
        "inequality_direction, not_strict (≥ for >: right, noted), frobenius_norm, other_norm, "
        "entrywise_bound, entrywise_sum, one_configuration (‖∂g/∂q‖₂ at q = 0 or q_d), missing_K (the rigid "
        "condition for elastic joints), alpha_on_one_block, other_joint; for a collision also gain_factor, inverse_gain, "
        "jacobian_not_transposed, other_link, tool_jacobian, gain_for_time_constant, half_life, settling_time, "
        "complement, from_zero, linearized, all_joints, joints_up_to_link, link_only, nonzero_entries, "
        "never_crosses; for interaction also printed_solution (F_d for the wall's force), stiffness_swapped, "
        "other_law, no_wall, target_point, swapped (natural for artificial), both_on_one_direction, "
        "velocity_force, missing_constraint, unknown_direction, oblique, value; for tracking also gains_swapped, "
        "inertia_left, joint_errors, gain_itself, damping_itself, over_Kp"
    )
    checks: dict[str, Any] = Field(description="what each test found (numeric points, symbolic stage)")
    units: dict[str, str | None] | None = None
    factor: str | None = None
    term_depends_on: list[str] | None = None
    difference_depends_on: list[str] | None = None


class LawInfo(BaseModel):
    """One control law the checker judges."""

    name: str
    title: str
    set_point: bool = Field(description="regulation: q_d constant, so dq_d = ddq_d = 0 in its instances")


class LawsResponse(BaseModel):
    laws: list[LawInfo]
    matrices: dict[str, str] = Field(description="matrix names and their meaning")
    vectors: dict[str, str] = Field(description="vector names and their meaning")
    reading: list[str] = Field(description="how the grammar reads a typed law")


class QuantityInfo(BaseModel):
    """One checkable quantity."""

    name: str
    symbol: str = Field(description="LaTeX")
    meaning: str
    unit: str | None = Field(description="SI units (None for a quantity that is identically 0)")
    symbols: list[str] = Field(description="the symbols the expected answer uses")
    shorthand: list[str] = Field(description="shorthand names that may stand in (s1 = sin q1, c1 = cos q1)")
    example: str = Field(description="an answer in the accepted syntax (the derived expression)")


class ExerciseQuantities(BaseModel):
    exercise: int
    quantities: list[QuantityInfo]


class SubjectQuantity(BaseModel):
    """One quantity of a subject judged by the engine's numbers (<j>: a joint's number, 1..n)."""

    name: str
    meaning: str
    unit: str | None


class SubjectQuantities(BaseModel):
    """A subject of POST /api/check beside the exercises: its quantities and what an answer is."""

    subject: str
    answer: str
    quantities: list[SubjectQuantity]


class QuantitiesResponse(BaseModel):
    syntax: dict[str, Any]
    exercises: list[ExerciseQuantities]
    subjects: list[SubjectQuantities] = Field(
        default_factory=list, description="collision, ...: the subjects judged by the engine's numbers"
    )


def _unprocessable(field: str, rule: str, msg: str, **ctx: Any) -> HTTPException:
    """A 422 in FastAPI's usual detail-list form, naming the field and the rule."""
    return HTTPException(
        status_code=422,
        detail=[{"loc": ["body", field], "msg": msg, "type": f"check.{rule}", "ctx": {"rule": rule, **ctx}}],
    )


@router.get("/api/check/quantities", response_model=QuantitiesResponse)
def check_quantities() -> dict:
    """Per exercise, the checkable quantities, and the accepted answer syntax."""
    checker.warm_in_background()  # the page asks for this first: start a judging process now
    return {"syntax": checker.syntax(), "exercises": checker.catalogue(), "subjects": _subjects()}


def _subjects() -> list[dict]:
    """The subjects beside the exercises, from their modules' catalogues."""
    return [
        {
            "subject": name,
            "answer": catalogue["answer"],
            "quantities": [{"name": q, "meaning": m, "unit": u} for q, m, u in catalogue["quantities"]],
        }
        for name, catalogue in CATALOGUES.items()
    ]


@router.get("/api/check/grammar")
def check_grammar() -> dict[str, Any]:
    """What the answer parser accepts and refuses: grammar, names, functions, decisions, examples."""
    return checker.grammar()


@router.get("/api/check/laws", response_model=LawsResponse)
def check_laws() -> dict:
    """The control laws a typed torque is judged against, the matrix and vector names, how products read."""
    return laws.catalogue()


@router.post(
    "/api/check",
    response_model=CheckResponse,
    response_model_exclude_none=True,
    responses={
        422: {"description": "unknown quantity, or an answer that breaks the syntax (column, rule)"},
        503: {
            "description": "every judging process is busy and the queue is full; retry after Retry-After seconds"
        },
    },
)
async def check_answer(body: CheckRequest, request: Request) -> dict:
    """Judge a typed answer against the solver's expression, with feedback that names the mistake."""
    try:
        if body.condition is not None:
            return await check_condition(body.condition, body.quantity, body.answer)
        if body.collision is not None:
            return await check_collision(body.collision, body.quantity, body.answer)
        if body.interaction is not None:
            return await check_interaction(body.interaction, body.quantity, body.answer)
        if body.tracking is not None:
            return await check_tracking(body.tracking, body.quantity, body.answer)
        if body.law is not None:
            if body.quantity != "tau":
                raise _unprocessable(
                    "quantity",
                    "unknown_quantity",
                    "a control law's quantity is its torque, 'tau'",
                    allowed=["tau"],
                )
            return await checker.check_law_async(body.law, body.n, body.answer)
        if body.redundancy is not None:
            return await _check_command(body.redundancy, body.quantity, body.answer)
        if body.robot is not None:
            d = await description_of(body.robot)
            try:
                m = await model_of(d, client_of(request))
            except Intractable as error:
                raise intractable(error) from error
            return await checker.check_robot_async(d, m, body.quantity, body.answer)
        return await checker.check_async(body.exercise, body.quantity, body.answer)
    except laws.UnknownLaw as exc:
        raise _unprocessable("law", "unknown_law", str(exc), allowed=exc.names) from None
    except checker.UnknownQuantity as exc:
        raise _unprocessable("quantity", "unknown_quantity", str(exc), allowed=exc.names) from None
    except checker.AnswerSyntaxError as exc:
        extra = {"allowed": exc.allowed} if exc.allowed else {}
        raise _unprocessable(
            "answer", exc.rule, f"column {exc.column}: {exc.message}", column=exc.column, **extra
        ) from None
    except checker.CheckerBusy as exc:
        raise HTTPException(
            status_code=503, detail=str(exc), headers={"Retry-After": str(exc.retry_after)}
        ) from None


async def _check_command(problem: RedundancyIn, quantity: str, answer: str) -> dict:
    """A number typed for one quantity of a redundancy solution, judged by app.check.commands."""
    try:
        d, scheme, out = await solution(problem)
    except RequestError as error:  # the problem's own refusal, located inside the redundancy field
        raise RequestError(
            ("body", "redundancy", *error.loc[1:]), error.msg, error.kind, error.value
        ) from None
    table = checkable(scheme, out, d.joint_types)
    if quantity not in table:
        raise checker.UnknownQuantity(f"{d.name} under {scheme.name}", quantity, list(table))
    meaning, unit, expected, mistakes = table[quantity]
    if not math.isfinite(expected):
        raise RequestError(
            ("body", "redundancy"), f"{quantity} has no finite value for these numbers", "no_solution"
        )
    mistakes = {k: v for k, v in mistakes.items() if math.isfinite(v[1])}
    read = await commands.read_async(answer)
    family = quantity.rstrip("0123456789")
    scale = max(
        (abs(v[2]) for k, v in table.items() if k.rstrip("0123456789") == family), default=abs(expected)
    )
    verdict = commands.judge_component(read["value"], expected, scale, quantity, unit, mistakes)
    return {
        "robot": d.name,
        "quantity": quantity,
        "decided_by": "numeric",
        "answer_read_as": read["answer_read_as"],
        **verdict,
        "feedback_ascii": verdict["feedback"],
    }
