"""The generalized momentum p = M(q) dq along a typed motion, and its integral h (Exercise 2's type)."""

from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy.integrate import cumulative_simpson, quad_vec

from app import robots
from app.robots.description import Description
from app.robots.exercises.motion import Motion
from app.robots.field_error import FieldError
from app.workers import TimeLimit, checkpoint

MAX_SAMPLES = 5001
# Subintervals the adaptive quadrature of h may split [0, T] into (21 evaluations of p each): a slow
# motion over 1000 s needs about 500, a fast one (sin(50 t) over 999 s) thousands, minutes of work.
QUADRATURE_INTERVALS = 1000
TOO_FAST = "the motion is too fast for this duration: shorten T or slow q(t)"


@dataclass(frozen=True)
class MomentumAlong:
    """p(t) at samples of [0, T], its running integral H(t), and h = H(T) by adaptive quadrature."""

    t: np.ndarray
    p: np.ndarray  # (N, n)
    running: np.ndarray  # (N, n)
    h: np.ndarray  # (n,)
    q: np.ndarray  # (N, n): the motion at the samples (what the lab plays)


def _check_duration(T: float) -> float:
    if not (isinstance(T, int | float) and np.isfinite(T) and 0 < T <= 1e3):
        raise FieldError("T", "the duration must be a number in (0, 1000] s")
    return float(T)


def momentum(description: Description, motion: Motion, t: np.ndarray) -> np.ndarray:
    """p(t) = M(q(t)) dq(t), shape (len(t), n)."""
    f = robots.dynamics(description)
    q, dq, _ = motion.at(t)
    return np.einsum("nij,nj->ni", f.M(q, description.values), dq)


def momentum_integral(
    description: Description, motion: Motion, T: float, samples: int = 401
) -> MomentumAlong:
    """h = integral of p(t) over [0, T] by adaptive quadrature; p(t) and its running integral on a grid."""
    T = _check_duration(T)
    if not 3 <= samples <= MAX_SAMPLES:
        raise FieldError("samples", f"between 3 and {MAX_SAMPLES}")
    motion.refuse_jumps(0.0, T)
    motion.refuse_unbounded(np.linspace(0.0, T, max(samples, 2001)), 2, "[0, T]")  # p needs q and q'
    t = np.linspace(0.0, T, samples)
    p = momentum(description, motion, t)
    q = motion.at(t)[0]
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise FieldError("q", "the motion is not finite on [0, T] (a division by zero?)")
    running = cumulative_simpson(p, x=t, axis=0, initial=0.0)

    def integrand(x: float) -> np.ndarray:
        checkpoint()  # an admitted request's time limit (app.robots.exercises.budget)
        return momentum(description, motion, np.array([x]))[0]

    try:
        h, _, info = quad_vec(
            integrand, 0.0, T, epsabs=1e-12, epsrel=1e-10, limit=QUADRATURE_INTERVALS, full_output=True
        )
    except TimeLimit as stopped:
        raise FieldError("T", f"{stopped} in the quadrature of p(t) over [0, T]; {TOO_FAST}") from None
    if info.status == 1:  # the subintervals ran out before the error estimate met the tolerance
        raise FieldError(
            "T",
            f"the quadrature of p(t) over [0, T] did not converge in {QUADRATURE_INTERVALS} subintervals: {TOO_FAST}",
        )
    return MomentumAlong(t, p, running, np.asarray(h, dtype=float), q)


def momentum_integral_closed_form(
    description: Description, expressions: tuple[sp.Expr, ...], x: sp.Symbol, T: float
) -> sp.Matrix | None:
    """h in closed form by sympy for q(x) = expressions (numbers substituted), or None if it does not integrate.

    Symbolic integration can take unbounded time: callers run this in a time-limited worker.
    """
    m = robots.model(description)
    subs = dict(zip(m.q, expressions, strict=True))
    velocities = [sp.diff(e, x) for e in expressions]
    values = description.numeric_values()
    p = (m.M.xreplace(subs).xreplace(values) * sp.Matrix(velocities)).applyfunc(sp.expand)
    h = p.applyfunc(lambda e: sp.integrate(e, (x, 0, sp.nsimplify(T))))
    if any(e.has(sp.Integral) for e in h):
        return None
    return h.applyfunc(sp.simplify)
