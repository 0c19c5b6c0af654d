"""Feedback that does not mislead, and symbols shown as the page shows them."""

import re
from fractions import Fraction

import pytest

from app.check import context, parse
from app.check.feedback import display, display_name
from app.check.judge import judge
from app.grammar.dimensions import unit
from app.grammar.parser import AnswerSyntaxError
from app.quantities import quantities

QUANTITIES = quantities()
T_STAR_INSIDE = "sqrt(b*(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))/tau_max1)"


def verdict(name: str, answer: str) -> dict:
    return judge(parse(answer), QUANTITIES[name].expr, context(name))


@pytest.mark.parametrize(
    ("name", "answer", "says"),
    [
        ("T_star", f"3.14*{T_STAR_INSIDE}", "3.14 for pi"),
        ("T_star", f"3.1416*{T_STAR_INSIDE}", "3.1416 for pi"),
        ("T_star", f"3.14159*{T_STAR_INSIDE}", "3.14159 for pi"),
        ("tau1", "(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))*b*3.14^2/T^2*cos(3.14*t/T)", "9.8596 for pi^2"),
        ("tau1", "(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))*b*9.87/T^2*cos(pi*t/T)", "9.87 for pi^2"),
    ],
)
def test_a_rounded_pi_is_named(name: str, answer: str, says: str) -> None:
    v = verdict(name, answer)
    assert not v["correct"] and v["mistakes"] == ["rounding"]
    assert "A constant was rounded" in v["feedback_ascii"] and says in v["feedback_ascii"]
    assert "factor" not in v["feedback_ascii"]
    assert "`" not in v["feedback"] and "`pi`" not in v["feedback_ascii"]


def test_a_wrong_decimal_is_not_called_a_rounded_pi() -> None:
    v = verdict("T_star", f"2.5*{T_STAR_INSIDE}")
    assert "rounded" not in v["feedback_ascii"] and v["mistakes"][0] == "factor"


def test_zero_to_a_symbolic_power_is_refused_with_what_to_type() -> None:
    for answer in ("0^q2", "(q1 - q1)^q2", "0^(dq1)"):
        with pytest.raises(AnswerSyntaxError) as info:
            parse(answer)
        assert info.value.rule == "zero_power" and "type 0" in info.value.message


def test_a_sign_that_holds_on_part_of_the_domain_is_named_with_where() -> None:
    v = verdict("detJ", "-sqrt((l2+q2)^2)")
    assert v["mistakes"] == ["domain"]
    text = v["feedback_ascii"]
    assert "where l2 + q2 < 0 it has the opposite sign" in text and "sqrt(x^2) is |x|" in text
    assert "depends only on" not in text


def test_a_nonzero_constant_for_a_zero_quantity_says_so_without_contradiction() -> None:
    v = verdict("Y21", "1e-30")
    assert v["mistakes"][0] == "not_zero"
    assert "constant 0" not in v["feedback_ascii"] and "1e-30" in v["feedback_ascii"]


def test_a_factor_close_to_one_is_not_printed_as_one() -> None:
    v = verdict("M22", "1.0001*m2")
    assert v["mistakes"][0] in ("factor", "rounding")
    assert not re.search(r"\b1 times", v["feedback_ascii"]), v["feedback_ascii"]


def test_units_read_one_way() -> None:
    assert unit((Fraction(-1, 2), Fraction(-1), Fraction(2))) == "s^2/(kg^(1/2) m)"
    assert unit((Fraction(1), Fraction(2), Fraction(-2))) == "kg m^2/s^2"
    assert unit((Fraction(-1), Fraction(0), Fraction(-1))) == "1/(kg s)"
    v = verdict("T_star", "pi*sqrt(b/tau_max1)")
    assert v["units"] == {"answer": "s/(kg^(1/2) m)", "expected": "s"}


@pytest.mark.parametrize(
    ("ascii_name", "shown"),
    [
        ("T_star", "T*"),
        ("dq1_star", "q̇1*"),
        ("dq2", "q̇2"),
        ("ddq1", "q̈1"),
        ("tau_max1", "τmax1"),
        ("pi", "π"),
    ],
)
def test_names_are_shown_as_on_the_page(ascii_name: str, shown: str) -> None:
    assert display_name(ascii_name) == shown


def test_feedback_shows_symbols_and_keeps_ascii_for_scripts() -> None:
    right = verdict("T_star", f"pi*{T_STAR_INSIDE}")
    assert right["correct"] and "T*" in right["feedback"] and "T_star" not in right["feedback"]
    assert "T_star" in right["feedback_ascii"]
    star = verdict("dq1_star", "c/(I1 + m1*dc1^2 + I2 + m2*(l1^2 + q2^2))")
    assert "q̇1*" in star["feedback"] and "dq1_star" in star["feedback_ascii"]
    assert display("2*pi^2 and `pi`") == "2·π² and pi"  # what to type stays ASCII
