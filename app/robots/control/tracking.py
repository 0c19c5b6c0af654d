"""Trajectory-tracking laws beyond computed torque: PD + feedforward, Slotine-Li passivity, and
computed torque on the tool's Cartesian position (feedback linearization in task space)."""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from app.robots.control.laws import Law, Reference, linear_frequency, pd_frequency
from app.robots.control.plant import SINGULAR, Plant
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import Chain
from app.robots.redundancy.tasks import Task, evaluate

SINGULAR_TASK = "the task Jacobian is singular along the motion: choose a reference away from singularities"
CONDITION_LIMIT = 1e8  # J's condition number past which J^-1 amplifies the error beyond any use


def sliding_frequency(model: Plant, Lambda: np.ndarray, Kd: np.ndarray, at: list[np.ndarray]) -> float:
    """The integrator's budget rate of a loop closed on s = de + Lambda e [rad/s].

    Such a loop does not oscillate: M ds = -Kd s decays at the eigenvalues of M^-1 Kd and e follows
    s through de = -Lambda e + s, so its fast modes are stiff decays LSODA's implicit method steps over
    in a few evaluations; the square root of the decay rate keeps a budget that grows with the gain
    without counting a decay as an oscillation (a robot of tiny inertia has a decay of 1e5 / s)."""
    lam = float(np.abs(np.linalg.eigvals(Lambda)).max())
    return lam + float(np.sqrt(inertia_rate(model, Kd, at)))


def inertia_rate(model: Plant, K: np.ndarray, at: list[np.ndarray]) -> float:
    """The largest |eigenvalue| of M^-1 K at the configurations: the rate of M ds = -K s [1/s]."""
    try:
        return max(float(np.abs(np.linalg.eigvals(np.linalg.solve(model.M(q), K))).max()) for q in at)
    except np.linalg.LinAlgError:
        raise FieldError("q0", SINGULAR) from None


def pd_feedforward(model: Plant, reference: Reference, Kp: np.ndarray, Kd: np.ndarray, q0) -> Law:
    """tau = M(q_d) ddq_d + C(q_d, dq_d) dq_d + g(q_d) + Kp e + Kd de: the inverse dynamics of the
    reference as feedforward; e = 0 is an equilibrium, locally stable for large enough gains."""

    def torque(t, q, dq, _z):
        q_d, dq_d = reference.q(t), reference.dq(t)
        feedforward = model.M(q_d) @ reference.ddq(t) + model.bias(q_d, dq_d)
        return feedforward + Kp @ (q_d - q) + Kd @ (dq_d - dq)

    return Law(torque, pd_frequency(model, Kp, [np.asarray(q0, dtype=float), reference.q(0.0)]))


@dataclass(frozen=True)
class Sliding:
    """The reference velocity dq_r = dq_d + Lambda e, its rate, and s = dq_r - dq = de + Lambda e."""

    reference: Reference
    Lambda: np.ndarray

    def at(self, t: float, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dq_r, ddq_r, s) at one state."""
        e, de = self.reference.q(t) - q, self.reference.dq(t) - dq
        dq_r = self.reference.dq(t) + self.Lambda @ e
        return dq_r, self.reference.ddq(t) + self.Lambda @ de, dq_r - dq


def passivity(model: Plant, reference: Reference, Lambda: np.ndarray, Kd: np.ndarray, q0) -> Law:
    """Slotine-Li: tau = M ddq_r + C(q, dq) dq_r + g + tau_f + Kd s; with an exact model
    M ds + (C + Kd) s = 0, so V = s^T M s / 2 decreases (dV/dt = -s^T Kd s) and s, then e, tend to 0."""
    sliding = Sliding(reference, Lambda)

    def torque(t, q, dq, _z):
        dq_r, ddq_r, s = sliding.at(t, q, dq)
        return model.M(q) @ ddq_r + model.coriolis(q, dq, dq_r) + model.g(q) + model.friction(dq) + Kd @ s

    return Law(torque, sliding_frequency(model, Lambda, Kd, [np.asarray(q0, dtype=float), reference.q(0.0)]))


@dataclass(frozen=True)
class TaskReference:
    """x_d(t) of the tool's position components and its first two derivatives."""

    x: Callable[[float], np.ndarray]
    dx: Callable[[float], np.ndarray]
    ddx: Callable[[float], np.ndarray]


def cartesian_task(c: Chain, components: tuple[str, ...]) -> Task:
    """The tool position's components as a square task (one component per joint), else refused."""
    if len(components) != c.n:
        raise FieldError(
            "controller.components",
            f"Cartesian computed torque needs a square task: {c.n} components for {c.n} joints, "
            f"{len(components)} given",
        )
    return Task("position", components=tuple(components))


def computed_torque_cartesian(
    model: Plant, c: Chain, task: Task, reference: TaskReference, Kp: np.ndarray, Kd: np.ndarray
) -> Law:
    """tau = M J^-1 (ddx_d + Kd de_x + Kp e_x - J-dot dq) + n(q, dq), e_x = x_d - p(q): with an exact
    model (and J regular), ddot e_x + Kd de_x + Kp e_x = 0."""

    def torque(t, q, dq, _z):
        state = evaluate(c, task, q, dq)
        if np.linalg.cond(state.J) > CONDITION_LIMIT:
            raise FieldError("reference.x", SINGULAR_TASK)
        e, de = reference.x(t) - state.value, reference.dx(t) - state.J @ dq
        ddx = reference.ddx(t) + Kd @ de + Kp @ e - state.dJdq
        return model.M(q) @ np.linalg.solve(state.J, ddx) + model.bias(q, dq)

    return Law(torque, linear_frequency(Kp, Kd))


def task_error(c: Chain, task: Task, reference: TaskReference, t: float, q, dq) -> tuple[np.ndarray, ...]:
    """e_x = x_d - p(q) and de_x = dx_d - J dq at one sample."""
    state = evaluate(c, task, q, dq)
    return reference.x(t) - state.value, reference.dx(t) - state.J @ np.asarray(dq, dtype=float)
