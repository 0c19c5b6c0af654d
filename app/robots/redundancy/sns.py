"""Saturation in the Null Space (Flacco, De Luca, Khatib 2012) with box bounds and the task scaling factor.

The same algorithm at velocity level (bounds on dq, task velocity dr) and at acceleration level
(bounds on ddq, task term ddr - Jdot dq): joints that would exceed a bound are saturated at it one
at a time, the task re-solved with the others; if the task cannot be met within the bounds, it is
scaled by the largest factor s in [0, 1] that the best saturated set allows.

That greedy choice (the most critical joint first) may miss the best set. The optimal variant
(Flacco, De Luca, Khatib 2015) finds the largest s of the linear program max s subject to J dq = s dr,
low <= dq <= high: an optimal vertex has m free joints at most whose columns (with dr) are independent,
so with J of full row rank some set of m free joints with J_F invertible, the other n - m at a bound,
attains it (dq_F = J_F^-1 (s dr - J_S dq_S) affine in s, scaled like the greedy step's). Every such
set is tried. Its secondary step is the joint velocity nearest dq0 realizing s dr within the bounds
(a primal active-set method: saturated joints released while their multipliers have the wrong sign).
"""

import itertools
from dataclasses import dataclass

import numpy as np

from app.robots.redundancy.inverses import pseudoinverse_matrix, rank

TOLERANCE = 1e-9


@dataclass
class SNSResult:
    dq: np.ndarray  # the command (a joint velocity, or acceleration at acceleration level)
    scale: float  # the task scaling factor: 1 when the task is feasible within the bounds
    saturated: list[int]  # 1-based joints held at a bound
    iterations: int


def task_scaling_factor(
    a: np.ndarray, b: np.ndarray, low: np.ndarray, high: np.ndarray, free: np.ndarray | None = None
) -> tuple[float, int]:
    """The largest s <= 1 with low <= s a + b <= high, and the free joint that limits it (s = 0: none works).

    Saturated joints (not `free`) have a = 0 in exact arithmetic; their round-off must not make them critical.
    """
    s_max, s_min, critical = 1.0, 0.0, -1
    for i in range(len(a)):
        if abs(a[i]) < 1e-12 or (free is not None and not free[i]):
            continue
        lo, hi = (low[i] - b[i]) / a[i], (high[i] - b[i]) / a[i]
        if lo > hi:
            lo, hi = hi, lo
        if hi < s_max:
            s_max, critical = hi, i
        s_min = max(s_min, lo)
    if s_min > s_max or s_max < 0:
        return 0.0, critical
    return s_max, critical


def sns(J: np.ndarray, dr: np.ndarray, low, high, dq0: np.ndarray | None = None) -> SNSResult:
    """SNS: dq = dq_N + (J W)# (s dr - J dq_N), W the non-saturated joints, dq_N the saturated values."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    m, n = J.shape
    W = np.ones(n)
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    dqN = dq0.copy()
    s = 1.0
    best_s, best_W, best_dqN = 0.0, W.copy(), dqN.copy()
    for iteration in range(1, n + 2):
        JW = J * W
        JW_pinv = pseudoinverse_matrix(JW)
        dq = dqN * (1 - W) + dq0 * W  # saturated joints at their values, free ones at the preference
        dq = dq + JW_pinv @ (s * dr - J @ dq)
        over = (dq < low - TOLERANCE) | (dq > high + TOLERANCE)
        if not over.any():
            return SNSResult(dq, s, [i + 1 for i in range(n) if W[i] == 0], iteration)
        # the command as s a + b: a from the task, b from the saturated joints and the preference
        a = JW_pinv @ dr
        b = dq - s * a
        s_task, critical = task_scaling_factor(a, b, low, high, W > 0)
        if s_task > best_s:
            best_s, best_W, best_dqN = s_task, W.copy(), dqN.copy()
        excess = np.where(W > 0, np.maximum(dq - high, low - dq), -np.inf)
        worst = critical if critical >= 0 else int(np.argmax(excess))
        W[worst] = 0.0
        dqN[worst] = high[worst] if dq[worst] > high[worst] else low[worst]
        if rank(J * W) < m:  # no more freedom to move: the best scaled task found so far
            s, W, dqN = best_s, best_W, best_dqN
            JW = J * W
            dq = dqN * (1 - W) + dq0 * W
            dq = dq + pseudoinverse_matrix(JW) @ (s * dr - J @ dq)
            return SNSResult(dq, s, [i + 1 for i in range(n) if W[i] == 0], iteration)
    raise AssertionError("SNS saturates at most n joints")  # pragma: no cover


def sns_optimal(J: np.ndarray, dr: np.ndarray, low, high, dq0: np.ndarray | None = None) -> SNSResult:
    """The optimal SNS: the largest scale factor any saturated set allows, then the dq nearest dq0 for it."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    m, n = J.shape
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    if rank(J) < m:  # no set of m free joints carries the task: the greedy algorithm's best
        return sns(J, dr, low, high, dq0)
    best_s, best_dq = -1.0, None
    for free in itertools.combinations(range(n), m):
        F = list(free)
        S = [j for j in range(n) if j not in free]
        JF = J[:, F]
        if rank(JF) < m:
            continue
        JF_inv = np.linalg.inv(JF)
        # every choice of bound for the saturated joints: rows of V (2^k, k)
        choices = list(itertools.product(*[(low[j], high[j]) for j in S]))
        V = np.array(choices, dtype=float).reshape(len(choices), len(S))
        a = JF_inv @ dr  # the free joints' velocity per unit of scale
        b = -(JF_inv @ J[:, S] @ V.T).T  # (2^k, m): theirs at s = 0 with the saturated joints held
        s_max, s_min = np.ones(len(V)), np.zeros(len(V))
        for i, j in enumerate(F):
            if abs(a[i]) < 1e-12:  # the scale does not move this joint: it is within its bounds or not
                inside = (b[:, i] >= low[j] - TOLERANCE) & (b[:, i] <= high[j] + TOLERANCE)
                s_max = np.where(inside, s_max, -np.inf)
                continue
            lo, hi = (low[j] - b[:, i]) / a[i], (high[j] - b[:, i]) / a[i]
            s_max = np.minimum(s_max, np.maximum(lo, hi))
            s_min = np.maximum(s_min, np.minimum(lo, hi))
        s_max = np.where(s_min <= s_max + TOLERANCE, s_max, -np.inf)
        k = int(np.argmax(s_max))
        if s_max[k] > best_s + TOLERANCE:
            s_k = max(float(s_max[k]), 0.0)
            dq = np.empty(n)
            dq[F], dq[S] = s_k * a + b[k], V[k]
            if np.abs(J @ dq - s_k * dr).max() <= 1e-9 * (1 + np.abs(dr).max()):  # J_F well conditioned
                best_s, best_dq = s_k, dq
    if best_dq is None:  # not even s = 0 fits the bounds: the greedy algorithm's best effort
        return sns(J, dr, low, high, dq0)
    best_dq = np.clip(best_dq, low, high)  # round-off of the free joints that reach a bound
    dq, steps = nearest_within(J, low, high, best_dq, dq0)
    saturated = [i + 1 for i in range(n) if _at_bound(dq[i], low[i], high[i])]
    return SNSResult(dq, best_s, saturated, steps)


def _at_bound(x: float, low: float, high: float) -> bool:
    return abs(x - low) <= 1e-9 * (1 + abs(low)) or abs(x - high) <= 1e-9 * (1 + abs(high))


def nearest_within(
    J: np.ndarray, low: np.ndarray, high: np.ndarray, x: np.ndarray, x0: np.ndarray
) -> tuple[np.ndarray, int]:
    """argmin |y - x0|^2 subject to J y = J x, low <= y <= high, from x within the bounds (primal active
    set), and the steps taken."""
    n, m = len(x), rank(J)
    x = x.copy()
    fixed = np.array([_at_bound(x[i], low[i], high[i]) for i in range(n)])
    # the held joints with the task's rows independent (J_F of full rank): unique multipliers. A scaled
    # task's vertex has one joint at a bound beyond those; it stays free, and a step may hold it again.
    for i in np.flatnonzero(fixed):
        if rank(J[:, ~fixed]) >= m:
            break
        fixed[i] = False
        if rank(J[:, ~fixed]) == rank(J[:, ~fixed & (np.arange(n) != i)]):
            fixed[i] = True  # its column adds nothing to the free ones': it stays held
    for step in range(1, 6 * n + 10):
        free = ~fixed
        g = x - x0  # the objective's gradient
        JF = J[:, free]
        JF_pinv = pseudoinverse_matrix(JF)
        p = np.zeros(n)
        p[free] = -(g[free] - JF_pinv @ (JF @ g[free]))  # the best move keeping J x = c and the fixed joints
        if np.linalg.norm(p) <= 1e-12 * (1 + np.linalg.norm(x)):
            # g = J^T lam + r: r_i <= 0 holds joint i at its upper bound, r_i >= 0 at its lower one
            lam = JF_pinv.T @ g[free]
            r = g - J.T @ lam
            upper = np.abs(x - high) <= np.abs(x - low)
            wrong = np.where(fixed, np.where(upper, r, -r), -np.inf)
            i = int(np.argmax(wrong))
            if wrong[i] <= 1e-10 * (1 + np.abs(g).max()):
                return x, step
            fixed[i] = False
            continue
        alpha, blocking = 1.0, -1
        for i in np.flatnonzero(free):
            if p[i] > 1e-15 and (high[i] - x[i]) < alpha * p[i]:
                alpha, blocking = (high[i] - x[i]) / p[i], i
            elif p[i] < -1e-15 and (low[i] - x[i]) > alpha * p[i]:
                alpha, blocking = (low[i] - x[i]) / p[i], i
        x = x + max(alpha, 0.0) * p
        if blocking >= 0:
            x[blocking] = high[blocking] if p[blocking] > 0 else low[blocking]
            fixed[blocking] = True
    return x, step  # pragma: no cover - the active set does not cycle on these small problems
