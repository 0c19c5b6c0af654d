"""Self-motion: the joints move along the null space of the task Jacobian while the task stays put.

dq/dλ = n(q), n a unit vector of ker J(q) kept continuous along the way (the previous direction
projected onto the new null space), with a feedback term J# (r(q0) - r(q)) that returns the drift of
the finite steps to the task's starting value. One parameter λ, in the joint units' norm (rad or m).
"""

import numpy as np

from app.robots.field_error import FieldError
from app.robots.redundancy.inverses import RANK_TOLERANCE, pseudoinverse_matrix, rank
from app.robots.redundancy.kinematics import Chain
from app.robots.redundancy.tasks import Task, evaluate


def null_direction(J: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """A unit vector of ker J: the previous one projected onto it (continuity), or the last right-singular one."""
    Vt = np.linalg.svd(J, full_matrices=True)[2]
    basis = Vt[rank(J, RANK_TOLERANCE) :].T  # (n, nullity): the right-singular vectors beyond the rank
    if basis.shape[1] == 0:
        raise FieldError("tasks", "the task leaves the robot no self-motion here (J has full column rank)")
    if previous is not None:
        projected = basis @ (basis.T @ previous)
        size = np.linalg.norm(projected)
        if size > 1e-9:
            return projected / size
    return basis[:, -1]


def self_motion(c: Chain, task: Task, q0, amount: float, steps: int = 200) -> np.ndarray:
    """q(λ) at steps + 1 values of λ from 0 to `amount` (negative: the other way), the task held at r(q0)."""
    q = np.asarray(q0, dtype=float).copy()
    held = evaluate(c, task, q).value
    path = [q.copy()]
    direction = None
    dl = amount / steps
    for _ in range(steps):
        state = evaluate(c, task, q)
        direction = null_direction(state.J, direction)
        q = q + dl * direction + pseudoinverse_matrix(state.J) @ (held - state.value)
        path.append(q.copy())
    return np.array(path)
