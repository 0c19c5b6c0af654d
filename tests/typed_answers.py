"""A corpus of answers as students type them, per exported question: the statement's decimals, exact
fractions, rearranged, and the classic wrong ones (sign, factor, missing term), with the verdicts due.

A number's sign slip is named as such; a number off by a factor or a missing term is only a wrong
number (any two numbers differ by a factor), so its verdict is the plain "wrong" sentence."""

import re

import sympy as sp

from app.variants import families as fam
from app.variants import variant
from app.variants.diagnosis import OTHER, classic_wrong
from app.variants.grading import NUMERIC_RTOL
from app.variants.maxima import maxima

# One seed per (template, robot family): every family each template draws.
SEEDS = {"ex1": (1, 2, 3), "ex2": (1, 3, 4), "ex3": (1, 2, 3), "ex4": (1, 4, 5, 24), "ex5": (1, 2, 19)}


def typed_with_decimals(template: str, robot: str, name: str, values: dict) -> str:
    """The family's formula with the statement's numbers typed in, as a student writes it (0.53, 9.81)."""
    expr = next(a.expr for a in fam.answers(template, robot) if a.name == name)
    body = maxima(expr)
    for sym_name, value in sorted(values.items(), key=lambda kv: -len(kv[0])):
        shown = format(float(value), "g") if value.is_Rational else maxima(value)
        assert not value.is_Rational or sp.Rational(shown) == value  # the statement's decimal is exact
        body = re.sub(rf"\b{re.escape(sym_name)}\b", f"({shown})", body)
    return body


def wrong_numbers(template: str, robot: str, name: str, values: dict, right: float) -> dict[str, float]:
    """A number's classic mistakes: the family's formula doubled, or without its last term, evaluated with
    the statement's numbers; none that a numeric test could not tell from the right number or its negative."""
    expr = next(a.expr for a in fam.answers(template, robot) if a.name == name)
    numbers = {s: values[s.name] for s in expr.free_symbols}
    out = {}
    for kind, wrong in classic_wrong(expr).items():
        value = float(sp.N(wrong.xreplace(numbers), 17))
        if kind != "sign" and min(abs(value - right), abs(value + right)) > 10 * NUMERIC_RTOL * abs(right):
            out[kind] = value
    return out


def corpus(template: str, seed: int) -> list[tuple[int, str, str, str]]:
    """(input, label, typed Maxima text, expected verdict: 'right' or the mistake's kind)."""
    v = variant(template, seed)
    return corpus_at(template, v.robot, v.values)


def corpus_at(template: str, robot: str, values: dict) -> list[tuple[int, str, str, str]]:
    """The corpus of the family's questions on the numbers `values` (name -> exact value), wherever they
    were drawn: by rplab's seed, or by STACK's rand() in the question itself."""
    rows = []
    for i, a in enumerate(fam.answers(template, robot), start=1):
        expr = a.expr.xreplace({s: values[s.name] for s in a.expr.free_symbols if s.name in values})
        rows.append((i, "decimals", typed_with_decimals(template, robot, a.name, values), "right"))
        if a.variables:
            rows.append((i, "fractions", maxima(expr), "right"))
            rows.append((i, "rearranged", maxima(sp.expand(expr)), "right"))
            for kind, wrong in classic_wrong(expr).items():
                rows.append((i, kind, maxima(wrong), kind))
        else:
            value = float(sp.N(expr, 17))
            rows.append((i, "four digits", f"{value:.4g}", "right"))
            if value != 0:
                rows.append((i, "sign", f"{-value:.6g}", "sign"))
            for kind, wrong in wrong_numbers(template, robot, a.name, values, value).items():
                rows.append((i, kind, f"{wrong:.6g}", OTHER))
    return rows
