"""Control laws as pure functions of the time and the state: tau = law(t, q, dq, z).

A law reads its own model of the robot (a Plant, possibly at wrong values: a model error) and a
reference q_d(t); a law with states of its own (an adaptive law's estimates) gives their rate too.
"""

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.robots.control.plant import Plant
from app.robots.field_error import FieldError


@dataclass(frozen=True)
class Reference:
    """q_d(t) and its first two derivatives."""

    q: Callable[[float], np.ndarray]
    dq: Callable[[float], np.ndarray]
    ddq: Callable[[float], np.ndarray]


def constant_reference(q_d) -> Reference:
    """A set point: q_d(t) = q_d, its derivatives zero (regulation)."""
    q_d = np.asarray(q_d, dtype=float)
    zero = np.zeros_like(q_d)
    return Reference(lambda _t: q_d, lambda _t: zero, lambda _t: zero)


def gain_matrix(value, n: int, name: str) -> np.ndarray:
    """A gain given as its diagonal [n] or as a full matrix [n][n]: symmetric positive definite."""
    K = np.asarray(value, dtype=float)
    if K.shape == (n,):
        K = np.diag(K)
    if K.shape != (n, n):
        raise FieldError(name, f"must be a diagonal of {n} entries or a {n} x {n} matrix")
    if not np.allclose(K, K.T, rtol=0, atol=1e-12 * (1 + np.abs(K).max())):
        raise FieldError(name, "must be symmetric")
    if np.linalg.eigvalsh(K).min() <= 0:
        raise FieldError(name, "must be positive definite")
    return K


@dataclass(frozen=True)
class Law:
    """A control law: its torque, the rate of its own states z (none for most laws), and the fastest
    oscillation of the loop it closes [rad/s] (the integrator's budget); `torques`, where a law has it,
    the same torque on rows of samples (t (N,), q, dq (N, n), z (N, states)) -> (N, n) at once, as a
    simulation's thousands of samples cost far more one by one than its integration does."""

    torque: Callable[[float, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    omega: float
    z0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rate: Callable[[float, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None
    torques: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None


def pd_gravity(model: Plant, reference: Reference, Kp: np.ndarray, Kd: np.ndarray, q0) -> Law:
    """tau = Kp (q_d - q) - Kd dq + g(q): regulation to q_d, globally asymptotically stable for Kp, Kd > 0."""

    def torque(t, q, dq, _z):
        return Kp @ (reference.q(t) - q) - Kd @ dq + model.g(q)

    return Law(torque, pd_frequency(model, Kp, [np.asarray(q0, dtype=float), reference.q(0.0)]))


def pd_constant_gravity(model: Plant, q_d, Kp: np.ndarray, Kd: np.ndarray, q0) -> Law:
    """tau = Kp (q_d - q) - Kd dq + g(q_d): regulation to q_d when Kp's smallest eigenvalue exceeds the
    bound alpha of the gravity Hessian (|dg/dq| <= alpha); weaker gains may settle elsewhere."""
    q_d = np.asarray(q_d, dtype=float)
    g_d = model.g(q_d)

    def torque(_t, q, dq, _z):
        return Kp @ (q_d - q) - Kd @ dq + g_d

    return Law(torque, pd_frequency(model, Kp, [np.asarray(q0, dtype=float), q_d]))


def computed_torque(model: Plant, reference: Reference, Kp: np.ndarray, Kd: np.ndarray) -> Law:
    """tau = M(q) (ddq_d + Kd de + Kp e) + n(q, dq), e = q_d - q: with an exact model, ddot e + Kd de + Kp e = 0."""

    def torque(t, q, dq, _z):
        e, de = reference.q(t) - q, reference.dq(t) - dq
        return model.M(q) @ (reference.ddq(t) + Kd @ de + Kp @ e) + model.bias(q, dq)

    return Law(torque, linear_frequency(Kp, Kd))


def linear_frequency(Kp: np.ndarray, Kd: np.ndarray) -> float:
    """The fastest rate of ddot e + Kd de + Kp e = 0 (an upper bound: sqrt(max eig Kp) + max eig Kd)."""
    return float(np.sqrt(np.linalg.eigvalsh(Kp).max()) + np.linalg.eigvalsh(Kd).max())


def pd_frequency(model: Plant, Kp: np.ndarray, at: list[np.ndarray]) -> float:
    """sqrt of the largest eigenvalue of M^-1 Kp at the given configurations: a PD loop's fastest oscillation."""
    try:
        return max(
            float(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(model.M(q), Kp))).max())) for q in at
        )
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None
