"""A tracking law's error dynamics checked (/api/check with "tracking"): the law, its gains, the verdict."""

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

from app.api.robots import RobotSpec, description_of
from app.check import UnknownQuantity, commands
from app.check import tracking as answers
from app.check.numeric_answer import judge_number
from app.errors import RequestError

WHERE = ("body", "tracking")
QUANTITY_NAMES = r"^(error_dynamics|omega_n[1-6]|zeta[1-6])$"
Gain = Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)]
Diagonal = Annotated[list[Gain], Field(min_length=1, max_length=6)]


class TrackingCheckIn(BaseModel):
    """A tracking law with an exact model: its kind, and where known the robot (its n) and the gains."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {"kind": "computed-torque", "robot": "2R", "Kp": [25, 25], "Kd": [10, 10]},
                {"kind": "passivity"},
            ]
        },
    )
    kind: Literal[answers.KINDS] = Field(  # type: ignore[valid-type]
        description="computed-torque: tau = M (ddq_d + Kd de + Kp e) + c + g; computed-torque-cartesian: "
        "tau = M J^-1 (ddx_d + Kd de_x + Kp e_x - dJ dq) + c + g; passivity (Slotine-Li): "
        "tau = M ddq_r + C dq_r + g + Kd s"
    )
    robot: RobotSpec | None = Field(default=None, description="the robot (its number of joints n)")
    Kp: Diagonal | None = Field(default=None, description="the diagonal of Kp [1/s^2]")
    Kd: Diagonal | None = Field(default=None, description="the diagonal of Kd [1/s] (passivity: [N m s/rad])")
    Lambda: Diagonal | None = Field(default=None, description="passivity: the diagonal of Lambda [1/s]")


async def check_tracking(body: TrackingCheckIn, quantity: str, answer: str) -> dict:
    """The verdict on `answer` typed for `quantity` of the tracking law (app.check.tracking)."""
    name = None
    n = None
    if body.robot is not None:
        try:
            d = await description_of(body.robot)
        except RequestError as error:
            raise RequestError((*WHERE, *error.loc[1:]), error.msg, error.kind, error.value) from None
        name, n = d.name, d.n
    if body.kind != "passivity" and body.Lambda is not None:
        raise RequestError((*WHERE, "Lambda"), "Lambda is a gain of the passivity law only", "value_error")
    gains = {k: v for k, v in (("Kp", body.Kp), ("Kd", body.Kd), ("Lambda", body.Lambda)) if v is not None}
    for key, value in gains.items():
        if n is None:
            n = len(value)
        if len(value) != n:
            raise RequestError((*WHERE, key), f"must have {n} entries, one per joint", "value_error")
    table = answers.numbers(body.kind, gains)
    names = ["error_dynamics", *table]
    if quantity not in names:
        raise UnknownQuantity(f"the {body.kind} law", quantity, names)
    out = {"tracking": body.kind, "quantity": quantity} | ({"robot": name} if name else {})
    if quantity == "error_dynamics":
        verdict = await commands.read_async(answer, answers.judge_dynamics, body.kind, n, gains)
        return {**out, **verdict}
    meaning, unit, expected, mistakes = table[quantity]
    read = await commands.read_async(answer)
    verdict = judge_number(read["value"], expected, abs(expected), quantity, unit, mistakes)
    verdict["checks"]["meaning"] = meaning
    return {
        **out,
        "decided_by": "numeric",
        "answer_read_as": read["answer_read_as"],
        **verdict,
        "feedback_ascii": verdict["feedback"],
    }
