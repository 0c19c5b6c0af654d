"""parse(text, names) with another robot's vocabulary, judged end to end (the lead's DH generalization)."""

import pytest
import sympy as sp

from app.check.feedback import Context
from app.check.judge import judge
from app.check.vocabulary import parse
from app.grammar.parser import AnswerSyntaxError

# A 4-joint robot's names, none of them in the exam's vocabulary (app.check.vocabulary.SYMBOLS).
q3, dq4, ddq6 = sp.symbols("q3 dq4 ddq6", real=True)
l3, m4, dc3, I2x = sp.symbols("l3 m4 dc3 I2", positive=True)
NAMES = {"q3": q3, "dq4": dq4, "ddq6": ddq6, "l3": l3, "m4": m4, "dc3": dc3, "I2": I2x}
KINETIC = (I2x + m4 * (l3**2 + dc3**2 + 2 * l3 * dc3 * sp.cos(q3))) * dq4**2 / 2
CONTEXT = Context(name="T4", meaning="kinetic energy of link 4", unit=None)


def test_a_custom_vocabulary_replaces_the_exam_symbols() -> None:
    assert parse("m4*dc3^2*dq4", NAMES) == m4 * dc3**2 * dq4
    assert parse("dc3", NAMES) == dc3  # a name, never d*c3
    assert parse("sin(q3)*pi", NAMES) == sp.sin(q3) * sp.pi  # functions and pi stay
    with pytest.raises(AnswerSyntaxError) as info:
        parse("m2*q2", NAMES)  # the exam's symbols are not in this vocabulary
    assert info.value.rule == "unknown_name" and info.value.column == 1
    assert set(info.value.allowed) >= set(NAMES) | {"pi", "sin", "sqrt"}
    assert "q1" not in info.value.allowed and "s1" not in info.value.allowed
    for name in NAMES:
        assert name in info.value.message


def test_a_vocabulary_cannot_shadow_functions_or_hold_non_names() -> None:
    for bad in ("sin", "pi", "2x", "a b", ""):
        with pytest.raises(ValueError, match="cannot be a name of the vocabulary"):
            parse("1", {bad: sp.Symbol("x")})


def test_answers_about_another_robot_are_judged_without_units() -> None:
    right = judge(parse("dq4^2*(I2 + m4*(l3^2 + dc3^2 + 2*l3*dc3*cos(q3)))/2", NAMES), KINETIC, CONTEXT)
    assert right["correct"] and right["decided_by"] == "symbolic"
    doubled = judge(parse("dq4^2*(I2 + m4*(l3^2 + dc3^2 + 2*l3*dc3*cos(q3)))", NAMES), KINETIC, CONTEXT)
    assert not doubled["correct"] and doubled["mistakes"] == ["factor"] and doubled["factor"] == "2"
    assert "units" not in doubled  # units unknown: skipped, not "inconsistent"
    missing = judge(parse("dq4^2*(I2 + m4*(l3^2 + dc3^2))/2", NAMES), KINETIC, CONTEXT)
    assert missing["mistakes"] == ["missing_term"]
    assert missing["term_depends_on"] == ["dc3", "dq4", "l3", "m4", "q3"]
