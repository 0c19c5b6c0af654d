"""Regulation under gravity and elastic joints on any robot, and the elastic transmission (thin routes)."""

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
from app.robots.control import elastic, regulation, transmission
from app.robots.control.gravity_bound import GravityBound, gravity_bound
from app.robots.control.laws import gain_matrix
from app.robots.control.plant import plant
from app.robots.exercises.budget import SOLVE_SECONDS, SOLVING
from app.robots.field_error import FieldError
from app.services.models import Intractable, model_of

router = APIRouter(tags=["robots: control"])

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Positive = Annotated[float, Strict(), Field(gt=0, le=1e7, allow_inf_nan=False)]
Vector = Annotated[list[Number], Field(max_length=6)]
Diagonal = Annotated[list[Positive], Field(min_length=1, max_length=6)]
Gain = Annotated[
    list[Positive] | list[Annotated[list[Number], Field(max_length=6)]],
    Field(
        max_length=6, description="its diagonal [n], or the whole symmetric positive definite matrix [n][n]"
    ),
]
Range = Annotated[list[Number], Field(min_length=2, max_length=2)]
Ranges = Annotated[
    list[Range | None],
    Field(
        max_length=6,
        description="per joint [lo, hi] (rad or m), null for the default: the whole turn for a revolute "
        "joint; a sliding joint g depends on needs its range (its d is unbounded)",
    ),
]

BOUND_TEXT = "‖∂g/∂q (q)‖₂ ≤ α for every q"
REGULATION_STATEMENT = (
    "if λ_min(Kp) > α, q_d is the unique equilibrium of τ = Kp (q_d − q) − Kd q̇ + g(q_d) and it is globally "
    "asymptotically stable (sufficient, not necessary)"
)
LEARNING_STATEMENT = (
    "(a) λ_min(Kp) > α and (b) γ ≥ 2 make the steady states q_i converge to q_d and u_i to g(q_d) from any "
    "q_0: ‖e_i‖ ≤ α / (γ λ_min(Kp) − α) ‖e_{i−1}‖ (De Luca and Panzieri, Int. J. Adaptive Control and "
    "Signal Processing 7(5), 1993)"
)
ELASTIC_STATEMENT = (
    "if λ_min([[K, −K], [−K, K + Kp]]) > α, (q_d, θ_d, 0, 0) with θ_d = q_d + K⁻¹ g(q_d) is the unique "
    "equilibrium of u = Kp (θ_d − θ) − Kd θ̇ + g(q_d) and it is globally asymptotically stable (Tomei, IEEE "
    "TAC 36(10), 1991); without gravity α = 0 and it holds for every Kp, Kd > 0"
)


def _optional(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


def _gain_schema(n: int) -> dict:
    """A gain of an n-joint robot: its diagonal (n entries > 0) or an n x n matrix (JSON Schema; that
    the matrix is symmetric positive definite no schema states)."""
    row = {"type": "array", **entries(n)}
    return {"anyOf": [{"type": "array", **entries(n)}, {"type": "array", "items": row, **entries(n)}]}


def _sized(vectors: tuple[str, ...], optional: tuple[str, ...]):
    """The fields with one entry per joint, for a robot of n joints (JSON Schema)."""

    def sized(n: int, names: list[str] | None) -> dict:
        joints = {"type": "array", **entries(n)}
        return (
            dict.fromkeys(vectors, joints)
            | {k: _optional(joints) for k in optional}
            | {"Kp": _gain_schema(n), "Kd": _gain_schema(n), "ranges": _optional(joints)}
            | overrides(names)
        )

    return sized


class Strict_(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class RegulationIn(Strict_):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {"robot": "2R", "law": "pd-constant-gravity", "q_d": [0.3, 0.5], "Kp": [60, 60], "Kd": [8, 8]}
            ],
            "anyOf": per_robot(_sized(("q_d",), ("q0", "dq0")), names=True),
        },
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    law: Literal["pd-constant-gravity", "iterative-gravity"] = Field(
        description="pd-constant-gravity: τ = Kp (q_d − q) − Kd q̇ + g(q_d); iterative-gravity: "
        "τ = γ Kp (q_d − q) − Kd q̇ + u_{i−1}, u_i updated at each steady state (u_0 = 0)"
    )
    q_d: Vector = Field(description="the set point [rad or m]")
    q0: Vector | None = Field(default=None, description="q(0) [rad or m]; zeros if left out")
    dq0: Vector | None = Field(default=None, description="dq(0) [rad/s or m/s]; zeros if left out")
    Kp: Gain
    Kd: Gain
    gamma: float = Field(default=2.0, gt=0, le=100, allow_inf_nan=False, description="iterative-gravity: γ")
    iterations: Count = Field(default=6, ge=1, le=20, description="iterative-gravity: how many")
    T: float = Field(
        default=10.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s] (of each iteration)"
    )
    samples: Count = Field(default=201, ge=2, le=2001, description="per simulation (per iteration)")
    ranges: Ranges | None = None


class ElasticIn(Strict_):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "robot": "2R",
                    "K": [500, 500],
                    "B": [0.1, 0.1],
                    "Kp": [80, 80],
                    "Kd": [6, 6],
                    "q_d": [0.3, 0.5],
                    "T": 10,
                }
            ],
            "anyOf": per_robot(_sized(("q_d", "K", "B"), ("q0", "theta0", "dq0", "dtheta0")), names=True),
        },
    )
    robot: RobotSpec
    values: dict[ParameterName, DescriptionNumber] | None = Field(default=None, max_length=64)
    K: Diagonal = Field(description="the joints' stiffness, diagonal [N m/rad or N/m]")
    B: Diagonal = Field(description="the motors' inertia (after the reduction), diagonal [kg m² or kg]")
    Kp: Gain
    Kd: Gain
    q_d: Vector = Field(description="the links' set point [rad or m] (θ_d = q_d + K⁻¹ g(q_d))")
    q0: Vector | None = Field(default=None, description="q(0); zeros if left out")
    theta0: Vector | None = Field(default=None, description="θ(0); zeros if left out")
    dq0: Vector | None = None
    dtheta0: Vector | None = None
    gravity: bool = Field(default=True, description="false: the robot moves without gravity (g = 0)")
    T: float = Field(default=10.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: Count = Field(default=201, ge=2, le=2001)
    ranges: Ranges | None = None


Mass = Annotated[float, Strict(), Field(ge=1e-3, le=1e4, allow_inf_nan=False)]
Stiffness = Annotated[float, Strict(), Field(ge=1e-3, le=1e5, allow_inf_nan=False)]
Friction = Annotated[float, Strict(), Field(ge=1e-6, le=1e4, allow_inf_nan=False)]


class TransmissionIn(Strict_):
    """The two masses, their spring and dissipation, the gain and the goal (not a robot of the catalogue)."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"B": 1, "M": 2, "K": 100, "D": 0.5, "F_theta": 2, "F_q": 1, "Kp": 50, "q_d": 0.3}]
        },
    )
    robot: RobotSpec | None = Field(
        default=None,
        description="not read: the system is two masses; accepted so an exam's call may carry it",
    )
    # physical ranges (no denormal mass: K / B stays finite); a mix too stiff for the loop's budget is
    # refused naming Kp
    B: Mass = Field(description="the motor mass [kg]")
    M: Mass = Field(description="the load mass [kg]")
    K: Stiffness = Field(description="the spring's stiffness [N/m]")
    D: float = Field(
        default=0.0, ge=0, le=1e4, allow_inf_nan=False, description="the spring's damping [N s/m]"
    )
    F_theta: Friction = Field(description="the motor mass's viscous friction [N s/m]")
    F_q: Friction = Field(description="the load mass's viscous friction [N s/m]")
    g0: float = Field(default=9.81, ge=0, le=100, allow_inf_nan=False, description="gravity along q [m/s²]")
    Kp: Stiffness = Field(description="τ = −M g0 + Kp (θ_d − θ) [N/m]")
    q_d: Number = Field(description="the load's goal height [m]")
    x0: Annotated[list[Number], Field(min_length=4, max_length=4)] = Field(
        default=[0.0, 0.0, 0.0, 0.0], description="(θ, q, θ̇, q̇) at t = 0 [m, m/s]"
    )
    T: float = Field(default=20.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: Count = Field(default=201, ge=2, le=2001)


class Out(BaseModel):
    model_config = ConfigDict(extra="allow")


def _length(name: str, values, n: int) -> np.ndarray:
    if values is None:
        return np.zeros(n)
    if len(values) != n:
        raise RequestError(("body", name), f"must have {n} entries, one per joint", "value_error")
    return np.asarray(values, dtype=float)


def _gain(name: str, value, n: int) -> np.ndarray:
    try:
        return gain_matrix(value, n, name)
    except (ValueError, TypeError):
        raise RequestError(
            ("body", name), f"must be a diagonal of {n} entries or a {n} x {n} matrix", "value_error"
        ) from None
    except FieldError as error:
        raise RequestError(("body", name), error.rule, "value_error") from error


def _solve(fn, *args):
    """Run a solve, turning the engine's refusals into 422s that name the field."""
    try:
        return fn(*args)
    except FieldError as error:
        raise RequestError(("body", *_loc(error.field)), error.rule, "value_error") from error
    except np.linalg.LinAlgError as error:
        raise RequestError(("body",), f"singular request: {error}", "singular") from error
    except (ArithmeticError, ValueError) as error:
        raise RequestError(
            ("body",), f"no finite solution for these numbers: {error}", "no_solution"
        ) from error


async def _robot(body) -> robots.Description:
    """The robot at the request's values, its model derived in a bounded worker where it can be (alpha is
    then proven from sympy's dg/dq; a robot too large to derive is bounded by sampling)."""
    d = await description_of(body.robot)
    at = await values_of(d, body.values)
    with contextlib.suppress(Intractable):
        await model_of(at, loc=values_loc(d, body.values))
    await asyncio.to_thread(robots.dynamics, at)
    return at


def _bound(b: GravityBound) -> dict:
    return {
        "alpha": finite("alpha", b.alpha),
        "found": finite("alpha", b.found),
        "at": finite("alpha", b.at),
        "proven": b.proven,
        "method": b.method,
        "text": BOUND_TEXT,
    }


def _regulation_job(d: robots.Description, body: RegulationIn) -> dict:
    n = d.n
    q_d, q0, dq0 = _length("q_d", body.q_d, n), _length("q0", body.q0, n), _length("dq0", body.dq0, n)
    Kp, Kd = _gain("Kp", body.Kp, n), _gain("Kd", body.Kd, n)
    p = plant(d)
    b = gravity_bound(
        d, None if body.ranges is None else [None if r is None else tuple(r) for r in body.ranges]
    )
    out: dict = {"alpha": _bound(b), "g_qd": finite("g", p.g(q_d))}
    lyapunov = {
        "V_text": regulation.V_TEXT,
        "V_latex": regulation.V_LATEX,
        "Vdot_text": regulation.VDOT_TEXT,
        "Vdot_latex": regulation.VDOT_LATEX,
    }
    if body.law == "pd-constant-gravity":
        u = p.g(q_d)
        lam, holds = regulation.gain_condition(Kp, b.alpha)
        out["condition"] = {
            "lambda_min_Kp": lam,
            "alpha": b.alpha,
            "holds": bool(holds),
            "statement": REGULATION_STATEMENT,
        }
        rest = regulation.equilibria(p, Kp, u, q_d)
        loop = regulation.simulate(p, Kp, Kd, u, q_d, q0, dq0, body.T, body.samples)
        out["lyapunov"] = lyapunov | {"note": "γ = 1, u = g(q_d)"}
    else:
        rest = regulation.equilibria(p, body.gamma * Kp, p.g(q_d), q_d)
        learning = regulation.iterative_learning(
            p, Kp, Kd, body.gamma, q_d, q0, body.iterations, body.T, body.samples, b.alpha
        )
        loop = learning.loop
        lam, holds = regulation.gain_condition(Kp, b.alpha, body.gamma)
        out["condition"] = {
            "lambda_min_Kp": lam,
            "alpha": b.alpha,
            "gamma": body.gamma,
            "holds": bool(holds),
            "ratio": learning.ratio if np.isfinite(learning.ratio) else None,
            "statement": LEARNING_STATEMENT,
        }
        out["iterations"] = [
            {"q": finite("q", it.q), "u": finite("u", it.u), "error": it.error, "settled": it.settled}
            for it in learning.iterations
        ]
        out["lyapunov"] = lyapunov | {"note": "per iteration, with u = u_{i−1}; V jumps when u is updated"}
    out["equilibria"] = [
        {"q": finite("q", e.q), "stable": e.stable, "stiffness_eigenvalues": finite("q", e.stiffness)}
        for e in rest
    ]
    out["simulation"] = {
        "t": finite("t", loop.t),
        "q": finite("q", loop.q),
        "dq": finite("dq", loop.dq),
        "tau": finite("tau", loop.tau),
        "V": finite("V", loop.V),
        "Vdot": finite("Vdot", loop.Vdot),
        "final_error": float(np.linalg.norm(loop.q[-1] - q_d)),
    }
    return out


@router.post(
    "/api/robots/control/regulation",
    response_model=Out,
    summary="PD with constant or learned gravity compensation: alpha, the gain condition, equilibria, V(t)",
)
async def control_regulation(body: RegulationIn) -> dict:
    """The bound alpha on dg/dq, the gain condition, the loop's equilibria and its simulation with V(t)."""
    d = await _robot(body)
    if body.law == "iterative-gravity" and body.T * body.iterations > 120:
        raise RequestError(("body", "iterations"), "iterations × T must be at most 120 s", "value_error")
    return await SOLVING.run(_solve, _regulation_job, d, body, time_limit=SOLVE_SECONDS)


def elastic_job(d: robots.Description, body: ElasticIn) -> dict:
    """The elastic-joint loop: the condition, the rest states, the simulated link and motor motion and V."""
    n = d.n
    q_d = _length("q_d", body.q_d, n)
    K, B = np.diag(_length("K", body.K, n)), np.diag(_length("B", body.B, n))
    Kp, Kd = _gain("Kp", body.Kp, n), _gain("Kd", body.Kd, n)
    p = plant(d) if body.gravity else elastic.weightless(plant(d))
    if body.gravity:
        b = gravity_bound(
            d, None if body.ranges is None else [None if r is None else tuple(r) for r in body.ranges]
        )
        bound: dict | None = _bound(b)
        alpha = b.alpha
    else:
        bound, alpha = None, 0.0
    s = elastic.setup(p, K, B, Kp, Kd, q_d)
    rest = elastic.equilibria(p, s)
    start = [_length(name, getattr(body, name), n) for name in ("q0", "theta0", "dq0", "dtheta0")]
    m = elastic.simulate(p, s, *start, body.T, body.samples)
    return {
        "alpha": bound,
        "theta_d": finite("theta_d", s.theta_d),
        "condition": {
            "lambda_min": s.condition(),
            "alpha": alpha,
            "holds": bool(s.condition() > alpha),
            "statement": ELASTIC_STATEMENT,
        },
        "equilibrium": {"q": finite("q", q_d), "theta": finite("theta", s.theta_d)},
        "equilibria": [
            {"q": finite("q", r.q), "theta": finite("theta", r.theta), "stable": r.stable} for r in rest
        ],
        "lyapunov": {
            "V_text": elastic.V_TEXT,
            "V_latex": elastic.V_LATEX,
            "Vdot_text": elastic.VDOT_TEXT,
            "Vdot_latex": elastic.VDOT_LATEX,
        },
        "simulation": {
            "t": finite("t", m.t),
            "q": finite("q", m.q),
            "theta": finite("theta", m.theta),
            "dq": finite("dq", m.dq),
            "dtheta": finite("dtheta", m.dtheta),
            "u": finite("u", m.u),
            "V": finite("V", m.V),
            "Vdot": finite("Vdot", m.Vdot),
            "final_error": float(np.linalg.norm(m.q[-1] - q_d)),
        },
    }


@router.post(
    "/api/robots/control/elastic",
    response_model=Out,
    summary="Elastic joints under motor-side PD with constant gravity compensation",
)
async def control_elastic(body: ElasticIn) -> dict:
    """theta_d, the condition on K and Kp, the rest states, the link and motor motion and V(t)."""
    d = await _robot(body)
    return await SOLVING.run(_solve, elastic_job, d, body, time_limit=SOLVE_SECONDS)


def transmission_job(body: TransmissionIn) -> dict:
    """The two-mass transmission: its model, the regulation and its proof's numbers, the inverse dynamics."""
    system = transmission.Transmission(body.B, body.M, body.K, body.D, body.F_theta, body.F_q, body.g0)
    motor, load = transmission.model()
    r = transmission.regulate(system, body.Kp, body.q_d, body.x0, body.T, body.samples)
    tau_d, coefficients = transmission.inverse_dynamics(system)
    limit = transmission.load_feedback_limit(system)
    return {
        "model": {"motor": transmission.shown(motor) + " = τ", "load": transmission.shown(load) + " = 0"},
        "tau_d": r.tau_d,
        "theta_d": r.theta_d,
        "hessian": finite("hessian", r.hessian),
        "hessian_eigenvalues": finite("hessian", np.linalg.eigvalsh(r.hessian)),
        "poles": {"real": finite("poles", r.poles.real), "imag": finite("poles", r.poles.imag)},
        "inverse_dynamics": {
            "text": transmission.shown(tau_d) + " (D = 0)",
            "coefficients": coefficients,
            "note": "τ_d = c1 q̇_d + c2 q̈_d + c3 q_d⁽³⁾ + c4 q_d⁽⁴⁾ − M g0, with D = 0",
        },
        "load_feedback_max_Kp": None if not np.isfinite(limit) else limit,
        "simulation": {
            "t": finite("t", r.t),
            "theta": finite("theta", r.theta),
            "q": finite("q", r.q),
            "dtheta": finite("dtheta", r.dtheta),
            "dq": finite("dq", r.dq),
            "tau": finite("tau", r.tau),
            "V": finite("V", r.V),
            "Vdot": finite("Vdot", r.Vdot),
        },
    }


@router.post(
    "/api/robots/control/elastic-transmission",
    response_model=Out,
    summary="Two masses, a pulley and a damped spring: model, regulation, inverse dynamics",
)
async def control_transmission(body: TransmissionIn) -> dict:
    """The model's equations, the equilibrium (tau_d, theta_d), the closed loop's poles and V(t), tau_d(t)."""
    if body.robot is not None:  # not read, but a robot given must be one (422 naming its field otherwise)
        await description_of(body.robot)
    return await SOLVING.run(_solve, transmission_job, body, time_limit=SOLVE_SECONDS)
