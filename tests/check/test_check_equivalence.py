"""Equivalence in the spirit of STACK's AlgEquiv answer-test rows, and the probe across branch cuts.

Each pair is judged in both directions against the exam's real domain (real q, xE, yE of
either sign; positive parameters): "correct" must hold exactly when the two are equal at
every point of that domain, with sympy's principal branches for roots, logarithms and atan.
"""

from itertools import permutations

import pytest
import sympy as sp

from app.check import parse
from app.check.feedback import Context
from app.check.judge import judge
from tests import exam_symbols as s

CONTEXT = Context(name="X", meaning="the expected expression", unit=None)

EQUAL = [
    ("q1 + q2", "q2 + q1"),
    ("2*q1", "q1 + q1"),
    ("(q1 + q2)^2", "q1^2 + 2*q1*q2 + q2^2"),
    ("(q1 - q2)*(q1 + q2)", "q1^2 - q2^2"),
    ("(q1^3 - 1)/(q1 - 1)", "q1^2 + q1 + 1"),
    ("(a + b)/(a*b)", "1/a + 1/b"),
    ("1/(1/a + 1/b)", "a*b/(a + b)"),
    ("sin(q1)^2 + cos(q1)^2", "1"),
    ("2*sin(q1)*cos(q1)", "sin(2*q1)"),
    ("cos(2*q1)", "1 - 2*sin(q1)^2"),
    ("cos(q1)^4 - sin(q1)^4", "cos(2q1)"),
    ("sin(q1 + q2)", "sin(q1)cos(q2) + cos(q1)sin(q2)"),
    ("tan(q1)", "sin(q1)/cos(q1)"),
    ("sec(q1)", "1/cos(q1)"),
    ("csc(q1)", "1/sin(q1)"),
    ("cot(q1)", "cos(q1)/sin(q1)"),
    ("csc(q1)^2 - cot(q1)^2", "1"),
    ("sin(-q1)", "-sin(q1)"),
    ("cos(pi - q1)", "-cos(q1)"),
    ("sin(q1 + pi/2)", "cos(q1)"),
    ("cosh(q2)^2 - sinh(q2)^2", "1"),
    ("tanh(q2)", "sinh(q2)/cosh(q2)"),
    ("cosh(q2)", "(exp(q2) + exp(-q2))/2"),
    ("exp(q1)*exp(q2)", "exp(q1 + q2)"),
    ("e^q1", "exp(q1)"),
    ("e^(2*ln(a))", "a^2"),
    ("exp(ln(q2))", "q2"),
    ("ln(exp(q2))", "q2"),
    ("ln(a*b)", "ln(a) + ln(b)"),
    ("ln(a^2)", "2*ln(a)"),
    ("ln(a/b)", "ln(a) - ln(b)"),
    ("sqrt(a*b)", "sqrt(a)*sqrt(b)"),
    ("sqrt(a/b)", "sqrt(a)/sqrt(b)"),
    ("sqrt(a^2)", "a"),
    ("sqrt(q2^2)", "abs(q2)"),
    ("sqrt(q2^4)", "q2^2"),
    ("sqrt(xE^2*yE^2)", "abs(xE*yE)"),
    ("abs(q1*q2)", "abs(q1)*abs(q2)"),
    ("abs(-q2)", "abs(q2)"),
    ("abs(q2)^2", "q2^2"),
    ("q2^2/abs(q2)", "abs(q2)"),
    ("sqrt(q2)^2", "q2"),
    ("(a^(1/3))^3", "a"),
    ("a^(1/2)", "sqrt(a)"),
    ("a^b*a^k", "a^(b + k)"),
    ("(a*b)^k", "a^k*b^k"),
    ("sqrt(8)", "2*sqrt(2)"),
    ("2^(1/2)*2^(1/3)", "2^(5/6)"),
    ("1/sqrt(2)", "sqrt(2)/2"),
    ("pi/4", "atan(1)"),
    ("atan2(sin(q1), cos(q1))", "q1"),
    ("atan(q2) + atan(1/q2)", "pi/2*q2/abs(q2)"),
    ("(l2 + q2)^2", "(-l2 - q2)^2"),
    ("q2/q2", "1"),
    ("0.5*m2", "m2/2"),
    ("1e-3*m2", "m2/1000"),
    ("1.25e2", "125"),
    ("3.5", "7/2"),
    ("2q1", "2*q1"),
    ("m2 q2 dq1^2", "dq1*dq1*q2*m2"),
    ("(q1 + 1)(q2 - 1)", "q1*q2 - q1 + q2 - 1"),
    ("xE + Fd/Kd", "(Kd*xE + Fd)/Kd"),
    ("2π", "2*pi"),
    ("q2²", "q2*q2"),
    ("3 − q1", "3 - q1"),
]

DIFFERENT = [
    ("q1 + q2", "q1 - q2"),
    ("(q1 + q2)^2", "q1^2 + q2^2"),
    ("sin(2*q1)", "2*sin(q1)"),
    ("cos(q1)^2", "1 - sin(q1)"),
    ("exp(q1 + q2)", "exp(q1) + exp(q2)"),
    ("tan(q1)", "cot(q1)"),
    ("cosh(q1)", "cos(q1)"),
    ("sin(q1)/q1", "1"),
    ("2q1", "2 + q1"),
    ("1/2*q1", "1/(2*q1)"),
    ("a^b^k", "(a^b)^k"),
    ("-q1^2", "(-q1)^2"),
    ("sqrt(q2^2)", "q2"),
    ("(q2^2)^(1/2)", "-q2"),
    ("abs(q2)", "q2"),
    ("abs(q1*q2)", "q1*abs(q2)"),
    ("sqrt(q2)^2", "abs(q2)"),
    ("sqrt(xE*yE)", "sqrt(xE)*sqrt(yE)"),
    ("sqrt(xE/yE)", "sqrt(xE)/sqrt(yE)"),
    ("1/sqrt(q2)", "sqrt(1/q2)"),
    ("(q2^3)^(1/3)", "q2"),
    ("q2^(2/3)", "(q2^2)^(1/3)"),
    ("ln(q2^2)", "2*ln(q2)"),
    ("ln(xE*yE)", "ln(xE) + ln(yE)"),
    ("ln(xE/yE)", "ln(xE) - ln(yE)"),
    ("atan(q2) + atan(1/q2)", "pi/2"),
    ("atan2(yE, xE)", "atan(yE/xE)"),
    ("-(l2 + q2)", "-sqrt((l2 + q2)^2)"),
    ("sqrt(-q2^2)", "abs(q2)"),
    ("m2/2", "0.5000001*m2"),
    ("m2*q2^2", "m2*q2^2 + 1e-12"),
    ("m2", "m2 + 1e-25"),
    ("m2", "m2*(1 + 1e-60)"),
    ("pi", "3.14159"),
    ("e", "2.71828"),
    ("sqrt(2)", "1.41421356"),
    ("exp(-1000)", "0"),
    ("m2*cos(exp(-100))", "m2"),
    ("m2*tanh(100)", "m2"),
    ("m2 + exp(-10^30*q2^2)", "m2"),
]


def verdict(answer: str, expected: str) -> dict:
    return judge(parse(answer), parse(expected), CONTEXT)


def test_the_table_has_at_least_a_hundred_pairs() -> None:
    assert len(EQUAL) + len(DIFFERENT) >= 100


@pytest.mark.parametrize(("left", "right"), EQUAL)
def test_equal_pairs_are_correct_both_ways(left: str, right: str) -> None:
    for answer, expected in ((left, right), (right, left)):
        v = verdict(answer, expected)
        assert v["correct"], (answer, expected, v["feedback"])
        assert v["decided_by"] in ("symbolic", "numeric")


@pytest.mark.parametrize(("left", "right"), DIFFERENT)
def test_different_pairs_are_not_correct_both_ways(left: str, right: str) -> None:
    for answer, expected in ((left, right), (right, left)):
        v = verdict(answer, expected)
        assert not v["correct"], (answer, expected, v)


# --- the branch-cut probe: sqrt(u/v) vs sqrt(u)/sqrt(v), sqrt(u/v)*sqrt(v/u) vs 1, 1/sqrt(u) vs sqrt(1/u)

REAL = [sym for sym in s.BY_NAME.values() if not sym.is_nonnegative]
FORMS = [
    (lambda u, v: sp.sqrt(u / v), lambda u, v: sp.sqrt(u) / sp.sqrt(v)),
    (lambda u, v: sp.sqrt(u / v) * sp.sqrt(v / u), lambda _u, _v: sp.Integer(1)),
    (lambda u, v: v / sp.sqrt(u), lambda u, v: v * sp.sqrt(1 / u)),
]


def test_the_branch_probe_accepts_none_of_its_168_pairs() -> None:
    """Each pair is equal only where its square roots take real values: rejected, saying where."""
    assert len(REAL) == 8  # q1 q2 dq1 dq2 ddq1 ddq2 xE yE
    pairs = [(f(u, v), g(u, v)) for f, g in FORMS for u, v in permutations(REAL, 2)]
    assert len(pairs) == 168
    accepted, misnamed = [], []
    for answer, expected in pairs:
        v = judge(answer, expected, CONTEXT)
        if v["correct"]:
            accepted.append(answer)
        if v["mistakes"] != ["domain"] or "only on part of the domain" not in v["feedback"]:
            misnamed.append((answer, v["feedback"]))
    assert accepted == []
    assert misnamed == []


def test_the_issue_false_accept_is_rejected_with_where_it_differs() -> None:
    from app.check import context
    from app.quantities import quantities

    v = judge(parse("(-l2-q2)*sqrt(xE/yE)*sqrt(yE)/sqrt(xE)"), quantities()["detJ"].expr, context("detJ"))
    assert not v["correct"] and v["mistakes"] == ["domain"]
    assert "where xE > 0 and yE < 0 it has the opposite sign" in v["feedback_ascii"]
    example = v["checks"]["numeric"]["counterexample"]
    assert example["at"]["xE"] > 0 > example["at"]["yE"]
    assert example["answer"] == pytest.approx(-example["expected"])
