"""A rigid robot closed by a control law, with the torques the world applies: simulated over [0, T].

    M(q) ddq + c(q, dq) + g(q) + tau_f(dq) = tau + tau_ext,    tau = law(t, q, dq, z),  dz/dt = law.rate

The robot is the true plant (its own values); the law holds its own model. tau_ext(t, q, dq) is a
disturbance, a contact force mapped by J^T, or a push on a link. An observer (a collision residual)
integrates states of its own alongside, fed what a real one would read or compute: q, dq, the commanded
tau; the world's tau_ext too, which a test or a chart compares it with.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from app.robots.control.integrate import integrate
from app.robots.control.laws import Law
from app.robots.control.plant import Plant

External = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
# The same world on rows of samples: t (N,), q, dq (N, n) -> tau_ext (N, n).
Externals = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Observer:
    """States w integrated with the loop: dw/dt = rate(t, q, dq, tau, tau_ext, w); omega [1/s] its
    fastest rate (an observer gain), for the integrator's budget."""

    w0: np.ndarray
    rate: Callable[[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    omega: float = 0.0


@dataclass(frozen=True)
class Trajectory:
    """The closed loop's samples: t (N,), q, dq, tau, tau_ext (N, n), z (N, states)."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    z: np.ndarray
    tau: np.ndarray
    tau_ext: np.ndarray
    w: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (N, observer states)


def simulate(
    robot: Plant,
    law: Law,
    q0,
    dq0,
    T: float,
    samples: int,
    external: External | None = None,
    omega: float = 0.0,
    observer: Observer | None = None,
    breaks: Sequence[float] = (),
    externals: Externals | None = None,
    closed: Callable[[float, np.ndarray], np.ndarray] | None = None,
) -> Trajectory:
    """The closed loop from (q0, dq0) over [0, T], sampled at `samples` instants; `omega` adds the
    world's own fastest rate (a stiff wall's) to the law's for the integrator's budget; `breaks` are
    the instants where `external` jumps (a push's start and end).

    `externals` is `external` on rows of samples, and `closed` the same loop's right-hand side of
    x = (q, dq, z) compiled as one function (no observer beside it): the integrator then calls it
    instead of assembling law, world and robot at each evaluation."""
    if closed is not None and observer is not None:
        raise ValueError("a compiled closed loop integrates no observer's states")
    n = robot.n
    q0, dq0 = np.asarray(q0, dtype=float), np.zeros(n) if dq0 is None else np.asarray(dq0, dtype=float)
    zeros = np.zeros(n)

    def pushed(t, q, dq):
        return zeros if external is None else external(t, q, dq)

    w0 = np.zeros(0) if observer is None else np.asarray(observer.w0, dtype=float)
    zs = 2 * n + len(law.z0)  # where the observer's states start in x

    def rhs(t, x):
        q, dq, z, w = x[:n], x[n : 2 * n], x[2 * n : zs], x[zs:]
        tau = law.torque(t, q, dq, z)
        world = pushed(t, q, dq)
        ddq = robot.acceleration(q, dq, tau + world)
        dz = law.rate(t, q, dq, z) if law.rate is not None else z[:0]
        dw = observer.rate(t, q, dq, tau, world, w) if observer is not None else w
        return np.concatenate([dq, ddq, dz, dw])

    fastest = law.omega + omega + (observer.omega if observer is not None else 0.0)
    x0 = np.concatenate([q0, dq0, law.z0, w0])
    s = integrate(rhs if closed is None else closed, x0, T, samples, fastest, breaks=breaks)
    q, dq, z, w = s.x[:, :n], s.x[:, n : 2 * n], s.x[:, 2 * n : zs], s.x[:, zs:]
    if law.torques is not None:
        tau = np.asarray(law.torques(s.t, q, dq, z), dtype=float)
    else:
        tau = np.array([law.torque(t, *x) for t, x in zip(s.t, zip(q, dq, z, strict=True), strict=True)])
    if external is None:
        tau_ext = np.zeros_like(q)
    elif externals is not None:
        tau_ext = np.asarray(externals(s.t, q, dq), dtype=float)
    else:
        tau_ext = np.array([external(t, a, b) for t, a, b in zip(s.t, q, dq, strict=True)])
    return Trajectory(s.t, q, dq, z, tau.reshape(len(s.t), n), tau_ext.reshape(len(s.t), n), w)
