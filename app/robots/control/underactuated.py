"""A robot with unactuated joints: its forced equilibria and their stabilization by the linear model.

    M(q) ddq + c(q, dq) + g(q) = S tau,    S = the actuated joints' columns of I

A forced equilibrium (q_bar, 0) held by a constant tau_bar needs the unactuated rows of g to vanish,
g_u(q_bar) = 0, and then tau_bar = g_a(q_bar) (on the Pendubot: a5 cos(q1 + q2) = 0, so q2 = -q1 ± pi/2,
and tau_bar = g1 there). About it, with dq = 0 the velocity terms are of second order, so

    M(q_bar) ddx + G dx = S dtau,    G = dg/dq (q_bar),   x = (q - q_bar, dq)

is the linear model dx/dt = A x + B dtau, A = [[0, I], [-M^-1 G, -M^-1 F]] (F the friction's slope at dq = 0); when it is
controllable (Kalman rank 2n) a state feedback dtau = -K x places its poles anywhere, and
tau = tau_bar - K (x - x_bar) makes the equilibrium locally asymptotically stable (Lyapunov's
indirect method).
"""

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.linalg import solve_continuous_are
from scipy.optimize import root

from app import robots
from app.robots.control.laws import Law
from app.robots.control.loop import Trajectory, simulate
from app.robots.control.plant import Plant
from app.robots.description import Description
from app.robots.field_error import FieldError

STEP = 1e-6  # of the central difference of the friction torque at dq = 0
UNCONTROLLABLE = (
    "the linear model is not controllable here (Kalman rank {rank} < {full}): no K places its poles"
)


@dataclass(frozen=True)
class Family:
    """Forced equilibria as a family: the unactuated joints' values as expressions of the actuated ones,
    with tau_bar = g_a there (sympy, at the robot's symbols)."""

    q_u: tuple[sp.Expr, ...]
    tau_bar: tuple[sp.Expr, ...]


def unactuated_joints(n: int, unactuated: list[int] | None) -> list[int]:
    """The unactuated joints, 1-based (default: the last one), checked."""
    joints = [n] if unactuated is None else list(unactuated)
    if not joints or len(set(joints)) != len(joints) or any(not 1 <= j <= n for j in joints):
        raise FieldError("unactuated", f"must be distinct joint numbers in 1..{n}")
    if len(joints) == n:
        raise FieldError("unactuated", "at least one joint must have an actuator")
    return sorted(joints)


def actuated_joints(n: int, unactuated: list[int]) -> list[int]:
    return [j for j in range(1, n + 1) if j not in unactuated]


def families(description: Description, unactuated: list[int]) -> list[Family]:
    """g_u(q) = 0 solved by sympy for the unactuated joints (empty when sympy finds no closed form)."""
    model = robots.model(description)
    n = description.n
    actuated = actuated_joints(n, unactuated)
    g = model.g
    equations = [sp.factor(g[j - 1]) for j in unactuated]
    unknowns = [model.q[j - 1] for j in unactuated]
    try:
        solutions = sp.solve(equations, unknowns, dict=True)
    except (NotImplementedError, ValueError):
        return []
    out = []
    for s in solutions:
        if set(s) != set(unknowns) or any(v.free_symbols & set(unknowns) for v in s.values()):
            continue  # a partial or implicit solution: not a family in closed form
        tau = tuple(sp.simplify(g[j - 1].subs(s)) for j in actuated)
        out.append(Family(tuple(_within_a_turn(s[u], model.q) for u in unknowns), tau))
    return out


def _within_a_turn(expr: sp.Expr, q) -> sp.Expr:
    """-q1 + 3 pi/2 shown as -q1 - pi/2: the constant term of a family taken into (-pi, pi]."""
    constant = expr.subs(dict.fromkeys(q, 0))
    if constant.is_number and constant.free_symbols == set() and constant.has(sp.pi):
        turns = sp.floor((sp.pi - constant) / (2 * sp.pi))
        return sp.expand(expr + 2 * sp.pi * turns)
    return expr


def family_member(description: Description, family: Family, unactuated: list[int], q_a) -> np.ndarray:
    """The family's equilibrium at the actuated joints' values q_a."""
    model = robots.model(description)
    n = description.n
    actuated = actuated_joints(n, unactuated)
    at = {model.q[j - 1]: float(v) for j, v in zip(actuated, q_a, strict=True)}
    at |= description.numeric_values()
    q = np.zeros(n)
    for j, v in zip(actuated, q_a, strict=True):
        q[j - 1] = float(v)
    for j, expr in zip(unactuated, family.q_u, strict=True):
        q[j - 1] = float(sp.N(expr.subs(at)))
    return q


def equilibrium(p: Plant, joint_types: str, unactuated: list[int], q_guess, tau_bar=None) -> np.ndarray:
    """A forced equilibrium near q_guess: g_u(q) = 0 with the actuated joints held at q_guess, or, given
    the constant torque tau_bar, g(q) = S tau_bar (the actuated joints free too)."""
    q_guess = np.asarray(q_guess, dtype=float)
    u = [j - 1 for j in unactuated]
    free = u if tau_bar is None else list(range(p.n))

    def residual(x: np.ndarray) -> np.ndarray:
        q = q_guess.copy()
        q[free] = x
        g = p.g(q)
        if tau_bar is None:
            return g[u]
        return g - selection(p.n, unactuated) @ np.asarray(tau_bar, dtype=float)

    solution = root(residual, q_guess[free], tol=1e-13)
    scale = 1.0 + float(np.abs(p.g(q_guess)).max())
    # hybr may report no progress at a residual already at rounding: the residual decides
    if np.abs(residual(solution.x)).max() > 1e-9 * scale:
        field = "q_bar" if tau_bar is None else "tau_bar"
        raise FieldError(field, "no forced equilibrium found near q_bar: g_u(q) = 0 has no root there")
    q = q_guess.copy()
    q[free] = solution.x
    revolute = np.array([t == "R" for t in joint_types])
    return np.where(revolute, np.pi - np.mod(np.pi - q, 2 * np.pi), q)  # angles into (-pi, pi]


def selection(n: int, unactuated: list[int]) -> np.ndarray:
    """S (n x m): the columns of I of the actuated joints, tau_joints = S tau."""
    return np.eye(n)[:, [j - 1 for j in actuated_joints(n, unactuated)]]


def gravity_jacobian(description: Description) -> Callable[[np.ndarray], np.ndarray]:
    """G(q) = dg/dq as a function, from the engine's symbolic g (at the robot's values)."""
    model = robots.model(description)
    G = model.g.jacobian(sp.Matrix(model.q)).subs(description.numeric_values())
    return sp.lambdify([model.q], G, "numpy")


@dataclass(frozen=True)
class Linearization:
    """dx/dt = A x + B dtau about (q_bar, 0), x = (q - q_bar, dq)."""

    q_bar: np.ndarray
    tau_bar: np.ndarray
    G: np.ndarray
    M: np.ndarray
    A: np.ndarray
    B: np.ndarray

    def rank(self) -> int:
        """The Kalman rank of [B, AB, ..., A^(2n-1) B]."""
        return int(np.linalg.matrix_rank(controllability_matrix(self.A, self.B)))

    def controllable(self) -> bool:
        return self.rank() == self.A.shape[0]


def controllability_matrix(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    blocks, block = [], B
    for _ in range(A.shape[0]):
        blocks.append(block)
        block = A @ block
    return np.hstack(blocks)


def linearize(description: Description, p: Plant, unactuated: list[int], q_bar) -> Linearization:
    """A, B at the forced equilibrium q_bar: G from the symbolic dg/dq, the friction's slope at dq = 0."""
    n = p.n
    q_bar = np.asarray(q_bar, dtype=float)
    G = np.asarray(gravity_jacobian(description)(q_bar), dtype=float).reshape(n, n)
    M = p.M(q_bar)
    F = np.column_stack([(p.friction(STEP * e) - p.friction(-STEP * e)) / (2 * STEP) for e in np.eye(n)])
    S = selection(n, unactuated)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ G, -Minv @ F]])
    B = np.vstack([np.zeros((n, S.shape[1])), Minv @ S])
    tau_bar = S.T @ p.g(q_bar)
    return Linearization(q_bar, tau_bar, G, M, A, B)


def placed_gain(lin: Linearization, poles) -> np.ndarray:
    """K with eig(A - B K) = poles (scipy's place_poles), refused when the model is not controllable."""
    _controllable(lin)
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (lin.A.shape[0],):
        raise FieldError("poles", f"must be {lin.A.shape[0]} poles, one per state")
    if np.any(poles.real >= 0):
        raise FieldError("poles", "must all have a negative real part (an asymptotically stable loop)")
    real = poles.real if np.all(poles.imag == 0) else poles
    # Imported here: scipy.signal (with the scipy.stats it pulls in) is half a second of every
    # process's start-up, and only pole placement needs it.
    from scipy.signal import place_poles

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the check below says whether the poles were placed
            K = np.asarray(place_poles(lin.A, lin.B, real).gain_matrix, dtype=float)
    except ValueError as error:
        raise FieldError("poles", str(error)) from None
    # place_poles may return a K that misses a pole repeated more often than there are inputs
    placed = np.sort_complex(np.linalg.eigvals(lin.A - lin.B @ K))
    if not np.allclose(placed, np.sort_complex(poles), atol=1e-6 * (1 + np.abs(poles).max())):
        raise FieldError(
            "poles", f"cannot all be placed with {lin.B.shape[1]} input(s): repeat a pole at most that often"
        )
    return K


def lqr_gain(lin: Linearization, Q, R) -> np.ndarray:
    """K = R^-1 B^T P, P the stabilizing solution of the continuous Riccati equation (LQR): Q [2n]
    and R [m] diagonals, positive."""
    _controllable(lin)
    Q, R = np.diag(np.asarray(Q, dtype=float)), np.diag(np.asarray(R, dtype=float))
    if Q.shape != lin.A.shape or np.any(np.diag(Q) <= 0):
        raise FieldError("Q", f"must be {lin.A.shape[0]} positive weights, one per state")
    if R.shape != (lin.B.shape[1],) * 2 or np.any(np.diag(R) <= 0):
        raise FieldError("R", f"must be {lin.B.shape[1]} positive weights, one per input")
    P = solve_continuous_are(lin.A, lin.B, Q, R)
    return np.linalg.solve(R, lin.B.T @ P)


def _controllable(lin: Linearization) -> None:
    if not lin.controllable():
        raise FieldError("unactuated", UNCONTROLLABLE.format(rank=lin.rank(), full=lin.A.shape[0]))


def stabilizing_law(lin: Linearization, K: np.ndarray, unactuated: list[int]) -> Law:
    """tau = S (tau_bar - K (x - x_bar)): the linear model's feedback on the nonlinear robot."""
    n = len(lin.q_bar)
    S = selection(n, unactuated)
    poles = np.linalg.eigvals(lin.A - lin.B @ K)

    def torque(_t, q, dq, _z):
        return S @ (lin.tau_bar - K @ np.concatenate([q - lin.q_bar, dq]))

    return Law(torque, float(np.abs(poles).max()))


def distance_from_equilibrium(q_bar: np.ndarray, trajectory: Trajectory) -> np.ndarray:
    """||(q - q_bar, dq)||_2 at each sample [SI, mixed]: the state's distance from the equilibrium (q_bar, 0)."""
    return np.linalg.norm(np.hstack([trajectory.q - q_bar, trajectory.dq]), axis=1)


LEFT_BASIN = (
    "the nonlinear loop leaves the equilibrium from this push (outside the region where the linear "
    "model holds): a smaller perturbation, other poles or a shorter T"
)
DEFAULT_WEIGHT = 100.0  # LQR's state weight Q = 100 I against R = I: gains that hold a 0.05 rad push


@dataclass(frozen=True)
class Analysis:
    """One forced equilibrium, its linear model, the feedback designed on it and the nonlinear loop."""

    unactuated: list[int]
    families: list[Family]
    linearization: Linearization
    rank: int
    open_loop: np.ndarray  # eig(A)
    K: np.ndarray | None  # None when the linear model is not controllable
    closed_loop: np.ndarray | None  # eig(A - B K)
    trajectory: Trajectory | None
    q0: np.ndarray


def analyse(
    description: Description,
    p: Plant,
    unactuated: list[int] | None,
    q_bar,
    tau_bar=None,
    poles=None,
    Q=None,
    R=None,
    perturbation: float = 0.05,
    T: float = 8.0,
    samples: int = 81,
) -> Analysis:
    """The equilibrium near q_bar (for tau_bar if given), A, B, the Kalman rank, K (poles placed if
    given, else LQR) and the nonlinear loop from q_bar + perturbation on every joint."""
    n = p.n
    joints = unactuated_joints(n, unactuated)
    m = n - len(joints)
    if len(q_bar) != n:
        raise FieldError("q_bar", f"must have {n} entries, one per joint")
    if tau_bar is not None and len(tau_bar) != m:
        raise FieldError("tau_bar", f"must have {m} entries, one per actuated joint")
    q = equilibrium(p, description.joint_types, joints, q_bar, tau_bar)
    lin = linearize(description, p, joints, q)
    rank = lin.rank()
    q0 = q + perturbation
    found = families(description, joints)
    if rank < 2 * n:
        return Analysis(joints, found, lin, rank, np.linalg.eigvals(lin.A), None, None, None, q0)
    if poles is not None:
        K = placed_gain(lin, poles)
    else:
        Q = np.full(2 * n, DEFAULT_WEIGHT) if Q is None else Q
        K = lqr_gain(lin, Q, np.ones(m) if R is None else R)
    try:
        out = simulate(p, stabilizing_law(lin, K, joints), q0, None, T, samples)
    except FieldError as error:  # the integrator's budget names the gains of the laws it usually runs
        raise FieldError("perturbation", f"{LEFT_BASIN} ({error.rule})") from None
    closed = np.linalg.eigvals(lin.A - lin.B @ K)
    return Analysis(joints, found, lin, rank, np.linalg.eigvals(lin.A), K, closed, out, q0)
