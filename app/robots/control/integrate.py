"""The one integrator of every closed loop: LSODA (it switches to an implicit method when the loop is
stiff: a stiff wall, an elastic joint, a high observer gain), bounded like the other robot solves.

An adaptive step follows the loop's fastest oscillation; a loop may use EVALUATIONS_PER_RADIAN
evaluations per radian of it over its duration beside a floor (app.robots.exercises.equilibria
measured LSODA at up to ~40 per radian on every preset). Past MAX_EVALUATIONS the simulation is
refused before it starts, and the admitted job's time limit ends it cleanly while it runs.
"""

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from app.robots.field_error import FieldError
from app.workers import TimeLimit, checkpoint

BASE_EVALUATIONS = 10_000
EVALUATIONS_PER_RADIAN = 100
MAX_EVALUATIONS = 1_000_000
MAX_DURATION = 60.0
TOO_STIFF = (
    "the closed loop is too stiff or too fast to simulate in time: lower the gains or the duration, "
    "or slow the reference down"
)
MIN_DURATION = 1e-3  # s: a shorter (or subnormal) T leaves scipy no sorted sample times
RTOL, ATOL = 1e-8, 1e-10


@dataclass(frozen=True)
class Samples:
    """The state at the sampled instants: t (N,), x (N, size)."""

    t: np.ndarray
    x: np.ndarray


def evaluation_cap(omega: float, duration: float) -> float:
    """The evaluations a simulation of fastest oscillation omega [rad/s] over `duration` may use."""
    return BASE_EVALUATIONS + EVALUATIONS_PER_RADIAN * omega * duration


def integrate(
    rhs: Callable[[float, np.ndarray], np.ndarray],
    x0: np.ndarray,
    duration: float,
    samples: int,
    omega: float,
    field: str = "gains",
    events: Sequence[Callable] = (),
    breaks: Sequence[float] = (),
) -> Samples:
    """x(t) of dx/dt = rhs(t, x) from x0 at `samples` instants of [0, duration]; a loop that cannot be
    simulated within its budget is refused naming `field` (the gains, as a rule).

    `breaks` are instants where rhs jumps (a push starts or ends): the integration restarts there, as
    an adaptive step taken across a jump could miss a short push whole or smear its edge."""
    if not MIN_DURATION <= duration <= MAX_DURATION:
        raise FieldError("T", f"in [{MIN_DURATION:g}, {MAX_DURATION:g}] s")
    cap = evaluation_cap(omega, duration)
    if not cap <= MAX_EVALUATIONS:  # NaN too
        raise FieldError(field, TOO_STIFF)
    evaluations = 0

    def bounded(t: float, x: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        if evaluations > cap:
            raise FieldError(field, TOO_STIFF)
        checkpoint()  # an admitted request's time limit (app.robots.exercises.budget)
        return rhs(t, x)

    t = np.linspace(0.0, duration, samples)
    edges = [0.0, *sorted({float(b) for b in breaks if 0.0 < b < duration}), duration]
    x, pieces = np.asarray(x0, dtype=float), []
    for k, (a, b) in enumerate(itertools.pairwise(edges)):
        last = k == len(edges) - 2
        inside = t[(t >= a) & ((t <= b) if last else (t < b))]
        at = np.union1d(inside, [a, b])  # the piece's ends too: its start state and the next one's
        try:
            sol = solve_ivp(
                bounded,
                (a, b),
                x,
                t_eval=at,
                rtol=RTOL,
                atol=ATOL,
                method="LSODA",
                events=list(events) or None,
            )
        except TimeLimit as stopped:
            raise FieldError(
                field, f"{stopped}: too long a simulation; shorten T or lower the gains"
            ) from None
        if not sol.success:
            raise FieldError(field, f"the simulation failed: {sol.message}")
        if not np.all(np.isfinite(sol.y)):
            raise FieldError(field, "the closed loop diverged: no finite state at every sample")
        x = sol.y[:, -1]
        pieces.append(sol.y[:, np.isin(at, inside)])
    return Samples(t, np.concatenate(pieces, axis=1).T)
