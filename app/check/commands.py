"""A number typed for one component of a computed command (a redundancy scheme's q̇, q̈ or τ, an SNS
scale factor, an objective H), judged against the engine's value, and the usual wrong commands named.

The answer is read in a worker of the checking pool, like every answer (user text never on a request
thread); what is judged is its value. A number is right when it agrees to the digits a written
solution keeps (three to four significant digits, or four decimals); when it is wrong, it is
compared with the same component of each mistaken command the engine lists
(app.robots.redundancy.mistakes), and the first it matches is named.
"""

import asyncio
import math
from collections.abc import Callable

import sympy as sp

from app.check.pool import BUDGET, CheckerBusy, pool
from app.grammar.parser import AnswerSyntaxError, parse, plain
from app.workers import Busy

ROUNDING = 5e-4  # relative: 1.2071 or -1.207 for -1.20710678...
DECIMALS = 5e-5  # absolute: half a unit of the fourth decimal, a written solution's usual -0.0700
SMALL = 1e-2  # ... but never more than this share of the command's largest component


def read_value(answer: str) -> dict:
    """In a worker: the answer read as a constant expression (no names) and its value."""
    expr = parse(answer, names={})
    value = complex(sp.N(expr, 20))
    if abs(value.imag) > 1e-12 * max(1.0, abs(value.real)) or not math.isfinite(value.real):
        raise AnswerSyntaxError(1, "not_real", "the answer must be a finite real number")
    return {"answer_read_as": plain(expr), "value": value.real}


async def read_async(answer: str, read: Callable[..., dict] = read_value, *args) -> dict:
    """`read(answer, *args)` (default `read_value`) in the checking pool, within the answer budget (a 422
    for a bad text, 503 if busy)."""
    try:
        future = pool().submit(read, answer, *args, time_limit=BUDGET)
    except Busy as busy:
        raise CheckerBusy(str(busy), busy.retry_after) from None
    outcome = await asyncio.wrap_future(future)
    if outcome.status == "done":
        return outcome.result
    if outcome.status == "raised" and isinstance(outcome.error, AnswerSyntaxError):
        raise outcome.error
    if outcome.status == "stopped":
        raise AnswerSyntaxError(
            1, "time_limit", f"reading this answer took longer than {BUDGET:g} s; write it more simply"
        )
    raise CheckerBusy("The server is overloaded: your answer could not be judged now. Please try again.")


def tolerance(expected: float, scale: float) -> float:
    """How far a right answer may be from the value: ROUNDING of it, or four decimals (of a command
    whose largest component is `scale`, at most SMALL of that)."""
    return max(ROUNDING * abs(expected), min(DECIMALS, SMALL * scale), 1e-12)


def judge_component(
    value: float,
    expected: float,
    scale: float,
    name: str,
    unit: str,
    mistakes: dict[str, tuple[str, float]],
) -> dict:
    """The verdict on `value` typed for `name` (= expected), with the mistake it matches if wrong."""
    tol = tolerance(expected, scale)
    checks: dict[str, dict] = {"numeric": {"answer": value, "expected": expected, "tolerance": tol}}
    shown = f"{expected:.6g} {unit}".strip()
    if abs(value - expected) <= tol:
        exact = abs(value - expected) <= 1e-9 * max(abs(expected), scale, 1e-12)
        text = f"Right: {name} = {shown}." if exact else f"Right to the digits typed: {name} = {shown}."
        return {
            "correct": True,
            "feedback": text,
            "mistakes": [] if exact else ["rounding"],
            "checks": checks,
        }
    for kind, (sentence, wrong) in mistakes.items():
        if abs(wrong - expected) > tol and abs(value - wrong) <= tolerance(wrong, scale):
            checks["numeric"]["matches"] = kind
            return {
                "correct": False,
                "feedback": f"Not right: this is {name} of {sentence}. The scheme's {name} is not that.",
                "mistakes": [kind],
                "checks": checks,
            }
    if abs(value + expected) <= tol and expected != 0:
        return {
            "correct": False,
            "feedback": f"Not right: the sign of {name} is wrong.",
            "mistakes": ["sign"],
            "checks": checks,
        }
    return {
        "correct": False,
        "feedback": f"Not right: {name} is not {value:.6g} {unit}".strip() + ". Recompute it step by step.",
        "mistakes": ["wrong"],
        "checks": checks,
    }
