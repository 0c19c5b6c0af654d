"""The robot as a closed loop sees it: M(q) ddq + c(q, dq) + g(q) + tau_f(dq) = tau at fixed values.

A controller's plant may be built at other values than the robot's (a model error: the seed's Ex. 4
with a wrong m2); both come from the same derived model (app.robots.dynamics), never from a formula
typed here.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from app import robots
from app.robots.description import STOPPING_RATE, Description
from app.robots.field_error import FieldError
from app.robots.newton_euler import absolute_forces, friction_coefficients, relative_rates

SINGULAR = "M(q) is singular here: every joint must move some mass or inertia"
STEP = 1e-6  # of the central difference of M along dq, relative to |q| + 1 (error ~1e-11 relative)


@dataclass(frozen=True)
class Plant:
    """M(q), c(q, dq), g(q) and the friction torque of one robot at one set of parameter values."""

    n: int
    M: Callable[[np.ndarray], np.ndarray]
    c: Callable[[np.ndarray, np.ndarray], np.ndarray]
    g: Callable[[np.ndarray], np.ndarray]
    friction: Callable[[np.ndarray], np.ndarray]
    values: dict[str, float]

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """n(q, dq) = c + g + tau_f: the torque that holds the robot at zero acceleration."""
        return self.c(q, dq) + self.g(q) + self.friction(dq)

    def acceleration(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ddq = M(q)^-1 (tau - n(q, dq)): the forward dynamics."""
        try:
            return np.linalg.solve(self.M(q), tau - self.bias(q, dq))
        except np.linalg.LinAlgError:
            raise FieldError("q0", SINGULAR) from None

    def coriolis(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, dq) v with C from the Christoffel symbols (so dM/dt - 2C is skew).

        c(q, dq) = C(q, dq) dq is a quadratic form in dq whose bilinear form is symmetric (the
        Christoffel symbols c_ijk are symmetric in j, k), so C(q, dq) v is that form at (dq, v):
        by polarization, (c(q, dq + v) - c(q, dq - v)) / 4.
        """
        return (self.c(q, dq + v) - self.c(q, dq - v)) / 4.0

    def coriolis_transposed(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """C(q, dq)^T dq = dM/dt dq - c(q, dq): the term of dp/dt = tau + C^T dq - g (momentum residual).

        dM/dt dq is M's derivative along dq, taken by a central difference of M.
        """
        h = STEP * (1.0 + float(np.abs(q).max(initial=0.0)))
        dM = (self.M(q + h * dq) - self.M(q - h * dq)) / (2.0 * h)
        return dM @ dq - self.c(q, dq)


def plant(description: Description, values: dict[str, float] | None = None) -> Plant:
    """The robot's plant at its values, or at `values` overriding some of them (a controller's model)."""
    at = {s.name: v for s, v in description.numeric_values(values).items()}
    f = robots.dynamics(description)
    n = description.n
    zeros = np.zeros(n)

    viscous, coulomb = friction_coefficients(description, description.numeric_values(values))

    def friction(dq: np.ndarray) -> np.ndarray:
        # sign(dq) smoothed as every simulated loop of the engine takes it (app.robots.numeric.smoothed)
        if description.absolute:  # at each joint's own rate, as generalized forces of the link angles
            rates = relative_rates(dq)
            return absolute_forces(viscous * rates + coulomb * np.tanh(rates / STOPPING_RATE))
        return viscous * dq + coulomb * np.tanh(dq / STOPPING_RATE)

    return Plant(
        n=n,
        M=lambda q: np.asarray(f.M(q, at), dtype=float),
        c=lambda q, dq: np.asarray(f.c(q, dq, at), dtype=float),
        g=lambda q: np.asarray(f.g(q, at), dtype=float),
        friction=friction if description.friction else lambda _dq: zeros,
        values=at,
    )
