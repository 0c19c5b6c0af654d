"""Exercise 2: the integral h of the generalized momentum along trajectory (1)."""

from collections.abc import Callable
from functools import cache

import numpy as np
import sympy as sp

from app.cache import disk_cached
from app.exercises import closed_form, rp, trajectory
from app.exercises.rp import Robot
from app.exercises.trajectory import Trajectory
from app.model import RP, generalized_momentum
from app.steps import Step

TRAJ_ARGS = trajectory.ARGS


def trajectory_position() -> sp.Matrix:
    """Eq. (1): q(t) = (a + b (1 - cos(pi t / T)), k)."""
    return sp.Matrix(
        [trajectory.a + trajectory.b * (1 - sp.cos(sp.pi * trajectory.t / trajectory.T)), trajectory.k]
    )


def trajectory_velocity() -> sp.Matrix:
    """dq/dt of eq. (1)."""
    return sp.diff(trajectory_position(), trajectory.t)


def trajectory_acceleration() -> sp.Matrix:
    """d2q/dt2 of eq. (1)."""
    return sp.diff(trajectory_position(), trajectory.t, 2)


def trajectory_states() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """q, dq and ddq of eq. (1) as expressions of t, a, b, k, T."""
    return trajectory_position(), trajectory_velocity(), trajectory_acceleration()


def along_trajectory(expr: sp.Basic) -> sp.Basic:
    """Substitute eq. (1) and its derivatives for q, dq, ddq."""
    qt, dqt, ddqt = trajectory_states()
    sub = {
        RP.q1: qt[0],
        RP.q2: qt[1],
        RP.dq1: dqt[0],
        RP.dq2: dqt[1],
        RP.ddq1: ddqt[0],
        RP.ddq2: ddqt[1],
    }
    return expr.subs(sub)


@cache
@disk_cached("ex2")
def derivation() -> dict[str, Step]:
    """p(t) along (1), its running integral H(t), and h = H(T)."""
    tau_ = sp.Symbol("tau", positive=True)  # dummy integration variable
    p_t = along_trajectory(generalized_momentum()).applyfunc(sp.simplify)
    running = p_t.subs(trajectory.t, tau_).applyfunc(
        lambda e: sp.simplify(sp.integrate(e, (tau_, 0, trajectory.t)))
    )
    h = running.subs(trajectory.t, trajectory.T).applyfunc(sp.factor)
    return {
        "q_t": Step("q_t", "Trajectory (1)", r"q(t)", trajectory_position()),
        "p_t": Step("p_t", "Generalized momentum along (1)", r"p(t)", p_t),
        "H_t": Step("H_t", "Running integral of p", r"\int_0^t p\,d\tau", running),
        "h": Step("h", "Integral of the momentum over [0, T]", r"h", h),
    }


def independent_of() -> list[str]:
    """The trajectory parameters that h does not depend on (the insight of Ex. 2)."""
    return list(_independent_of())


@cache
def _independent_of() -> tuple[str, ...]:
    h = derivation()["h"].expr
    return tuple(sym.name for sym in TRAJ_ARGS if not h.has(sym))


@cache
def _compiled():
    d = derivation()
    args = (*TRAJ_ARGS, *RP.parameters)
    return (
        closed_form.compile_vector(args, d["h"].expr),
        closed_form.compile_vector((trajectory.t, *args), d["H_t"].expr),
        # q, dq and ddq of eq. (1) in one call: the states where the engine's model is asked
        closed_form.compile_expr(
            (trajectory.t, *TRAJ_ARGS),
            list(trajectory_position().col_join(trajectory_velocity()).col_join(trajectory_acceleration())),
        ),
    )


@cache
def _momentum_along() -> Callable:
    """p = M(q) dq of the engine's model along (1): one compiled function of (t, a, b, k, T, *Robot.values())."""
    return rp.along(lambda m: m.M * sp.Matrix(m.dq), trajectory_states(), (trajectory.t, *TRAJ_ARGS))


def warm() -> None:
    """Derive Ex. 2 and compile its answers, once per process."""
    _compiled()
    _momentum_along()
    rp.warm()


def _times(t) -> np.ndarray:
    return np.atleast_1d(np.asarray(t, dtype=float))


def momentum_integral(robot: Robot, traj: Trajectory) -> np.ndarray:
    """Ex. 2: h = integral of p(t) over [0, T], closed form from the symbolic model."""
    return _compiled()[0](*traj.values(), *robot.values())


def joint_states(traj: Trajectory, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q(t), dq(t) and ddq(t) of eq. (1) at the times t, each of shape (N, 2)."""
    t = _times(t)
    # one row per joint quantity: the (N, 2) views' joints are then contiguous rows, which the
    # engine's vectorized model reads faster than strided columns
    rows = np.empty((6, len(t)))
    # numpy scalars, not Python floats: a T near the float range's end (T* of a vanishing torque bound)
    # makes T**2 inf and ddq 0 where a Python float's power raises OverflowError
    values = (np.float64(v) for v in traj.values())
    with np.errstate(over="ignore"):
        for k, entry in enumerate(_compiled()[2](t, *values)):
            rows[k] = entry
    return rows[0:2].T, rows[2:4].T, rows[4:6].T


def joint_trajectory(traj: Trajectory, t) -> tuple[np.ndarray, np.ndarray]:
    """q(t) and dq(t) of eq. (1) at the times t, each of shape (N, 2)."""
    q, dq, _ = joint_states(traj, t)
    return q, dq


def momentum_along(robot: Robot, traj: Trajectory, t) -> np.ndarray:
    """p(t) = M(q(t)) dq(t) along (1) at the times t, shape (N, 2), M the engine's model."""
    # numpy scalars, as in joint_states: a huge T makes T**2 inf rather than raise OverflowError
    with np.errstate(over="ignore"):
        return _momentum_along()(_times(t), *map(np.float64, traj.values()), *map(np.float64, robot.values()))


def running_integral(robot: Robot, traj: Trajectory, t) -> np.ndarray:
    """The integral of p from 0 to t, shape (N, 2) (the closed form of the derivation)."""
    return _compiled()[1](_times(t), *traj.values(), *robot.values())


@cache
def _gauss_legendre(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(nodes)


def momentum_quadrature(robot: Robot, traj: Trajectory, nodes: int = 32) -> np.ndarray:
    """h by Gauss-Legendre quadrature of p = M(q(t)) dq(t), M the engine's compiled model at the nodes."""
    x, w = _gauss_legendre(nodes)
    return 0.5 * traj.T * (w @ momentum_along(robot, traj, 0.5 * traj.T * (x + 1.0)))
