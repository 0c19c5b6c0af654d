"""The kinetic-energy-optimal joint velocity keeping the first na momenta fixed (Exercise 3's type), any robot."""

from dataclasses import dataclass

import numpy as np

from app import robots
from app.exercises.ex3 import optimal_velocity_general, optimal_velocity_pseudoinverse
from app.robots.description import Description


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
