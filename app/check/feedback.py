"""Feedback that teaches: what kind of mistake a wrong answer makes (issue 6).

Every diagnosis is numeric over the judge's random points (cheap and bounded) and names
a kind the page can show: the printed solution's mistaken form, the formula of another
quantity, wrong units, a wrong sign, a constant or variable factor, missing or extra
terms (and the variables they depend on), a wrong coefficient on one term, rounding.
"""

from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations

import numpy as np
import sympy as sp

from app.check.dimensions import dimension_problem, unit_of, units_known
from app.check.sampling import Comparison, close, compare, evaluate

MAX_TERMS_FOR_SUBSETS = 10  # 2^10 subsets of terms at most
MAX_EXPANDED_TERMS = 200  # expand the answer only if the result stays this small


@dataclass(frozen=True)
class Context:
    """What the feedback may refer to: the quantity, its units, the printed form, its neighbours."""

    name: str
    meaning: str
    unit: str | None
    printed: sp.Basic | None = None
    explanation: str | None = None
    others: dict[str, tuple[str, sp.Basic]] = field(default_factory=dict)  # name -> (meaning, expr)


@dataclass
class Diagnosis:
    """The kinds of mistake found, the sentence for the student, and data for the page."""

    kinds: list[str]
    text: str
    extra: dict


def correct_text(context: Context, symbolic: bool) -> str:
    """The sentence for a right answer, saying how it was established."""
    how = (
        "the difference simplifies to 0 and both agree at every random point of the domain"
        if symbolic
        else "both agree at every random point of the domain (the symbolic simplification did not "
        "finish within its budget)"
    )
    return f"Correct: your answer equals the derived {context.name} ({context.meaning}); {how}."


def rounding_text() -> str:
    """The sentence for an answer that is right up to a rounded number."""
    return (
        "Almost: your answer agrees to many digits but is not exact, as if a number were rounded. "
        "Type exact numbers (1/3, pi, sqrt(2)) instead of decimals."
    )


def diagnose(answer: sp.Basic, expected: sp.Basic, cmp: Comparison, context: Context) -> Diagnosis:
    """Name the mistake in a wrong answer, from the most specific explanation to the most general."""
    name = context.name
    notes: list[str] = []
    kinds: list[str] = []
    extra: dict = {}
    mask = cmp.usable & np.isfinite(cmp.answer)
    a, e = cmp.answer[mask], cmp.expected[mask]

    # The units come first: a wrong unit explains every other symptom (skipped where units are unknown).
    if units_known(answer) and units_known(expected):
        answer_unit = unit_of(answer)
        extra["units"] = {"answer": answer_unit, "expected": context.unit}
        if answer_unit is None:
            kinds.append("units")
            notes.append(f"Your answer has inconsistent units: {dimension_problem(answer)}.")
        elif expected != 0 and answer != 0 and context.unit is not None and answer_unit != context.unit:
            kinds.append("units")
            notes.append(f"Your answer is in {answer_unit}, but {name} is in {context.unit}.")

    if context.printed is not None and compare(answer, context.printed).equal:
        kinds.insert(0, "printed_solution")
        notes.insert(
            0, f"This is the printed solution's {name}, which the derivation corrects. {context.explanation}"
        )
        return Diagnosis(kinds, " ".join(notes), extra)

    for other, (meaning, other_expr) in context.others.items():
        if other_expr != 0 and compare(answer, other_expr).equal:
            kinds.insert(0, "other_quantity")
            notes.insert(0, f"This is the expression of {other} ({meaning}), not of {name}.")
            return Diagnosis(kinds, " ".join(notes), extra)

    if answer == 0:
        kinds.insert(0, "zero")
        notes.insert(0, f"Your answer is 0, but {name} is not zero.")
        return Diagnosis(kinds, " ".join(notes), extra)

    if expected == 0:
        depends = _depends_on(answer, cmp)
        kinds.insert(0, "not_zero")
        tail = f" (it depends on {_names(depends)})" if depends else f" (it is the constant {_real(a[0])})"
        notes.insert(0, f"{name} is identically 0; your answer is not{tail}.")
        return Diagnosis(kinds, " ".join(notes), extra)

    if a.size == 0:
        kinds.append("undefined")
        notes.append(
            "Your answer cannot be evaluated where the right one is defined (undefined, or too large for floating point)."
        )
        return Diagnosis(kinds, " ".join(notes), extra)

    if close(a, -e).all():
        kinds.insert(0, "sign")
        notes.insert(0, "Off by sign: your answer is the negative of the right one.")
        return Diagnosis(kinds, " ".join(notes), extra)

    ratio = _constant_ratio(a, e)
    if ratio is not None:
        kinds.insert(0, "factor")
        notes.insert(0, f"Off by a constant factor: your answer is {ratio} times the right one.")
        extra["factor"] = ratio
        return Diagnosis(kinds, " ".join(notes), extra)

    term_note = _term_mistake(answer, expected, cmp, kinds, extra)
    if term_note:
        notes.insert(0, term_note)
        return Diagnosis(kinds, " ".join(notes), extra)

    difference = expected - answer
    depends = _depends_on(difference, cmp)
    extra["difference_depends_on"] = depends
    factor_vars = _variable_factor(answer, expected, cmp)
    if factor_vars:
        kinds.insert(0, "factor")
        notes.insert(0, f"Off by a factor that depends only on {_names(factor_vars)}.")
        return Diagnosis(kinds, " ".join(notes), extra)

    if close(a, e, rtol=1e-3).all():
        kinds.insert(0, "rounding")
        notes.insert(0, rounding_text())
        return Diagnosis(kinds, " ".join(notes), extra)

    kinds.insert(0, "wrong")
    sentence = "Not equivalent: your answer differs from the right one"
    sentence += f" by an expression that depends on {_names(depends)}." if depends else "."
    yours = set(_depends_on(answer, cmp))
    right = {s.name for s in expected.free_symbols}
    if yours - right:
        sentence += f" {name} does not depend on {_names(sorted(yours - right))}, yours does."
    if right - yours:
        sentence += f" {name} depends on {_names(sorted(right - yours))}, yours does not."
    notes.insert(0, sentence)
    return Diagnosis(kinds, " ".join(notes), extra)


def _term_mistake(
    answer: sp.Basic, expected: sp.Basic, cmp: Comparison, kinds: list[str], extra: dict
) -> str:
    """Missing terms, extra terms, or one term with a wrong coefficient; '' if none fits."""
    n = cmp.answer.size
    mask = cmp.usable & np.isfinite(cmp.answer)
    missing = (cmp.expected - cmp.answer)[mask]  # what the answer lacks

    right_terms = sp.Add.make_args(sp.expand(expected))
    found = _subset_matching(right_terms, missing, cmp.values, n, mask, proper=True)
    if found:
        depends = _names_of(found)
        kinds.insert(0, "missing_term")
        extra["term_depends_on"] = depends
        many = "terms are" if len(found) > 1 else "term is"
        return f"Incomplete: {len(found)} {many} missing, depending on {_names(depends)}."

    answer_terms = sp.Add.make_args(_expand_if_small(answer))
    found = _subset_matching(answer_terms, -missing, cmp.values, n, mask, proper=True)
    if found:
        depends = _names_of(found)
        kinds.insert(0, "extra_term")
        extra["term_depends_on"] = depends
        many = "terms" if len(found) > 1 else "term"
        return f"Your answer has {len(found)} extra {many}, depending on {_names(depends)}."

    if len(right_terms) > 1:
        for term in right_terms:
            values = evaluate(term, cmp.values, n)[mask]
            lam = _constant_ratio(missing, values, raw=True)
            if lam is not None and not close(np.array([lam]), np.array([0.0])).all():
                depends = _names_of([term])
                kinds.insert(0, "term_coefficient")
                extra["term_depends_on"] = depends
                yours = 1 - lam
                if abs(yours + 1) < 1e-9:
                    how = "has the wrong sign"
                else:
                    how = f"is {_recognize(complex(yours)) or f'{yours.real:.4g}'} times what it should be"
                return f"Almost: the term depending on {_names(depends)} {how}."
    return ""


def _subset_matching(
    terms: tuple[sp.Basic, ...],
    target: np.ndarray,
    values: dict,
    n: int,
    mask: np.ndarray,
    proper: bool = False,
) -> list[sp.Basic]:
    """The smallest subset of terms (proper if asked) whose sum equals the target everywhere, or []."""
    if len(terms) < 1 or len(terms) > 3 * MAX_TERMS_FOR_SUBSETS:
        return []
    table = [evaluate(t, values, n)[mask] for t in terms]
    largest = len(terms) if len(terms) <= MAX_TERMS_FOR_SUBSETS else 2
    if proper:
        largest = min(largest, len(terms) - 1)
    for size in range(1, largest + 1):
        for combo in combinations(range(len(terms)), size):
            if close(sum(table[i] for i in combo), target).all():
                return [terms[i] for i in combo]
    return []


def _expand_if_small(expr: sp.Basic) -> sp.Basic:
    """expand(expr) if the estimated number of terms is small, else expr unchanged."""
    return sp.expand(expr) if _term_estimate(expr) <= MAX_EXPANDED_TERMS else expr


def _term_estimate(expr: sp.Basic) -> int:
    """An upper bound of the number of terms expand() would produce."""
    if expr.is_Add:
        return sum(_term_estimate(arg) for arg in expr.args)
    if expr.is_Mul:
        total = 1
        for arg in expr.args:
            total *= _term_estimate(arg)
            if total > MAX_EXPANDED_TERMS:
                return total
        return total
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        inner = _term_estimate(expr.base)
        return inner ** int(expr.exp) if inner > 1 else 1
    return 1


def _constant_ratio(x: np.ndarray, y: np.ndarray, raw: bool = False):
    """x / y if it is the same real constant at every point (as text, or as a number if raw)."""
    with np.errstate(all="ignore"):
        keep = np.abs(y) > 1e-9 * max(1.0, float(np.abs(y).max(initial=0.0)))
        if keep.sum() < 3:
            return None
        r = x[keep] / y[keep]
    if not np.isfinite(r).all():
        return None
    r0 = complex(np.median(r.real) + 1j * np.median(r.imag))
    if abs(r0) < 1e-9:  # "0 times the right one" is not a factor: the answer vanished
        return None
    if not close(r, np.full_like(r, r0)).all() or not close(x, r0 * y).all():
        return None
    if raw:
        return r0
    return _recognize(r0) or f"{r0.real:.6g}"


def _recognize(r: complex) -> str | None:
    """A real number as a small fraction times a power of pi ('3/2', '2*pi', '1/pi^2'), or None."""
    if abs(r.imag) > 1e-9 * max(1.0, abs(r.real)):
        return None
    x = r.real
    for power in (0, 1, -1, 2, -2):
        candidate = x / np.pi**power
        fraction = Fraction(candidate).limit_denominator(24)
        if fraction != 0 and abs(float(fraction) - candidate) <= 1e-9 * max(1.0, abs(candidate)):
            number = str(fraction)
            if power == 0:
                return number
            pi = "pi" if abs(power) == 1 else f"pi^{abs(power)}"
            if power > 0:
                return pi if fraction == 1 else f"-{pi}" if fraction == -1 else f"{number}*{pi}"
            return (
                f"{fraction.numerator}/({fraction.denominator}*{pi})"
                if fraction.denominator != 1
                else f"{fraction.numerator}/{pi}"
            )
    return None


def _variable_factor(answer: sp.Basic, expected: sp.Basic, cmp: Comparison) -> list[str]:
    """The variables of answer/expected when that ratio depends on at most two of them, else []."""
    if expected == 0:
        return []
    ratio = answer / expected
    depends = _depends_on(ratio, cmp)
    return depends if 0 < len(depends) <= 2 else []


def _depends_on(expr: sp.Basic, cmp: Comparison) -> list[str]:
    """The symbols expr varies with, found by redrawing one symbol at a time at the same points."""
    n = cmp.answer.size
    base = evaluate(expr, cmp.values, n)
    rng = np.random.default_rng(7)
    found = []
    for sym in sorted(expr.free_symbols, key=lambda v: v.name):
        moved = dict(cmp.values)
        moved[sym] = cmp.values[sym] * rng.uniform(0.6, 1.4, n) + rng.uniform(0.05, 0.3, n)
        again = evaluate(expr, moved, n)
        both = np.isfinite(base) & np.isfinite(again)
        if both.any() and not close(base[both], again[both]).all():
            found.append(sym.name)
    return found


def _real(value: complex) -> str:
    """A value for a sentence: '2.5' or '(1+2j)'."""
    return f"{value.real:.6g}" if abs(value.imag) < 1e-12 else f"{value:.6g}"


def _names_of(terms: list[sp.Basic]) -> list[str]:
    """The sorted names of the symbols in some terms."""
    return sorted({sym.name for term in terms for sym in term.free_symbols})


def _names(names: list[str]) -> str:
    """'q2', 'q2 and m2', 'q2, dq1 and m2'; 'no symbol (a constant)' for none."""
    if not names:
        return "no symbol (a constant)"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
