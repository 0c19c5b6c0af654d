"""The kinetic-energy-optimal joint velocity keeping the first na momenta fixed (Exercise 3's type), any robot."""

from dataclasses import dataclass

import numpy as np

from app import robots
from app.errors import NoSolutionError, ParameterError
from app.robots.description import Description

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


@dataclass(frozen=True)
class OptimalVelocity:
    """dq* minimizing p^T dq = 2T with p_a = c; its momentum and kinetic energy."""

    dq_star: np.ndarray
    momentum: np.ndarray
    kinetic_energy: float
    pseudoinverse: np.ndarray  # eq. (4) evaluated directly: the same vector, by the general formula


def optimal_velocity(description: Description, q, na: int, c) -> OptimalVelocity:
    """Ex. 3 on any robot at configuration q: dq* = (M_aa^-1 c, 0), checked against eq. (4)."""
    M = robots.dynamics(description).M(np.asarray(q, dtype=float), description.values)
    dq = optimal_velocity_general(M, na, c)
    p = M @ dq
    return OptimalVelocity(dq, p, float(dq @ M @ dq / 2), optimal_velocity_pseudoinverse(M, na, c))
