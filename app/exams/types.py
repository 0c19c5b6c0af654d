"""The exercise types an exam may name: the engine's (their parameters as their routes take them) and
the course's types rplab does not solve yet (named, so a typo is told apart from a type still to come)."""

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict

from app.robots.control.interaction import contact_target
from app.robots.exercises import profiles

Number = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=-1e6, le=1e6)]
Positive = Annotated[float, Strict(), Field(gt=0, le=1e6, allow_inf_nan=False)]
Expression = Annotated[str, Field(min_length=1, max_length=200)]
Constants = Annotated[
    dict[Annotated[str, Field(max_length=16)], Number], Field(default_factory=dict, max_length=16)
]
Joint = Annotated[int, Strict(), Field(ge=1, le=6)]


class Parameters(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    def body(self) -> dict:
        """The JSON body of the type's route, the robot left out."""
        return self.model_dump(exclude_none=True)


class DynamicModel(Parameters):
    """M(q), c, g by Lagrange; the quantities asked are checked by the robot checker."""

    asked: list[Annotated[str, Field(max_length=8)]] = Field(
        default_factory=list, max_length=64, description="checkable names: M11, c1, g2, tau1, Jx1, ..."
    )


class MomentumIntegral(Parameters):
    """h = integral of p = M(q) dq along q(t) over [0, T]."""

    q: list[Expression] = Field(max_length=6, description="q_i(t), one per joint [rad or m]")
    constants: Constants
    T: float = Field(ge=1e-3, le=1000, allow_inf_nan=False, description="duration [s]")


class OptimalVelocity(Parameters):
    """The kinetic-energy-optimal dq with the first na momenta fixed to c."""

    q: list[Number] = Field(max_length=6)
    na: int = Field(ge=1, le=5)
    c: list[Number] = Field(max_length=5)


class Profile(Parameters):
    shape: Literal[profiles.SHAPES]  # type: ignore[valid-type]
    start: list[Number] = Field(max_length=6)
    end: list[Number] = Field(max_length=6)
    ramp: float = Field(default=0.25, gt=0, le=0.5, allow_inf_nan=False)


class MinTime(Parameters):
    """The minimum motion time T* along a path q(s), s = t/T, under |tau_i| <= tau_max_i."""

    q: list[Expression] | None = Field(default=None, max_length=6)
    profile: Profile | None = None
    constants: Constants
    tau_max: list[Positive] = Field(max_length=6)


class Equilibria(Parameters):
    """Where g(q) vanishes for the free joints, the others held at q."""

    q: list[Number] = Field(max_length=6)
    free: list[Joint] = Field(min_length=1, max_length=6)


class FaultIn(Parameters):
    joint: Joint
    value: Number = Field(description="the torque or force lost from the commanded one [N m or N]")
    t0: float = Field(default=0.0, ge=0, le=60, allow_inf_nan=False, description="when it starts [s]")


class FaultResidual(Parameters):
    """The momentum residual of an actuator fault: the body of its route, the robot left out."""

    q0: list[Number] = Field(max_length=6, description="q(0), at rest [rad or m]")
    T: float = Field(gt=0, le=20, allow_inf_nan=False, description="duration [s]")
    samples: int = Field(default=201, ge=2, le=4001)
    K_O: list[Annotated[float, Strict(), Field(gt=0, le=1000, allow_inf_nan=False)]] = Field(
        max_length=6, description="the residual's diagonal gain [1/s]"
    )
    fault: FaultIn


class Redundancy(Parameters):
    """Redundancy resolution at one instant: the body of its route, the robot left out."""

    model_config = ConfigDict(extra="allow", strict=True)


Diagonal = Annotated[list[Positive], Field(min_length=1, max_length=6)]
Vector = Annotated[list[Number], Field(max_length=6)]


class ElasticJointsPD(Parameters):
    """Motor-side PD of a robot with elastic joints (the body of its route, the robot left out)."""

    K: Diagonal = Field(description="the joints' stiffness, diagonal [N m/rad or N/m]")
    B: Diagonal = Field(description="the motors' inertia, diagonal [kg m² or kg]")
    Kp: Diagonal = Field(description="the diagonal of K_P")
    Kd: Diagonal = Field(description="the diagonal of K_D")
    q_d: Vector = Field(description="the links' set point [rad or m]; without gravity theta_d = q_d")
    q0: Vector | None = None
    theta0: Vector | None = None
    dq0: Vector | None = None
    dtheta0: Vector | None = None
    gravity: bool = Field(default=False, description="the exercise's robot moves without gravity")
    T: float = Field(default=20.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: int = Field(default=401, ge=3, le=2001)


class UnderactuatedEquilibria(Parameters):
    """Forced equilibria of a robot with unactuated joints and a state feedback on the linear model
    (the body of its route, the robot left out)."""

    unactuated: list[Joint] | None = Field(
        default=None, max_length=5, description="the joints without an actuator (default: the last)"
    )
    q_bar: Vector = Field(description="the actuated joints' values, the unactuated ones a guess [rad or m]")
    tau_bar: Vector | None = Field(default=None, description="a constant torque, one per actuated joint")
    poles: list[Annotated[float, Strict(), Field(lt=0, ge=-1e3, allow_inf_nan=False)]] | None = Field(
        default=None, max_length=12, description="the closed loop's real poles [1/s]; default: LQR"
    )
    perturbation: float = Field(default=0.05, ge=-0.5, le=0.5, allow_inf_nan=False, description="[rad or m]")
    T: float = Field(default=8.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: int = Field(default=81, ge=2, le=2001)


class ElasticTransmission(Parameters):
    """Two masses B and M, a pulley and a damped spring under gravity (the body of its route)."""

    B: float = Field(ge=1e-3, le=1e4, allow_inf_nan=False)
    M: float = Field(ge=1e-3, le=1e4, allow_inf_nan=False)
    K: float = Field(ge=1e-3, le=1e5, allow_inf_nan=False)
    D: float = Field(default=0.0, ge=0, le=1e4, allow_inf_nan=False)
    F_theta: float = Field(ge=1e-6, le=1e4, allow_inf_nan=False)
    F_q: float = Field(ge=1e-6, le=1e4, allow_inf_nan=False)
    g0: float = Field(default=9.81, ge=0, le=100, allow_inf_nan=False)
    Kp: float = Field(ge=1e-3, le=1e5, allow_inf_nan=False)
    q_d: Number
    x0: list[Number] = Field(default=[0.0, 0.0, 0.0, 0.0], min_length=4, max_length=4)
    T: float = Field(default=20.0, ge=1e-3, le=60, allow_inf_nan=False)
    samples: int = Field(default=201, ge=3, le=2001)


Point = Annotated[list[Number], Field(min_length=2, max_length=3)]


class CompliantWall(Parameters):
    """A compliant plane: it pushes the tool out along `normal` with Ke delta + De delta-dot, never pulls."""

    point: Point = Field(description="a point of the wall, one entry per tool component [m]")
    normal: Point = Field(description="its normal, out of the wall toward the robot")
    stiffness: Positive = Field(description="K_e [N/m]")
    damping: float = Field(default=0.0, ge=0, le=1e5, allow_inf_nan=False, description="D_e [N s/m]")


class ContactForceControl(Parameters):
    """A 1-D contact task against a compliant wall: the target impedance along its normal with the
    desired force F_d in place of the measured one, a position loop along it (the seed's Ex. 4)."""

    wall: CompliantWall
    M_d: Positive = Field(description="the target's inertia along the normal [kg]")
    D_d: Positive = Field(description="its damping [N s/m]")
    K_d: Positive = Field(description="its stiffness [N/m]")
    F_d: Positive = Field(description="the force to apply to the wall [N]")
    K_P: Positive = Field(description="the position loop's stiffness along the wall [1/s²]")
    K_D: Positive = Field(description="its damping [1/s]")
    x_E: Point = Field(description="the set point of the tool (the contact point) [m]")
    q0: Vector = Field(description="q(0) [rad or m]")
    dq0: Vector | None = Field(default=None, description="dq(0) [rad/s or m/s] (default 0)")
    T: float = Field(default=2.0, ge=1e-3, le=60, allow_inf_nan=False, description="duration [s]")
    samples: int = Field(default=201, ge=2, le=2001)

    def body(self) -> dict:
        """The interaction route's body: the target's matrices n nᵀ (M_d, D_d, K_d) + (I − n nᵀ) (1, K_D,
        K_P) and the force −F_d n, built by the engine, as a reader posts them."""
        m = len(self.x_E)
        target = contact_target(
            self.wall.normal, self.M_d, self.D_d, self.K_d, self.F_d, self.K_P, self.K_D, self.x_E, m
        )
        controller = {
            "law": "impedance",
            "force": target.force,
            **{k: _diagonal_or_full(getattr(target, k)) for k in ("M_d", "D_d", "K_d")},
            "x_d": list(self.x_E),
            "F_d": [float(v) + 0.0 for v in target.F_d],  # + 0.0: no -0.0 in the call shown
        }
        out = {"q0": self.q0, "T": self.T, "samples": self.samples, "controller": controller}
        return out | ({} if self.dq0 is None else {"dq0": self.dq0}) | {"environment": self.wall.body()}


def _diagonal_or_full(matrix) -> list:
    """A matrix as the route takes it: its diagonal if it has nothing else, else its rows."""
    rows = np.asarray(matrix, dtype=float)
    if np.count_nonzero(rows - np.diag(np.diag(rows))) == 0:
        return [float(v) + 0.0 for v in np.diag(rows)]
    return [[float(v) + 0.0 for v in row] for row in rows]


# name -> (its parameters, the route that solves it, whether the page solves it while rendering: the
# others are asked of their route by the page when a student opens the solution)
ENGINE: dict[str, tuple[type[Parameters], str, bool]] = {
    "dynamic-model": (DynamicModel, "/api/robots/model", True),
    "momentum-integral": (MomentumIntegral, "/api/robots/momentum-integral", True),
    "optimal-velocity": (OptimalVelocity, "/api/robots/optimal-velocity", True),
    "min-time": (MinTime, "/api/robots/min-time", True),
    "equilibria": (Equilibria, "/api/robots/equilibria", True),
    "redundancy": (Redundancy, "/api/robots/redundancy", False),
    "fault-residual": (FaultResidual, "/api/robots/collision/simulate", True),
    "elastic-joints-pd": (ElasticJointsPD, "/api/robots/control/elastic", True),
    "elastic-transmission": (ElasticTransmission, "/api/robots/control/elastic-transmission", True),
    "contact-force-control": (ContactForceControl, "/api/robots/interaction/simulate", True),
    "underactuated-equilibria": (UnderactuatedEquilibria, "/api/robots/control/underactuated", True),
}

# The course's exercise types rplab does not solve yet: what each one is about.
NOT_YET: dict[str, str] = {
    "moving-frames-kinetic-energy": "the kinetic energy by the recursive moving-frames algorithm",
}


def names() -> str:
    """Every type an exam may name, for the mistake that names an unknown one."""
    return f"rplab solves {', '.join(ENGINE)}; not yet solvable: {', '.join(NOT_YET)}"
