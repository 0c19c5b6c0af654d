"""What students type: each form accepted as decided, or refused with the column
and what to type; and the bounds that keep parse() to milliseconds whatever the text (a crowd of hostile answers cannot stall the pool)."""

import pytest
import sympy as sp

from app.check.vocabulary import grammar, parse
from app.grammar.parser import AnswerSyntaxError, plain
from tests import exam_symbols as s

q1, q2, m2, l1, b = s.q1, s.q2, s.m2, s.l1, s.b


@pytest.mark.parametrize(
    ("typed", "expected"),
    [
        # scientific notation, read exactly
        ("1e-4", sp.Rational(1, 10000)),
        ("5.1e-2", sp.Rational(51, 1000)),
        ("3E2", sp.Integer(300)),
        ("2.5e+1*m2", 25 * m2),
        ("2e-1", sp.Rational(1, 5)),  # the e belongs to the number when digits follow
        ("2e", 2 * sp.E),  # ... and is Euler's number otherwise
        ("2exp(q1)", 2 * sp.exp(q1)),
        # implicit multiplication where it reads one way
        ("2q1", 2 * q1),
        ("2(q1+1)", 2 * (q1 + 1)),
        ("(q1+1)(q2-1)", (q1 + 1) * (q2 - 1)),
        ("cos(q1)(q2+1)", sp.cos(q1) * (q2 + 1)),
        ("m2 q2", m2 * q2),
        ("m2(l1+q2)", m2 * (l1 + q2)),
        ("2sin(q1)cos(q1)", 2 * sp.sin(q1) * sp.cos(q1)),
        ("2q1^2", 2 * q1**2),  # a product binds looser than a power
        ("2q1/3", 2 * q1 / 3),
        ("-2q1", -2 * q1),
        ("dc1", s.dc1),  # a name, never d*c1
        ("ddq1", s.ddq1),
        # Unicode from formula editors and PDFs
        ("3\u2212q1", 3 - q1),
        ("3\u2013q1", 3 - q1),
        ("\u03c0", sp.pi),
        ("2\u03c0", 2 * sp.pi),
        ("2\u00d7q1", 2 * q1),
        ("2\u00b7q1", 2 * q1),
        ("2\u22c5q1", 2 * q1),
        ("q1\u00f7q2", q1 / q2),
        ("q2\u00b2", q2**2),
        ("q2\u00b3", q2**3),
        ("q2\u00b9\u2070", q2**10),
        ("q2\u207b\u00b9", 1 / q2),
        ("q1\u00b2q2", q1**2 * q2),  # a superscript ends by itself
        ("m2\u00a0q2", m2 * q2),
        # names
        ("abs(q2)", sp.Abs(q2)),
        ("ln(b)", sp.log(b)),
        ("atan(q1)", sp.atan(q1)),
        ("atan2(s.yE, s.xE)".replace("s.", ""), sp.atan2(s.yE, s.xE)),
        ("sec(q1)", sp.sec(q1)),
        ("csc(q1)", sp.csc(q1)),
        ("cot(q1)", sp.cot(q1)),
        ("sinh(q1)", sp.sinh(q1)),
        ("cosh(q1)", sp.cosh(q1)),
        ("tanh(q1)", sp.tanh(q1)),
        ("e", sp.E),
        ("e^q1", sp.exp(q1)),
    ],
)
def test_accepted_forms_read_as_decided(typed: str, expected: sp.Basic) -> None:
    read = parse(typed)
    assert read == expected
    assert parse(plain(read)) == read  # answer_read_as is in the same grammar


@pytest.mark.parametrize(
    ("typed", "rule", "column", "says"),
    [
        ("1/2q1", "ambiguous", 4, "a/(b*c)"),
        ("q1/2 q2", "ambiguous", 6, "(a/b)*c"),
        ("q1^2q2", "ambiguous", 5, "q1^2*q2"),
        ("q1^2(q2)", "ambiguous", 5, "q1^(2*q2)"),
        ("q1 2", "implicit_multiplication", 4, "type *"),
        ("2 3", "implicit_multiplication", 3, "type *"),
        ("m2q2", "unknown_name", 1, "m2*q2"),
        ("s1c1", "unknown_name", 1, "s1*c1"),
        ("dcq1", "unknown_name", 1, "allowed names"),
        ("log(b)", "refused_name", 1, "ln(x)"),
        ("arctan(q1)", "refused_name", 1, "atan(x)"),
        ("E", "refused_name", 1, "Euler's number is e"),
        ("2*Pi", "refused_name", 3, "type pi"),
        ("sin q1", "function_call", 5, "sin(...)"),
        ("sin^2(q1)", "function_call", 4, "sin(x)^2"),
        ("cos(q1)^2 + sin**2(q1)", "function_call", 16, "sin(x)^2"),
        ("atan2(yE)", "function_call", 9, "atan2(y, x)"),
        ("q1, q2", "character", 3, "atan2"),
        ("\u221ab", "character", 1, "sqrt(...)"),
        ("\u03b8", "character", 1, "q1"),
        ("0^q2", "zero_power", 2, "type 0"),
        ("0^0", "zero_power", 2, "type 0"),
        ("1e100", "max_exponent", 1, "1e99"),
        ("q2\u00b2 \u00b3", "superscript", 5, "two superscripts"),
        (".\u00b2", "character", 1, "inside a number"),  # '²'.isdigit() is True in Python
        ("\u0663", "character", 1, "ASCII"),  # an Arabic-Indic digit is not a number here
    ],
)
def test_refused_forms_say_where_and_what_to_type(typed: str, rule: str, column: int, says: str) -> None:
    with pytest.raises(AnswerSyntaxError) as info:
        parse(typed)
    assert (info.value.rule, info.value.column) == (rule, column), info.value
    assert says in info.value.message


@pytest.mark.timeout(10)
@pytest.mark.parametrize(
    "typed",
    [
        "sqrt((10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40+1)",  # 51 characters; was ~30 s in parse()
        "(10^30)^40*(10^30)^40*(10^30)^40*(10^30)^40",  # printing it hit the 4300-digit limit
        "sqrt(10^40 + 1)",
        "(10^40 + 7)^(1/3)",
        "1e99*1e99*1e99*1e99*1e99*1e99",
        "999999999999999999999999999999*999999999999999999999999999999*" * 3 + "1",
        "2^(10^40)",
        "(10^40)^q1",
    ],
)
def test_huge_exact_numbers_are_refused_while_building(typed: str) -> None:
    with pytest.raises(AnswerSyntaxError) as info:
        parse(typed)
    assert info.value.rule in ("max_number", "max_exponent")


def test_moderate_exact_numbers_still_parse_and_print() -> None:
    assert parse("sqrt(10^38 + 1)") == sp.sqrt(10**38 + 1)
    assert parse("2^64*3^40") == 2**64 * 3**40
    assert len(plain(parse("1e99*1e50"))) < 200


def test_the_grammar_route_data_is_read_by_the_parser_itself() -> None:
    g = grammar()
    assert {
        "grammar",
        "numbers",
        "names",
        "functions",
        "implicit_multiplication",
        "unicode",
        "limits",
    } <= set(g)
    for example in g["examples"]["accepted"]:
        assert parse(example["read_as"]) == parse(example["answer"])
    for example in g["examples"]["refused"]:
        assert example["rule"] and example["column"] >= 1 and example["message"]
    assert set(g["functions"]) >= {"abs", "ln", "atan", "atan2", "sec", "csc", "cot", "sinh", "cosh", "tanh"}
    assert "log" in g["refused_names"] and "dc1 is one name" in g["names"]["rule"]
