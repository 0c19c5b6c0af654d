"""Regulation to a set point q_d under gravity with a constant feedforward u (no g(q) fed back):

    tau = gamma Kp (q_d - q) - Kd dq + u

* constant gravity compensation: gamma = 1, u = g(q_d). If lambda_min(Kp) > alpha (alpha bounds
  ||dg/dq||, app.robots.control.gravity_bound), q_d is the unique equilibrium and it is globally
  asymptotically stable: the closed loop's potential U(q) + 1/2 e^T Kp e + e^T g(q_d), e = q_d - q,
  has Hessian dg/dq + Kp >= (lambda_min(Kp) - alpha) I > 0, so it is strictly convex with its only
  stationary point at q_d; V = T + that potential (minus its value at q_d) has V' = -dq^T Kd dq, and
  LaSalle's invariance principle ends the proof (Siciliano, Sciavicco, Villani, Oriolo, "Robotics:
  Modelling, Planning and Control", 2009, Sec. 8.5.2; Tomei, IEEE TAC 36(10), 1991).
* iterative gravity learning (De Luca and Panzieri, "Learning gravity compensation in robots: rigid
  arms, elastic joints, flexible links", Int. J. Adaptive Control and Signal Processing 7(5), 1993;
  De Luca's Robotics 2 lecture "Iterative learning for gravity compensation"): iteration i runs the
  law with u = u_{i-1} (u_0 = 0) to its steady state q_i, where g(q_i) = gamma Kp (q_d - q_i) + u_{i-1};
  then u_i = gamma Kp (q_d - q_i) + u_{i-1} (= g(q_i), measured without a model). With e_i = q_d - q_i,
  gamma Kp e_i = g(q_i) - g(q_{i-1}), so ||e_i|| <= alpha / (gamma lambda_min(Kp) - alpha) ||e_{i-1}||:
  a contraction when (a) lambda_min(Kp) > alpha and (b) gamma >= 2 (sufficient: gamma lambda_min(Kp)
  > 2 alpha is what the proof uses), and then q_i -> q_d and u_i -> g(q_d) from any q_0.

Every closed loop is simulated by the one integrator (app.robots.control.integrate).
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from app.robots.control.gravity_bound import gradient
from app.robots.control.integrate import integrate
from app.robots.control.laws import pd_frequency
from app.robots.control.plant import Plant
from app.workers import checkpoint

STARTS = 48  # root searches for the equilibria, beside q_d itself
SAME = 1e-6  # two equilibria closer than this [rad or m] are one
SETTLED = 1e-6  # a steady state: |dq| below this at the end of an iteration [rad/s or m/s]
GAUSS = np.polynomial.legendre.leggauss(
    16
)  # U(q) - U(q_d), the line integral of g: error < 1e-12 J for segments up to 2 pi

V_TEXT = "V = ½ q̇ᵀ M(q) q̇ + ½ eᵀ γKp e + U(q) − U(q_d) + eᵀ u,   e = q_d − q"
V_LATEX = (
    r"V = \tfrac12 \dot q^T M(q) \dot q + \tfrac12 e^T \gamma K_P e + U(q) - U(q_d) + e^T u,"
    r"\quad e = q_d - q"
)
VDOT_TEXT = "V̇ = −q̇ᵀ Kd q̇ ≤ 0   (q̇ᵀ(Ṁ − 2C)q̇ = 0, ∂U/∂q = g(q))"
VDOT_LATEX = r"\dot V = -\dot q^T K_D \dot q \le 0"


@dataclass(frozen=True)
class Equilibrium:
    """A rest state of the loop: q, and whether it is stable (Kp + dg/dq > 0 there; with Kd > 0 it is
    then a strict minimum of the loop's potential, asymptotically stable; a negative eigenvalue makes
    it unstable)."""

    q: np.ndarray
    stiffness: np.ndarray  # eigenvalues of gamma Kp + dg/dq at q
    stable: bool


@dataclass(frozen=True)
class Loop:
    """The simulated loop: t (N,), q, dq, tau (N, n), V and V' (N,) [J, W]."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray


def potential_difference(p: Plant, start: np.ndarray, q: np.ndarray) -> float:
    """U(q) - U(start) as the line integral of g = dU/dq along the segment (Gauss-Legendre) [J]."""
    nodes, weights = GAUSS
    step = np.asarray(q, dtype=float) - start
    s = (nodes + 1) / 2
    return float(sum(w / 2 * p.g(start + si * step) @ step for si, w in zip(s, weights, strict=True)))


def lyapunov(
    p: Plant, Kp: np.ndarray, u: np.ndarray, q_d: np.ndarray, q: np.ndarray, dq: np.ndarray
) -> float:
    """V at a state: kinetic energy, the loop's potential about q_d (Kp standing for gamma Kp) [J]."""
    e = q_d - q
    return float(0.5 * dq @ p.M(q) @ dq + 0.5 * e @ Kp @ e + potential_difference(p, q_d, q) + e @ u)


def simulate(
    p: Plant,
    Kp: np.ndarray,
    Kd: np.ndarray,
    u: np.ndarray,
    q_d: np.ndarray,
    q0: np.ndarray,
    dq0: np.ndarray,
    T: float,
    samples: int,
) -> Loop:
    """tau = Kp (q_d - q) - Kd dq + u on the robot from (q0, dq0) over [0, T], with V(t) and V'(t)."""
    n = p.n

    def torque(q, dq):
        return Kp @ (q_d - q) - Kd @ dq + u

    def rhs(_t, x):
        q, dq = x[:n], x[n:]
        return np.concatenate([dq, p.acceleration(q, dq, torque(q, dq))])

    omega = pd_frequency(p, Kp, [q0, q_d])
    s = integrate(rhs, np.concatenate([q0, dq0]), T, samples, omega, field="Kp")
    q, dq = s.x[:, :n], s.x[:, n:]
    tau = np.array([torque(a, b) for a, b in zip(q, dq, strict=True)])
    V = np.array([lyapunov(p, Kp, u, q_d, a, b) for a, b in zip(q, dq, strict=True)])
    # friction, where the robot has it, dissipates too: V' = -dq^T Kd dq - dq^T tau_f(dq)
    Vdot = np.array([-(b @ Kd @ b) - b @ p.friction(b) for b in dq])
    return Loop(s.t, q, dq, tau, V, Vdot)


START_RADIUS = 100.0  # [rad or m]


def equilibria(
    p: Plant, Kp: np.ndarray, u: np.ndarray, q_d: np.ndarray, starts: int = STARTS
) -> list[Equilibrium]:
    """The rest states of the loop: the q solving Kp (q_d - q) + u = g(q), from many starts.

    Every solution has ||q - q_d|| <= (||u|| + max ||g||) / lambda_min(Kp), so the starts are drawn
    in that ball's box (max ||g|| estimated on random configurations); q_d itself is the first.
    """
    n = p.n
    rng = np.random.default_rng(7)
    largest = max(float(np.linalg.norm(p.g(x))) for x in rng.uniform(-np.pi, np.pi, (64, n)))
    # A gain near zero puts that ball at infinity (and sin(inf) has no value): the starts stay within
    # START_RADIUS, where angles have long repeated and a sliding joint is far past any robot's stroke.
    radius = min(
        (float(np.linalg.norm(u)) + 1.2 * largest) / float(np.linalg.eigvalsh(Kp).min()), START_RADIUS
    )
    points = [q_d] + list(q_d + radius * rng.uniform(-1, 1, (starts, n)))
    scale = 1.0 + float(np.abs(Kp).max()) + largest

    def F(q):
        return Kp @ (q_d - q) + u - p.g(q)

    def J(q):
        return -Kp - gradient(p, q)

    found: list[Equilibrium] = []
    for x0 in points:
        checkpoint()
        sol = root(F, x0, jac=J, method="hybr", options={"xtol": 1e-13})
        if not np.all(np.isfinite(sol.x)) or np.abs(F(sol.x)).max() > 1e-8 * scale:
            continue
        if any(np.abs(sol.x - e.q).max() < SAME for e in found):
            continue
        H = Kp + gradient(p, sol.x)
        eig = np.linalg.eigvalsh((H + H.T) / 2)
        found.append(Equilibrium(sol.x, eig, bool(eig.min() > 0)))
    found.sort(key=lambda e: float(np.linalg.norm(e.q - q_d)))
    return found


@dataclass(frozen=True)
class Iteration:
    """One learning iteration: its steady state q_i, the updated feedforward u_i = g(q_i), |q_d - q_i|."""

    q: np.ndarray
    u: np.ndarray
    error: float
    settled: bool  # the loop was at rest at the iteration's end (|dq| < SETTLED)


LEARNING_GAMMA = 2.0  # the course's condition (b) on the learning scheme's gamma


def gain_condition(Kp: np.ndarray, alpha: float, gamma: float | None = None) -> tuple[float, bool]:
    """lambda_min(Kp) and whether the sufficient condition above holds: lambda_min(Kp) > alpha for
    constant compensation, with gamma >= 2 beside it for the learning scheme (the course's (a), (b))."""
    lam = float(np.linalg.eigvalsh(Kp).min())
    return lam, lam > alpha and (gamma is None or gamma >= LEARNING_GAMMA)


@dataclass(frozen=True)
class Learning:
    iterations: list[Iteration]
    loop: Loop  # the iterations one after the other, each from the previous steady state at rest
    ratio: float  # the contraction alpha / (gamma lambda_min(Kp) - alpha) (inf: none proven)


def iterative_learning(
    p: Plant,
    Kp: np.ndarray,
    Kd: np.ndarray,
    gamma: float,
    q_d: np.ndarray,
    q0: np.ndarray,
    iterations: int,
    T: float,
    samples: int,
    alpha: float,
) -> Learning:
    """De Luca and Panzieri's scheme: `iterations` runs of duration T, u updated at each steady state."""
    n = p.n
    u, q = np.zeros(n), np.asarray(q0, dtype=float)
    gain = gamma * Kp
    done: list[Iteration] = []
    parts: list[Loop] = []
    for i in range(iterations):
        loop = simulate(p, gain, Kd, u, q_d, q, np.zeros(n), T, samples)
        end, moving = loop.q[-1], float(np.abs(loop.dq[-1]).max())
        # the steady state the loop tends to, polished from where it ends (the loop's own rest state)
        sol = root(lambda x, u=u: gain @ (q_d - x) + u - p.g(x), end, method="hybr", options={"xtol": 1e-13})
        rest = sol.x if sol.success and np.abs(sol.x - end).max() < 1e-3 else end
        u = gain @ (q_d - rest) + u
        done.append(Iteration(rest, u, float(np.linalg.norm(q_d - rest)), moving < SETTLED))
        parts.append(Loop(loop.t + i * T, loop.q, loop.dq, loop.tau, loop.V, loop.Vdot))
        q = rest
    lam = float(np.linalg.eigvalsh(Kp).min())
    ratio = alpha / (gamma * lam - alpha) if gamma * lam > alpha else float("inf")
    joined = Loop(
        *(np.concatenate([getattr(part, f) for part in parts]) for f in ("t", "q", "dq", "tau", "V", "Vdot"))
    )
    return Learning(done, joined, ratio)
