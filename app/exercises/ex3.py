"""Exercise 3: the kinetic-energy-optimal velocity that keeps p_a = c (any n, and the RP robot)."""

from functools import cache

import numpy as np
import sympy as sp

from app import numeric
from app import symbols as s
from app.errors import NoSolutionError, ParameterError
from app.model import inertia_matrix
from app.robot import Robot, check_number
from app.steps import Step

MAX_JOINTS = 12


def check_inertia(M) -> np.ndarray:
    """M as a float array, or NoSolutionError unless it is square, symmetric, positive definite."""
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.shape[0] < 2:
        raise NoSolutionError(f"M must be a square n x n matrix with n >= 2; got shape {M.shape}.")
    if M.shape[0] > MAX_JOINTS:
        raise NoSolutionError(f"M may have at most {MAX_JOINTS} rows; got {M.shape[0]}.")
    if not np.all(np.isfinite(M)):
        raise NoSolutionError("M must have finite entries.")
    if not np.allclose(M, M.T, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(M).max())):
        raise NoSolutionError("M is not symmetric, so it cannot be an inertia matrix.")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise NoSolutionError(
            "M is not positive definite, so the kinetic energy is not a norm and the problem has no minimum."
        ) from None
    return M


def _check_problem(M, na: int, c) -> tuple[np.ndarray, np.ndarray]:
    M = check_inertia(M)
    n = M.shape[0]
    if isinstance(na, bool) or not isinstance(na, int) or not 1 <= na <= n - 1:
        raise ParameterError("na", f"an integer in 1..{n - 1} (n = {n})", na)
    c = np.atleast_1d(np.asarray(c, dtype=float))
    if c.shape != (na,):
        raise ParameterError("c", f"a vector of length na = {na}", c.tolist())
    if not np.all(np.isfinite(c)):
        raise ParameterError("c", "finite", c.tolist())
    return M, c


def optimal_velocity_pseudoinverse(M, na: int, c) -> np.ndarray:
    """Eq. (4): dq* = M^-1 Ma^T (Ma M^-1 Ma^T)^-1 c, the M-weighted pseudoinverse of Ma."""
    M, c = _check_problem(M, na, c)
    Ma = M[:na, :]
    Minv_MaT = np.linalg.solve(M, Ma.T)
    return Minv_MaT @ np.linalg.solve(Ma @ Minv_MaT, c)


def optimal_velocity_general(M, na: int, c) -> np.ndarray:
    """Ex. 3, any n: dq* = (Maa^-1 c, 0), the simplification of eq. (4)."""
    M, c = _check_problem(M, na, c)
    dq = np.zeros(M.shape[0])
    dq[:na] = np.linalg.solve(M[:na, :na], c)
    return dq


def pseudoinverse_solution(M: sp.Matrix, na: int, c: sp.Matrix) -> sp.Matrix:
    """Eq. (4) on a symbolic M (used to derive the RP robot's closed form)."""
    Ma = M[:na, :]
    Minv = M.inv()
    return (Minv * Ma.T * (Ma * Minv * Ma.T).inv() * c).applyfunc(sp.simplify)


@cache
def derivation() -> dict[str, Step]:
    """Eq. (4) applied to the RP robot's M(q) with na = 1, simplified by sympy."""
    dq_star = pseudoinverse_solution(inertia_matrix(), 1, sp.Matrix([s.c]))
    p_star = (inertia_matrix() * dq_star).applyfunc(sp.simplify)
    return {
        "dq_star": Step("dq_star", "Optimal joint velocity for the RP robot", r"\dot{q}^{*}", dq_star),
        "p_star": Step("p_star", "Momentum at the optimum", r"M(q)\,\dot{q}^{*}", p_star),
    }


@cache
def _compiled():
    args = (s.q1, s.q2, s.c, *s.ROBOT_SYMBOLS)
    return numeric.compile_vector(args, derivation()["dq_star"].expr)


def optimal_velocity(robot: Robot, q, c: float) -> np.ndarray:
    """Ex. 3 for the RP robot: dq* = (c / M11(q2), 0)."""
    c = check_number("c", c)
    return _compiled()(q[0], q[1], c, *robot.values())


def kinetic_energy(M, dq) -> float:
    """T = 1/2 dq^T M dq (the objective is p^T dq = 2 T)."""
    dq = np.asarray(dq, dtype=float)
    return 0.5 * float(dq @ np.asarray(M, dtype=float) @ dq)
