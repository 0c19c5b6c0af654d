"""Collision detection and isolation: the generalized-momentum and energy residuals, a push on a link,
an actuator fault, and which joints can see what.

With p = M(q) dq, dp/dt = tau + tau_ext - tau_f + C(q, dq)^T dq - g(q) (the property dM/dt = C + C^T),
so the momentum residual

    r(t) = K_O (p(t) - p(0) - integral_0^t (tau - tau_f + C^T dq - g + r) ds)

obeys dr/dt = K_O (tau_ext - r) when its model is exact: each component a first-order filter of the
external torque, without the acceleration. The energy residual does the same for the scalar power
dq^T tau_ext: E = T + U, dE/dt = dq^T (tau + tau_ext - tau_f), and

    sigma(t) = k_E (E(t) - E(0) - integral_0^t (dq^T (tau - tau_f) + sigma) ds).

U(q(t)) - U(q(0)) is the work of gravity along the path, integral g(q)^T dq (g = dU/dq), so the
observer needs no potential of its own beside the model's g.
"""

from dataclasses import dataclass

import numpy as np

from app.robots.control.loop import External, Observer, Trajectory
from app.robots.control.plant import Plant
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import Chain, point


@dataclass(frozen=True)
class Residuals:
    """The momentum residual (gain K_O, n x n) and the energy residual (gain k_E [1/s]) on a model of
    the robot (possibly at wrong values), started at rest or in motion at (q0, dq0)."""

    model: Plant
    K_O: np.ndarray
    k_E: float
    p0: np.ndarray
    T0: float

    @property
    def n(self) -> int:
        return self.model.n

    def momentum(self, q: np.ndarray, dq: np.ndarray, w: np.ndarray) -> np.ndarray:
        """r = K_O (p - p0 - w), w the integral of tau - tau_f + C^T dq - g + r."""
        return self.K_O @ (self.model.M(q) @ dq - self.p0 - w[: self.n])

    def energy(self, q: np.ndarray, dq: np.ndarray, w: np.ndarray) -> float:
        """sigma = k_E (T - T0 - w_E), w_E the integral of dq^T (tau - tau_f) - g^T dq + sigma."""
        return float(self.k_E * (0.5 * dq @ self.model.M(q) @ dq - self.T0 - w[self.n]))

    def rate(self, _t, q, dq, tau, _tau_ext, w) -> np.ndarray:
        """dw/dt: what a real observer integrates (the commanded tau, never the world's tau_ext)."""
        m = self.model
        driving = tau - m.friction(dq)
        r = self.momentum(q, dq, w)
        momentum = driving + m.coriolis_transposed(q, dq) - m.g(q) + r
        power = dq @ driving - dq @ m.g(q) + self.energy(q, dq, w)
        return np.append(momentum, power)

    def observer(self) -> Observer:
        """The residuals' states (n + 1, zero at t = 0) integrated alongside the loop."""
        fastest = float(max(np.abs(np.linalg.eigvals(self.K_O)).max(), self.k_E))
        return Observer(np.zeros(self.n + 1), self.rate, fastest)

    def of(self, out: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """r (N, n) and sigma (N,) at a simulation's samples."""
        r = np.array([self.momentum(q, dq, w) for q, dq, w in zip(out.q, out.dq, out.w, strict=True)])
        sigma = np.array([self.energy(q, dq, w) for q, dq, w in zip(out.q, out.dq, out.w, strict=True)])
        return r.reshape(len(out.t), self.n), sigma


def residuals(model: Plant, K_O: np.ndarray, k_E: float, q0, dq0) -> Residuals:
    """The residuals on `model` with gains K_O (n x n, positive definite) and k_E > 0, from (q0, dq0)."""
    q0, dq0 = np.asarray(q0, dtype=float), np.asarray(dq0, dtype=float)
    if not k_E > 0:
        raise FieldError("k_E", "must be > 0 [1/s]")
    M0 = model.M(q0)
    return Residuals(model, np.asarray(K_O, dtype=float), float(k_E), M0 @ dq0, float(0.5 * dq0 @ M0 @ dq0))


@dataclass(frozen=True)
class Push:
    """A force [N] in frame 0 on the point at `offset` [m] in frame `link` (1..n), over [t0, t0 + duration)."""

    link: int
    offset: np.ndarray
    force: np.ndarray
    t0: float
    duration: float

    def on(self, t: float) -> bool:
        return self.t0 <= t < self.t0 + self.duration

    def torque(self, c: Chain, q: np.ndarray) -> np.ndarray:
        """J^T F: the joint torque of the force, J the linear Jacobian of its point."""
        return point(c, q, self.link, self.offset).Jv.T @ self.force

    def external(self, c: Chain) -> External:
        zeros = np.zeros(c.n)
        return lambda t, q, _dq: self.torque(c, q) if self.on(t) else zeros

    @property
    def breaks(self) -> tuple[float, float]:
        return (self.t0, self.t0 + self.duration)


@dataclass(frozen=True)
class Fault:
    """An actuator fault: u_f [N m or N] lost from joint `joint`'s (1..n) commanded torque from t0 on.

    The robot then moves under tau - u_f e_j: to the residual, whose model knows only the commanded
    tau, the fault is the external torque -u_f e_j (so r_j -> -u_f; the exam's r_1 is -r_j, -> u_f).
    """

    joint: int
    value: float
    t0: float

    def external(self, n: int) -> External:
        lost = -self.value * np.eye(n)[self.joint - 1]
        zeros = np.zeros(n)
        return lambda t, _q, _dq: lost if t >= self.t0 else zeros

    @property
    def breaks(self) -> tuple[float]:
        return (self.t0,)


@dataclass(frozen=True)
class Detection:
    """The first time [s] each residual component crosses its threshold (None: never), the energy
    residual's, and the isolation verdict they support."""

    first: tuple[float | None, ...]
    energy: float | None
    time: float | None  # the earliest of the momentum residual's crossings

    @property
    def detected(self) -> tuple[int, ...]:
        """The joints (1-based) whose residual crossed."""
        return tuple(j + 1 for j, t in enumerate(self.first) if t is not None)

    @property
    def link_at_least(self) -> int | None:
        """A force on link k moves no residual beyond joint k: the highest joint that sees it bounds
        the link from below (the collision is on that link or one further out)."""
        return max(self.detected, default=None)


def first_crossing(t: np.ndarray, x: np.ndarray, threshold: float, starts=()) -> float | None:
    """The first instant |x| reaches `threshold`, linearly interpolated between samples (None: never).

    `starts` are the instants a force starts acting: x keeps its value up to one, so a crossing in a
    sample interval holding a start is interpolated from the start, never before it.
    """
    above = np.abs(x) >= threshold
    if not above.any():
        return None
    k = int(np.argmax(above))
    if k == 0:
        return float(t[0])
    a, b = float(x[k - 1]), float(x[k])
    left = max([float(t[k - 1]), *(s for s in starts if t[k - 1] < s < t[k])])
    target = np.copysign(threshold, b)  # the side it crosses on (a sign change may cross -threshold)
    return float(left + (target - a) / (b - a) * (t[k] - left))


def detect(
    t: np.ndarray, r: np.ndarray, sigma: np.ndarray, thresholds, energy_threshold: float, starts=()
) -> Detection:
    """Detection by thresholds on each |r_j| and on |sigma| (`starts`: when forces start, `first_crossing`)."""
    first = tuple(first_crossing(t, r[:, j], float(h), starts) for j, h in enumerate(thresholds))
    found = [f for f in first if f is not None]
    return Detection(first, first_crossing(t, sigma, energy_threshold, starts), min(found, default=None))


def visible(c: Chain, q: np.ndarray, push: Push, tolerance: float = 1e-9) -> tuple[int, ...]:
    """The joints (1-based) on which the push shows at q: the nonzero entries of J^T F (none beyond its
    link, whose motion does not move the point; none where F lies along what J^T maps to 0)."""
    tau = push.torque(c, q)
    scale = tolerance * (1.0 + float(np.abs(push.force).max(initial=0.0)))
    return tuple(j + 1 for j in range(c.n) if abs(tau[j]) > scale)


def step_response(K_O: np.ndarray, tau_ext: np.ndarray, elapsed: float) -> np.ndarray:
    """r at `elapsed` [s] after a constant tau_ext starts, the model exact and r = 0 before:
    dr/dt = K_O (tau_ext - r) gives r = (I - e^{-K_O elapsed}) tau_ext (0 before the start)."""
    if elapsed <= 0:
        return np.zeros_like(np.asarray(tau_ext, dtype=float))
    w, V = np.linalg.eig(np.asarray(K_O, dtype=float))
    decay = (V @ np.diag(np.exp(-w * elapsed)) @ np.linalg.inv(V)).real
    return tau_ext - decay @ tau_ext


def crossing_time(k_O: float, tau: float, threshold: float, t0: float) -> float | None:
    """When |r_j| of a diagonal gain k_O reaches `threshold` under a constant tau_j from t0: |r_j|
    = (1 - e^{-k_O (t - t0)}) |tau_j| rises to |tau_j|, so t0 - ln(1 - threshold / |tau_j|) / k_O, or
    None if |tau_j| does not exceed the threshold (the residual only approaches it)."""
    if not abs(tau) > threshold:
        return None
    return float(t0 - np.log1p(-threshold / abs(tau)) / k_O)
