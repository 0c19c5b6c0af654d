"""Exercise 4: feedback-linearizing force/impedance regulation against a compliant wall."""

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from functools import cache, lru_cache, partial
from types import SimpleNamespace

import numpy as np
import sympy as sp

from app import robots
from app.cache import disk_cached
from app.errors import NoSolutionError, ParameterError
from app.exercises import closed_form, rp
from app.exercises.rp import Robot
from app.model import RP
from app.robots.control import interaction as contact
from app.robots.control import loop
from app.robots.control.plant import Plant, plant
from app.robots.description import MIN_MAGNITUDE
from app.robots.field_error import FieldError
from app.robots.parameters import check_number
from app.steps import Step

# Ex. 4's symbols: the target impedance and position loop, the desired force and contact point (the
# answer checker's Md ... yE), the end-effector's position, velocity, force and commanded acceleration,
# and the wall.
notation = SimpleNamespace(
    **{name: sp.Symbol(name, positive=True) for name in ("Md", "Dd", "Kd", "KD", "KP", "Fd")},
    **{
        name: sp.Symbol(name, real=True)
        for name in ("xE", "yE", "x", "y", "dx", "dy", "Fx", "Fy", "ax", "ay")
    },
    **{name: sp.Symbol(name, nonnegative=True) for name in ("Ke", "De")},
)

# A Jacobian with |det J| = |q2 + l2| below this is treated as singular.
SINGULAR_TOLERANCE = 1e-6
MAX_SIMULATION_STEPS = 200_000


@dataclass(frozen=True)
class Gains:
    """Target impedance (2) and position loop (3); all positive."""

    Md: float = 2.0
    Dd: float = 60.0
    Kd: float = 500.0
    KD: float = 20.0
    KP: float = 100.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            object.__setattr__(self, name, check_number(name, value))


@dataclass(frozen=True)
class Task:
    """The desired contact force Fd > 0 and the contact point (xE, yE) on the wall x = xE."""

    Fd: float = 5.0
    xE: float = 0.6
    yE: float = -0.3

    def __post_init__(self) -> None:
        object.__setattr__(self, "Fd", check_number("Fd", self.Fd))
        for name in ("xE", "yE"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), -math.inf))


@dataclass(frozen=True)
class Wall:
    """A frictionless compliant wall at x = xE: stiffness Ke > 0, damping De >= 0."""

    stiffness: float = 2000.0
    damping: float = 20.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness", check_number("stiffness", self.stiffness))
        object.__setattr__(self, "damping", check_number("damping", self.damping, 0.0, strict=False))


UNITS = {
    "Md": "kg",
    "Dd": "N s/m",
    "Kd": "N/m",
    "KD": "1/s",
    "KP": "1/s^2",
    "Fd": "N",
    "xE": "m",
    "yE": "m",
    "stiffness": "N/m",
    "damping": "N s/m",
}


def acceleration_command_law() -> sp.Matrix:
    """Eqs. (7)-(8): solve the target dynamics (2)-(3) for the accelerations (ax, ay)."""
    target_x = (
        notation.Md * notation.ax
        + notation.Dd * notation.dx
        + notation.Kd * (notation.x - notation.xE)
        - notation.Fd
    )
    target_y = notation.ay + notation.KD * notation.dy + notation.KP * (notation.y - notation.yE)
    sol = sp.solve([target_x, target_y], [notation.ax, notation.ay], dict=True)[0]
    return sp.Matrix([sp.expand(sol[notation.ax]), sp.expand(sol[notation.ay])])


@cache
@disk_cached("ex4")
def derivation() -> dict[str, Step]:
    """det J and J-dot, the acceleration command, the control law (6) in joint terms, the equilibrium."""
    d = robots.model(rp.description())  # the engine's derivation of the preset
    M, c, g, J, pee = d["M"], d["c"], d["g"], d["J"], d["p_ee"]
    # J-dot by the chain rule, sum_i dJ/dq_i dq_i: the one term of law (6) the dynamic model lacks
    Jdot = sum((sp.diff(J, qi) * dqi for qi, dqi in zip(RP.q, RP.dq, strict=True)), sp.zeros(*J.shape))
    Jdot = Jdot.applyfunc(sp.factor_terms)
    a_cmd = acceleration_command_law()
    vee = J * RP.dq
    a_of_q = a_cmd.subs({notation.x: pee[0], notation.y: pee[1], notation.dx: vee[0], notation.dy: vee[1]})
    F = sp.Matrix([notation.Fx, notation.Fy])
    tau = M * J.inv() * (a_of_q - Jdot * RP.dq) + c + g - J.T * F
    rest = sp.solve(list(a_cmd.subs({notation.dx: 0, notation.dy: 0})), [notation.x, notation.y], dict=True)[
        0
    ]
    x_eq, y_eq = sp.expand(rest[notation.x]), sp.expand(rest[notation.y])
    return {
        "detJ": Step("detJ", "Determinant of the Jacobian", r"\det J", sp.simplify(J.det())),
        "Jdot": Step("Jdot", "Time derivative of the Jacobian", r"\dot{J}(q,\dot{q})", Jdot),
        "a_cmd": Step("a_cmd", "Acceleration command, eqs. (7)-(8)", r"a", a_cmd),
        "tau_law": Step("tau_law", "Control law (6) in the joint variables", r"\tau", tau),
        "x_eq": Step("x_eq", "Equilibrium abscissa", r"\bar{x}", x_eq),
        "y_eq": Step("y_eq", "Equilibrium ordinate", r"\bar{y}", y_eq),
        "impedance_force": Step(
            "impedance_force",
            "Impedance force at rest",
            r"K_{d}(\bar{x}-x_{E})",
            sp.simplify(notation.Kd * (x_eq - notation.xE)),
        ),
        "wall_force": Step(
            "wall_force",
            "Force the wall really exerts at rest",
            r"K_{e}(\bar{x}-x_{E})",
            sp.simplify(notation.Ke * (x_eq - notation.xE)),
        ),
    }


# The wall x = xE of Fig. 2 as the engine's compliant plane: its normal points back, toward the robot.
NORMAL = (-1.0, 0.0)


def _engine_values(robot: Robot) -> dict[str, float]:
    """The robot's values as the engine's models take them: a nonzero value below the engine's smallest
    magnitude (1e-9 in SI units, which the exam's rules admit as >= 0) is 0 there, as it is to every
    product of the model in floating point."""
    return {k: 0.0 if abs(v) < MIN_MAGNITUDE else v for k, v in rp.values(robot).items()}


@lru_cache(maxsize=64)
def _plant(robot: Robot) -> Plant:
    """The engine's model of the preset (M, c, g) at the robot's values."""
    return plant(rp.description(), _engine_values(robot))


@dataclass(frozen=True)
class _PresetTool(contact.ToolSpace):
    """The preset's tool space with x, J and J-dot dq compiled from the engine's derived tool point: the
    same numbers as its chain's at a small part of the cost, as a simulation asks for them thousands
    of times."""

    values: tuple[float, ...] = ()

    def motion(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        e = _compiled_tool()[3](q[0], q[1], dq[0], dq[1], *self.values)
        return np.array(e[:2]), np.array(e[2:6]).reshape(2, 2), np.array(e[6:])

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, J, _ = self.motion(q, ZERO)
        return x, J

    def position(self, q: np.ndarray) -> np.ndarray:
        return self.motion(q, ZERO)[0]


ZERO = np.zeros(2)


@lru_cache(maxsize=64)
def _space(robot: Robot) -> contact.ToolSpace:
    """The engine's tool space of the preset in the plane of motion: x(q), J(q), J-dot(q, dq) dq."""
    space = contact.tool_space(rp.description(), _engine_values(robot))
    return _PresetTool(space.chain, space.axes, _parameters(robot))


def _parameters(robot: Robot) -> tuple[float, ...]:
    """The robot's values in the order of the derivation's parameters."""
    at = _plant(robot).values
    return tuple(at[p.name] for p in robots.model(rp.description()).parameters)


def _target(gains: Gains, task: Task) -> contact.Impedance:
    """Eqs. (2)-(3) as the engine's 1-D contact target: the impedance along x, a position loop along y."""
    return contact.contact_target(
        NORMAL, gains.Md, gains.Dd, gains.Kd, task.Fd, gains.KP, gains.KD, (task.xE, task.yE), 2
    )


def _environment(task: Task, wall: Wall) -> contact.Wall:
    return contact.wall((task.xE, task.yE), NORMAL, wall.stiffness, wall.damping, 2)


def check_regular(robot: Robot, q) -> None:
    """Raise NoSolutionError at the singularity q2 = -l2, where det J = -(q2 + l2) = 0."""
    if abs(q[1] + robot.l2) < SINGULAR_TOLERANCE:
        raise NoSolutionError(
            f"The Jacobian is singular at q2 = -l2 = {-robot.l2:g} m (det J = -(q2 + l2) = 0): "
            "the end-effector sits on joint 2's line and cannot move along the prismatic axis's normal."
        )


def end_effector_state(robot: Robot, q, dq) -> tuple[float, float, float, float]:
    """(x, y, dx, dy) of the end-effector from the engine's p_ee(q) and J(q) dq."""
    x, J = _space(robot).jacobian(np.asarray(q, dtype=float))
    return (*map(float, x), *map(float, J @ np.asarray(dq, dtype=float)))


def _command(target: contact.Impedance, x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Eqs. (7)-(8) on rows of states: M_d a = F_d - D_d x' - K_d (x - x_d), F_d in place of the measured F."""
    rest = target.F_d - dx @ target.D_d.T - (x - target.x_d) @ target.K_d.T
    return np.linalg.solve(target.M_d, rest.T).T


def acceleration_command(gains: Gains, task: Task, x: float, y: float, dx: float, dy: float):
    """Eqs. (7)-(8): (ax, ay) from the end-effector state."""
    return tuple(map(float, _command(_target(gains, task), np.array([x, y]), np.array([dx, dy]))))


def control_torque(robot: Robot, gains: Gains, task: Task, q, dq, F) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (6): tau = M J^-1 (a - Jdot dq) + c + g - J^T F (the engine's law); returns (tau, a)."""
    check_regular(robot, q)
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    space = _space(robot)
    motion = space.motion(q, dq)
    a = _command(_target(gains, task), motion[0], motion[1] @ dq)
    tau = contact.linearizing_torque(
        _plant(robot), space, q, dq, a, np.asarray(F, dtype=float), motion=motion
    )
    return tau, a


def wall_force(wall: Wall, task: Task, x: float, dx: float) -> float:
    """Normal force of the wall on the end-effector: -(Ke (x - xE) + De dx) in contact, never pulling."""
    return -_environment(task, wall).push(np.array([x, task.yE]), np.array([dx, 0.0]))


@dataclass(frozen=True)
class Equilibrium:
    """Rest point of eqs. (2)-(3) and the two forces there (N)."""

    x: float
    y: float
    impedance_force: float
    wall_force: float


def equilibrium(gains: Gains, task: Task, wall: Wall) -> Equilibrium:
    """x_eq = xE + Fd / Kd, y_eq = yE; impedance force Kd (x_eq - xE) and wall force Ke (x_eq - xE)."""
    values = _equilibrium_fn()(gains.Kd, gains.KP, task.Fd, task.xE, task.yE, wall.stiffness)
    return Equilibrium(*(float(v) for v in values))


@cache
def _equilibrium_fn():
    d = derivation()
    exprs = [d[k].expr for k in ("x_eq", "y_eq", "impedance_force", "wall_force")]
    return sp.lambdify(
        (notation.Kd, notation.KP, notation.Fd, notation.xE, notation.yE, notation.Ke), exprs, modules="math"
    )


def inverse_kinematics(robot: Robot, x: float, y: float) -> tuple[float, float]:
    """Joint position that puts the end-effector at (x, y), with q2 + l2 > 0."""
    reach2 = x * x + y * y - robot.l1**2
    if reach2 <= SINGULAR_TOLERANCE**2:
        raise NoSolutionError(
            f"The point ({x:g}, {y:g}) m is not reachable: it must lie farther than l1 = {robot.l1:g} m from the base."
        )
    d = math.sqrt(reach2)
    return math.atan2(y, x) - math.atan2(-d, robot.l1), d - robot.l2


def _step_count(duration: float, dt: float) -> int:
    duration = check_number("duration", duration)
    dt = check_number("dt", dt)
    steps = int(round(duration / dt))
    if steps > MAX_SIMULATION_STEPS:
        raise NoSolutionError(f"duration / dt = {steps} steps; at most {MAX_SIMULATION_STEPS} are allowed.")
    return max(steps, 1)


@dataclass(frozen=True)
class Simulation:
    """Samples of the closed loop: times (N,), joint states (N, 2), end-effector, forces, torques."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    x: np.ndarray
    y: np.ndarray
    contact_force: np.ndarray
    tau: np.ndarray


def simulate_model_error(
    plant: Robot, gains: Gains, task: Task, wall: Wall, q0, dq0, duration: float, dt: float, belief: Robot
) -> Simulation:
    """Ex. 4 with the controller's model at `belief`: the engine's impedance law against its wall on
    the one integrator of the closed loops, sampled every dt."""
    steps = _step_count(duration, dt)
    check_regular(belief, q0)
    q0, dq0 = np.asarray(q0, dtype=float), np.asarray(dq0, dtype=float)
    target, environment = _target(gains, task), _environment(task, wall)
    space = _space(plant)
    sensor, external = contact.contact(space, environment)
    law = contact.impedance_law(_plant(belief), _space(belief), target, sensor, environment, q0)
    law = replace(law, torques=partial(_torques, plant, belief, target, task, wall))
    try:
        out = loop.simulate(
            _plant(plant),
            law,
            q0,
            dq0,
            steps * dt,
            steps + 1,
            external,
            contact.world_omega(_plant(plant), space, environment, q0),
            externals=partial(_external_torques, plant, task, wall),
            closed=closed_loop(plant, gains, task, wall, belief),
        )
    except FieldError as e:
        raise NoSolutionError(f"The closed loop cannot be simulated: {e.rule}.") from None
    if max(np.abs(out.q).max(), np.abs(out.dq).max()) > 1e6:
        raise NoSolutionError("The closed loop diverged (a joint state beyond 1e6).")
    x, _, push = _contact(plant, task, wall, out.q, out.dq)
    return Simulation(out.t, out.q, out.dq, x[:, 0], x[:, 1], push, out.tau)


def _contact(
    robot: Robot, task: Task, wall: Wall, q: np.ndarray, dq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x (N, 2), J (N, 2, 2) and the wall's push [N] on rows of states: Ke (x - xE) + De x' in contact,
    never pulling (the engine's Wall.push)."""
    x, J = _tool_jacobian(robot, q)
    depth = x[:, 0] - task.xE
    rate = _rows(J, dq)[:, 0]
    return x, J, np.where(depth > 0.0, np.maximum(0.0, wall.stiffness * depth + wall.damping * rate), 0.0)


def _external_torques(robot: Robot, task: Task, wall: Wall, _t, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """tau_ext = J^T F of the wall's force F = push n on rows of states."""
    _, J, push = _contact(robot, task, wall, q, dq)
    return _transposed_rows(J, push[:, None] * np.array(NORMAL))


def _torques(
    plant: Robot,
    belief: Robot,
    target: contact.Impedance,
    task: Task,
    wall: Wall,
    _t,
    q: np.ndarray,
    dq: np.ndarray,
    _z,
) -> np.ndarray:
    """Law (6) on the belief over rows of samples: M J^-1 (a - J-dot dq) + c + g is the belief's inverse
    dynamics at the commanded joint acceleration J^-1 (a - J-dot dq); the force is the plant's wall's."""
    x, J, dJdq = _tool_motion(belief, q, dq)
    ddq = _solve(J, _command(target, x, _rows(J, dq)) - dJdq)
    F = _contact(plant, task, wall, q, dq)[2][:, None] * np.array(NORMAL)
    return rp.engine().tau(q, dq, ddq, _plant(belief).values) - _transposed_rows(J, F)


def closed_loop(
    plant: Robot, gains: Gains, task: Task, wall: Wall, belief: Robot
) -> Callable[[float, np.ndarray], np.ndarray]:
    """dx/dt of x = (q, dq) under law (6) on the belief against the plant's wall: one compiled call."""
    f = _compiled_loop()
    numbers = (
        *(getattr(gains, k) for k in ("Md", "Dd", "Kd", "KD", "KP")),
        task.Fd,
        task.xE,
        task.yE,
        wall.stiffness,
        wall.damping,
        *_parameters(plant),
        *_parameters(belief),
    )

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        try:
            return np.array(f(*x.tolist(), *numbers))
        except ZeroDivisionError:  # J of the belief singular (det J = 0), as contact._solve refuses it
            raise FieldError("q0", contact.SINGULAR_J) from None

    return rhs


@cache
def _compiled_loop() -> Callable:
    """The closed loop's right-hand side from the engine's derivation of the preset, compiled once: the
    wall's force on the plant's tool point, law (6) of derivation() at the belief's parameters, then the
    plant's M ddq = tau + J^T F - c - g (the preset has no friction), all in one scalar function."""
    m = robots.model(rp.description())
    if rp.description().friction:
        raise NotImplementedError("the fused loop has no friction term; the preset has none")
    d = derivation()
    q, dq = sp.Matrix(m.q), sp.Matrix(m.dq)
    believed = {p: sp.Dummy(f"{p.name}_belief", **p.assumptions0) for p in m.parameters}
    x = sp.Matrix(m.tool[:2])
    J = x.jacobian(q)
    depth, rate = x[0] - notation.xE, (J * dq)[0]
    push = sp.Piecewise((sp.Max(0, notation.Ke * depth + notation.De * rate), depth > 0), (0, True))
    F = push * sp.Matrix(NORMAL)
    tau = d["tau_law"].expr.xreplace(believed).xreplace({notation.Fx: F[0], notation.Fy: F[1]})
    ddq = m["M"].LUsolve(tau + J.T * F - m["c"] - m["g"])
    args = (
        *m.q,
        *m.dq,
        notation.Md,
        notation.Dd,
        notation.Kd,
        notation.KD,
        notation.KP,
        notation.Fd,
        notation.xE,
        notation.yE,
        notation.Ke,
        notation.De,
        *m.parameters,
        *believed.values(),
    )
    return sp.lambdify(args, [*dq, *ddq], modules="math", cse=True)


def _tool_motion(robot: Robot, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x (N, 2), J (N, 2, 2) and J-dot dq (N, 2) on rows of states, from the engine's tool point."""
    x, J, dJdq, _ = _compiled_tool()
    args = (*q.T, *dq.T, *_parameters(robot))
    return x(*args), J(*args).reshape(-1, 2, 2), dJdq(*args)


def _tool_jacobian(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x (N, 2) and J (N, 2, 2) on rows of positions (J-dot's terms left out)."""
    x, J, _, _ = _compiled_tool()
    args = (*q.T, *np.zeros_like(q).T, *_parameters(robot))
    return x(*args), J(*args).reshape(-1, 2, 2)


@cache
def _compiled_tool() -> tuple:
    """The preset's derived tool point in the plane, its Jacobian and J-dot dq, compiled once: each
    vectorized over rows of states, and all three of one state by one call on floats."""
    m = robots.model(rp.description())
    q, dq = sp.Matrix(m.q), sp.Matrix(m.dq)
    x = sp.Matrix(m.tool[:2])
    J = x.jacobian(q)
    dJdq = (J * dq).jacobian(q) * dq
    args = (*m.q, *m.dq, *m.parameters)
    one = sp.lambdify(args, [*x, *J, *dJdq], modules="math", cse=True)
    return (*(closed_form.compile_vector(args, e) for e in (x, J.reshape(4, 1), dJdq)), one)


def warm() -> None:
    """Derive Ex. 4 and compile its closed forms and its loop: the server's warm-up (the lab simulates in
    process) and each simulation worker (before its first job) call it once."""
    derivation(), _equilibrium_fn(), _compiled_loop(), _compiled_tool()


def control_law_structure() -> dict[str, Step]:
    """Eqs. (5)-(6) of the Ex. 4 solution in matrix symbols: the model in contact and the linearizing law."""
    M, J, Jdot = (sp.MatrixSymbol(name, 2, 2) for name in ("M", "J", r"\dot{J}"))
    dq, a, c, g, F, tau = (sp.MatrixSymbol(name, 2, 1) for name in (r"\dot{q}", "a", "c", "g", "F", r"\tau"))
    return {
        "contact_model": Step(
            "contact_model", "Dynamic model in contact, eq. (5)", r"M\ddot{q} + c + g", tau + J.T * F
        ),
        "law": Step(
            "law",
            "Feedback-linearizing law, eq. (6)",
            r"\tau",
            M * J.inv() * (a - Jdot * dq) + c + g - J.T * F,
        ),
    }


def target_response(mass: float, damping: float, stiffness: float, z0: float, dz0: float, t: np.ndarray):
    """Free response of m z'' + d z' + k z = 0 from (z0, dz0): returns z(t), z'(t), z''(t).

    Uses expm(A t) = exp(-sigma t) (cosh(w t) I + sinh(w t)/w (A + sigma I)) for the 2x2
    companion matrix A (Cayley-Hamilton), with sigma = d/2m and w = sqrt(sigma^2 - k/m),
    valid for under-, over- and critically damped cases alike.
    """
    sigma = damping / (2.0 * mass)
    w = np.sqrt(complex(sigma**2 - stiffness / mass))
    # exp(-sigma t) cosh(w t) and exp(-sigma t) sinh(w t) / w written with exp((w - sigma) t), which never
    # exceeds 1: cosh(w t) alone overflows for a strongly overdamped target (KD = 1e6 gives w t ~ 1e6).
    slow = np.exp(-stiffness / mass / (sigma + w) * t)  # exp((w - sigma) t), w - sigma without cancellation
    decay_cosh = slow * (1.0 + np.exp(-2.0 * w * t)) / 2.0
    decay_sinhc = np.exp(-sigma * t) * t if abs(w) < 1e-12 else slow * -np.expm1(-2.0 * w * t) / (2.0 * w)
    z = (decay_cosh * z0 + decay_sinhc * (sigma * z0 + dz0)).real
    dz = (decay_cosh * dz0 + decay_sinhc * (-stiffness / mass * z0 - sigma * dz0)).real
    ddz = -(damping * dz + stiffness * z) / mass
    return z, dz, ddz


def _rows(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A_k v_k for each row k (einsum: matmul's per-row 2 x 2 products cost ~10x as much)."""
    return np.einsum("...ij,...j->...i", A, v)


def _transposed_rows(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A_k^T v_k for each row k."""
    return np.einsum("...ji,...j->...i", A, v)


def _solve(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A_k^-1 v_k for each row k."""
    return np.linalg.solve(A, v[..., None])[..., 0]


def simulate_exact(
    plant: Robot, gains: Gains, task: Task, wall: Wall, q0, dq0, duration: float = 4.0, dt: float = 1e-3
) -> Simulation:
    """Ex. 4 with the exact model: law (6) makes x and y obey eqs. (2)-(3) exactly, solved in closed form.

    The joint motion follows by inverse kinematics on the branch of q0, the torque from the law
    with the wall's force at each instant. Agrees with a fixed-step RK4 (the tests') to the integrator's accuracy.
    """
    steps = _step_count(duration, dt)
    check_regular(plant, q0)
    t = np.arange(steps + 1) * dt
    x0, y0, dx0, dy0 = end_effector_state(plant, q0, dq0)
    eq = equilibrium(gains, task, wall)
    xr, dx, ddx = target_response(gains.Md, gains.Dd, gains.Kd, x0 - eq.x, dx0, t)
    yr, dy, ddy = target_response(1.0, gains.KD, gains.KP, y0 - eq.y, dy0, t)
    x, y = xr + eq.x, yr + eq.y
    # Inverse kinematics on the branch of q0: |p|^2 = l1^2 + (q2 + l2)^2.
    branch = 1.0 if q0[1] + plant.l2 > 0 else -1.0
    reach = branch * np.sqrt(np.maximum(x**2 + y**2 - plant.l1**2, 0.0))
    if np.abs(reach).min() < SINGULAR_TOLERANCE:
        raise NoSolutionError("The motion reached the singularity q2 = -l2, where the law (6) is undefined.")
    q1 = np.unwrap(np.arctan2(y, x) - np.arctan2(-reach, plant.l1))
    q1 += 2 * np.pi * np.round((q0[0] - q1[0]) / (2 * np.pi))
    q2 = reach - plant.l2
    q = np.stack([q1, q2], axis=1)
    _, J, _ = _tool_motion(plant, q, np.zeros_like(q))
    dq = _solve(J, np.stack([dx, dy], axis=1))
    at, J, dJdq = _tool_motion(plant, q, dq)
    pen = x - task.xE
    push = np.where(pen > 0.0, np.maximum(0.0, wall.stiffness * pen + wall.damping * dx), 0.0)
    # Law (6) on the exact model: J^-1 (a - J-dot dq) is the joint acceleration, tau = M ddq + c + g - J^T F
    ddq = _solve(J, _command(_target(gains, task), at, _rows(J, dq)) - dJdq)
    F = push[:, None] * np.array(NORMAL)
    tau = rp.engine().tau(q, dq, ddq, _plant(plant).values) - _rows(np.swapaxes(J, 1, 2), F)
    return Simulation(t=t, q=q, dq=dq, x=x, y=y, contact_force=push, tau=tau)


def simulate(
    plant: Robot,
    gains: Gains,
    task: Task,
    wall: Wall,
    q0,
    dq0,
    duration: float = 4.0,
    dt: float = 1e-3,
    belief: Robot | None = None,
) -> Simulation:
    """Ex. 4: the closed loop against the wall; closed form when the controller's model is exact, else
    simulated by the engine."""
    try:
        with np.errstate(all="ignore"):
            if belief is None or belief == plant:
                sim = simulate_exact(plant, gains, task, wall, q0, dq0, duration, dt)
            else:
                sim = simulate_model_error(plant, gains, task, wall, q0, dq0, duration, dt, belief)
    except (NoSolutionError, ParameterError):
        raise
    except (ArithmeticError, ValueError) as e:  # overflow or a math domain error in extreme settings
        raise NoSolutionError(f"The closed loop cannot be computed for these values ({e}).") from e
    if not all(np.all(np.isfinite(a)) for a in (sim.q, sim.dq, sim.tau, sim.contact_force)):
        raise NoSolutionError("The closed loop leaves the range of floating-point numbers for these values.")
    return sim
