"""Exercise 1: the dynamic model M(q) ddq + c + g = tau and its linear parametrization Y a."""

from dataclasses import dataclass

import numpy as np

from app import model
from app.exercises import rp
from app.exercises.rp import Robot


@dataclass(frozen=True)
class Dynamics:
    """Every term of Exercise 1 at one state (SI units)."""

    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    tau: np.ndarray
    Y: np.ndarray
    coefficients: np.ndarray


def dynamics(robot: Robot, q, dq, ddq) -> Dynamics:
    """Ex. 1a-b: M(q), c(q, dq), g(q), tau = M ddq + c + g, Y and a at one state (the engine's model)."""
    f, v = rp.engine(), rp.values(robot)
    q, dq, ddq = (np.asarray(x, dtype=float) for x in (q, dq, ddq))
    return Dynamics(
        M=f.M(q, v),
        c=f.c(q, dq, v),
        g=f.g(q, v),
        tau=f.tau(q, dq, ddq, v),
        Y=rp.regressor(robot, q, dq, ddq),
        coefficients=rp.coefficients(robot),
    )


def balanced_regressor(robot: Robot, q, dq, ddq) -> np.ndarray:
    """Ex. 1b with dc1 = 0: the 2x2 regressor of the two remaining coefficients."""
    q, dq, ddq = (np.asarray(x, dtype=float) for x in (q, dq, ddq))
    return rp.balanced().Y(q, dq, ddq, rp.values(robot))


def warm() -> None:
    """Derive and compile the exam's robot and its balanced case, once per process."""
    rp.warm()


def stacked_regressor(robot: Robot, samples: int = 40, seed: int = 0, balanced: bool = False) -> np.ndarray:
    """Y evaluated at random states and stacked, (2 samples) x r."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-3, 3, (2, samples))
    dq, ddq = rng.uniform(-2, 2, (2, samples)), rng.uniform(-2, 2, (2, samples))
    f = rp.balanced() if balanced else rp.engine()
    return f.Y(q.T, dq.T, ddq.T, rp.values(robot)).reshape(samples * 2, f.r)


def regressor_rank(robot: Robot, samples: int = 40, seed: int = 0, balanced: bool = False) -> int:
    """Ex. 1b: numerical rank of the stacked regressor (3 in general, 2 when g0 = 0)."""
    return int(np.linalg.matrix_rank(stacked_regressor(robot, samples, seed, balanced)))


def minimality(robot: Robot) -> dict:
    """Ex. 1b: is r = 3 minimal? The general case, the balanced link and the horizontal plane."""
    a_bal, _ = model.balanced_parametrization()
    return {
        "r": 3,
        "rank_of_stacked_regressor": regressor_rank(robot),
        "balanced_rank": regressor_rank(robot.replace(dc1=0.0), balanced=True),
        "balanced_coefficients": [str(e) for e in a_bal],
        "horizontal_rank": regressor_rank(robot.replace(g0=0.0)),
        "discussion": (
            "The three coefficients are minimal: Y has three independent columns (numerical rank 3). "
            "With a balanced first link (dc1 = 0), a3 = m2 l1 = l1 a2 is a known multiple of a2, so the "
            "third column folds into the second and two coefficients suffice (r = 2). The columns of Y "
            "stay independent in that case: minimality is lost in the coefficients, not in Y. On a "
            "horizontal plane (g0 = 0) the third column of Y vanishes and a3 cannot be identified."
        ),
    }


def regressor_torque(robot: Robot, q, dq, ddq) -> np.ndarray:
    """Ex. 1b: Y(q, dq, ddq) a, the linear parametrization that must reproduce tau."""
    return rp.engine().regressor_torque(
        np.asarray(q, float), np.asarray(dq, float), np.asarray(ddq, float), rp.values(robot)
    )


def balanced_coefficients(robot: Robot) -> np.ndarray:
    """Ex. 1b with dc1 = 0: the two remaining dynamic coefficients (a1, a2) of the balanced link."""
    return rp.balanced().coefficients(rp.values(robot))
