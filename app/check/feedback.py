"""Feedback that teaches: what kind of mistake a wrong answer makes.

Every diagnosis is numeric over the judge's random points (cheap and bounded) and names
a kind the page can show: the printed solution's mistaken form, the formula of another
quantity, wrong units, a wrong sign, a constant or variable factor, missing or extra
terms (and the variables they depend on), a wrong coefficient on one term, rounding.
"""

import re
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import combinations

import numpy as np
import sympy as sp

from app.check.sampling import Comparison, close, compare, evaluate
from app.check.vocabulary import DIMENSIONS
from app.grammar.dimensions import Table, dimension_problem, unit_of, units_known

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
    dimensions: Table | None = None  # the symbols' units (None: the exam's robot)


@dataclass
class Diagnosis:
    """The kinds of mistake found, the sentence for the student, and data for the page."""

    kinds: list[str]
    text: str
    extra: dict


# How the page shows names that ASCII spells out (q̇1 for dq1, T* for T_star).
DISPLAY_WORDS = {
    "pi": "π",
    "sqrt": "√",
    "tau1": "τ1",
    "tau2": "τ2",
    "tau_max1": "τmax1",
    "detJ": "det J",
    "x_eq": "x̄",
    "y_eq": "ȳ",
}
SUPERSCRIPT_DIGITS = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


def display_name(word: str) -> str:
    """One name as the page shows it: dq1 -> q̇1, ddq2 -> q̈2, T_star -> T*, pi -> π."""
    if word in DISPLAY_WORDS:
        return DISPLAY_WORDS[word]
    if word.endswith("_star"):
        return display_name(word[: -len("_star")]) + "*"
    derivative = re.fullmatch(r"(d{1,2})q(\d+)", word)
    if derivative:
        mark = "\u0307" if len(derivative.group(1)) == 1 else "\u0308"
        return f"q{mark}{derivative.group(2)}"
    return word


FACTOR_NOTE = "Off by a constant factor: your answer is {ratio} times the right one."
# Where a grade counts, the ratio would hand over the answer (divide by it): the kind of mistake only.
GRADED_FACTOR_NOTE = (
    "Off by a constant factor: the form of your answer is right, a constant coefficient in it is not "
    "(a missing 1/2, a length or a mass too many or too few)."
)
_FACTOR = re.escape(FACTOR_NOTE).replace(re.escape("{ratio}"), ".+?")  # a pattern re caches


def without_ratio(text: str) -> str:
    """A feedback sentence with the factor's value replaced by the kind of mistake (for grading)."""
    return re.sub(_FACTOR, lambda _: GRADED_FACTOR_NOTE, text)


def display(text: str) -> str:
    """A feedback sentence with symbols as the page shows them (q̇1, T*, π, x², a·b).

    Text between backticks is what to type: it stays ASCII (the backticks are dropped).
    """
    parts = text.split("`")
    for i in range(0, len(parts), 2):
        part = parts[i].replace("**", "^").replace("*", "·")
        part = re.sub(r"[A-Za-z_][A-Za-z0-9_]*", lambda m: display_name(m.group()), part)
        parts[i] = re.sub(r"\^(-?[0-9]+)", lambda m: m.group(1).translate(SUPERSCRIPT_DIGITS), part)
    return "".join(parts)


def ascii_text(text: str) -> str:
    """A feedback sentence in plain ASCII, for scripts (the backticks dropped)."""
    return text.replace("`", "")


def correct_text(context: Context, symbolic: bool) -> str:
    """The sentence for a right answer, saying how it was established."""
    how = (
        "the difference simplifies to 0 and both agree at every random point of the domain"
        if symbolic
        else "both agree at every random point of the domain (the symbolic simplification did not "
        "finish within its budget)"
    )
    return f"Correct: your answer equals the derived {context.name} ({context.meaning}); {how}."


def unconfirmed_text() -> str:
    """The sentence for an answer the numbers cannot tell apart, yet cannot prove equal either."""
    return (
        "Not confirmed: your answer agrees with the right one at every random point to every digit "
        "computed, but it holds a number or term so much smaller or larger than the rest that a "
        "difference could hide below that precision, and the symbolic simplification did not prove "
        "them equal. Simplify your answer (drop negligible terms, use exact numbers) and try again."
    )


def rounding_text() -> str:
    """The sentence for an answer that is right up to a rounded number."""
    return (
        "Almost: your answer agrees to many digits but is not exact, as if a number were rounded. "
        "Type exact numbers (`1/3`, `pi`, `sqrt(2)`) instead of decimals."
    )


def diagnose(answer: sp.Basic, expected: sp.Basic, cmp: Comparison, context: Context) -> Diagnosis:
    """Name the mistake in a wrong answer, from the most specific explanation to the most general."""
    name = context.name
    notes: list[str] = []
    kinds: list[str] = []
    extra: dict = {}
    mask = cmp.usable & np.isfinite(cmp.answer)
    a, e = cmp.answer[mask], cmp.expected[mask]

    if expected != 0 and a.size and a.size == int(cmp.usable.sum()) and close(a, e, rtol=1e-6).all():
        # Right to six digits everywhere, exactly nowhere: a rounded number (its units follow from that).
        return Diagnosis(["rounding"], _rounded_constants_text(answer, expected) or rounding_text(), extra)

    # The units come first: a wrong unit explains every other symptom (skipped where units are unknown).
    table = DIMENSIONS if context.dimensions is None else context.dimensions
    if units_known(answer, table) and units_known(expected, table):
        answer_unit = unit_of(answer, table)
        extra["units"] = {"answer": answer_unit, "expected": context.unit}
        if answer_unit is None:
            kinds.append("units")
            notes.append(f"Your answer has inconsistent units: {dimension_problem(answer, table)}.")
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
        tail = (
            f" (it depends on {_names(depends)})"
            if depends
            else f" (it is a nonzero constant, about {_real(a[0])})"
        )
        notes.insert(0, f"{name} is identically 0; your answer is not{tail}.")
        return Diagnosis(kinds, " ".join(notes), extra)

    if a.size == 0:
        kinds.append("undefined")
        notes.append(
            "Your answer cannot be evaluated where the right one is defined (undefined, or too large for floating point)."
        )
        return Diagnosis(kinds, " ".join(notes), extra)

    partial = _partial_domain(answer, expected, cmp, context)
    if partial:
        kinds.insert(0, "domain")
        notes.insert(0, partial)
        return Diagnosis(kinds, " ".join(notes), extra)

    rounded = _rounded_constants_text(answer, expected)
    if rounded:
        return Diagnosis(["rounding"], rounded, extra)

    if close(a, -e).all():
        kinds.insert(0, "sign")
        notes.insert(0, "Off by sign: your answer is the negative of the right one.")
        return Diagnosis(kinds, " ".join(notes), extra)

    ratio = _constant_ratio(a, e)
    if ratio is not None:
        kinds.insert(0, "factor")
        notes.insert(0, FACTOR_NOTE.format(ratio=ratio))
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
            if close(np.add.reduce([table[i] for i in combo]), target).all():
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
    return _recognize(r0) or f"{r0.real:.10g}"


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
    """A value for a sentence: '2.5', '1e-30' or '(1+2j)'."""
    return f"{value.real:.6g}" if abs(value.imag) < 1e-12 * max(1.0, abs(value.real)) else f"{value:.4g}"


def _names_of(terms: list[sp.Basic]) -> list[str]:
    """The sorted names of the symbols in some terms."""
    return sorted({sym.name for term in terms for sym in term.free_symbols})


def _names(names: list[str]) -> str:
    """'q2', 'q2 and m2', 'q2, dq1 and m2'; 'no symbol (a constant)' for none."""
    if not names:
        return "no symbol (a constant)"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


# --- equal only on part of the domain (branch cuts, |x|, roots of negative numbers) -------------


def _partial_domain(answer: sp.Basic, expected: sp.Basic, cmp: Comparison, context: Context) -> str:
    """Where the answer equals the right one and where not, if it does on part of the domain; else ''."""
    agree = cmp.usable & cmp.agree
    differ = cmp.usable & ~cmp.agree
    if agree.sum() < 2 or not differ.any():
        return ""
    where = _region(answer, expected, cmp, differ)
    a, e = cmp.answer[differ], cmp.expected[differ]
    if not np.isfinite(a).any():
        what = "it is undefined"
    elif np.isfinite(a).all() and close(a, -e).all():
        what = "it has the opposite sign"
    elif (
        np.isfinite(a).all()
        and (np.abs(a.imag) > 1e-12 * np.maximum(1, np.abs(a))).any()
        and (np.abs(e.imag) <= 1e-12 * np.maximum(1, np.abs(e))).all()
    ):
        what = "it is a complex number"
    else:
        what = "it differs"
    index = int(np.flatnonzero(differ)[0])
    at = ", ".join(
        f"{sym.name} = {float(vals[index]):.4g}"
        for sym, vals in sorted(cmp.values.items(), key=lambda kv: kv[0].name)
    )
    sentence = (
        f"Equal only on part of the domain: your answer equals {context.name} at {int(agree.sum())} of "
        f"{int(cmp.usable.sum())} random points, but where {where or 'the other points lie'} {what} "
        f"(e.g. at {at}: yours is {_real(cmp.answer[index]) if np.isfinite(cmp.answer[index]) else 'undefined'}, "
        f"{context.name} is {_real(cmp.expected[index])})."
    )
    if answer.has(sp.Abs) or expected.has(sp.Abs):
        sentence += " Note that sqrt(x^2) is |x|, which is -x where x < 0."
    if any(p.exp.is_Rational and not p.exp.is_Integer for p in answer.atoms(sp.Pow)):
        sentence += (
            " Roots of quantities that can be negative take the principal value: sqrt(u/v) is not "
            "sqrt(u)/sqrt(v) when v < 0, and 1/sqrt(u) is not sqrt(1/u) when u < 0."
        )
    return sentence


def _region(answer: sp.Basic, expected: sp.Basic, cmp: Comparison, differ: np.ndarray) -> str:
    """A condition on signs ('xE > 0 and yE < 0', 'l2 + q2 < 0') true exactly where they differ, or ''."""
    n = cmp.answer.size
    usable = cmp.usable
    conditions: list[tuple[str, np.ndarray]] = []
    for candidate in _sign_candidates(answer, expected):
        values = evaluate(candidate, cmp.values, n)
        if not np.isfinite(values[usable]).all() or (np.abs(values[usable].imag) > 0).any():
            continue
        text = sp.sstr(candidate)
        conditions.append((f"{text} < 0", values.real < 0))
        conditions.append((f"{text} > 0", values.real > 0))
    target = differ[usable]
    for text, mask in conditions:
        if (mask[usable] == target).all():
            return text
    for (text1, mask1), (text2, mask2) in combinations(conditions, 2):
        if ((mask1 & mask2)[usable] == target).all():
            return f"{text1} and {text2}"
    return ""


def _sign_candidates(answer: sp.Basic, expected: sp.Basic) -> list[sp.Basic]:
    """Quantities whose sign can decide a branch: real symbols, radicands, |.| and log arguments."""
    found: list[sp.Basic] = []
    for expr in (answer, expected):
        for sym in sorted(expr.free_symbols, key=lambda v: v.name):
            if not sym.is_nonnegative and sym not in found:
                found.append(sym)
        for node in sp.preorder_traversal(expr):
            inner = None
            if node.is_Pow and node.exp.is_Rational and not node.exp.is_Integer:
                inner = node.base
            elif node.func in (sp.Abs, sp.log) and node.args:
                inner = node.args[0]
            if inner is not None and inner.free_symbols and inner not in found:
                found.append(inner)
    return found[:12]


# --- a rounded constant (3.14 for pi) ------------------------------------------------------------

_EXACT_CONSTANTS = [sp.pi, sp.E, sp.sqrt(2), sp.sqrt(3)]


def _rounded_constants(answer: sp.Basic, expected: sp.Basic) -> list[tuple[str, str]]:
    """The decimals of the answer that stand for pi, e, sqrt(2), ... if putting them back makes it right."""
    exacts = [c for c in _EXACT_CONSTANTS if expected.has(c) or c is sp.pi]
    replacement: dict[sp.Basic, sp.Basic] = {}
    for number in _typed_decimals(answer):
        for constant in exacts:
            best = _as_multiple(float(number), constant)
            if best is not None:
                replacement[number] = best
                break
    if not replacement:
        return []
    if not compare(answer.xreplace(replacement), expected).equal:
        return []
    return [
        (f"{float(n):.10g}", sp.sstr(exact).replace("**", "^"))
        for n, exact in sorted(replacement.items(), key=lambda kv: float(kv[0]))
    ]


def _rounded_constants_text(answer: sp.Basic, expected: sp.Basic) -> str:
    """'A constant was rounded: ... 3.14 for pi ...' if that explains the answer, else ''."""
    rounded = _rounded_constants(answer, expected)
    if not rounded:
        return ""
    shown = ", ".join(f"{number} for {exact}" for number, exact in rounded)
    return (
        f"A constant was rounded: your answer has {shown}. Type the exact constant "
        "(`pi`, `e`, `sqrt(2)`); with it, your answer would be right."
    )


def _typed_decimals(expr: sp.Basic) -> set[sp.Rational]:
    """The numbers of an expression that look typed as decimals (3.14, 1.571), outside exponents."""
    exponents = {p.exp for p in expr.atoms(sp.Pow)}
    found = set()
    for number in expr.atoms(sp.Rational):
        q = int(number.q)
        while q % 2 == 0 or q % 5 == 0:
            q //= 2 if q % 2 == 0 else 5
        if q == 1 and number.q > 5 and number not in exponents and abs(number) >= 0.05:
            found.add(number)
    return found


def _as_multiple(x: float, constant: sp.Basic) -> sp.Basic | None:
    """The simplest p/q * constant^k (|p|, q <= 12, k = +-1, +-2) within 1% of x, or None."""
    best = None
    for k in (1, 2, -1, -2):
        ratio = x / float(constant) ** k
        fraction = Fraction(ratio).limit_denominator(12)
        error = abs(float(fraction) - ratio) / abs(float(fraction)) if fraction else 1.0
        score = (fraction.denominator, abs(k), error)
        if error <= 0.01 and abs(fraction.numerator) <= 12 and (best is None or score < best[0]):
            best = (score, sp.Rational(fraction.numerator, fraction.denominator) * constant**k)
    return best[1] if best else None
