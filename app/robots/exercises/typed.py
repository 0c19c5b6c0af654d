"""Exercise solves on typed motions as worker-process jobs: picklable inputs in, picklable answers out.

A typed motion is parsed, differentiated and compiled inside the job, since a compiled Motion does
not pickle (its functions are generated code) and since sympy on user text must run where a job
past its limit is a killed process (app.workers), never in a thread of the server. Each job reports
the field it is reading, so a job stopped there is refused naming that field.
"""

from dataclasses import dataclass

import numpy as np
import sympy as sp

from app import robots
from app.robots.description import Description, DescriptionError
from app.robots.exercises import min_time, momentum, profiles
from app.robots.exercises.motion import compiled_motion, motion
from app.robots.field_error import FieldError
from app.workers import report, shared_pool

LONGEST = 1e4  # s: the longest duration whose tau(t) is computed (inverse_dynamics' bound)


def pool():
    """The worker processes of typed-motion solves, shared by the API's routes and the lab's folders."""
    return shared_pool("typed motion", size=2, queue=8)


class Unsolvable(ValueError):
    """The solver found no answer (a plain message: it crosses the worker's pipe as itself)."""


def _solving(fn, *args):
    """fn(*args) with the solvers' own refusals made picklable; reports that the inputs are read."""
    report(None)  # stopped from here on: the solve, not a field, ran out of time
    try:
        return fn(*args)
    except (FieldError, DescriptionError):
        raise
    except ValueError as error:  # ParameterError / NoSolutionError, whose constructors differ
        raise Unsolvable(str(error)) from None


def robot_at(source: dict, values: dict[str, float]) -> Description:
    """A robot's description at other parameter values (a lab's sliders), validated again."""
    return robots.robot({**source, "parameters": values})


def at_values(job, source: dict, values: dict[str, float], *args):
    """job(robot, *args) on the robot of `source` at other parameter values (a lab's sliders)."""
    return job(robot_at(source, values), *args)


@dataclass(frozen=True)
class MomentumAnswer:
    """h along a typed motion, and the motion's expressions (for the time-limited closed form)."""

    result: momentum.MomentumAlong
    expressions: tuple[sp.Expr, ...]
    symbol: sp.Symbol


def momentum_job(
    d: Description, texts: list[str], constants: dict, T: float, samples: int, field: str = "q"
) -> MomentumAnswer:
    """Ex. 2's type: h = integral of M(q) dq over [0, T] along q(t) typed as text."""
    path = motion(d, texts, "t", constants, field)
    result = _solving(momentum.momentum_integral, d, path, T, samples)
    return MomentumAnswer(result, path.expressions, path.symbol)


@dataclass(frozen=True)
class MinTimeAnswer:
    """T* along a typed path and tau(t) at a duration (the given one, else T*; None if neither)."""

    result: min_time.MinimumTime
    series: dict | None  # t, tau, q


def _series(d: Description, path, T: float | None, result: min_time.MinimumTime, samples: int) -> dict | None:
    """tau(t) at the given duration, else at T* when it is one to play (positive, at most LONGEST s)."""
    duration = T or result.T_star
    if not duration or (T is None and duration > LONGEST):
        return None
    return _solving(min_time.inverse_dynamics, d, path, duration, samples)


def min_time_job(
    d: Description,
    texts: list[str],
    constants: dict,
    tau_max: list[float],
    T: float | None,
    samples: int,
    field: str = "q",
) -> MinTimeAnswer:
    """Ex. 5's type: the minimum T with |tau_i| <= tau_max_i along q(t/T), and tau(t) at T (or T*)."""
    path = motion(d, texts, "s", constants, field)
    result = _solving(min_time.min_motion_time, d, path, np.asarray(tau_max, dtype=float))
    return MinTimeAnswer(result, _series(d, path, T, result, samples))


def profile_min_time_job(
    d: Description,
    shape: str,
    start: list[float],
    end: list[float],
    ramp: float,
    tau_max: list[float],
    T: float | None,
    samples: int,
) -> MinTimeAnswer:
    """Ex. 5's type on one of the course's standard paths (cubic, quintic, bang-bang, bang-coast-bang)."""
    s = sp.Symbol("s", real=True)
    try:
        exprs = profiles.profile_path(shape, start, end, s, ramp)
    except ValueError as error:
        raise FieldError("profile", str(error)) from None
    path = compiled_motion(d.n, "s", s, tuple(exprs), {}, exprs, "profile")
    result = _solving(min_time.min_motion_time, d, path, np.asarray(tau_max, dtype=float))
    return MinTimeAnswer(result, _series(d, path, T, result, samples))
