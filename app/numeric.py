"""The derived model compiled once to numpy functions of (state, robot parameters)."""

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp

from app import symbols as s
from app.model import derivation
from app.robot import Robot

STATE = (s.q1, s.q2, s.dq1, s.dq2, s.ddq1, s.ddq2)
ARGS = (*STATE, *s.ROBOT_SYMBOLS)


def compile_expr(args: tuple[sp.Symbol, ...], expr: sp.Basic, module: str = "numpy") -> Callable:
    """lambdify with common subexpressions shared; called only at start-up."""
    return sp.lambdify(args, expr, modules=module, cse=True)


def compile_vector(args: tuple[sp.Symbol, ...], expr: sp.Matrix) -> Callable:
    """A vectorized function: array inputs of shape (N,) give an (N, len(expr)) array.

    Entries are compiled as a list so that constant entries broadcast too.
    """
    fn = sp.lambdify(args, list(expr), modules="numpy", cse=True)

    def evaluate(*values):
        # Each entry is written into one preallocated array (a constant one broadcast there): per
        # call a few microseconds, where stacking broadcast views cost tens for a short vector.
        entries = fn(*values)
        shape = np.broadcast_shapes(*map(np.shape, entries))
        out = np.empty((*shape, len(entries)))
        for i, entry in enumerate(entries):
            out[..., i] = entry
        return out

    return evaluate


@dataclass(frozen=True)
class CompiledModel:
    """Numeric M, c, g, tau, Y, a, p_ee, J, Jdot; each takes (*STATE, *robot values)."""

    M: Callable
    c: Callable
    g: Callable
    tau: Callable
    Y: Callable
    a: Callable
    p_ee: Callable
    J: Callable
    Jdot: Callable


@cache
def compiled() -> CompiledModel:
    """Compile every quantity of the derivation once per process."""
    d = derivation()
    return CompiledModel(**{name: compile_expr(ARGS, d[name]) for name in CompiledModel.__annotations__})


@cache
def _inertia_vector() -> Callable:
    return compile_vector(ARGS, derivation()["M"].reshape(4, 1))


def warm() -> None:
    """Compile the model's quantities and the inertia along a path, once per process."""
    compiled()
    _inertia_vector()


def inertia_along(robot: Robot, q: np.ndarray) -> np.ndarray:
    """M(q) at many joint positions q (N, 2) in one call, shape (N, 2, 2)."""
    q = np.asarray(q, dtype=float)
    zeros = np.zeros(len(q))
    return _inertia_vector()(q[:, 0], q[:, 1], zeros, zeros, zeros, zeros, *robot.values()).reshape(-1, 2, 2)


def _args(robot: Robot, q, dq=(0.0, 0.0), ddq=(0.0, 0.0)) -> tuple[float, ...]:
    return (q[0], q[1], dq[0], dq[1], ddq[0], ddq[1], *robot.values())


def inertia(robot: Robot, q) -> np.ndarray:
    """M(q) as a 2x2 array."""
    return np.asarray(compiled().M(*_args(robot, q)), dtype=float)


def coriolis(robot: Robot, q, dq) -> np.ndarray:
    """c(q, dq) as a vector."""
    return np.asarray(compiled().c(*_args(robot, q, dq)), dtype=float).reshape(2)


def gravity(robot: Robot, q) -> np.ndarray:
    """g(q) as a vector."""
    return np.asarray(compiled().g(*_args(robot, q)), dtype=float).reshape(2)


def torque(robot: Robot, q, dq, ddq) -> np.ndarray:
    """tau = M ddq + c + g."""
    return np.asarray(compiled().tau(*_args(robot, q, dq, ddq)), dtype=float).reshape(2)


def regressor(robot: Robot, q, dq, ddq) -> np.ndarray:
    """Y(q, dq, ddq), 2x3 (uses only the known l1 and g0 of the robot)."""
    return np.asarray(compiled().Y(*_args(robot, q, dq, ddq)), dtype=float)


def coefficients(robot: Robot) -> np.ndarray:
    """The dynamic coefficients a (3,)."""
    return np.asarray(compiled().a(*_args(robot, (0.0, 0.0))), dtype=float).reshape(3)


def end_effector(robot: Robot, q) -> np.ndarray:
    """p_ee(q) = (x, y)."""
    return np.asarray(compiled().p_ee(*_args(robot, q)), dtype=float).reshape(2)


def jacobian(robot: Robot, q) -> np.ndarray:
    """J(q), 2x2."""
    return np.asarray(compiled().J(*_args(robot, q)), dtype=float)


def jacobian_derivative(robot: Robot, q, dq) -> np.ndarray:
    """Jdot(q, dq), 2x2."""
    return np.asarray(compiled().Jdot(*_args(robot, q, dq)), dtype=float)


def joint_acceleration(robot: Robot, q, dq, tau, F=(0.0, 0.0)) -> np.ndarray:
    """Forward dynamics of eq. (5): ddq = M^-1 (tau + J^T F - c - g)."""
    rhs = np.asarray(tau, dtype=float) + jacobian(robot, q).T @ np.asarray(F, dtype=float)
    return np.linalg.solve(inertia(robot, q), rhs - coriolis(robot, q, dq) - gravity(robot, q))


def kinetic_energy(robot: Robot, q, dq) -> float:
    """T = 1/2 dq^T M(q) dq."""
    dq = np.asarray(dq, dtype=float)
    return 0.5 * float(dq @ inertia(robot, q) @ dq)
