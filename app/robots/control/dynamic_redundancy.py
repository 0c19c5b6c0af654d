"""Dynamic redundancy closed on the robot: a torque-norm-minimizing scheme drives M(q) ddq + n(q, dq) = tau.

At every evaluation of the one integrator the scheme (app.robots.redundancy.solve, min-torque) gets
the task acceleration ddr = ddr_d + Kd (dr_d - J dq) + Kp (r_d - r) and its torque moves the robot.
The task is stabilized by the feedback; the null-space motion has none, so the minimum-torque-norm
solution's joint velocities grow over time ("whipping", Hollerbach and Suh 1987) while the
minimum-acceleration one (|tau|^2_{M^-2}) stays bounded: the simulation shows which.
"""

import numpy as np

from app.robots.control.integrate import integrate
from app.robots.control.laws import linear_frequency
from app.robots.field_error import FieldError
from app.robots.redundancy.kinematics import Chain
from app.robots.redundancy.simulate import Tracked, goal, held, recording, sample
from app.robots.redundancy.solve import Dynamics, Scheme, solve


def simulate(
    c: Chain,
    tracked: list[Tracked],
    scheme: Scheme,
    dynamics: Dynamics,
    q0,
    dq0,
    T: float,
    samples: int,
    Kp: float,
    Kd: float,
) -> dict:
    """q(t), dq(t), tau(t), the task error and |dq(t)| of the robot under the torque scheme over [0, T]."""
    n = c.n
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    holds = held(c, tracked, q0)

    def command(t: float, q: np.ndarray, dq: np.ndarray) -> tuple[list, dict]:
        goals = [goal(tr, hold, t, Kp, Kd) for tr, hold in zip(tracked, holds, strict=True)]
        return goals, solve(c, goals, scheme, q, dq, dynamics)

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, dq = x[:n], x[n:]
        tau = command(t, q, dq)[1]["tau"]
        try:  # the robot's forward dynamics under the scheme's torque
            ddq = np.linalg.solve(dynamics.M(q), tau - dynamics.n(q, dq))
        except np.linalg.LinAlgError:
            raise FieldError(
                "q", "M(q) is singular here: every joint must move some mass or inertia"
            ) from None
        return np.concatenate([dq, ddq])

    omega = linear_frequency(np.array([[Kp]]), np.array([[Kd]]))  # the task's error dynamics
    s = integrate(rhs, np.concatenate([q0, dq0]), T, samples, omega, field="scheme")
    out = recording()
    for t, x in zip(s.t, s.x, strict=True):
        q, dq = x[:n], x[n:]
        goals, result = command(t, q, dq)
        sample(out, c, goals, t, q, dq, result)
    return out
