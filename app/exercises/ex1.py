"""Exercise 1: the dynamic model M(q) ddq + c + g = tau and its linear parametrization Y a."""

from dataclasses import dataclass
from functools import cache

import numpy as np

from app import model, numeric
from app.robot import Robot
from app.symbols import ROBOT_SYMBOLS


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
    """Ex. 1a-b: M(q), c(q, dq), g(q), tau = M ddq + c + g, Y and a at one state."""
    return Dynamics(
        M=numeric.inertia(robot, q),
        c=numeric.coriolis(robot, q, dq),
        g=numeric.gravity(robot, q),
        tau=numeric.torque(robot, q, dq, ddq),
        Y=numeric.regressor(robot, q, dq, ddq),
        coefficients=numeric.coefficients(robot),
    )


@cache
def _balanced_regressor():
    return numeric.compile_expr(numeric.ARGS, model.balanced_parametrization()[1])


def balanced_regressor(robot: Robot, q, dq, ddq) -> np.ndarray:
    """Ex. 1b with dc1 = 0: the 2x2 regressor of the two remaining coefficients."""
    return np.asarray(_balanced_regressor()(*q, *dq, *ddq, *robot.values()), dtype=float)


@cache
def _regressor_vectors():
    # Both regressors flattened, compiled for arrays of states (one call for many samples).
    return (
        numeric.compile_vector(numeric.ARGS, model.regressor().reshape(6, 1)),
        numeric.compile_vector(numeric.ARGS, model.balanced_parametrization()[1].reshape(4, 1)),
    )


def warm() -> None:
    """Compile both regressors (for one state and for many), once per process."""
    _balanced_regressor()
    _regressor_vectors()


def stacked_regressor(robot: Robot, samples: int = 40, seed: int = 0, balanced: bool = False) -> np.ndarray:
    """Y evaluated at random states and stacked, (2 samples) x r."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-3, 3, (2, samples))
    dq, ddq = rng.uniform(-2, 2, (2, samples)), rng.uniform(-2, 2, (2, samples))
    fn = _regressor_vectors()[1 if balanced else 0]
    r = 2 if balanced else 3
    values = fn(*q, *dq, *ddq, *(np.full(samples, v) for v in robot.values()))
    return values.reshape(samples * 2, r)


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
    return numeric.regressor(robot, q, dq, ddq) @ numeric.coefficients(robot)


@cache
def _balanced_coefficients():
    return numeric.compile_expr(ROBOT_SYMBOLS, model.balanced_parametrization()[0])


def balanced_coefficients(robot: Robot) -> np.ndarray:
    """Ex. 1b with dc1 = 0: the two remaining dynamic coefficients (a1, a2) of the balanced link."""
    return np.asarray(_balanced_coefficients()(*robot.values()), dtype=float).reshape(-1)
