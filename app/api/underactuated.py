"""Forced equilibria of a robot with unactuated joints and their stabilization by the linear model (thin route)."""

from typing import Annotated

import numpy as np
import sympy as sp
from fastapi import APIRouter
from pydantic import BaseModel, ConfigDict, Field, Strict

from app import robots, steps
from app.api.control_regulation import Out, _robot, _solve
from app.api.errors import finite
from app.api.robots import DescriptionNumber, ParameterName, RobotSpec, entries, per_robot
from app.robots.control import underactuated
from app.robots.control.plant import plant
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING

router = APIRouter(tags=["robots: control"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Positive = Annotated[float, Strict(), Field(gt=0, le=1e7, allow_inf_nan=False)]
Pole = Annotated[float, Strict(), Field(lt=0, ge=-1e3, allow_inf_nan=False)]
Joint = Annotated[int, Strict(), Field(ge=1, le=6)]


def sized(n: int, _names: list[str] | None) -> dict:
    """The fields whose length the robot's n joints fix (JSON Schema): q_bar n, the state's 2n."""
    states = {"anyOf": [{"type": "array", **entries(2 * n)}, {"type": "null"}]}
    return {"q_bar": entries(n), "poles": states, "Q": states}


class UnderactuatedIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"robot": "2R", "unactuated": [2], "q_bar": [0.3, 1.2]}],
            "anyOf": per_robot(sized),
        },
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    unactuated: list[Joint] | None = Field(
        default=None, max_length=5, description="the joints without an actuator, 1-based (default: the last)"
    )
    q_bar: list[Number] = Field(
        max_length=6,
        description="[rad or m]: the actuated joints are held there and the unactuated ones solved from "
        "g_u(q) = 0 near it; with tau_bar, a guess of the whole equilibrium",
    )
    tau_bar: list[Number] | None = Field(
        default=None, max_length=6, description="the constant torque [N m or N], one per actuated joint"
    )
    poles: list[Pole] | None = Field(
        default=None, max_length=12, description="the closed loop's real poles [1/s], 2n; default: LQR"
    )
    Q: list[Positive] | None = Field(default=None, max_length=12, description="LQR state weights, 2n")
    R: list[Positive] | None = Field(
        default=None, max_length=6, description="LQR input weights, one per input"
    )
    perturbation: float = Field(
        default=0.05,
        ge=-0.5,
        le=0.5,
        allow_inf_nan=False,
        description="added to every joint of q_bar [rad or m]",
    )
    T: float = Field(default=8.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: int = Field(default=81, ge=2, le=2001)


def _shown(name: sp.Symbol, expr: sp.Expr) -> dict:
    return {
        "text": f"{steps.text(name)} = {steps.text(expr)}",
        "mathml": steps.mathml(steps.latex(sp.Eq(name, expr, evaluate=False)), display="inline"),
    }


def underactuated_job(d: robots.Description, body: UnderactuatedIn) -> dict:
    """The families, the equilibrium, A, B, the rank, K, the poles and the nonlinear loop."""
    a = underactuated.analyse(
        d, plant(d), body.unactuated, body.q_bar, body.tau_bar, body.poles, body.Q, body.R,
        body.perturbation, body.T, body.samples,
    )  # fmt: skip
    lin = a.linearization
    model = robots.model(d)
    names = [model.q[j - 1] for j in a.unactuated]
    actuated = underactuated.actuated_joints(d.n, a.unactuated)
    out: dict = {
        "unactuated": a.unactuated,
        "families": [
            {
                "q_u": [_shown(q, e) for q, e in zip(names, f.q_u, strict=True)],
                "tau_bar": [
                    _shown(sp.Symbol(f"tau{j}"), t) for j, t in zip(actuated, f.tau_bar, strict=True)
                ],
            }
            for f in a.families
        ],
        "equilibrium": {"q": finite("q_bar", lin.q_bar), "tau_bar": finite("tau_bar", lin.tau_bar)},
        "A": finite("A", lin.A),
        "B": finite("B", lin.B),
        "G": finite("G", lin.G),
        "rank": a.rank,
        "controllable": a.K is not None,
        "open_loop_poles": _complex(a.open_loop),
        "K": None,
        "closed_loop_poles": None,
        "simulation": None,
    }
    if a.K is not None and a.closed_loop is not None and a.trajectory is not None:
        s = a.trajectory
        error = underactuated.distance_from_equilibrium(lin.q_bar, s)
        out |= {
            "K": finite("K", a.K),
            "closed_loop_poles": _complex(a.closed_loop),
            "simulation": {
                "q0": finite("q0", a.q0),
                "t": finite("t", s.t),
                "q": finite("q", s.q),
                "dq": finite("dq", s.dq),
                "tau": finite("tau", s.tau),
                "error": finite("error", error),
            },
        }
    return out


def _complex(values: np.ndarray) -> dict:
    return {"real": finite("poles", values.real), "imag": finite("poles", values.imag)}


@router.post(
    "/api/robots/control/underactuated",
    response_model=Out,
    summary="Forced equilibria of an underactuated robot and a state feedback on its linear model",
)
async def control_underactuated(body: UnderactuatedIn) -> dict:
    """g_u(q) = 0 families, the equilibrium, A, B, Kalman rank, K, poles and the nonlinear closed loop."""
    d = await _robot(body)
    return await SOLVING.run(_solve, underactuated_job, d, body, time_limit=SOLVE_SECONDS)
