"""The exam's RP robot as the engine serves it: the preset's description and compiled model at a Robot's values.

Every term of the dynamic model (M, c, g, tau, Y, a) the exam's exercises use is the engine's
(app.robots), the same compiled model the robot lab and /api/robots/* use for this preset. The
end-effector's position, Jacobian and its derivative in the plane of motion (Exercise 4) are the exam's
own steps of the engine's derivation (app.model), compiled here.
"""

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np
import sympy as sp

from app import model, robots
from app.exercises.closed_form import ARGS, compile_expr, compile_vector
from app.robots import parameters, straight_line
from app.robots.description import with_value
from app.robots.numeric import CompiledRobot


@cache
def description() -> robots.Description:
    """The preset of the exam's robot (Fig. 1)."""
    return robots.robot(robots.EXAM)


# The exam's parameters are the preset's: its names, values (the defaults), units, meanings and rules.
_DECLARED = parameters.rules(robots.EXAM)
MEANINGS: dict[str, str] = _DECLARED.meanings
RULES: dict[str, tuple[bool, float]] = _DECLARED.bounds  # name -> (strict?, lower bound)
SUMS: tuple[parameters.PositiveSum, ...] = _DECLARED.positive  # sums of terms that must be > 0
UNITS: dict[str, str] = dict(description().units)
Robot = parameters.record_type(
    "Robot",
    robots.EXAM,
    __name__,
    """Kinematic and dynamic parameters of the RP robot (SI units); each refused value names its field.

    The defaults are a table-top arm: a 0.5 m offset, a 3 kg slider with its centre of mass 0.2 m
    behind the tip, so the animations fill the view and the torques are a few newton metres.
    """,
)
DEFAULT_ROBOT = Robot()
NAMES: tuple[str, ...] = tuple(DEFAULT_ROBOT.as_dict())  # Robot.values()'s order


def _compiled(description: robots.Description) -> CompiledRobot:
    f = robots.dynamics(description)
    if not isinstance(f, CompiledRobot):  # a two-joint robot the engine derives is never routed elsewhere
        raise TypeError(f"the exam's robot is not served by its compiled model: {type(f).__name__}")
    return f


@cache
def engine() -> CompiledRobot:
    """The engine's numeric model of the preset (derived and compiled once per process, from its cache)."""
    return _compiled(description())


@cache
def balanced() -> CompiledRobot:
    """The engine's numeric model of the preset with a balanced first link, dc1 = 0 (Ex. 1b)."""
    return _compiled(with_value(description(), "dc1", 0))


@cache
def _regressor_of_one_state() -> Callable:
    """The engine's Y printed by its straight-line printer for one state on floats: its batch function
    cost tens of microseconds of numpy calls on one state, the whole of Ex. 1's other terms several times."""
    m = robots.model(description())
    size = m.n * m.r
    tail = [
        f"out = _empty({size})",
        *(f"out[{k}] = e_{k}" for k in range(size)),
        f"return out.reshape({m.n}, {m.r})",
    ]
    code = straight_line.code("Y", [m.q, m.dq, m.ddq, m.parameters], list(m.Y), tail)
    return straight_line.loaded("Y", code, [p.name for p in m.parameters])


def regressor(robot: Robot, q, dq, ddq) -> np.ndarray:
    """Y(q, dq, ddq) of one state, n x r."""
    return _regressor_of_one_state()(_floats(q), _floats(dq), _floats(ddq), values(robot))


@lru_cache(maxsize=256)
def coefficients(robot: Robot) -> np.ndarray:
    """The dynamic coefficients a (r,), once per robot (a function of its parameters alone); read-only."""
    a = engine().coefficients(values(robot))
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Kinematics:
    """p_ee, J and Jdot in the plane of motion; each takes (*STATE, *robot values)."""

    p_ee: object
    J: object
    Jdot: object


@cache
def kinematics() -> Kinematics:
    """The end-effector's steps of the derivation compiled once per process."""
    d = model.derivation()
    return Kinematics(**{name: compile_expr(ARGS, d[name]) for name in ("p_ee", "J", "Jdot")})


def along(
    quantity: Callable[[robots.RobotModel], sp.Matrix],
    states: tuple[sp.Matrix, sp.Matrix, sp.Matrix],
    args: tuple[sp.Symbol, ...],
    zero: tuple[str, ...] = (),
    compiler: Callable = compile_vector,
) -> Callable:
    """A quantity of the engine's symbolic model along a motion, compiled as one vectorized function of
    (*args, *Robot.values()): q, dq, ddq given as expressions of args, the parameters in `zero` set to 0.
    `compiler` is closed_form's compile_vector (an (N, k) array) or compile_columns (k arrays).

    On a batch of times this is one call, where the states' own function, their rows and transposes
    and the terms a zero parameter cancels (gravity on a horizontal plane) cost more than the quantity.
    """
    m = robots.model(description())
    by_name = {p.name: p for p in m.parameters}
    if set(by_name) != set(NAMES):
        raise TypeError(f"the exam's robot has parameters {sorted(by_name)}, not {sorted(NAMES)}")
    expr = quantity(m).subs({by_name[name]: 0 for name in zero})
    expr = expr.subs(dict(zip((*m.q, *m.dq, *m.ddq), [*states[0], *states[1], *states[2]], strict=True)))
    # common factors taken out of each entry once the motion is in: tau1 = ddq1 (I1 + ...) is then one
    # product on the batch instead of one per parameter and a sum of them
    return compiler((*args, *(by_name[name] for name in NAMES)), expr.applyfunc(sp.factor_terms))


def warm() -> None:
    """Derive and compile the preset, its balanced case and the end-effector's steps once per process."""
    engine()
    balanced()
    kinematics()
    _regressor_of_one_state()


def values(robot: Robot) -> dict[str, float]:
    """The robot's parameters as the engine takes them: by name."""
    return dict(zip(NAMES, robot.values(), strict=True))


def _floats(x) -> list[float]:
    return np.asarray(x, dtype=float).tolist()


def _state(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def inertia(robot: Robot, q) -> np.ndarray:
    """M(q), 2x2 (q one state) or (N, 2, 2) (q of shape (N, 2))."""
    return engine().M(_state(q), values(robot))


def coriolis(robot: Robot, q, dq) -> np.ndarray:
    """c(q, dq)."""
    return engine().c(_state(q), _state(dq), values(robot))


def gravity(robot: Robot, q) -> np.ndarray:
    """g(q)."""
    return engine().g(_state(q), values(robot))


def torque(robot: Robot, q, dq, ddq) -> np.ndarray:
    """tau = M ddq + c + g."""
    return engine().tau(_state(q), _state(dq), _state(ddq), values(robot))


def _args(robot: Robot, q, dq=(0.0, 0.0)) -> tuple[float, ...]:
    return (q[0], q[1], dq[0], dq[1], 0.0, 0.0, *robot.values())


def end_effector(robot: Robot, q) -> np.ndarray:
    """p_ee(q) = (x, y) in the plane of motion."""
    return np.asarray(kinematics().p_ee(*_args(robot, q)), dtype=float).reshape(2)


def jacobian(robot: Robot, q) -> np.ndarray:
    """J(q), 2x2."""
    return np.asarray(kinematics().J(*_args(robot, q)), dtype=float)


def jacobian_derivative(robot: Robot, q, dq) -> np.ndarray:
    """Jdot(q, dq), 2x2."""
    return np.asarray(kinematics().Jdot(*_args(robot, q, dq)), dtype=float)


def joint_acceleration(robot: Robot, q, dq, tau, F=(0.0, 0.0)) -> np.ndarray:
    """Forward dynamics of eq. (5): ddq = M^-1 (tau + J^T F - c - g)."""
    rhs = _state(tau) + jacobian(robot, q).T @ _state(F)
    return np.linalg.solve(inertia(robot, q), rhs - coriolis(robot, q, dq) - gravity(robot, q))


def kinetic_energy(robot: Robot, q, dq) -> float:
    """T = 1/2 dq^T M(q) dq."""
    dq = _state(dq)
    return 0.5 * float(dq @ inertia(robot, q) @ dq)
