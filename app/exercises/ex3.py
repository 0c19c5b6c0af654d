"""Exercise 3: the kinetic-energy-optimal velocity that keeps p_a = c (any n, and the RP robot)."""

from functools import cache

import numpy as np
import sympy as sp

from app.cache import disk_cached
from app.exercises import rp
from app.exercises.rp import Robot
from app.model import RP, inertia_matrix
from app.robots.exercises.optimal_velocity import optimal_velocity_general
from app.robots.parameters import check_number
from app.steps import Step

constraint = sp.Symbol("c", positive=True)  # the value c of the momentum constraint p_a = c


def pseudoinverse_solution(M: sp.Matrix, na: int, c: sp.Matrix) -> sp.Matrix:
    """Eq. (4) on a symbolic M (used to derive the RP robot's closed form)."""
    Ma = M[:na, :]
    Minv = M.inv()
    return (Minv * Ma.T * (Ma * Minv * Ma.T).inv() * c).applyfunc(sp.simplify)


@cache
@disk_cached("ex3")
def derivation() -> dict[str, Step]:
    """Eq. (4) applied to the RP robot's M(q) with na = 1, simplified by sympy."""
    dq_star = pseudoinverse_solution(inertia_matrix(), 1, sp.Matrix([constraint]))
    p_star = (inertia_matrix() * dq_star).applyfunc(sp.simplify)
    return {
        "dq_star": Step("dq_star", "Optimal joint velocity for the RP robot", r"\dot{q}^{*}", dq_star),
        "p_star": Step("p_star", "Momentum at the optimum", r"M(q)\,\dot{q}^{*}", p_star),
    }


def optimal_velocity(robot: Robot, q, c: float) -> np.ndarray:
    """Ex. 3 for the RP robot: dq* = (M_aa^-1 c, 0) with n_a = 1, i.e. (c / M11(q2), 0), M the engine's."""
    c = check_number("c", c)
    return optimal_velocity_general(rp.inertia(robot, q), 1, [c])


def kinetic_energy(M, dq) -> float:
    """T = 1/2 dq^T M dq (the objective is p^T dq = 2 T)."""
    dq = np.asarray(dq, dtype=float)
    return 0.5 * float(dq @ np.asarray(M, dtype=float) @ dq)


def weighted_pseudoinverse_formula() -> sp.MatrixExpr:
    """Eq. (4) of the Ex. 3 solution in matrix symbols: M^-1 Ma^T (Ma M^-1 Ma^T)^-1 c."""
    n, na = sp.Symbol("n", integer=True, positive=True), sp.Symbol("n_a", integer=True, positive=True)
    M, Ma, c = sp.MatrixSymbol("M", n, n), sp.MatrixSymbol("M_a", na, n), sp.MatrixSymbol("c", na, 1)
    return M.inv() * Ma.T * (Ma * M.inv() * Ma.T).inv() * c


@cache
def general_derivation(n: int = 3, na: int = 2) -> dict[str, Step]:
    """Ex. 3, any n: eq. (4), and sympy applying it to a generic symmetric M to reach (Maa^-1 c, 0)."""
    M = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"M_{{{min(i, j) + 1}{max(i, j) + 1}}}"))
    c = sp.Matrix([sp.Symbol(f"c_{{{i + 1}}}") for i in range(na)])
    generic = pseudoinverse_solution(M, na, c)
    # The closed form of the solution: the first na rows solve Maa dq_a = c, the others are zero.
    reduced = (M[:na, :na].inv() * c).applyfunc(sp.simplify).col_join(sp.zeros(n - na, 1))
    if (generic - reduced).applyfunc(sp.simplify) != sp.zeros(n, 1):
        raise RuntimeError("eq. (4) did not reduce to (Maa^-1 c, 0)")
    return {
        "eq4": Step(
            "eq4",
            "M-weighted pseudoinverse solution, eq. (4)",
            r"\dot{q}^{*}",
            weighted_pseudoinverse_formula(),
        ),
        "generic_M": Step("generic_M", f"A generic symmetric {n} x {n} inertia matrix", r"M", M),
        "generic": Step("generic", f"Eq. (4) for n = {n}, n_a = {na}", r"\dot{q}^{*}", generic),
        "reduced": Step(
            "reduced",
            "The same vector as (Maa^-1 c, 0)",
            r"\begin{pmatrix}M_{aa}^{-1} c\\ 0\end{pmatrix}",
            reduced,
        ),
    }


def momentum(robot: Robot, q, dq) -> np.ndarray:
    """Ex. 3: the generalized momentum p = M(q) dq; at dq* its first entry is the constrained p_a = c."""
    return rp.inertia(robot, q) @ np.asarray(dq, dtype=float)


@cache
def _optimal_flow_is_uniform() -> bool:
    """True if dq* depends on q2 only and dq2* = 0, so q2 stays put and q1 turns at a constant rate."""
    dq_star = derivation()["dq_star"].expr
    return sp.simplify(dq_star[1]) == 0 and not dq_star.has(RP.q1)


def warm() -> None:
    """Derive Ex. 3, compile the engine's model and decide the optimal flow's shape, once per process."""
    rp.warm()
    _optimal_flow_is_uniform()


def motion_under_optimal_velocity(robot: Robot, q0, c: float, t) -> np.ndarray:
    """Ex. 3: q(t) of the robot commanded dq = dq*(q) from q0, on the times t (N,), shape (N, 2).

    dq* = (c / M11(q2), 0) leaves q2 fixed, so the flow is uniform: q(t) = q0 + t dq*(q0).
    """
    if not _optimal_flow_is_uniform():
        raise RuntimeError("dq* is not uniform along its own flow; integrate it instead")
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q0 = np.asarray(q0, dtype=float)
    return q0 + t[:, None] * optimal_velocity(robot, q0, c)[None, :]
