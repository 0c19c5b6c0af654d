"""Slotine-Li adaptive control with the robot's own minimal parametrization Y(q, dq, ddq) a = tau.

The law needs the regressor at (q, dq, v, a): Y_r a = M(q) a + C(q, dq) v + g(q). It follows from the
engine's Y by linearity: Y(q, 0, a) a = M a + g, and the velocity terms are a quadratic form in dq
whose bilinear form C(q, dq) v is symmetric, so by polarization
    Y_r = Y(q, 0, a) + (Y(q, dq + v, 0) - Y(q, dq - v, 0)) / 4
(the gravity columns cancel in the difference). Friction is no quadratic form (and its viscous term
is odd in dq), so a robot with friction is refused rather than adapted wrongly.
"""

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from app import robots
from app.robots import straight_line
from app.robots.control.laws import Law, Reference
from app.robots.control.plant import Plant
from app.robots.control.tracking import Sliding, sliding_frequency
from app.robots.field_error import FieldError

NO_REGRESSOR = (
    "adaptive control needs the robot's regressor Y, and this robot is beyond the symbolic derivation "
    "(its numbers come from Newton-Euler): choose another law"
)
FRICTION = (
    "adaptive control with this robot's regressor assumes no friction (tau_f is not a quadratic form "
    "in dq, so the Slotine-Li regressor cannot be polarized from Y): remove the friction or choose another law"
)


@dataclass(frozen=True)
class Regressor:
    """The engine's Y and a of one robot, at the values the controller believes (its known quantities)."""

    f: Any  # the compiled model: coefficients(values)
    one: Callable  # Y(q, dq, ddq, values) of one state on floats
    values: dict[str, float]

    def slotine_li(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Y_r(q, dq, v, a) (n x r) with Y_r a = M(q) a + C(q, dq) v + g(q), by polarization."""
        q_, zero = q.tolist(), [0.0] * len(q)
        at_rest = self.one(q_, zero, a.tolist(), self.values)
        plus = self.one(q_, (dq + v).tolist(), zero, self.values)
        minus = self.one(q_, (dq - v).tolist(), zero, self.values)
        return at_rest + (plus - minus) / 4.0

    def coefficients(self, values: dict[str, float]) -> np.ndarray:
        """a at the given values (r,)."""
        return np.asarray(self.f.coefficients(values), dtype=float)


_one_state: dict[str, Callable] = {}
_lock = threading.Lock()


def one_state_Y(description: robots.Description) -> Callable:
    """The engine's Y printed as straight-line code on floats (the vectorized Y costs ~0.4 ms a state,
    which an integrator calling it thousands of times cannot afford); once per robot and process."""
    key = description.key
    with _lock:
        if key in _one_state:
            return _one_state[key]
    m = robots.model(description)
    size = m.n * m.r
    tail = [
        f"out = _empty({size})",
        *(f"out[{k}] = e_{k}" for k in range(size)),
        f"return out.reshape({m.n}, {m.r})",
    ]
    compiled = straight_line.code("Y", [m.q, m.dq, m.ddq, m.parameters], list(m.Y), tail)
    function = straight_line.loaded("Y", compiled, [p.name for p in m.parameters])
    with _lock:
        _one_state[key] = function
    return function


def regressor(f, description, values: dict[str, float]) -> Regressor:
    """The robot's regressor, or a refusal naming why adaptive control cannot use it."""
    if not hasattr(f, "Y"):
        raise FieldError("controller.law", NO_REGRESSOR)
    if description.friction:
        raise FieldError("robot", FRICTION)
    return Regressor(f, one_state_Y(description), values)


def adaptive(
    model: Plant,
    Y: Regressor,
    reference: Reference,
    Lambda: np.ndarray,
    Kd: np.ndarray,
    Gamma: np.ndarray,
    a0: np.ndarray,
    q0,
) -> Law:
    """Slotine-Li adaptive: tau = Y_r(q, dq, dq_r, ddq_r) a_hat + Kd s, d a_hat/dt = Gamma^-1 Y_r^T s;
    V = s^T M s / 2 + a_tilde^T Gamma a_tilde / 2 never increases (dV/dt = -s^T Kd s), so s -> 0."""
    sliding = Sliding(reference, Lambda)
    Gamma_inv = np.linalg.inv(Gamma)

    last: list = [None, None]  # the loop asks the torque, then the rate, of one state: computed once

    def parts(t, q, dq):
        key = (t, q.tobytes(), dq.tobytes())
        if last[0] != key:
            dq_r, ddq_r, s = sliding.at(t, q, dq)
            last[:] = key, (Y.slotine_li(q, dq, dq_r, ddq_r), s)
        return last[1]

    def torque(t, q, dq, a_hat):
        Yr, s = parts(t, q, dq)
        return Yr @ a_hat + Kd @ s

    def rate(t, q, dq, _a_hat):
        Yr, s = parts(t, q, dq)
        return Gamma_inv @ (Yr.T @ s)

    at = [np.asarray(q0, dtype=float), reference.q(0.0)]
    adapt = float(np.sqrt(np.abs(np.linalg.eigvalsh(Gamma_inv)).max()))  # the estimates' own rate scale
    omega = sliding_frequency(model, Lambda, Kd, at) + adapt
    return Law(torque, omega, z0=np.asarray(a0, dtype=float), rate=rate)


def lyapunov(
    robot: Plant, reference: Reference, Lambda: np.ndarray, t: float, q, dq, a_tilde=None, Gamma=None
) -> float:
    """V = s^T M(q) s / 2 (+ a_tilde^T Gamma a_tilde / 2 for the adaptive law), M the true robot's."""
    _, _, s = Sliding(reference, Lambda).at(t, np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
    V = 0.5 * float(s @ robot.M(np.asarray(q, dtype=float)) @ s)
    if a_tilde is not None:
        V += 0.5 * float(a_tilde @ Gamma @ a_tilde)
    return V
