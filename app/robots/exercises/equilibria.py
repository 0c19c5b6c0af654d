"""Gravity and equilibria on any robot: where g(q) vanishes, and PD + gravity compensation to q_d."""

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

from app import robots
from app.robots.description import Description
from app.robots.field_error import FieldError
from app.workers import TimeLimit, checkpoint

MAX_DURATION = 60.0
# Evaluations of the closed loop's dynamics one simulation may use. An adaptive step follows the fastest
# oscillation, sqrt of the largest eigenvalue of M^-1 KP: at these tolerances LSODA spends up to ~40
# evaluations per radian of it (measured on every preset), so a simulation may use 100 per radian over
# its duration beside a floor for the slow loops; heavier damping only makes the loop stiff, which
# LSODA's implicit method takes in few steps. Beyond the absolute cap (seconds of CPU compiled; by
# Newton-Euler the time limit ends it first) the simulation is refused before it starts.
BASE_EVALUATIONS = 10_000
EVALUATIONS_PER_RADIAN = 100
MAX_EVALUATIONS = 1_000_000
SINGULAR = "M(q) is singular: every joint must move some mass or inertia"
TOO_STIFF = "the closed loop is too stiff to simulate in time: lower the gains or the duration"


@dataclass(frozen=True)
class Regulation:
    """The closed loop tau = KP (q_d - q) - KD dq + g(q), simulated from (q0, dq0)."""

    t: np.ndarray
    q: np.ndarray  # (N, n)
    dq: np.ndarray
    tau: np.ndarray
    error: np.ndarray  # (N,): |q_d - q(t)|, the distance left to the goal at each sample
    final_error: float  # |q(T) - q_d|


def gravity(description: Description, q) -> np.ndarray:
    """g(q) at a configuration."""
    return robots.dynamics(description).g(np.asarray(q, dtype=float), description.values)


def _checked(description: Description, free: list[int]) -> None:
    n = description.n
    if not free or any(not 1 <= i <= n for i in free) or len(set(free)) != len(free):
        raise FieldError("free", f"distinct joint numbers in 1..{n}")


def arbitrary_joints(description: Description, free: list[int], probes: int = 8) -> list[int]:
    """The free joints (1-based) g(q) does not depend on: any value of theirs leaves g as it is.

    g is analytic in q, so a joint whose shifts by 0.7 and -1.3 change g at none of `probes` random
    configurations does not enter g at all (a joint that did would have to cancel at every probe).
    """
    _checked(description, free)
    rng = np.random.default_rng(1)
    qs = rng.uniform(-1.5, 1.5, (probes, description.n))
    base = np.array([gravity(description, q) for q in qs])
    scale = max(1.0, float(np.abs(base).max()))
    arbitrary = []
    for i in free:
        shifted = [qs.copy() for _ in (0.7, -1.3)]
        for s, shift in zip(shifted, (0.7, -1.3), strict=True):
            s[:, i - 1] += shift
        change = max(
            float(np.abs(np.array([gravity(description, q) for q in s]) - base).max()) for s in shifted
        )
        if change <= 1e-10 * scale:
            arbitrary.append(i)
    return arbitrary


def equilibria(description: Description, q, free: list[int], starts: int = 24) -> list[np.ndarray]:
    """Configurations where g_i(q) = 0 for the free joints (1-based), the others held at q.

    Multi-start root finding from a grid of the free joints g depends on (the others, arbitrary,
    stay at q: any value of theirs is as much an equilibrium); revolute solutions are wrapped to
    (-pi, pi] and duplicates removed.
    """
    q = np.asarray(q, dtype=float)
    _checked(description, free)
    equations = [i - 1 for i in free]
    held = set(arbitrary_joints(description, free))
    index = [i - 1 for i in free if i not in held]
    if not index:  # g does not depend on any free joint: q is an equilibrium or none is
        return [q] if np.abs(gravity(description, q)[equations]).max() <= 1e-8 else []
    revolute = np.array([description.joint_types[i] == "R" for i in index])
    rng = np.random.default_rng(0)
    span = np.where(revolute, np.pi, 1.0)
    found: list[np.ndarray] = []

    def residual(x: np.ndarray) -> np.ndarray:
        checkpoint()  # an admitted request's time limit (app.robots.exercises.budget)
        full = q.copy()
        full[index] = x
        return gravity(description, full)[equations]

    # more equations than unknowns when a joint is arbitrary: Levenberg-Marquardt takes those
    method = "hybr" if len(index) == len(equations) else "lm"
    for x0 in [q[index], *(rng.uniform(-1, 1, (starts, len(index))) * span)]:
        solution = root(residual, x0, tol=1e-12, method=method)
        if not solution.success or np.abs(residual(solution.x)).max() > 1e-8:
            continue
        x = np.where(revolute, np.pi - np.mod(np.pi - solution.x, 2 * np.pi), solution.x)  # into (-pi, pi]
        x = np.where(revolute & np.isclose(x, -np.pi, atol=1e-9), np.pi, x)
        full = q.copy()
        full[index] = x
        if not any(np.allclose(full, other, atol=1e-6) for other in found):
            found.append(full)
    return sorted(found, key=lambda v: tuple(v.round(9).tolist()))


def evaluation_cap(M: list[np.ndarray], KP: np.ndarray, duration: float) -> float:
    """The evaluations a simulation may use: a floor, plus a share per radian of its fastest
    oscillation sqrt(max eig M^-1 KP) (M at the start and at the goal) over the duration."""
    try:
        omega = max(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(m, np.diag(KP)))).max()) for m in M)
    except np.linalg.LinAlgError:
        raise FieldError("robot", SINGULAR) from None
    return BASE_EVALUATIONS + EVALUATIONS_PER_RADIAN * float(omega) * duration


def pd_gravity_compensation(
    description: Description, q_d, KP, KD, q0, dq0=None, duration: float = 5.0, samples: int = 501
) -> Regulation:
    """Simulate M ddq + c + g = KP (q_d - q) - KD dq + g(q): it converges to q_d for positive gains."""
    n = description.n
    q_d, q0 = np.asarray(q_d, dtype=float), np.asarray(q0, dtype=float)
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    KP, KD = (np.broadcast_to(np.asarray(k, dtype=float), (n,)) for k in (KP, KD))
    if np.any(KP <= 0) or np.any(KD <= 0):
        raise FieldError("gains", "KP and KD must be positive")
    if not 0 < duration <= MAX_DURATION:
        raise FieldError("duration", f"in (0, {MAX_DURATION:g}] s")
    f, values = robots.dynamics(description), description.values

    def law(q, dq, g):
        return KP * (q_d - q) - KD * dq + g

    evaluations, cap = 0, evaluation_cap([f.M(q0, values), f.M(q_d, values)], KP, duration)
    if not cap <= MAX_EVALUATIONS:  # NaN too
        raise FieldError("gains", TOO_STIFF)
    closed_loop, p = f.closed_loop, f.parameter_values(values)
    kp, kd, goal = tuple(KP.tolist()), tuple(KD.tolist()), tuple(q_d.tolist())

    def rhs(_t, x):
        nonlocal evaluations
        evaluations += 1
        if evaluations > cap:
            raise FieldError("gains", TOO_STIFF)
        checkpoint()  # an admitted request's time limit (app.robots.exercises.budget)
        try:
            return closed_loop(x.tolist(), p, kp, kd, goal)
        except ZeroDivisionError:
            raise FieldError("robot", SINGULAR) from None

    t = np.linspace(0.0, duration, samples)
    try:
        sol = solve_ivp(
            rhs, (0.0, duration), np.concatenate([q0, dq0]), t_eval=t, rtol=1e-8, atol=1e-10, method="LSODA"
        )
    except TimeLimit as stopped:
        raise FieldError(
            "gains", f"{stopped}: too long a simulation; shorten the duration or lower the gains"
        ) from None
    if not sol.success:
        raise FieldError("gains", f"the simulation failed: {sol.message}")
    q, dq = sol.y[:n].T, sol.y[n:].T
    tau = law(q, dq, f.g(q, values))
    error = np.linalg.norm(q_d - q, axis=1)
    return Regulation(sol.t, q, dq, tau, error, float(error[-1]))
