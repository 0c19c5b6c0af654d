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

import functools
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


@functools.cache
def _splits(n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every choice of m free joints (C, m), the others held (C, n - m), and which bound each holds (P, n - m)."""
    choices = list(itertools.combinations(range(n), m))
    free = np.array(choices, dtype=int).reshape(len(choices), m)
    held = np.array([[j for j in range(n) if j not in f] for f in choices], dtype=int).reshape(
        len(choices), n - m
    )
    bits = np.array(list(itertools.product((0.0, 1.0), repeat=n - m)), dtype=float).reshape(
        2 ** (n - m), n - m
    )
    return free, held, bits


def sns_optimal(J: np.ndarray, dr: np.ndarray, low, high, dq0: np.ndarray | None = None) -> SNSResult:
    """The optimal SNS: the largest scale factor any saturated set allows, then the dq nearest dq0 for it."""
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    m, n = J.shape
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    if rank(J) < m:  # no set of m free joints carries the task: the greedy algorithm's best
        return sns(J, dr, low, high, dq0)
    free, held, bits = _splits(n, m)
    JF = J[:, free].transpose(1, 0, 2)  # (C, m, m): each choice's free columns
    sv = np.linalg.svd(JF, compute_uv=False)
    invertible = sv[:, -1] > np.maximum(1e-9 * sv[:, 0], 1e-12)
    free, held, JF = free[invertible], held[invertible], JF[invertible]
    JF_inv = np.linalg.inv(JF)
    V = low[held][:, None, :] + bits[None] * (high - low)[held][:, None, :]  # (C, P, n - m) held values
    a = JF_inv @ dr  # (C, m): the free joints' velocity per unit of scale
    b = -np.einsum("cij,cjk,cpk->cpi", JF_inv, J[:, held].transpose(1, 0, 2), V)  # (C, P, m): at s = 0
    lo_F, hi_F, A = low[free][:, None, :], high[free][:, None, :], a[:, None, :]
    moving = np.abs(A) > 1e-12  # a joint the scale does not move is within its bounds or not, whatever s
    step = np.where(moving, A, 1.0)
    ends = np.stack([(lo_F - b) / step, (hi_F - b) / step])
    s_max = np.minimum(1.0, np.where(moving, ends.max(axis=0), np.inf).min(axis=2))
    s_min = np.maximum(0.0, np.where(moving, ends.min(axis=0), -np.inf).max(axis=2))
    outside = ~moving & ((b < lo_F - TOLERANCE) | (b > hi_F + TOLERANCE))
    s_max = np.where((s_min <= s_max + TOLERANCE) & ~outside.any(axis=2), s_max, -np.inf)  # (C, P)
    for flat in np.argsort(-s_max, axis=None)[:8]:  # the best first; an ill-conditioned J_F may miss
        c, k = np.unravel_index(flat, s_max.shape)
        if not np.isfinite(s_max[c, k]):
            break
        s_k = max(float(s_max[c, k]), 0.0)
        dq = np.empty(n)
        dq[free[c]], dq[held[c]] = s_k * a[c] + b[c, k], V[c, k]
        if np.abs(J @ dq - s_k * dr).max() <= 1e-9 * (1 + np.abs(dr).max()):
            dq, steps = nearest_within(J, low, high, np.clip(dq, low, high), dq0)
            saturated = [i + 1 for i in range(n) if _at_bound(dq[i], low[i], high[i])]
            return SNSResult(dq, s_k, saturated, steps)
    return sns(J, dr, low, high, dq0)  # not even s = 0 fits the bounds: the greedy algorithm's best effort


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
