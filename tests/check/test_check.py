"""Answer checking in-process: the whitelist parser, the judge, the feedback.

The judge runs here without the worker pool (tests/check/test_check_api.py and
tests/check/test_check_hostile.py go through it); the expected answers are the solvers' own.
"""

import ast
from pathlib import Path

import pytest
import sympy as sp

from app import ROOT
from app.check import context, parse
from app.check.judge import expected_at, judge
from app.check.sampling import POINTS
from app.check.vocabulary import allowed_names
from app.grammar.parser import MAX_DEPTH, MAX_EXPONENT, AnswerSyntaxError
from app.printed import differences, printed_forms
from app.quantities import quantities
from app.steps import text
from tests import exam_symbols as s

QUANTITIES = quantities()
NAMES = list(QUANTITIES)


def verdict(name: str, answer: str) -> dict:
    """The judge's verdict on one typed answer for one quantity."""
    return judge(parse(answer), QUANTITIES[name].expr, context(name))


# --- the parser --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text_", "expected"),
    [
        ("m2*q2^2 + I1", s.m2 * s.q2**2 + s.I1),
        ("m2*q2**2", s.m2 * s.q2**2),
        ("-q1^2", -(s.q1**2)),  # unary minus binds looser than power
        ("2^3^2", sp.Integer(512)),  # right-associative
        ("q2^-1", 1 / s.q2),
        ("s1*c1", sp.sin(s.q1) * sp.cos(s.q1)),
        ("0.5*m2", s.m2 / 2),  # decimals are exact
        (".25", sp.Rational(1, 4)),
        ("a - b - k", s.a - s.b - s.k),  # left-associative
        ("T/t/b", s.T / s.t / s.b),
        ("sqrt(b)*pi", sp.sqrt(s.b) * sp.pi),
        ("exp(t) + tan(q1)", sp.exp(s.t) + sp.tan(s.q1)),
        ("tau_max1 * ( Fd / Kd )", s.tau_max1 * s.Fd / s.Kd),
        ("+xE\n-\tyE", s.xE - s.yE),
        ("2q2", 2 * s.q2),  # implicit multiplication where it reads one way
        ("m2 q2", s.m2 * s.q2),
        ("q1(q2)", s.q1 * s.q2),
        ("(q1)(q2)", s.q1 * s.q2),
    ],
)
def test_parser_builds_the_expression(text_: str, expected: sp.Basic) -> None:
    assert sp.simplify(parse(text_) - expected) == 0
    assert parse(text_) == expected


@pytest.mark.parametrize(
    ("text_", "rule", "column"),
    [
        ("", "empty", 1),
        ("   ", "empty", 1),
        ("q2 2", "implicit_multiplication", 4),
        ("1/2q2", "ambiguous", 4),
        ("q1^2q2", "ambiguous", 5),
        ("m2*x", "unknown_name", 4),
        ("sin q1", "function_call", 5),
        ("(q1 + q2", "parentheses", 1),
        ("q1 + q2)", "parentheses", 8),
        ("q1 +", "incomplete", 5),
        ("q1 * * q2", "syntax", 6),
        ("q1.real", "character", 3),
        ("q1, q2", "character", 3),
        ("M11 = m2", "character", 5),  # "type only the right-hand side"
        ("q2^65", "max_exponent", 3),
        ("1.2.3", "number", 4),
        ("1/(q1 - q1)", "division_by_zero", 2),
        ("tan(pi/2)", "undefined", 1),
        ("((q1 + 1)^64)^64", "max_exponent", 14),  # sympy would merge it into (q1 + 1)^4096
        ("q1 if q2", "unknown_name", 4),
    ],
)
def test_parser_refuses_with_column_and_rule(text_: str, rule: str, column: int) -> None:
    with pytest.raises(AnswerSyntaxError) as info:
        parse(text_)
    assert info.value.rule == rule
    assert info.value.column == column


def test_unknown_name_lists_what_is_allowed() -> None:
    with pytest.raises(AnswerSyntaxError) as info:
        parse("m2*theta")
    assert info.value.allowed == allowed_names()
    for name in ("q1", "ddq2", "tau_max1", "pi", "s1", "c1", "sqrt"):
        assert name in info.value.message


def test_parser_bounds_depth_and_exponents() -> None:
    depth_ok = "(" * (MAX_DEPTH - 1) + "q1" + ")" * (MAX_DEPTH - 1)
    assert parse(depth_ok) == s.q1
    with pytest.raises(AnswerSyntaxError, match="deeper"):
        parse("(" * (MAX_DEPTH + 1) + "q1" + ")" * (MAX_DEPTH + 1))
    assert parse(f"q2^{MAX_EXPONENT}") == s.q2**MAX_EXPONENT
    with pytest.raises(AnswerSyntaxError) as info:
        parse("9^9^9^9")
    assert info.value.rule == "max_exponent"


@pytest.mark.parametrize("name", NAMES)
def test_the_example_answer_parses_to_the_solver_expression(name: str) -> None:
    """GET /api/check/quantities serves text(expr) as the example: the parser must read it back."""
    expr = QUANTITIES[name].expr
    assert parse(text(expr)) == expr


def test_no_module_of_the_checker_evaluates_text() -> None:
    """The checker's source never calls eval, exec, compile, sympify, S, parse_expr or lambdify."""
    forbidden = {"eval", "exec", "compile", "sympify", "S", "parse_expr", "lambdify", "__import__"}
    files = [*Path(ROOT / "app" / "check").glob("*.py"), ROOT / "app" / "api" / "check.py"]
    assert len(files) >= 6
    for path in files:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                called = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
                assert called not in forbidden, f"{path.name}:{node.lineno} calls {called}"


# --- right answers, in several equivalent forms, for every quantity -------------------------------


def equivalent_forms(expr: sp.Basic) -> dict[str, str]:
    """Equivalent texts of one expression: printed, expanded, factored, reordered, s1/c1, trig identities."""
    forms = {"printed": text(expr), "expanded": text(sp.expand(expr)), "factored": text(sp.factor(expr))}
    terms = sp.Add.make_args(sp.expand(expr))
    forms["reordered"] = " + ".join(f"({text(term)})" for term in reversed(terms))
    forms["shorthand"] = text(expr).replace("sin(q1)", "s1").replace("cos(q1)", "c1")
    forms["times_pythagoras"] = f"({text(expr)})*(s1^2 + c1^2)"
    half_angle = expr.replace(sp.cos, lambda x: 1 - 2 * sp.sin(x / 2) ** 2)  # cos x = 1 - 2 sin^2(x/2)
    if half_angle != expr:
        forms["half_angle"] = text(half_angle)
    double_angle = expr.replace(  # sin^2 x = (1 - cos 2x)/2
        lambda e: e.is_Pow and e.base.func == sp.sin and e.exp == 2,
        lambda e: (1 - sp.cos(2 * e.base.args[0])) / 2,
    )
    if double_angle != expr:
        forms["double_angle"] = text(double_angle)
    return forms


@pytest.mark.parametrize("name", NAMES)
def test_equivalent_forms_are_correct(name: str) -> None:
    forms = equivalent_forms(QUANTITIES[name].expr)
    assert len(set(forms.values())) >= 3
    for kind, answer in forms.items():
        v = verdict(name, answer)
        assert v["correct"], (name, kind, answer, v["feedback"])
        assert v["decided_by"] in ("symbolic", "numeric")
        assert v["checks"]["numeric"]["agreed"]


# Typed by hand, in the exam's notation (s1, c1, grouped as a student would write them).
HAND_WRITTEN = {
    "M11": ["I1 + m1*dc1^2 + I2 + m2*(l1^2 + q2^2)", "(I1 + I2) + m1*dc1*dc1 + m2*l1^2 + m2*q2^2"],
    "M12": ["-m2*l1", "-(l1*m2)"],
    "M22": ["m2", "m2*(s1^2 + c1^2)"],
    "c1": ["2*m2*q2*dq1*dq2", "m2*q2*dq1*dq2 + dq2*m2*q2*dq1"],
    "c2": ["-m2*q2*dq1^2", "-m2*q2*dq1*dq1"],
    "g1": ["g0*((m1*dc1 + m2*l1)*c1 + m2*q2*s1)", "g0*(m1*dc1*c1 + m2*(l1*c1 + q2*s1))"],
    "g2": ["-m2*g0*c1", "-g0*m2*cos(q1)"],
    "a1": ["I1 + m1*dc1^2 + I2 + m2*l1^2"],
    "a2": ["m2"],
    "a3": ["m1*dc1 + m2*l1"],
    "Y11": ["ddq1"],
    "Y12": ["q2^2*ddq1 - l1*ddq2 + 2*q2*dq1*dq2 + g0*q2*s1", "q2*(q2*ddq1 + 2*dq1*dq2 + g0*s1) - l1*ddq2"],
    "Y13": ["g0*c1"],
    "Y21": ["0", "s1^2 + c1^2 - 1"],
    "Y22": ["ddq2 - l1*ddq1 - q2*dq1^2 - g0*c1"],
    "Y23": ["0"],
    "h1": ["2*b*(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))"],
    "h2": ["-2*b*m2*l1"],
    "dq1_star": ["c/(I1 + m1*dc1^2 + I2 + m2*(l1^2 + q2^2))"],
    "dq2_star": ["0"],
    "x_eq": ["xE + Fd/Kd", "(Kd*xE + Fd)/Kd"],
    "y_eq": ["yE"],
    "J11": ["-l1*s1 + (q2 + l2)*c1"],
    "J12": ["s1", "2*sin(q1/2)*cos(q1/2)"],
    "J21": ["l1*c1 + (q2 + l2)*s1"],
    "J22": ["-c1", "sin(q1/2)^2 - cos(q1/2)^2"],
    "detJ": ["-(q2 + l2)", "-l2 - q2"],
    "tau1": ["(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))*b*pi^2/T^2*cos(pi*t/T)"],
    "tau2": [
        "-m2*b*pi^2/T^2*(l1*cos(pi*t/T) + k*b*sin(pi*t/T)^2)",
        "-m2*b*pi^2/T^2*(l1*cos(pi*t/T) + k*b*(1 - cos(2*pi*t/T))/2)",
    ],
    "T_star": ["pi*sqrt(b*(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))/tau_max1)"],
}


def test_every_quantity_has_hand_written_answers() -> None:
    assert set(HAND_WRITTEN) == set(NAMES)


@pytest.mark.parametrize(("name", "answer"), [(n, a) for n, answers in HAND_WRITTEN.items() for a in answers])
def test_hand_written_answers_are_correct(name: str, answer: str) -> None:
    v = verdict(name, answer)
    assert v["correct"], v["feedback"]
    assert v["feedback"].startswith("Correct")


def test_a_trig_identity_is_proved_symbolically() -> None:
    v = verdict("tau2", HAND_WRITTEN["tau2"][1])
    assert v["decided_by"] == "symbolic"
    assert v["checks"]["symbolic"]["result"] == "zero"


# --- wrong answers, with the kind of mistake named ---------------------------------------------------

NONZERO = [n for n in NAMES if QUANTITIES[n].expr != 0]


@pytest.mark.parametrize("name", NONZERO)
def test_sign_and_factor_mistakes_are_named(name: str) -> None:
    expr = text(QUANTITIES[name].expr)
    negative = verdict(name, f"-({expr})")
    assert not negative["correct"] and negative["mistakes"][0] == "sign"
    assert "sign" in negative["feedback"]
    tripled = verdict(name, f"3*({expr})")
    assert not tripled["correct"] and tripled["mistakes"][0] == "factor"
    assert tripled["factor"] == "3"
    halved = verdict(name, f"({expr})/2")
    assert halved["factor"] == "1/2"


@pytest.mark.parametrize(
    "name", [n for n in NONZERO if len(sp.Add.make_args(sp.expand(QUANTITIES[n].expr))) > 1]
)
def test_a_missing_term_is_named_with_its_variables(name: str) -> None:
    terms = sp.Add.make_args(sp.expand(QUANTITIES[name].expr))
    for dropped in range(len(terms)):
        rest = sp.Add(*(t for i, t in enumerate(terms) if i != dropped))
        v = verdict(name, text(rest))
        assert not v["correct"]
        kind = v["mistakes"][0]
        # Dropping a term can also produce another quantity (M11 - m2 q2^2 = a1) or the printed form.
        assert kind in ("missing_term", "other_quantity", "printed_solution"), (text(rest), v)
        if kind == "missing_term":
            assert v["term_depends_on"] == sorted(sym.name for sym in terms[dropped].free_symbols)


def test_an_extra_term_and_a_wrong_coefficient_are_named() -> None:
    extra = verdict("M11", "I1 + I2 + m1*dc1^2 + m2*l1^2 + m2*q2^2 + m2*q2*l1")
    assert extra["mistakes"][0] == "extra_term"
    assert extra["term_depends_on"] == ["l1", "m2", "q2"]
    coefficient = verdict("M11", "I1 + I2 + m1*dc1^2 + m2*l1^2 + 2*m2*q2^2")
    assert coefficient["mistakes"][0] == "term_coefficient"
    assert "m2 and q2" in coefficient["feedback"]


def test_wrong_units_are_named() -> None:
    v = verdict("tau1", "(I1 + m1*dc1^2 + I2 + m2*(l1^2 + k^2))*b*pi^2*cos(pi*t/T)")
    assert "units" in v["mistakes"]
    assert v["units"] == {"answer": "kg m^2", "expected": "kg m^2/s^2"}
    assert v["mistakes"][0] == "factor" and "T" in v["feedback"]  # missing 1/T^2
    mixed = verdict("M11", "I1 + q1")
    assert "units" in mixed["mistakes"] and "inconsistent units" in mixed["feedback"]


@pytest.mark.parametrize("difference", differences(), ids=lambda d: d.quantity)
def test_the_printed_mistaken_forms_are_recognized(difference) -> None:
    printed = printed_forms()[difference.quantity]
    v = verdict(difference.quantity, text(printed))
    assert not v["correct"]
    assert v["mistakes"][0] == "printed_solution"
    assert difference.explanation in v["feedback_ascii"]


def test_the_printed_forms_that_agree_with_the_derivation_are_correct() -> None:
    corrected = {d.quantity for d in differences()}
    for name, printed in printed_forms().items():
        if name not in corrected:
            assert verdict(name, text(printed))["correct"], name


def test_other_quantity_and_zero_are_named() -> None:
    assert verdict("M11", "I1 + I2 + m1*dc1^2 + m2*l1^2")["mistakes"][0] == "other_quantity"
    zero = verdict("M11", "0")
    assert zero["mistakes"][0] == "zero"
    not_zero = verdict("Y21", "q2*ddq1")
    assert not_zero["mistakes"][0] == "not_zero" and "ddq1 and q2" in not_zero["feedback_ascii"]


def test_a_rounded_number_is_not_correct() -> None:
    v = verdict("h1", "2.0000001*b*(I1 + I2 + m1*dc1^2 + m2*(l1^2 + k^2))")
    assert not v["correct"]
    # Differences below the floating-point tolerance are caught in 30-digit arithmetic.
    for tiny in ("m2 + 0.000000000001", "m2 + 0.000000000001*q1", "m2*1.0000000000001"):
        w = verdict("M22", tiny)
        assert not w["correct"] and w["mistakes"] == ["rounding"], (tiny, w)


def test_a_wrong_answer_comes_with_a_counterexample_point() -> None:
    v = verdict("J11", "-l1*s1 + q2*c1")
    example = v["checks"]["numeric"]["counterexample"]
    point = {s.BY_NAME[k]: v for k, v in example["at"].items()}
    assert example["expected"] == pytest.approx(float(QUANTITIES["J11"].expr.subs(point)), rel=1e-9)
    assert example["answer"] != pytest.approx(example["expected"])


def test_the_expected_values_are_evaluated_once_per_question_and_judge_as_fresh_ones() -> None:
    expected = QUANTITIES["M11"].expr
    answers = ["I1 + m1*dc1^2 + I2 + m2*(l1^2 + q2^2)", "I1 + m2*q2^2", "m2*q2 + I2"]
    expected_at.cache_clear()
    fresh = []
    for answer in answers:
        fresh.append(judge(parse(answer), expected, context("M11")))
        expected_at.cache_clear()
    for answer in answers:  # the second and third find the first's expected values
        before = expected_at.cache_info()
        assert judge(parse(answer), expected, context("M11")) == fresh[answers.index(answer)]
        after = expected_at.cache_info()
        assert after.misses - before.misses == (POINTS if answer == answers[0] else 0)
