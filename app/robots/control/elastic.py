"""A robot with elastic joints (Spong's reduced model) under PD on the motor side with constant gravity
compensation:

    M(q) ddq + c(q, dq) + g(q) + K (q - theta) = 0,       B ddtheta + K (theta - q) = u,
    u = Kp (theta_d - theta) - Kd dtheta + g(q_d),        theta_d = q_d + K^-1 g(q_d)

(q the link positions, theta the motors' after the reduction, K the joints' stiffness and B the
motors' inertia, both diagonal > 0). The loop is a mechanical system with the potential

    P(q, theta) = U(q) + 1/2 (q - theta)^T K (q - theta) + 1/2 (theta_d - theta)^T Kp (theta_d - theta)
                  - g(q_d)^T theta

whose Hessian is [[dg/dq + K, -K], [-K, K + Kp]] >= [[K, -K], [-K, K + Kp]] - alpha I. So if
lambda_min([[K, -K], [-K, K + Kp]]) > alpha (Tomei, "A simple PD controller for robots with elastic
joints", IEEE TAC 36(10), 1991), P is strictly convex, (q_d, theta_d) its only stationary point, and
V = 1/2 dq^T M dq + 1/2 dtheta^T B dtheta + P - P(q_d, theta_d) has V' = -dtheta^T Kd dtheta: with
LaSalle's principle, (q_d, theta_d, 0, 0) is the unique, globally asymptotically stable equilibrium.
Without gravity (alpha = 0, theta_d = q_d) it holds for every Kp, Kd > 0: the exam's Exercise 3.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh
from scipy.optimize import root

from app.robots.control.gravity_bound import gradient
from app.robots.control.integrate import integrate
from app.robots.control.plant import Plant
from app.robots.control.regulation import SAME, potential_difference
from app.robots.field_error import FieldError
from app.workers import checkpoint

STARTS = 48

V_TEXT = (
    "V = ½ q̇ᵀ M(q) q̇ + ½ θ̇ᵀ B θ̇ + U(q) − U(q_d) + ½ (q − θ)ᵀ K (q − θ) − ½ (q_d − θ_d)ᵀ K (q_d − θ_d)"
    " + ½ (θ_d − θ)ᵀ Kp (θ_d − θ) − g(q_d)ᵀ (θ − θ_d)"
)
V_LATEX = (
    r"V = \tfrac12 \dot q^T M(q) \dot q + \tfrac12 \dot\theta^T B \dot\theta + U(q) - U(q_d)"
    r" + \tfrac12 (q-\theta)^T K (q-\theta) - \tfrac12 (q_d-\theta_d)^T K (q_d-\theta_d)"
    r" + \tfrac12 (\theta_d-\theta)^T K_P (\theta_d-\theta) - g(q_d)^T(\theta-\theta_d)"
)
VDOT_TEXT = "V̇ = −θ̇ᵀ Kd θ̇ ≤ 0   (q̇ᵀ(Ṁ − 2C)q̇ = 0, ∂U/∂q = g(q))"
VDOT_LATEX = r"\dot V = -\dot\theta^T K_D \dot\theta \le 0"


def weightless(p: Plant) -> Plant:
    """The same robot without gravity: g(q) = 0 (M, c and friction unchanged)."""
    zeros = np.zeros(p.n)
    return dataclasses.replace(p, g=lambda _q: zeros)


@dataclass(frozen=True)
class Setup:
    """The loop's constants: stiffness K, motor inertia B, gains, q_d and the motor set point theta_d."""

    K: np.ndarray
    B: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    q_d: np.ndarray
    theta_d: np.ndarray
    u0: np.ndarray  # g(q_d), the constant compensation

    @property
    def stiffness(self) -> np.ndarray:
        """[[K, -K], [-K, K + Kp]]: the Hessian of the loop's elastic and control potential."""
        return np.block([[self.K, -self.K], [-self.K, self.K + self.Kp]])

    def condition(self) -> float:
        """lambda_min([[K, -K], [-K, K + Kp]]): the condition asks it above alpha."""
        return float(np.linalg.eigvalsh(self.stiffness).min())


def setup(p: Plant, K, B, Kp, Kd, q_d) -> Setup:
    """The constants, with theta_d = q_d + K^-1 g(q_d)."""
    q_d = np.asarray(q_d, dtype=float)
    g_d = p.g(q_d)
    return Setup(K, B, Kp, Kd, q_d, q_d + np.linalg.solve(K, g_d), g_d)


@dataclass(frozen=True)
class Motion:
    """The simulated link and motor motion: t (N,), q, theta, dq, dtheta, u (N, n), V and V' (N,)."""

    t: np.ndarray
    q: np.ndarray
    theta: np.ndarray
    dq: np.ndarray
    dtheta: np.ndarray
    u: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray


def lyapunov(p: Plant, s: Setup, q, theta, dq, dtheta) -> float:
    """V at a state [J]: zero exactly at (q_d, theta_d, 0, 0)."""
    d, d_e, e = q - theta, s.q_d - s.theta_d, s.theta_d - theta
    return float(
        0.5 * dq @ p.M(q) @ dq
        + 0.5 * dtheta @ s.B @ dtheta
        + potential_difference(p, s.q_d, q)
        + 0.5 * d @ s.K @ d
        - 0.5 * d_e @ s.K @ d_e
        + 0.5 * e @ s.Kp @ e
        - s.u0 @ (theta - s.theta_d)
    )


def frequency(p: Plant, s: Setup, at: list[np.ndarray]) -> float:
    """The loop's fastest oscillation [rad/s]: sqrt of the largest generalized eigenvalue of the
    stiffness [[K, -K], [-K, K + Kp]] over the inertia diag(M(q), B) at the given q (it holds
    sqrt(K/M), sqrt(K/B) and sqrt((K + Kp)/B)), plus the motor damping's rate max Kd/B."""
    try:
        fastest = max(
            float(eigh(s.stiffness, np.block([[p.M(q), 0 * s.B], [0 * s.B, s.B]]), eigvals_only=True).max())
            for q in at
        )
    except np.linalg.LinAlgError:
        raise FieldError("q0", "M(q) is singular here: every joint must move some mass or inertia") from None
    return float(np.sqrt(max(fastest, 0.0)) + np.abs(np.linalg.solve(s.B, s.Kd)).max())


def simulate(p: Plant, s: Setup, q0, theta0, dq0, dtheta0, T: float, samples: int) -> Motion:
    """The closed loop from (q0, theta0, dq0, dtheta0) over [0, T] (LSODA: stiff K switches it to BDF)."""
    n = p.n

    def control(theta, dtheta):
        return s.Kp @ (s.theta_d - theta) - s.Kd @ dtheta + s.u0

    def rhs(_t, x):
        q, theta, dq, dtheta = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n :]
        spring = s.K @ (q - theta)
        ddq = p.acceleration(q, dq, -spring)
        ddtheta = np.linalg.solve(s.B, control(theta, dtheta) + spring)
        return np.concatenate([dq, dtheta, ddq, ddtheta])

    x0 = np.concatenate([np.asarray(v, dtype=float) for v in (q0, theta0, dq0, dtheta0)])
    out = integrate(rhs, x0, T, samples, frequency(p, s, [x0[:n], s.q_d]), field="K")
    q, theta, dq, dtheta = (out.x[:, k * n : (k + 1) * n] for k in range(4))
    u = np.array([control(a, b) for a, b in zip(theta, dtheta, strict=True)])
    V = np.array([lyapunov(p, s, *x) for x in zip(q, theta, dq, dtheta, strict=True)])
    Vdot = np.array([-(b @ s.Kd @ b) - a @ p.friction(a) for a, b in zip(dq, dtheta, strict=True)])
    return Motion(out.t, q, theta, dq, dtheta, u, V, Vdot)


@dataclass(frozen=True)
class Rest:
    """A rest state (q, theta) of the loop, and whether it is a strict minimum of P (stable)."""

    q: np.ndarray
    theta: np.ndarray
    stable: bool


def equilibria(p: Plant, s: Setup, starts: int = STARTS) -> list[Rest]:
    """The rest states: g(q) + K (q - theta) = 0 and K (theta - q) = Kp (theta_d - theta) + g(q_d), i.e.
    theta = q + K^-1 g(q) with Kp (theta_d - q - K^-1 g(q)) + g(q_d) - g(q) = 0, solved from many starts."""
    n = p.n
    rng = np.random.default_rng(7)
    largest = max(float(np.linalg.norm(p.g(x))) for x in rng.uniform(-np.pi, np.pi, (64, n)))
    Kinv = np.linalg.inv(s.K)
    lam = float(np.linalg.eigvalsh(s.Kp).min())
    radius = (np.linalg.norm(s.Kp @ Kinv, 2) * largest + 2.2 * largest) / lam + 1e-3
    points = [s.q_d] + list(s.theta_d + radius * rng.uniform(-1, 1, (starts, n)))
    scale = 1.0 + float(np.abs(s.Kp).max()) + largest

    def F(q):
        return s.Kp @ (s.theta_d - q - Kinv @ p.g(q)) + s.u0 - p.g(q)

    found: list[Rest] = []
    for x0 in points:
        checkpoint()
        sol = root(F, x0, method="hybr", options={"xtol": 1e-13})
        if not np.all(np.isfinite(sol.x)) or np.abs(F(sol.x)).max() > 1e-8 * scale:
            continue
        if any(np.abs(sol.x - r.q).max() < SAME for r in found):
            continue
        G = gradient(p, sol.x)
        H = s.stiffness + np.block([[(G + G.T) / 2, np.zeros((n, n))], [np.zeros((n, n)), np.zeros((n, n))]])
        found.append(Rest(sol.x, sol.x + Kinv @ p.g(sol.x), bool(np.linalg.eigvalsh(H).min() > 0)))
    found.sort(key=lambda r: float(np.linalg.norm(r.q - s.q_d)))
    return found
