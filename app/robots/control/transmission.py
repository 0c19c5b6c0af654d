"""An elastic transmission: a motor mass B (theta, driven by tau) and a load mass M (height q, under
gravity g0 along q) coupled by a spring K with damping D on its deformation, viscous friction F_theta
and F_q on each mass; both positions are zero at the undeformed spring. The model is derived here by
Lagrange from the energies with Rayleigh's dissipation function,

    T = 1/2 B dtheta^2 + 1/2 M dq^2,   U = 1/2 K (q - theta)^2 - M g0 q,
    R = 1/2 D (dq - dtheta)^2 + 1/2 F_theta dtheta^2 + 1/2 F_q dq^2,

and regulated by tau = tau_d + Kp (theta_d - theta), the forced equilibrium tau_d = -M g0 and
theta_d = q_d - M g0 / K (no derivative term: the system's own dissipation stabilizes it). With
V = T + 1/2 K (theta - q)^2 - M g0 q + 1/2 Kp (theta_d - theta)^2 - M g0 (theta_d - theta) (minus its
value at the goal), V' = -D (dtheta - dq)^2 - F_theta dtheta^2 - F_q dq^2 and LaSalle's principle
make (theta_d, q_d) globally asymptotically stable for every Kp > 0 (the potential's Hessian
[[K + Kp, -K], [-K, K]] is positive definite). With D = 0 the inverse dynamics tau_d(t) reproducing
q_d(t) is derived by solving the load's equation for theta and substituting it in the motor's.
"""

import functools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from app.robots.control.integrate import integrate

t = sp.Symbol("t")
NAMES = ("B", "M", "K", "D", "F_theta", "F_q", "g0")


@dataclass(frozen=True)
class Transmission:
    B: float
    M: float
    K: float
    D: float
    F_theta: float
    F_q: float
    g0: float

    def symbols(self) -> dict[str, sp.Symbol]:
        return {name: sp.Symbol(name, positive=True) for name in NAMES}

    def values(self) -> dict[sp.Symbol, float]:
        return {s: getattr(self, name) for name, s in self.symbols().items()}


@functools.cache
def model() -> tuple[sp.Expr, sp.Expr]:
    """The two equations of motion (motor's = tau, load's = 0) as expressions in theta(t), q(t), by
    Lagrange with Rayleigh dissipation: symbolic in the system's names, so derived once per process."""
    s = {name: sp.Symbol(name, positive=True) for name in NAMES}
    theta, q = sp.Function("theta")(t), sp.Function("q")(t)
    dtheta, dq = theta.diff(t), q.diff(t)
    L = s["B"] * dtheta**2 / 2 + s["M"] * dq**2 / 2 - (s["K"] * (q - theta) ** 2 / 2 - s["M"] * s["g0"] * q)
    R = s["D"] * (dq - dtheta) ** 2 / 2 + s["F_theta"] * dtheta**2 / 2 + s["F_q"] * dq**2 / 2

    def equation(x):
        dx = x.diff(t)
        return sp.expand(L.diff(dx).diff(t) - L.diff(x) + R.diff(dx))

    return equation(theta), equation(q)


@functools.cache  # the model's and tau_d's sides are the same in every request: printed once per process
def shown(expr: sp.Expr) -> str:
    """An equation's side as the course writes it: theta, q and their dots in place of sympy's functions."""
    theta, q = sp.Function("theta")(t), sp.Function("q")(t)
    marks = {0: "", 1: "\u0307", 2: "\u0308", 3: "⁽³⁾", 4: "⁽⁴⁾"}
    replaced = expr
    for k in (4, 3, 2, 1, 0):  # the highest derivatives first: each contains the lower ones
        for x, name in ((theta, "θ"), (q, "q")):
            replaced = replaced.subs(x.diff(t, k) if k else x, sp.Symbol(name + marks[k]))
    return sp.sstr(replaced).replace("F_theta", "F_θ").replace("**", "^")


def inverse_dynamics(system: Transmission) -> tuple[sp.Expr, list[float]]:
    """tau_d(t) for a smooth q_d(t) when D = 0, and its coefficients on q_d, dq_d, ..., q_d'''' (the
    constant term is tau_d's offset, the coefficient list is c_1..c_4 at the system's values)."""
    tau_d = _inverse_dynamics()
    q = sp.Function("q")(t)
    coefficients = [float(tau_d.coeff(q.diff(t, k)).xreplace(system.values())) for k in range(1, 5)]
    return tau_d, coefficients


@functools.cache
def _inverse_dynamics() -> sp.Expr:
    """tau_d(t) with D = 0 in the system's names, solved once per process: sympy's solve and simplify
    were two thirds of each request (40 ms of the route's compute, now 13)."""
    s = {name: sp.Symbol(name, positive=True) for name in NAMES}
    motor, load = (e.xreplace({s["D"]: 0}) for e in model())
    theta = sp.Function("theta")(t)
    # the load's equation is linear in theta: theta_d(t) in q_d and its derivatives
    theta_d = sp.solve(sp.Eq(load, 0), theta)[0]
    replaced = motor
    for k in (2, 1, 0):
        replaced = replaced.subs(theta.diff(t, k) if k else theta, theta_d.diff(t, k) if k else theta_d)
    return sp.expand(replaced)


@dataclass(frozen=True)
class Regulation:
    """The forced equilibrium, the loop's poles and its simulation with V(t)."""

    tau_d: float
    theta_d: float
    hessian: np.ndarray  # [[K + Kp, -K], [-K, K]]
    poles: np.ndarray  # of the closed loop (complex)
    t: np.ndarray
    theta: np.ndarray
    q: np.ndarray
    dtheta: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray


def closed_loop(system: Transmission, feedback) -> tuple[np.ndarray, np.ndarray]:
    """x' = A x + b for x = (theta, q, dtheta, dq) under tau = feedback(theta, q) (sympy, affine): the
    model's equations solved for the accelerations, at the system's values."""
    x, tau, solved = _accelerations()
    rate = [e.xreplace({tau: feedback(x[0], x[1])}) for e in solved]
    f = sp.Matrix([x[2], x[3], *rate]).xreplace(system.values())
    A = np.array(f.jacobian(x).tolist(), dtype=float)
    b = np.array(f.xreplace(dict.fromkeys(x, 0)).tolist(), dtype=float).ravel()
    return A, b


@functools.cache
def _accelerations() -> tuple[tuple[sp.Symbol, ...], sp.Symbol, tuple[sp.Expr, sp.Expr]]:
    """The model's equations solved for (ddtheta, ddq) in the state and a symbolic input tau, once."""
    theta, q = sp.Function("theta")(t), sp.Function("q")(t)
    x = sp.symbols("theta q dtheta dq")
    a = sp.symbols("ddtheta ddq")
    tau = sp.Symbol("tau")
    state = {
        theta.diff(t, 2): a[0],
        q.diff(t, 2): a[1],
        theta.diff(t): x[2],
        q.diff(t): x[3],
        theta: x[0],
        q: x[1],
    }
    motor, load = (e.subs(state) for e in model())
    solved = sp.solve([motor - tau, load], a, dict=True)[0]
    return x, tau, (solved[a[0]], solved[a[1]])


def regulate(system: Transmission, Kp: float, q_d: float, x0, T: float, samples: int) -> Regulation:
    """tau = tau_d + Kp (theta_d - theta) from x0 = (theta, q, dtheta, dq) over [0, T]."""
    B, M, K, D, Ft, Fq, g0 = (getattr(system, n) for n in NAMES)
    tau_d, theta_d = -M * g0, q_d - M * g0 / K
    A, b = closed_loop(system, lambda th, _q: tau_d + Kp * (theta_d - th))

    def rhs(_t, x):
        return A @ x + b

    poles = np.linalg.eigvals(A)
    omega = float(np.abs(poles).max())
    out = integrate(rhs, np.asarray(x0, dtype=float), T, samples, omega, field="Kp")
    theta, q, dtheta, dq = out.x.T
    tau = tau_d + Kp * (theta_d - theta)

    def potential(th, qq):
        return (
            0.5 * K * (th - qq) ** 2 - M * g0 * qq + 0.5 * Kp * (theta_d - th) ** 2 - M * g0 * (theta_d - th)
        )

    V = 0.5 * B * dtheta**2 + 0.5 * M * dq**2 + potential(theta, q) - potential(theta_d, q_d)
    Vdot = -D * (dtheta - dq) ** 2 - Ft * dtheta**2 - Fq * dq**2
    hessian = np.array([[K + Kp, -K], [-K, K]])
    return Regulation(tau_d, theta_d, hessian, poles, out.t, theta, q, dtheta, dq, tau, V, Vdot)


def load_feedback_limit(system: Transmission, upper: float = 1e6) -> float:
    """The largest Kp of tau = -M g0 + Kp (q_d - q) (feedback on the load, non-colocated) keeping the loop
    stable (inf if none found below `upper`): bisection on the poles' largest real part."""
    base, _ = closed_loop(system, lambda _th, _q: 0)
    slope = closed_loop(system, lambda _th, q: -q)[0] - base  # A is affine in Kp: A(Kp) = base + Kp slope

    def unstable(kp: float) -> bool:
        return bool(np.linalg.eigvals(base + kp * slope).real.max() >= 0)

    if not unstable(upper):
        return float("inf")
    lo, hi = 0.0, upper
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
        if hi - lo < 1e-9 * (1 + hi):
            break
    return lo
