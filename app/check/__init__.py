"""Answer checking: parse a student's formula safely, judge it against the solver's, teach.

- sampling.py: random points of the valid domain and a tree-walking numeric evaluator;
- judge.py: numeric and symbolic equivalence, and which test decided;
- feedback.py: the kind of mistake (sign, factor, missing/extra term, units, printed form);
- pool.py: worker processes that enforce the time budget.

It reads answers with the grammar (app.grammar, below it) and judges them against the exam's
quantities and the engine's units, all imported downward.
"""

import asyncio
import concurrent.futures
import threading
from collections import OrderedDict
from functools import cache

import sympy as sp

from app.check.control_law import LAWS, UnknownLaw, judge_law
from app.check.feedback import Context
from app.check.pool import BUDGET, CheckerBusy, pool, read_and_judge, warm_in_background
from app.check.vocabulary import DIMENSIONS, SHORTHAND, SYMBOLS, grammar, parse
from app.grammar.dimensions import unit_of
from app.grammar.parser import (
    CONSTANTS,
    FUNCTIONS,
    MAX_DEPTH,
    MAX_LENGTH,
    MAX_NODES,
    TWO_ARGUMENT_FUNCTIONS,
    AnswerSyntaxError,
)
from app.printed import differences, printed_forms
from app.quantities import quantities
from app.robots.units import dimensions_of
from app.steps import text
from app.workers import TimeLimit

__all__ = [
    "AnswerSyntaxError",
    "CheckerBusy",
    "UnknownQuantity",
    "catalogue",
    "check",
    "check_async",
    "check_law_async",
    "grammar",
    "parse",
    "syntax",
    "warm_in_background",
]


class UnknownQuantity(ValueError):
    """The quantity is not one of the exercise's checkable quantities."""

    def __init__(self, exercise: int | str, quantity: str, names: list[str]):
        self.exercise, self.quantity, self.names = exercise, quantity, names
        of = f"exercise {exercise}" if isinstance(exercise, int) else f"the robot {exercise!r}"
        super().__init__(f"{quantity!r} is not a checkable quantity of {of}; it has: {', '.join(names)}")


def _quantities() -> dict:
    return quantities()


def names_of(exercise: int) -> list[str]:
    """The checkable quantities of one exercise, in the exam's order."""
    return [name for name, q in _quantities().items() if q.exercise == exercise]


@cache
def context(name: str) -> Context:
    """What the feedback on quantity `name` may refer to (its units, printed form, neighbours)."""
    qs = _quantities()
    q = qs[name]
    corrected = {d.quantity: d for d in differences()}
    others = {n: (o.meaning, o.expr) for n, o in qs.items() if o.exercise == q.exercise and n != name}
    return Context(
        name=name,
        meaning=q.meaning,
        unit=unit_of(q.expr, DIMENSIONS) if q.expr != 0 else None,
        printed=printed_forms()[name] if name in corrected else None,
        explanation=corrected[name].explanation if name in corrected else None,
        others=others,
    )


def check(exercise: int, quantity: str, answer: str) -> dict:
    """Judge one answer: {"correct", "feedback", "decided_by", "checks", "mistakes", ...}.

    Raises UnknownQuantity, AnswerSyntaxError (both for a 422) or CheckerBusy (503).
    """
    return submit(exercise, quantity, answer).result()


async def check_async(exercise: int, quantity: str, answer: str) -> dict:
    """`check` from the event loop: the request waits without holding a thread."""
    return await asyncio.wrap_future(submit(exercise, quantity, answer))


CACHE_SIZE = 4096  # verdicts kept: a class submitting the same answer 200 times costs one judgement
_verdicts: OrderedDict[tuple, concurrent.futures.Future] = OrderedDict()
_verdicts_lock = threading.Lock()


def submit(exercise: int, quantity: str, answer: str) -> concurrent.futures.Future:
    """A Future of the verdict: from the cache, joined to the same check in progress, or a new job.

    Raises UnknownQuantity at once, and CheckerBusy at once when the pool's queue is full.
    """
    names = names_of(exercise)
    if quantity not in names:
        raise UnknownQuantity(exercise, quantity, names)
    header = {"exercise": exercise, "quantity": quantity}
    return _submit(
        (exercise, quantity, answer), header, answer, _quantities()[quantity].expr, context(quantity)
    )


def _submit(
    key: tuple, header: dict, answer: str, expected, context: Context, names: dict | None = None
) -> concurrent.futures.Future:
    """The verdict on `answer` (cached under `key`), read and judged in the checking pool."""
    with _verdicts_lock:
        known = _verdicts.get(key)
        if known is not None:
            _verdicts.move_to_end(key)
            return known
    job = pool().submit(read_and_judge, answer, expected, context, names, time_limit=BUDGET)
    verdict: concurrent.futures.Future = concurrent.futures.Future()
    with _verdicts_lock:
        _verdicts[key] = verdict
        while len(_verdicts) > CACHE_SIZE:
            _verdicts.popitem(last=False)

    def settle(done: concurrent.futures.Future) -> None:
        try:
            _settle(verdict, key, header, done.result())
        except Exception as exc:  # never leave the waiting requests hanging
            with _verdicts_lock:
                _verdicts.pop(key, None)
            if not verdict.done():
                verdict.set_exception(exc)

    job.add_done_callback(settle)
    return verdict


def _settle(verdict: concurrent.futures.Future, key: tuple, header: dict, outcome) -> None:
    """Turn a worker's outcome into the verdict (or the syntax error) every waiting request gets."""
    if outcome.status in ("failed", "overloaded") or (outcome.status == "stopped" and not outcome.exhausted):
        # A crashed worker or an overloaded machine (a stop before the whole CPU budget was used)
        # says little about the answer: the requests waiting now share this outcome, later ones
        # are judged afresh.
        with _verdicts_lock:
            if _verdicts.get(key) is verdict:
                del _verdicts[key]
    if outcome.status == "overloaded":
        verdict.set_exception(
            CheckerBusy("The server is overloaded: your answer could not be judged now. Please try again.")
        )
        return
    if outcome.status == "raised" and isinstance(outcome.error, AnswerSyntaxError):
        verdict.set_exception(outcome.error)
        return
    found = outcome.result if outcome.status == "done" else outcome.partial
    if found is None:  # stopped, or failed, while still reading the answer
        if outcome.status == "stopped":
            error = AnswerSyntaxError(
                1, "time_limit", f"reading this answer took longer than {BUDGET:g} s; write it more simply"
            )
        else:
            reason = (
                f"{type(outcome.error).__name__}: {outcome.error}"[:200]
                if outcome.error
                else "the worker failed"
            )
            error = AnswerSyntaxError(1, "unreadable", f"this answer could not be read ({reason})")
        verdict.set_exception(error)
        return
    if "correct" not in found:
        stopped = outcome.status == "stopped"
        found = {
            **found,
            "correct": False,
            "decided_by": "timeout" if stopped else "error",
            "feedback": (
                f"Not judged equivalent: your answer could not be evaluated within {BUDGET:g} s. "
                "Simplify it and try again."
                if stopped
                else "Not judged equivalent: your answer could not be evaluated on the domain."
            ),
            "checks": {},
            "mistakes": [],
        }
    elif outcome.status != "done" and found.get("decided_by") != "symbolic":
        found = {**found, "checks": {**found["checks"], "symbolic": {"result": "stopped", "after_s": BUDGET}}}
    verdict.set_result({**header, **found})


def syntax() -> dict:
    """The accepted syntax, for the page and for error messages."""
    return {
        "symbols": [*SYMBOLS, *CONSTANTS],
        "shorthand": {name: text(expr) for name, expr in SHORTHAND.items()},
        "functions": [*FUNCTIONS, *TWO_ARGUMENT_FUNCTIONS],
        "operators": ["+", "-", "*", "/", "^", "**", "(", ")"],
        "numbers": "decimal numbers such as 2, 0.5, .25, 1e-4 (read exactly: 0.5 is 1/2)",
        "notes": [
            "a product may be written without * where it reads one way: 2q2, 2(q1+1), m2 q2; "
            "not after a division (1/2q1) or a ^ exponent (q1^2q2)",
            "^ and ** are the same power, right-associative: a^b^c = a^(b^c); -q1^2 = -(q1^2)",
            "s1 and c1 stand for sin(q1) and cos(q1); pi and e are the constants",
            "the whole grammar, with every decision and examples: GET /api/check/grammar",
        ],
        "limits": {"length": MAX_LENGTH, "depth": MAX_DEPTH, "nodes": MAX_NODES},
    }


def catalogue() -> list[dict]:
    """Per exercise, each checkable quantity with its meaning, symbol, units, symbols and an example."""
    by_exercise: dict[int, list[dict]] = {}
    for name, q in _quantities().items():
        uses = q.symbols
        by_exercise.setdefault(q.exercise, []).append(
            {
                "name": name,
                "symbol": q.symbol,
                "meaning": q.meaning,
                "unit": unit_of(q.expr, DIMENSIONS) if q.expr != 0 else None,
                "symbols": uses,
                "shorthand": [n for n in SHORTHAND if "q1" in uses],
                "example": text(q.expr),
            }
        )
    return [{"exercise": n, "quantities": items} for n, items in sorted(by_exercise.items())]


def robot_quantities(model) -> dict[str, tuple[str, str, sp.Basic]]:
    """A robot's checkable quantities: name -> (LaTeX symbol, meaning, derived expression)."""
    n = model.n
    out: dict[str, tuple[str, str, sp.Basic]] = {}
    for i in range(n):
        for j in range(n):
            out[f"M{i + 1}{j + 1}"] = (
                f"M_{{{i + 1}{j + 1}}}",
                f"inertia matrix, entry ({i + 1},{j + 1})",
                model.M[i, j],
            )
    for key, symbol, meaning in (
        ("c", "c", "Coriolis/centrifugal term of joint"),
        ("g", "g", "gravity term of joint"),
        ("tau", r"\tau", "torque (force) of joint"),
    ):
        vector = model[key]
        for i in range(n):
            out[f"{key}{i + 1}"] = (f"{symbol}_{{{i + 1}}}", f"{meaning} {i + 1}", vector[i])
    J = model.tool.jacobian(model.q)  # the tool point's, in frame 0, 3 x n (a planar robot's normal row is 0)
    for row, axis in enumerate("xyz"):
        for j in range(n):
            out[f"J{axis}{j + 1}"] = (
                f"J_{{{axis}{j + 1}}}",
                f"tool position Jacobian, ∂{axis}/∂q{j + 1} (row {axis}, column {j + 1})",
                J[row, j],
            )
    return out


def robot_vocabulary(description, model) -> dict[str, sp.Basic]:
    """The names an answer about this robot may use: joint variables and its parameters."""
    names = {sym.name: sym for sym in (*model.q, *model.dq, *model.ddq)}
    return {**names, **description.symbols}


def check_robot(description, model, quantity: str, answer: str) -> dict:
    """Judge one answer about any robot's M_ij, c_i, g_i or tau_i (docs/api.md, "Robots")."""
    return submit_robot(description, model, quantity, answer).result()


async def check_robot_async(description, model, quantity: str, answer: str) -> dict:
    """`check_robot` from the event loop."""
    return await asyncio.wrap_future(submit_robot(description, model, quantity, answer))


def submit_robot(description, model, quantity: str, answer: str) -> concurrent.futures.Future:
    """A Future of the verdict on an answer about a robot; raises UnknownQuantity, CheckerBusy at once."""
    table = robot_quantities(model)
    if quantity not in table:
        raise UnknownQuantity(description.name, quantity, list(table))
    symbol, meaning, expected = table[quantity]
    family = quantity.rstrip("0123456789")
    others = {k: (v[1], v[2]) for k, v in table.items() if k != quantity and k.rstrip("0123456789") == family}
    dimensions = dimensions_of(description)
    context = Context(
        name=quantity,
        meaning=meaning,
        unit=unit_of(expected, dimensions) if expected != 0 else None,
        printed=None,
        explanation=None,
        others=others,
        dimensions=dimensions,
    )
    header = {"exercise": None, "robot": description.name, "quantity": quantity}
    key = ("robot", description.key, description.name, quantity, answer)
    return _submit(key, header, answer, expected, context, robot_vocabulary(description, model))


_laws_judged: OrderedDict[tuple, dict] = OrderedDict()  # verdicts on typed laws, CACHE_SIZE at most


async def check_law_async(law: str, n: int | None, answer: str) -> dict:
    """A typed control law judged against the course's `law` (control_law.py), read in the checking pool.

    Raises UnknownLaw and AnswerSyntaxError (a 422 each) or CheckerBusy (503).
    """
    if law not in LAWS:
        raise UnknownLaw(law)
    key = (law, n, answer)
    with _verdicts_lock:
        known = _laws_judged.get(key)
        if known is not None:
            _laws_judged.move_to_end(key)
            return known
    try:
        found = await pool().run(judge_law, law, answer, n, time_limit=BUDGET)
    except TimeLimit:
        raise AnswerSyntaxError(
            1, "time_limit", f"reading this answer took longer than {BUDGET:g} s; write it more simply"
        ) from None
    verdict = {"exercise": None, "law": law, "n": n, "quantity": "tau", **found}
    with _verdicts_lock:
        _laws_judged[key] = verdict
        while len(_laws_judged) > CACHE_SIZE:
            _laws_judged.popitem(last=False)
    return verdict
