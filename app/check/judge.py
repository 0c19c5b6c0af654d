"""Is the student's expression the solver's one? Two independent tests, and which one decided.

- numeric: both expressions at 48 random points of the valid domain (sampling.py), every
  point evaluated in mpmath at several hundred bits from exact binary coordinates, with
  sympy's principal branches. One reliable point where they differ proves them different.
- symbolic: the difference is simplified in stages of growing cost (expand, trig
  expansion, cancel, trigsimp, simplify); reaching 0 proves them equal.

Agreement at every random point, to the precision's last bits, with nothing that could
hide a smaller difference (sampling.py says when), is the classic randomized identity
test: the answer is judged equal and `decided_by` says "numeric". Where something could
hide a difference, only the symbolic proof may say "correct" (never a false accept).
This module runs inside a worker process (pool.py), which is killed when it overruns.
"""

from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from app.check import feedback
from app.check.sampling import (
    MIN_POINTS,
    POINTS,
    Comparison,
    PreciseValue,
    compare,
    precise,
    precise_equal,
    precision_for,
)

SYMBOLIC_STAGES: list[tuple[str, Callable[[sp.Basic], sp.Basic]]] = [
    ("expand", sp.expand),
    ("expand_trig", lambda d: sp.expand(sp.expand_trig(d))),
    ("cancel", sp.cancel),
    ("trigsimp", lambda d: sp.trigsimp(sp.expand(d))),
    ("simplify", sp.simplify),
]


def precise_comparison(answer: sp.Basic, expected: sp.Basic, cmp: Comparison) -> Comparison:
    """The comparison again, every point in mpmath at the precision both expressions need.

    Its values replace the floating-point ones (so the feedback sees sympy's principal
    values); `reliable` and `hides` say which points may reject, and whether any forbids
    accepting on numbers alone.
    """
    precision = precision_for(answer, expected)
    n = cmp.answer.size
    a_values = np.full(n, np.nan, dtype=complex)
    e_values = np.full(n, np.nan, dtype=complex)
    usable = np.zeros(n, dtype=bool)
    agree = np.zeros(n, dtype=bool)
    reliable = np.zeros(n, dtype=bool)
    hides = False
    own = sorted(expected.free_symbols, key=lambda sym: sym.name)
    for i in range(n):
        point = {sym: float(vals[i]) for sym, vals in cmp.values.items()}
        a = precise(answer, point, precision)
        e = expected_at(expected, tuple((sym, point[sym]) for sym in own), precision)
        if e.value is None or not e.reliable:
            continue
        usable[i] = True
        e_values[i] = e.value
        reliable[i] = a.reliable
        hides = hides or a.hides or e.hides
        if a.value is not None:
            a_values[i] = a.value
            agree[i] = precise_equal(a, e, precision)
    return Comparison(cmp.values, a_values, e_values, usable, agree, reliable, hides)


# the points of the last 32 questions judged in this worker: each key holds its expected expression
# (a described robot's torque can be thousands of nodes), so the memory stays small
@lru_cache(maxsize=32 * POINTS)
def expected_at(
    expected: sp.Basic, point: tuple[tuple[sp.Symbol, float], ...], precision: int
) -> PreciseValue:
    """The expected value at one point, remembered: every answer to a question is compared at the same
    points, and the expected side (an entry of M, a torque) is most of a judgement's work."""
    return precise(expected, dict(point), precision)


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
    report: Callable[[dict], None] = lambda _verdict: None,
) -> dict:
    """The verdict on one answer; `report` receives the numeric verdict before the symbolic work.

    `feedback` shows symbols as the page does (q̇1, T*, π); `feedback_ascii` keeps the ASCII.
    """
    return _shown(_verdict(answer, expected, context, lambda verdict: report(_shown(dict(verdict)))))


def _shown(verdict: dict) -> dict:
    """The verdict with its feedback as the page shows it, and the ASCII form beside it."""
    return {
        **verdict,
        "feedback": feedback.display(verdict["feedback"]),
        "feedback_ascii": feedback.ascii_text(verdict["feedback"]),
    }


def _verdict(
    answer: sp.Basic, expected: sp.Basic, context: feedback.Context, report: Callable[[dict], None]
) -> dict:
    """judge()'s work, with the feedback in ASCII."""
    if answer - expected == 0:
        # The same expression once sympy has built both: proved at once, so a loaded machine's
        # budget cannot cost a right answer its verdict; the numbers still run for `checks`.
        report(
            {
                "correct": True,
                "decided_by": "symbolic",
                "feedback": feedback.correct_text(context, symbolic=True),
                "checks": {"symbolic": {"result": "zero", "stage": "construction"}},
                "mistakes": [],
            }
        )
        report = lambda _verdict: None  # noqa: E731 - nothing later may replace that verdict
    cmp = precise_comparison(answer, expected, compare(answer, expected))
    usable = int(cmp.usable.sum())
    numeric: dict[str, object] = {"points": POINTS, "usable_points": usable, "agreed": bool(cmp.equal)}
    if usable < MIN_POINTS:
        return {
            "correct": False,
            "decided_by": "numeric",
            "feedback": "The expected value is undefined at too many points of the domain to compare.",
            "checks": {"numeric": numeric},
            "mistakes": [],
        }
    if (cmp.usable & ~cmp.agree & cmp.reliable).any():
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
    confirmed = cmp.equal and not cmp.hides
    numeric["confirmed"] = confirmed
    verdict: dict[str, Any]
    if confirmed:
        verdict = {
            "correct": True,
            "decided_by": "numeric",
            "feedback": feedback.correct_text(context, symbolic=False),
            "checks": {"numeric": numeric, "symbolic": {"result": "stopped"}},
            "mistakes": [],
        }
    else:  # equal as far as the numbers can see, which is not far enough to say "correct"
        verdict = {
            "correct": False,
            "decided_by": "numeric",
            "feedback": feedback.unconfirmed_text(),
            "checks": {"numeric": numeric, "symbolic": {"result": "stopped"}},
            "mistakes": ["not_confirmed"],
        }
    report(verdict)
    result, stage = symbolic_difference(answer, expected)
    verdict["checks"]["symbolic"] = {"result": result, "stage": stage}
    if result == "zero":
        verdict.update(
            correct=True,
            decided_by="symbolic",
            feedback=feedback.correct_text(context, symbolic=True),
            mistakes=[],
        )
    elif result == "nonzero":
        # Equal to every digit the points show, yet a nonzero constant apart: a rounded number.
        verdict.update(
            correct=False,
            decided_by="symbolic",
            feedback=feedback.rounding_text(),
            mistakes=["rounding"],
        )
    return verdict


def _counterexample(answer: sp.Basic, expected: sp.Basic, cmp: Comparison) -> dict:
    """One point (rounded, so a student can retype it) where the answer and the expected value differ."""
    index = int(np.flatnonzero(cmp.usable & ~cmp.agree & cmp.reliable)[0])
    exact = {sym: float(vals[index]) for sym, vals in cmp.values.items()}
    rounded = {sym: round(value, 4) for sym, value in exact.items()}
    precision = precision_for(answer, expected)
    a, e = precise(answer, rounded, precision), precise(expected, rounded, precision)
    if a.value is not None and e.value is not None and precise_equal(a, e, precision):
        rounded = exact  # rounding moved the point to where they agree: give it in full
        a, e = precise(answer, exact, precision), precise(expected, exact, precision)
    return {
        "at": {sym.name: value for sym, value in rounded.items()},
        "answer": _real_or_none(a.value),
        "expected": _real_or_none(e.value),
    }


def _real_or_none(value: complex | None) -> float | None:
    """A JSON-safe real number, or None if the value is undefined, complex or not finite."""
    if value is None or not np.isfinite(value) or abs(value.imag) > 1e-12 * max(1.0, abs(value.real)):
        return None
    return round(float(value.real), 9)
