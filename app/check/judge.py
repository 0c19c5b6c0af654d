"""Is the student's expression the solver's one? Two independent tests, and which one decided.

- numeric: both expressions at many random points of the valid domain (sampling.py); one
  point where they differ, confirmed in 30-digit arithmetic, proves them different.
- symbolic: the difference is simplified in stages of growing cost (expand, trig
  expansion, cancel, trigsimp, simplify); reaching 0 proves them equal.

Agreement at every random point with the symbolic stages inconclusive is the classic
randomized identity test: the answer is judged equal and `decided_by` says "numeric".
This module runs inside a worker process (pool.py), which is killed when it overruns.
"""

from collections.abc import Callable

import numpy as np
import sympy as sp

from app.check import feedback
from app.check.sampling import MIN_POINTS, POINTS, Comparison, compare

SYMBOLIC_STAGES: list[tuple[str, Callable[[sp.Basic], sp.Basic]]] = [
    ("expand", sp.expand),
    ("expand_trig", lambda d: sp.expand(sp.expand_trig(d))),
    ("cancel", sp.cancel),
    ("trigsimp", lambda d: sp.trigsimp(sp.expand(d))),
    ("simplify", sp.simplify),
]


PRECISE_DIGITS = 30
PRECISE_RTOL = 1e-20  # an identity leaves ~1e-30 in 30-digit arithmetic; a rounded 1e-12 stays visible


def _precise(expr: sp.Basic, point: dict[sp.Symbol, sp.Float]) -> complex:
    """expr at one point in 30-digit arithmetic (sympy's evalf adapts its precision to cancellations)."""
    try:
        return complex(expr.evalf(PRECISE_DIGITS, subs=point))
    except (OverflowError, TypeError, ValueError):  # zoo, nan, beyond the float range
        return complex(np.nan)


def _point(cmp: Comparison, index: int) -> dict[sp.Symbol, sp.Float]:
    return {sym: sp.Float(float(vals[index]), PRECISE_DIGITS) for sym, vals in cmp.values.items()}


def _differ(a: complex, e: complex) -> bool:
    return not np.isfinite(a) or abs(a - e) > PRECISE_RTOL * max(1.0, abs(a), abs(e))


def confirmed_difference(answer: sp.Basic, expected: sp.Basic, cmp: Comparison) -> bool:
    """Whether a point where floats disagree still disagrees in 30-digit arithmetic (the worst three)."""
    bad = np.flatnonzero(cmp.usable & ~cmp.agree)
    errors = np.nan_to_num(np.abs(cmp.answer[bad] - cmp.expected[bad]), nan=np.inf)
    for index in bad[np.argsort(-errors)][:3]:
        point = _point(cmp, int(index))
        if _differ(_precise(answer, point), _precise(expected, point)):
            return True
    return False


def precise_difference(answer: sp.Basic, expected: sp.Basic, cmp: Comparison, points: int = 3) -> bool:
    """Whether answers that agree in floating point differ in 30-digit arithmetic (a rounded number)."""
    for index in np.flatnonzero(cmp.usable)[:points]:
        point = _point(cmp, int(index))
        if _differ(_precise(answer, point), _precise(expected, point)):
            return True
    return False


def symbolic_difference(answer: sp.Basic, expected: sp.Basic) -> tuple[str, str]:
    """('zero' | 'nonzero' | 'inconclusive', stage): simplify answer - expected in growing stages."""
    difference = answer - expected
    if difference == 0:
        return "zero", "construction"
    for stage, method in SYMBOLIC_STAGES:
        reduced = method(difference)
        if reduced == 0:
            return "zero", stage
        if reduced.is_number and reduced.is_zero is False:
            return "nonzero", stage
    return "inconclusive", SYMBOLIC_STAGES[-1][0]


def judge(
    answer: sp.Basic,
    expected: sp.Basic,
    context: feedback.Context,
    report: Callable[[dict], None] = lambda verdict: None,
) -> dict:
    """The verdict on one answer; `report` receives the numeric verdict before the symbolic work."""
    cmp = compare(answer, expected)
    usable = int(cmp.usable.sum())
    numeric = {"points": POINTS, "usable_points": usable, "agreed": bool(cmp.equal)}
    if usable < MIN_POINTS:
        return {
            "correct": False,
            "decided_by": "numeric",
            "feedback": "The expected value is undefined at too many points of the domain to compare.",
            "checks": {"numeric": numeric},
            "mistakes": [],
        }
    if not cmp.equal and confirmed_difference(answer, expected, cmp):
        diagnosis = feedback.diagnose(answer, expected, cmp, context)
        numeric["counterexample"] = _counterexample(answer, expected, cmp)
        return {
            "correct": False,
            "decided_by": "numeric",
            "feedback": diagnosis.text,
            "checks": {"numeric": numeric, "symbolic": {"result": "skipped"}},
            "mistakes": diagnosis.kinds,
            **diagnosis.extra,
        }
    numeric["agreed"] = True
    if precise_difference(answer, expected, cmp):
        # Equal to 9 digits at every point, apart in the 30-digit ones: a rounded number.
        numeric["agreed"] = False
        return {
            "correct": False,
            "decided_by": "numeric",
            "feedback": feedback.rounding_text(),
            "checks": {"numeric": numeric, "symbolic": {"result": "skipped"}},
            "mistakes": ["rounding"],
        }
    verdict = {
        "correct": True,
        "decided_by": "numeric",
        "feedback": feedback.correct_text(context, symbolic=False),
        "checks": {"numeric": numeric, "symbolic": {"result": "stopped"}},
        "mistakes": [],
    }
    report(verdict)
    result, stage = symbolic_difference(answer, expected)
    verdict["checks"]["symbolic"] = {"result": result, "stage": stage}
    if result == "zero":
        verdict["decided_by"] = "symbolic"
        verdict["feedback"] = feedback.correct_text(context, symbolic=True)
    elif result == "nonzero":
        # Equal to 9 digits everywhere, yet a nonzero constant apart: a rounded number.
        verdict.update(
            correct=False,
            decided_by="symbolic",
            feedback=feedback.rounding_text(),
            mistakes=["rounding"],
        )
    return verdict


def _counterexample(answer: sp.Basic, expected: sp.Basic, cmp: Comparison) -> dict:
    """One point (rounded, so a student can retype it) where the answer and the expected value differ."""
    index = int(np.flatnonzero(cmp.usable & ~cmp.agree)[0])
    at = {sym: round(float(vals[index]), 4) for sym, vals in cmp.values.items()}
    point = {sym: sp.Float(value, PRECISE_DIGITS) for sym, value in at.items()}
    return {
        "at": {sym.name: value for sym, value in at.items()},
        "answer": _real_or_none(_precise(answer, point)),
        "expected": _real_or_none(_precise(expected, point)),
    }


def _real_or_none(value: complex) -> float | None:
    """A JSON-safe real number, or None if the value is complex or not finite."""
    if not np.isfinite(value) or abs(value.imag) > 1e-12 * max(1.0, abs(value.real)):
        return None
    return round(float(value.real), 9)
