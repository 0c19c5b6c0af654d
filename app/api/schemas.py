"""Pydantic models of the JSON API (docs/api.md is written from them): every field with its unit, its rule and a default where one exists.

Numbers are JSON numbers only (strict mode: "2" or true is not a number), finite
(NaN, Infinity and overflowing literals are rejected) and at most LIMIT in
magnitude, so every answer stays a finite float. Unknown fields are rejected, so
a typo such as "M2" is reported instead of silently taking a default.
"""

from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationInfo, field_validator

from app.exercises import ex4, ex5
from app.exercises.rp import DEFAULT_ROBOT, MEANINGS, RULES, SUMS, UNITS
from app.exercises.trajectory import DEFAULT_TRAJECTORY
from app.exercises.trajectory import UNITS as TRAJECTORY_UNITS
from app.robots.exercises.optimal_velocity import MAX_JOINTS as GENERAL_MAX_JOINTS

# Largest magnitude of any number in a request (SI units): generous for a
# classroom robot, small enough that no formula of the exam overflows.
LIMIT = 1e6
# Ex. 4 simulation bounds: the work per request is at most MAX_STEPS RK4 steps.
MAX_DURATION = 20.0
MIN_DT = 1e-4
MAX_DT = 0.05
MAX_STEPS = min(20_000, ex4.MAX_SIMULATION_STEPS)
# duration / dt <= MAX_STEPS as JSON Schema can state it: (smallest dt, longest duration) bands.
STEP_BANDS = [(1e-3, 20.0), (5e-4, 10.0), (2e-4, 4.0), (1e-4, 2.0)]
DEFAULT_DURATION, DEFAULT_DT = 4.0, 1e-3
MIN_T = 1e-3  # shortest motion time of trajectory (1), s

DEFAULT_GAINS = ex4.Gains()
DEFAULT_TASK = ex4.Task()
DEFAULT_WALL = ex4.Wall()
DEFAULT_Q0 = [0.0, 0.3]  # rad, m: the end-effector starts clear of the default wall


class Strict(BaseModel):
    """Base of every request model: JSON numbers only, no unknown fields."""

    model_config = ConfigDict(strict=True, extra="forbid")


def number(description: str, unit: str, default=..., **rules) -> object:
    """A finite JSON number with its unit in the description, within +-LIMIT unless told otherwise."""
    rules.setdefault("le", LIMIT)
    if "gt" not in rules and "ge" not in rules:
        rules["ge"] = -LIMIT
    return Field(default, description=f"{description} [{unit}]", allow_inf_nan=False, **rules)


Finite = Annotated[float, Field(allow_inf_nan=False, ge=-LIMIT, le=LIMIT)]


def _whole_number(value: object) -> object:
    # JSON Schema counts 3.0 as an integer; strict mode alone would refuse it.
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


Count = Annotated[int, BeforeValidator(_whole_number)]
# A joint or frame number, 1..6. The bounds stand before the validator: after it, pydantic writes them
# into the schema as "ge"/"le", which JSON Schema does not know (a fuzzer then sends link = -9e12).
JointNumber = Annotated[int, Field(ge=1, le=6), BeforeValidator(_whole_number)]


def vector(description: str, unit: str, length: int = 2, default=...) -> object:
    """A list of `length` finite numbers."""
    return Field(default, description=f"{description} [{unit}]", min_length=length, max_length=length)


# ---------------------------------------------------------------- shared objects


def _robot_field(name: str) -> object:
    strict, lower = RULES[name]
    bound = {"gt": lower} if strict else {"ge": lower}
    rule = f"{'>' if strict else '>='} {lower:g}"
    return number(f"{MEANINGS[name]}; {rule}", UNITS[name], getattr(DEFAULT_ROBOT, name), **bound)


def _one_term_positive() -> list[dict]:
    """The engine's sums that must be > 0 (I1 + I2 + m1 dc1^2: M(q) regular at q2 = 0) as JSON Schema says
    them: one term positive, each term by its one name whose bound admits 0 (m1 > 0 already), so one of
    I1, I2, dc1 is positive (a missing one takes its positive default)."""
    out = []
    for rule in SUMS:
        for monomial in rule.monomials:
            loose = [name for name, _ in monomial if not RULES[name][0]]
            if len(loose) != 1:
                raise ValueError(f"{rule.rule}: a term with one name that may be 0, not {loose}")
            out.append({"properties": {loose[0]: {"exclusiveMinimum": 0}}})
    return out


POSITIVE_INERTIA = _one_term_positive()


class RobotIn(Strict):
    """The RP robot's parameters (Fig. 1); a missing field takes the default of GET /api/robot.

    I1 + I2 + m1 dc1^2 must be positive: one of I1, I2, dc1 is > 0.
    """

    model_config = ConfigDict(
        json_schema_extra={"examples": [DEFAULT_ROBOT.as_dict()], "anyOf": POSITIVE_INERTIA}
    )

    l1: float = _robot_field("l1")
    l2: float = _robot_field("l2")
    dc1: float = _robot_field("dc1")
    m1: float = _robot_field("m1")
    m2: float = _robot_field("m2")
    I1: float = _robot_field("I1")
    I2: float = _robot_field("I2")
    g0: float = _robot_field("g0")


def _trajectory_field(name: str, description: str, **rules) -> object:
    return number(description, TRAJECTORY_UNITS[name], getattr(DEFAULT_TRAJECTORY, name), **rules)


class TrajectoryIn(Strict):
    """Eq. (1): q1(t) = a + b (1 - cos(pi t / T)), q2(t) = k, t in [0, T]."""

    model_config = ConfigDict(json_schema_extra={"examples": [DEFAULT_TRAJECTORY.as_dict()]})

    a: float = _trajectory_field("a", "initial angle of joint 1")
    b: float = _trajectory_field("b", "half the rotation of joint 1; > 0", gt=0)
    k: float = _trajectory_field("k", "constant position of the prismatic joint; > 0", gt=0)
    T: float = _trajectory_field("T", f"motion time; >= {MIN_T:g}", ge=MIN_T)


class TrajectoryShapeIn(Strict):
    """Eq. (1) without its duration: T is the unknown of Ex. 5."""

    model_config = ConfigDict(json_schema_extra={"examples": [{"a": 0.3, "b": 0.6, "k": 0.4}]})

    a: float = _trajectory_field("a", "initial angle of joint 1")
    b: float = _trajectory_field("b", "half the rotation of joint 1; > 0", gt=0)
    k: float = _trajectory_field("k", "constant position of the prismatic joint; > 0", gt=0)
    T: float | None = Field(
        None, description="ignored if sent (the motion time is the unknown T*) [s]", allow_inf_nan=False
    )


class GainsIn(Strict):
    """Target impedance (2) along x and position loop (3) along y; all > 0."""

    model_config = ConfigDict(json_schema_extra={"examples": [vars(DEFAULT_GAINS)]})

    Md: float = number("desired apparent mass along x; > 0", ex4.UNITS["Md"], DEFAULT_GAINS.Md, gt=0)
    Dd: float = number("desired damping along x; > 0", ex4.UNITS["Dd"], DEFAULT_GAINS.Dd, gt=0)
    Kd: float = number("desired stiffness along x; > 0", ex4.UNITS["Kd"], DEFAULT_GAINS.Kd, gt=0)
    KD: float = number("velocity gain along y; > 0", ex4.UNITS["KD"], DEFAULT_GAINS.KD, gt=0)
    KP: float = number("position gain along y; > 0", ex4.UNITS["KP"], DEFAULT_GAINS.KP, gt=0)


class WallIn(Strict):
    """The compliant, frictionless wall x = xE of Ex. 4."""

    model_config = ConfigDict(json_schema_extra={"examples": [vars(DEFAULT_WALL)]})

    stiffness: float = number("wall stiffness Ke; > 0", ex4.UNITS["stiffness"], DEFAULT_WALL.stiffness, gt=0)
    damping: float = number("wall damping De; >= 0", ex4.UNITS["damping"], DEFAULT_WALL.damping, ge=0)


def _robot() -> object:
    return Field(default_factory=RobotIn, description="robot parameters; missing fields take defaults")


def _trajectory() -> object:
    return Field(default_factory=TrajectoryIn, description="trajectory (1); missing fields take defaults")


def _example(any_of: list[dict] | None = None, **body) -> ConfigDict:
    """The model's example; `any_of`: cross-field rules as JSON Schema alternatives."""
    extra: dict = {"examples": [body]}
    if any_of:
        extra["anyOf"] = any_of
    return ConfigDict(json_schema_extra=extra)


# ---------------------------------------------------------------- GET /api/robot


class RobotOut(BaseModel):
    """Defaults and units of every shared object."""

    robot: dict[str, float] = Field(description="default robot parameters (SI units)")
    units: dict[str, str] = Field(description="unit of each robot parameter")
    meanings: dict[str, str] = Field(description="meaning of each robot parameter")
    rules: dict[str, str] = Field(description="valid range of each robot parameter")
    trajectory: dict[str, float] = Field(description="default trajectory (1)")
    trajectory_units: dict[str, str] = Field(description="unit of each trajectory parameter")
    gains: dict[str, float] = Field(description="default gains of Ex. 4")
    task: dict[str, float] = Field(description="default Fd [N], xE [m], yE [m] of Ex. 4")
    wall: dict[str, float] = Field(description="default wall of Ex. 4")
    ex4_units: dict[str, str] = Field(description="unit of each gain, task and wall parameter")
    limits: dict[str, float] = Field(
        description="upper limits of requests (magnitude, steps, samples, joints)"
    )


# ---------------------------------------------------------------- Exercise 1


class Formula(BaseModel):
    """A symbolic result: LaTeX to display, text in the syntax /api/check accepts."""

    symbol: str = Field(description="LaTeX of the left-hand side, e.g. M(q)")
    latex: str = Field(description="LaTeX of the expression (sin q1, cos q1 written s1, c1)")
    text: str = Field(description="plain expression in the syntax of /api/check (matrices as lists of rows)")


class StepOut(BaseModel):
    """One step of the Lagrangian derivation."""

    key: str
    title: str
    latex: str = Field(description="the equation in LaTeX")
    mathml: str = Field(description="the equation in MathML Core")
    text: str = Field(description="the right-hand side in the syntax of /api/check")


class DifferenceOut(BaseModel):
    """A formula where the printed solution and the derivation disagree."""

    exercise: int
    quantity: str
    printed: Formula
    derived: Formula
    explanation: str


class RemarkOut(BaseModel):
    """A point where the printed text leads to a wrong conclusion."""

    exercise: int
    key: str
    text: str


class MinimalityOut(BaseModel):
    """Ex. 1b: is the parametrization with r = 3 coefficients minimal?"""

    r: int = Field(description="number of dynamic coefficients")
    rank_of_stacked_regressor: int = Field(description="numerical rank of Y stacked over random states")
    balanced_rank: int = Field(description="rank of the 2-column regressor when dc1 = 0")
    balanced_coefficients: list[str] = Field(description="the coefficients left when dc1 = 0")
    horizontal_rank: int = Field(description="rank of the stacked regressor when g0 = 0")
    discussion: str
    balanced_a: Formula = Field(description="the coefficients when dc1 = 0")
    balanced_Y: Formula = Field(description="their 2x2 regressor when dc1 = 0")


class ModelOut(BaseModel):
    """Ex. 1: the symbolic dynamic model, step by step from the Lagrangian."""

    steps: list[StepOut] = Field(description="every step of the derivation, in order")
    M: Formula = Field(description="inertia matrix [kg m^2, kg m; kg m, kg]")
    c: Formula = Field(description="Coriolis and centrifugal vector [N m, N]")
    g: Formula = Field(description="gravity vector [N m, N]")
    C1: Formula = Field(description="Christoffel matrix of the first row, c1 = dq^T C1 dq")
    C2: Formula = Field(description="Christoffel matrix of the second row, c2 = dq^T C2 dq")
    Y: Formula = Field(description="regressor, tau = Y a")
    a: Formula = Field(description="dynamic coefficients in the exam's choice and order")
    coefficients: Formula = Field(description="the same as a")
    r: int = Field(description="number of dynamic coefficients (3)")
    minimality: MinimalityOut
    differences: list[DifferenceOut] = Field(description="where the printed solution is wrong")
    remarks: list[RemarkOut] = Field(description="remarks on the printed text")


class DynamicsIn(Strict):
    """A state of the robot: joint positions, velocities, accelerations."""

    model_config = _example(robot=DEFAULT_ROBOT.as_dict(), q=[0.4, 0.3], dq=[0.5, -0.2], ddq=[1.0, 0.5])

    robot: RobotIn = _robot()
    q: list[Finite] = vector("joint positions (q1, q2)", "rad, m")
    dq: list[Finite] = vector("joint velocities", "rad/s, m/s")
    ddq: list[Finite] = vector("joint accelerations", "rad/s^2, m/s^2")


class DynamicsOut(BaseModel):
    """Ex. 1: every term of M(q) ddq + c + g = tau = Y a at the state."""

    M: list[list[float]] = Field(description="inertia matrix [kg m^2, kg m; kg m, kg]")
    c: list[float] = Field(description="Coriolis and centrifugal terms [N m, N]")
    g: list[float] = Field(description="gravity terms [N m, N]")
    tau: list[float] = Field(description="joint torque and force M ddq + c + g [N m, N]")
    Y: list[list[float]] = Field(description="regressor, 2 x 3")
    coefficients: list[float] = Field(description="dynamic coefficients a [kg m^2, kg, kg m]")


# ---------------------------------------------------------------- Exercise 2


class MomentumIntegralIn(Strict):
    """The robot and trajectory (1)."""

    model_config = _example(robot=DEFAULT_ROBOT.as_dict(), trajectory=DEFAULT_TRAJECTORY.as_dict())

    robot: RobotIn = _robot()
    trajectory: TrajectoryIn = _trajectory()


class MomentumIntegralOut(BaseModel):
    """Ex. 2: h = integral of p(t) = M(q(t)) dq(t) over [0, T]."""

    h: list[float] = Field(description="closed form from the symbolic model [kg m^2, kg m]")
    h_quadrature: list[float] = Field(description="Gauss-Legendre quadrature of M(q) dq [kg m^2, kg m]")
    independent_of: list[str] = Field(description="trajectory parameters h does not depend on")


# ---------------------------------------------------------------- Exercise 3


class OptimalVelocityIn(Strict):
    """The RP robot at q with the momentum of joint 1 fixed to c (na = 1)."""

    model_config = _example(robot=DEFAULT_ROBOT.as_dict(), q=[0.4, 0.3], c=1.0)

    robot: RobotIn = _robot()
    q: list[Finite] = vector("joint positions (q1, q2)", "rad, m")
    c: float = number("required generalized momentum of joint 1; > 0", "kg m^2/s", gt=0)


class OptimalVelocityOut(BaseModel):
    """Ex. 3: the velocity of least kinetic energy with p1 = c."""

    dq_star: list[float] = Field(description="optimal joint velocity [rad/s, m/s]")
    momentum: list[float] = Field(description="M(q) dq_star; its first entry equals c [kg m^2/s, kg m/s]")
    kinetic_energy: float = Field(description="kinetic energy at dq_star [J]")


def _check_square(M: list[list[float]]) -> list[list[float]]:
    if any(len(row) != len(M) for row in M):
        raise ValueError(f"M must be square: each of its {len(M)} rows needs {len(M)} entries")
    return M


def _sizes() -> list[dict]:
    """M n x n, 1 <= na <= n - 1 and c of length na, as JSON Schema alternatives (one per n and na)."""
    return [
        {
            "properties": {
                "M": {"minItems": n, "maxItems": n, "items": {"minItems": n, "maxItems": n}},
                "na": {"const": na},
                "c": {"minItems": na, "maxItems": na},
            }
        }
        for n in range(2, GENERAL_MAX_JOINTS + 1)
        for na in range(1, n)
    ]


class GeneralOptimalVelocityIn(Strict):
    """Any n-joint robot: M (n x n, symmetric positive definite), the first na momenta fixed to c."""

    model_config = _example(_sizes(), M=[[2.0, 0.3, 0.1], [0.3, 1.5, 0.2], [0.1, 0.2, 1.0]], na=1, c=[1.0])

    M: list[Annotated[list[Finite], Field(min_length=2, max_length=GENERAL_MAX_JOINTS)]] = Field(
        description=f"inertia matrix, n x n with 2 <= n <= {GENERAL_MAX_JOINTS}, symmetric positive definite "
        "[SI units of each joint]",
        min_length=2,
        max_length=GENERAL_MAX_JOINTS,
    )
    na: Count = Field(
        description="number of constrained momenta, 1 <= na <= n - 1", ge=1, le=GENERAL_MAX_JOINTS - 1
    )
    c: list[Finite] = Field(
        description="required momenta of the first na joints [SI]",
        min_length=1,
        max_length=GENERAL_MAX_JOINTS - 1,
    )

    _square = field_validator("M")(_check_square)


class GeneralOptimalVelocityOut(BaseModel):
    """Ex. 3 for any n: dq* = (Maa^-1 c, 0)."""

    dq_star: list[float] = Field(description="optimal joint velocity [SI]")
    dq_star_pseudoinverse: list[float] = Field(
        description="the same from eq. (4), the M-weighted pseudoinverse"
    )
    kinetic_energy: float = Field(description="kinetic energy at dq_star [J]")


# ---------------------------------------------------------------- Exercise 4


def _task_field(name: str, description: str, **rules) -> object:
    return number(description, ex4.UNITS[name], getattr(DEFAULT_TASK, name), **rules)


class ControlTorqueIn(Strict):
    """Law (6) at one state, with the measured contact force F."""

    model_config = _example(
        robot=DEFAULT_ROBOT.as_dict(),
        gains=vars(DEFAULT_GAINS),
        Fd=DEFAULT_TASK.Fd,
        xE=DEFAULT_TASK.xE,
        yE=DEFAULT_TASK.yE,
        q=[0.0, 0.3],
        dq=[0.1, 0.0],
        F=[-2.0, 0.0],
    )

    robot: RobotIn = _robot()
    gains: GainsIn = Field(default_factory=GainsIn, description="gains; missing fields take defaults")
    Fd: float = _task_field("Fd", "desired contact force; > 0", gt=0)
    xE: float = _task_field("xE", "abscissa of the wall x = xE")
    yE: float = _task_field("yE", "desired ordinate along the wall")
    q: list[Finite] = vector("joint positions (q1, q2); q2 != -l2", "rad, m")
    dq: list[Finite] = vector("joint velocities", "rad/s, m/s")
    F: list[Finite] = vector("force of the environment on the end-effector (Fx, Fy)", "N")


class ControlTorqueOut(BaseModel):
    """Ex. 4: tau of law (6) and the Cartesian acceleration command (7)-(8)."""

    tau: list[float] = Field(description="joint torque and force [N m, N]")
    acceleration_command: list[float] = Field(description="commanded (ax, ay) [m/s^2]")
    end_effector: list[float] = Field(description="end-effector state (x, y, dx, dy) [m, m, m/s, m/s]")


def _step_bands() -> list[dict]:
    """STEP_BANDS in JSON Schema; a band that the default duration breaks needs duration given."""
    bands = []
    for lo, hi in STEP_BANDS:
        band: dict = {"properties": {"dt": {"minimum": lo}, "duration": {"maximum": hi}}}
        if DEFAULT_DURATION > hi:
            band["required"] = ["duration"]
        if DEFAULT_DT < lo:
            band.setdefault("required", []).append("dt")
        bands.append(band)
    return bands


class SimulateIn(Strict):
    """The closed loop of Ex. 4 from (q0, dq0) against the wall."""

    model_config = _example(
        _step_bands(),
        robot=DEFAULT_ROBOT.as_dict(),
        gains=vars(DEFAULT_GAINS),
        Fd=DEFAULT_TASK.Fd,
        xE=DEFAULT_TASK.xE,
        yE=DEFAULT_TASK.yE,
        wall=vars(DEFAULT_WALL),
        q0=DEFAULT_Q0,
        dq0=[0.0, 0.0],
        duration=2.0,
        dt=0.002,
    )

    robot: RobotIn = Field(
        default_factory=RobotIn, description="the real plant; missing fields take defaults"
    )
    belief: RobotIn | None = Field(
        None, description="the robot the controller believes in (model mismatch); default: the plant"
    )
    gains: GainsIn = Field(default_factory=GainsIn, description="gains; missing fields take defaults")
    Fd: float = _task_field("Fd", "desired contact force; > 0", gt=0)
    xE: float = _task_field("xE", "abscissa of the wall x = xE")
    yE: float = _task_field("yE", "desired ordinate along the wall")
    wall: WallIn = Field(default_factory=WallIn, description="the wall; missing fields take defaults")
    q0: list[Finite] = vector("initial joint positions; q2 != -l2", "rad, m", default=DEFAULT_Q0)
    dq0: list[Finite] = vector("initial joint velocities", "rad/s, m/s", default=[0.0, 0.0])
    duration: float = number(
        f"simulated time, at most {MAX_DURATION:g}; see dt for shorter steps",
        "s",
        DEFAULT_DURATION,
        gt=0,
        le=MAX_DURATION,
    )
    dt: float = number(
        f"sampling step, {MIN_DT:g}..{MAX_DT:g}; at most {MAX_STEPS} samples: "
        + ", ".join(f"dt >= {lo:g} for duration <= {hi:g}" for lo, hi in STEP_BANDS),
        "s",
        DEFAULT_DT,
        ge=MIN_DT,
        le=MAX_DT,
    )

    @field_validator("dt")
    @classmethod
    def _bounded_steps(cls, dt: float, info: ValidationInfo) -> float:
        duration = info.data.get("duration")
        if duration is not None and not any(dt >= lo and duration <= hi for lo, hi in STEP_BANDS):
            bands = ", ".join(f"dt >= {lo:g} s for duration <= {hi:g} s" for lo, hi in STEP_BANDS)
            raise ValueError(
                f"duration / dt = {round(duration / dt)} steps; at most {MAX_STEPS} are allowed: {bands}"
            )
        return dt


class EquilibriumOut(BaseModel):
    """Rest point of (2)-(3) and the forces there."""

    x: float = Field(description="equilibrium abscissa [m]")
    y: float = Field(description="equilibrium ordinate [m]")
    impedance_force: float = Field(description="Kd (x - xE) [N]")
    wall_force: float = Field(description="Ke (x - xE), the force the wall really exerts [N]")


class SimulateOut(BaseModel):
    """Ex. 4: samples of the closed loop every dt."""

    t: list[float] = Field(description="times [s]")
    q: list[list[float]] = Field(description="joint positions (q1, q2) [rad, m]")
    dq: list[list[float]] = Field(description="joint velocities [rad/s, m/s]")
    x: list[float] = Field(description="end-effector abscissa [m]")
    y: list[float] = Field(description="end-effector ordinate [m]")
    contact_force: list[float] = Field(description="normal force the wall exerts, >= 0 [N]")
    tau: list[list[float]] = Field(description="commanded joint torque and force [N m, N]")
    equilibrium: EquilibriumOut


# ---------------------------------------------------------------- Exercise 5


class InverseDynamicsIn(Strict):
    """Trajectory (1) on a horizontal plane, sampled."""

    model_config = _example(
        robot=DEFAULT_ROBOT.as_dict(), trajectory=DEFAULT_TRAJECTORY.as_dict(), samples=11
    )

    robot: RobotIn = Field(default_factory=RobotIn, description="robot parameters; g0 is taken as 0")
    trajectory: TrajectoryIn = _trajectory()
    samples: Count = Field(
        201,
        description=f"number of equally spaced times in [0, T], 2..{ex5.MAX_SAMPLES}",
        ge=2,
        le=ex5.MAX_SAMPLES,
    )


class InverseDynamicsOut(BaseModel):
    """Ex. 5: tau(t) along (1) with g0 = 0."""

    t: list[float] = Field(description="times [s]")
    tau1: list[float] = Field(description="torque of joint 1 [N m]")
    tau2: list[float] = Field(description="force of joint 2 [N]")
    tau1_peak: float = Field(description="max |tau1| over [0, T], reached at t = 0 and t = T [N m]")


class MinTimeIn(Strict):
    """Trajectory (1) without T, and the torque bound of joint 1."""

    model_config = _example(
        robot=DEFAULT_ROBOT.as_dict(), trajectory={"a": 0.3, "b": 0.6, "k": 0.4}, tau_max1=5.0
    )

    robot: RobotIn = Field(default_factory=RobotIn, description="robot parameters; g0 is taken as 0")
    trajectory: TrajectoryShapeIn = Field(
        default_factory=TrajectoryShapeIn, description="a, b, k of (1); missing fields take defaults"
    )
    tau_max1: float = number("bound on |tau1|; > 0", "N m", gt=0)


class MinTimeOut(BaseModel):
    """Ex. 5: the minimum motion time and the force of joint 2 when tau1 saturates."""

    T_star: float = Field(description="minimum motion time [s]")
    saturation_times: list[float] = Field(description="instants where |tau1| = tau_max1 [s]")
    tau2_at_saturation: list[float] = Field(description="tau2 at those instants [N]")
